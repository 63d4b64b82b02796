"""The package version: pyproject.toml reads it (dynamic version), so does `calfarm --version`."""

__version__ = "0.2.0"
