import os

# before anything imports MuJoCo: headless rendering for every test module, whatever runs first
os.environ.setdefault("MUJOCO_GL", "egl")

import importlib.util
import warnings
from pathlib import Path

import pytest

warnings.filterwarnings("ignore", message=".*package dir.*")

ROOT = Path(__file__).resolve().parents[1]


def load_analysis(name: str):
    """A script of analysis/ as a module (the benchmarks live outside the library)."""
    spec = importlib.util.spec_from_file_location(
        f"analysis_{name}", ROOT / "analysis" / f"{name}.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def robot():
    import calfarm_kin as ck

    return ck.load_robot()


@pytest.fixture(scope="session")
def q_stand(robot):
    return robot.standing_configuration()


def pytest_collection_modifyitems(config, items):
    """Tests that drive chromium (through the `browser` fixture) carry the `browser` marker."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.browser)
