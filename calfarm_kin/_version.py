"""The package version, read by pyproject.toml (setuptools dynamic version) and `calfarm --version`."""

__version__ = "0.2.0"
