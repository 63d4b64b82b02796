import os

# before anything imports MuJoCo: headless rendering for every test module, whatever runs first
os.environ.setdefault("MUJOCO_GL", "egl")

import warnings

import pytest

warnings.filterwarnings("ignore", message=".*package dir.*")


@pytest.fixture(scope="session")
def robot():
    import calfarm_kin as ck

    return ck.load_robot()


@pytest.fixture(scope="session")
def q_stand(robot):
    return robot.standing_configuration()
