"""Every dependency the toolkit names imports together from the one environment."""

import importlib

import pytest

NAMED = ["pinocchio", "placo", "qpsolvers", "proxsuite", "mujoco", "meshcat", "numpy", "coal"]


def test_named_packages_import_together():
    mods = {name: importlib.import_module(name) for name in NAMED}
    assert mods["pinocchio"].__version__ == "3.8.0"  # placo 0.10.2 is built against it
    import qpsolvers

    assert "proxqp" in qpsolvers.available_solvers


def test_example_robot_data_found_through_metadata():
    from calfarm_kin.model import example_robot_data_share, stock_go2_urdf_path

    share = example_robot_data_share()
    assert (share / "example-robot-data").is_dir()
    assert stock_go2_urdf_path().is_file()


def test_placo_loads_the_robot(tmp_path):
    placo = pytest.importorskip("placo")
    from calfarm_kin.model import urdf_for_mujoco

    path = tmp_path / "go2_calfarm.urdf"
    path.write_text(urdf_for_mujoco())
    wrapper = placo.RobotWrapper(str(path), placo.Flags.ignore_collisions)
    assert "FL_arm_slide_joint" in list(wrapper.joint_names())
