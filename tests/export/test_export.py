"""`calfarm export`: the folder works on its own, copied away from this checkout and venv.

Each check runs on a copy in a new temporary place, with the original deleted, and uses an
outside reader as the oracle: urdfdom's check_urdf, Pinocchio's URDF and SRDF parsers, MuJoCo
in a fresh process.
"""

import filecmp
import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from calfarm_kin import sim
from calfarm_kin.cli import main
from calfarm_kin.errors import CalfarmError
from calfarm_kin.export import MJCF_FILE, SRDF_FILE, URDF_FILE, export_folder
from calfarm_kin.model import (
    ARM_LINK_SUFFIXES,
    FLOOR_NAME,
    CollisionChecker,
    example_robot_data_share,
)
from calfarm_kin.sim import ConventionMap

_TIMEOUT_S = 120


def _copied_export(tmp_path_factory, robot, name: str, **options) -> Path:
    """Export, copy the folder to a fresh place, delete the original; return the copy."""
    made = tmp_path_factory.mktemp(f"made_{name}") / "out"
    export_folder(robot, made, **options)
    copy = tmp_path_factory.mktemp(f"moved_{name}") / "go2_calfarm"
    shutil.copytree(made, copy)
    shutil.rmtree(made)
    return copy


@pytest.fixture(scope="module")
def folder(tmp_path_factory, robot):
    return _copied_export(tmp_path_factory, robot, "plain")


@pytest.fixture(scope="module")
def ros_folder(tmp_path_factory, robot):
    return _copied_export(tmp_path_factory, robot, "ros", ros=True)


def _random_q(robot, rng):
    m = robot.model
    lo, hi = m.lowerPositionLimit.copy(), m.upperPositionLimit.copy()
    q = pin.neutral(m)
    q[7:] = rng.uniform(lo[7:], hi[7:])
    q[0:3] = rng.uniform(-0.5, 0.5, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def _configurations(robot, n: int = 4):
    rng = np.random.default_rng(7)
    return [robot.standing_configuration()] + [_random_q(robot, rng) for _ in range(n)]


# ---------------------------------------------------------------------------------------------
# the URDF


@pytest.mark.parametrize("variant", ["folder", "ros_folder"])
def test_check_urdf_parses_the_copied_urdf(variant, request):
    exe = shutil.which("check_urdf")
    if exe is None:
        pytest.skip(
            "urdfdom's check_urdf is missing: run `make urdfdom` (apt-installs Debian's "
            "liburdfdom-tools; `make test` does it)"
        )
    urdf = request.getfixturevalue(variant) / URDF_FILE
    res = subprocess.run([exe, str(urdf)], capture_output=True, text=True, timeout=_TIMEOUT_S)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Successfully Parsed XML" in res.stdout
    assert "robot name is: go2_calfarm" in res.stdout


def _load_pinocchio(urdf: Path, package_dir: Path):
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer(), mimic=True)
    geoms = {}
    for kind in (pin.GeometryType.COLLISION, pin.GeometryType.VISUAL):
        geoms[kind] = pin.buildGeomFromUrdf(model, str(urdf), kind, None, [str(package_dir)])
    return model, geoms


def _assert_same_fk(robot, model, geoms, root: Path):
    assert model.nq == robot.model.nq and list(model.names) == list(robot.model.names)
    for kind, gm in geoms.items():
        ref = robot.collision_model if kind == pin.GeometryType.COLLISION else robot.visual_model
        assert [g.name for g in gm.geometryObjects] == [g.name for g in ref.geometryObjects]
        for g in gm.geometryObjects:
            if g.meshPath.endswith((".stl", ".dae")):  # read from the copy, not the venv
                assert Path(g.meshPath).resolve().is_relative_to(root.resolve()), g.meshPath
    data = model.createData()
    names = [f.name for f in model.frames]
    assert names == [f.name for f in robot.model.frames]
    for q in _configurations(robot):
        pin.framesForwardKinematics(model, data, q)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        for k in range(model.nframes):
            assert np.allclose(
                data.oMf[k].homogeneous, robot.data.oMf[k].homogeneous, atol=1e-12, rtol=0
            ), names[k]


def test_pinocchio_loads_the_copy_and_its_fk_is_the_toolkit_s(folder, robot):
    urdf = folder / URDF_FILE
    # relative mesh paths: Pinocchio resolves them against its package dirs, here the URDF's own
    model, geoms = _load_pinocchio(urdf, urdf.parent)
    _assert_same_fk(robot, model, geoms, folder)


def test_ros_form_loads_with_the_package_parent_as_only_path(ros_folder, robot):
    text = (ros_folder / URDF_FILE).read_text()
    refs = re.findall(r'filename="([^"]*)"', text)
    assert refs and all(r.startswith("package://go2_calfarm/meshes/") for r in refs)
    model, geoms = _load_pinocchio(ros_folder / URDF_FILE, ros_folder.parent)
    _assert_same_fk(robot, model, geoms, ros_folder)
    pkg = ET.parse(ros_folder / "package.xml").getroot()
    assert pkg.get("format") == "3" and pkg.findtext("name") == "go2_calfarm"
    assert pkg.find("maintainer").get("email")
    assert pkg.findtext("export/build_type") == "ament_cmake"
    assert "install(DIRECTORY urdf srdf mjcf meshes" in (ros_folder / "CMakeLists.txt").read_text()


def test_only_the_referenced_meshes_are_copied_unmodified(folder):
    share = example_robot_data_share() / "example-robot-data" / "robots"
    urdf = folder / URDF_FILE
    mjcf = folder / MJCF_FILE
    refs = {
        (urdf.parent / r).resolve() for r in re.findall(r'filename="([^"]*)"', urdf.read_text())
    }
    refs |= {(mjcf.parent / r).resolve() for r in re.findall(r' file="([^"]*)"', mjcf.read_text())}
    meshes = {
        p.resolve()
        for p in (folder / "meshes").rglob("*")
        if p.suffix.lower() in (".stl", ".dae", ".obj")
    }
    assert meshes == refs and all(p.is_file() for p in refs)
    for p in meshes:
        rel = p.relative_to((folder / "meshes").resolve())
        assert filecmp.cmp(p, share / rel, shallow=False), rel


def test_the_meshes_licence_travels_with_them(folder):
    files = importlib.metadata.files("example-robot-data")
    lic = [f for f in files if ".dist-info" in str(f) and Path(str(f)).name.startswith("LICENSE")]
    assert lic, "example-robot-data's distribution carries a LICENSE"
    copied = folder / "meshes" / "LICENSE.example-robot-data"
    assert copied.read_bytes() == Path(lic[0].locate()).read_bytes()
    notice = (folder / "meshes" / "NOTICE.md").read_text()
    assert "LICENSE.example-robot-data" in notice and "MPL-2.0" in notice
    assert "MPL-2.0" in (folder / "meshes" / "go2_description" / "README.md").read_text()
    assert "meshes/NOTICE.md" in (folder / "README.md").read_text()


def test_the_folder_readme_code_runs_in_the_copy(folder, ros_folder, robot):
    for root in (folder, ros_folder):
        code = re.search(r"```python\n(.*?)```", (root / "README.md").read_text(), re.S).group(1)
        code += "\nprint(len(q), model.nq)\n"
        res = subprocess.run(
            [sys.executable, "-c", code],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=_TIMEOUT_S,
            env={**os.environ, "PYTHONPATH": ""},
        )
        assert res.returncode == 0, res.stderr
        nq = int(res.stdout.split()[-1])
        assert int(res.stdout.split()[-2]) == nq and nq >= robot.model.nq


# ---------------------------------------------------------------------------------------------
# the MJCF, in a fresh process


_MUJOCO_SCRIPT = r"""
import json, sys
import mujoco, numpy as np
m = mujoco.MjModel.from_xml_path(sys.argv[1])
d = mujoco.MjData(m)
out = {"names": [m.body(i).name for i in range(m.nbody)], "nu": m.nu, "ncam": m.ncam,
       "nsite": m.nsite, "nexclude": m.nexclude, "nmesh": m.nmesh,
       "actuators": [m.actuator(i).name for i in range(m.nu)],
       "gainprm": m.actuator_gainprm[:, 0].tolist(),
       "cameras": [m.camera(i).name for i in range(m.ncam)],
       "xpos": [], "xquat": []}
for qpos in json.loads(sys.stdin.read()):
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    out["xpos"].append(d.xpos.tolist())
    out["xquat"].append(d.xquat.tolist())
print(json.dumps(out))
"""


def _mujoco_in_fresh_process(xml: Path, qposes, cwd: Path) -> dict:
    res = subprocess.run(
        [sys.executable, "-c", _MUJOCO_SCRIPT, str(xml)],
        cwd=cwd,
        input=json.dumps([q.tolist() for q in qposes]),
        capture_output=True,
        text=True,
        timeout=_TIMEOUT_S,
        env={**os.environ, "PYTHONPATH": ""},
    )
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def _assert_mujoco_matches(out: dict, robot):
    model = sim.build_model(robot)
    conv = ConventionMap.build(robot.model, model)
    import mujoco

    data = mujoco.MjData(model)
    assert out["names"] == [model.body(i).name for i in range(model.nbody)]
    assert (out["nu"], out["ncam"], out["nsite"], out["nexclude"]) == (
        model.nu,
        model.ncam,
        model.nsite,
        model.nexclude,
    )
    assert out["actuators"] == [model.actuator(i).name for i in range(model.nu)]
    assert np.array_equal(out["gainprm"], model.actuator_gainprm[:, 0])
    assert sim.HEAD_CAMERA in out["cameras"]
    for k, q in enumerate(_configurations(robot)):
        data.qpos[:] = conv.q_to_qpos(q, model.qpos0)
        mujoco.mj_kinematics(model, data)
        assert np.abs(np.array(out["xpos"][k]) - data.xpos).max() <= 1e-9
        assert np.abs(np.array(out["xquat"][k]) - data.xquat).max() <= 1e-9
        # and Pinocchio's link frames (independent of MuJoCo's URDF import)
        pin.framesForwardKinematics(robot.model, robot.data, q)
        for b, name in enumerate(out["names"]):
            if b and robot.model.existFrame(name):
                p = robot.data.oMf[robot.model.getFrameId(name)].translation
                assert np.abs(np.array(out["xpos"][k][b]) - p).max() <= 1e-9, name


def test_mujoco_loads_the_copied_mjcf_in_a_fresh_process(folder, robot, tmp_path):
    model = sim.build_model(robot)
    conv = ConventionMap.build(robot.model, model)
    qposes = [conv.q_to_qpos(q, model.qpos0) for q in _configurations(robot)]
    out = _mujoco_in_fresh_process(folder / MJCF_FILE, qposes, tmp_path)
    assert out["nmesh"] == model.nmesh
    _assert_mujoco_matches(out, robot)


def test_sim_export_writes_a_portable_mjcf_and_creates_its_folder(robot, tmp_path):
    target = tmp_path / "new" / "deeper" / "go2.xml"
    assert main(["sim", "export", str(target)]) == 0
    assert (target.parent / "meshes" / "LICENSE.example-robot-data").is_file()
    moved = tmp_path / "elsewhere"
    shutil.copytree(target.parent, moved)
    shutil.rmtree(tmp_path / "new")
    _assert_no_absolute_paths(moved, tmp_path)
    model = sim.build_model(robot)
    conv = ConventionMap.build(robot.model, model)
    qposes = [conv.q_to_qpos(q, model.qpos0) for q in _configurations(robot)]
    _assert_mujoco_matches(_mujoco_in_fresh_process(moved / "go2.xml", qposes, tmp_path), robot)


# ---------------------------------------------------------------------------------------------
# the SRDF


def test_srdf_states_are_the_standing_stance_and_the_hold_pose(folder, robot):
    model = pin.buildModelFromUrdf(str(folder / URDF_FILE), pin.JointModelFreeFlyer(), mimic=True)
    pin.loadReferenceConfigurations(model, str(folder / SRDF_FILE), False)
    refs = model.referenceConfigurations
    assert "standing" in refs and "hold" in refs
    standing = robot.standing_configuration()
    assert not np.array_equal(standing, pin.neutral(model))
    assert np.array_equal(np.asarray(refs["standing"]), standing)
    hold = np.asarray(refs["hold"])
    arm = np.concatenate([robot.arm_q_indices(s) for s in ("left", "right")])
    assert np.array_equal(hold[arm], np.tile(robot.hold_arm_q(), 2))
    rest = np.setdiff1d(np.arange(model.nq), arm)
    assert np.array_equal(hold[rest], pin.neutral(model)[rest])  # `hold` names the arms only


def test_srdf_disables_exactly_the_pairs_the_collision_checker_ignores(folder, robot):
    urdf = str(folder / URDF_FILE)
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer(), mimic=True)
    gm = pin.buildGeomFromUrdf(
        model, urdf, pin.GeometryType.COLLISION, None, [str(folder / "urdf")]
    )
    # every pair of two links (addAllCollisionPairs would skip pairs on one joint; a link's
    # geometries are never tested against each other, an SRDF has no word for that)
    for i in range(gm.ngeoms):
        for j in range(i + 1, gm.ngeoms):
            if gm.geometryObjects[i].parentFrame != gm.geometryObjects[j].parentFrame:
                gm.addCollisionPair(pin.CollisionPair(i, j))
    pin.removeCollisionPairs(model, gm, str(folder / SRDF_FILE), False)
    names = [g.name for g in gm.geometryObjects]
    kept = {frozenset((names[p.first], names[p.second])) for p in gm.collisionPairs}

    def is_arm(name):
        return any(name.startswith(f"{p}_{s}_") for p in ("FL", "FR") for s in ARM_LINK_SUFFIXES)

    kept_arm = {k for k in kept if any(is_arm(n) for n in k)}
    checked = {frozenset(p) for p in CollisionChecker(robot).pair_names if FLOOR_NAME not in p}
    assert kept_arm == checked
    # the stock Go2's adjacent pairs are disabled too
    assert frozenset(("base_0", "FL_thigh_0")) not in kept
    assert frozenset(("RL_calf_0", "RL_foot_0")) not in kept


# ---------------------------------------------------------------------------------------------
# portability, determinism, and the target folder


def _assert_no_absolute_paths(root: Path, tmp_base: Path):
    forbidden = {
        str(tmp_base),
        str(root),
        "/work",
        "site-packages",
        sys.prefix,
        str(Path.home()),
        str(example_robot_data_share()),
        "file://",
    }
    for path in root.rglob("*"):
        if not path.is_file():
            continue
        data = path.read_bytes()
        for word in forbidden:
            assert word.encode() not in data, f"{path.relative_to(root)} contains {word!r}"
        if path.suffix in (".urdf", ".xml", ".srdf"):
            for el in ET.parse(path).getroot().iter():
                for key, value in el.attrib.items():
                    assert not value.startswith(("/", "\\")) and not re.match(
                        r"^[A-Za-z]:[\\/]", value
                    ), (path, key)
        if path.suffix in (".md", ".txt") or path.name in ("CMakeLists.txt",):
            assert not re.search(r"(^|[\s`'\"(=])/[A-Za-z]", data.decode()), path


def test_no_file_in_the_folder_holds_an_absolute_path(folder, ros_folder, tmp_path_factory):
    for root in (folder, ros_folder):
        _assert_no_absolute_paths(root, tmp_path_factory.getbasetemp())


def test_exporting_twice_gives_the_same_bytes(folder, robot, tmp_path):
    again = tmp_path / "again"
    export_folder(robot, again)
    a = sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())
    b = sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    assert a == b
    for rel in a:
        assert (folder / rel).read_bytes() == (again / rel).read_bytes(), rel


def test_a_non_empty_folder_needs_force(robot, tmp_path):
    out = tmp_path / "exists"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    with pytest.raises(CalfarmError, match="--force"):
        export_folder(robot, out)
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]  # untouched
    stale = out / "meshes" / "stale.stl"
    stale.parent.mkdir()
    stale.write_text("old")
    res = export_folder(robot, out, force=True)
    assert (out / "mine.txt").read_text() == "keep me"  # only the export's own entries replaced
    assert not stale.exists()
    assert (out / URDF_FILE).is_file() and URDF_FILE in res.files
    assert json.loads(json.dumps(res.to_dict()))["files"] == res.files
    # and the CLI: refused without --force (exit 2, the reason on stderr), fine with it
    assert main(["export", "--out", str(out)]) == 2
    assert main(["export", "--out", str(out), "--force"]) == 0


def test_a_file_where_the_folder_should_be_is_a_clear_error(robot, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    with pytest.raises(CalfarmError, match="is a file"):
        export_folder(robot, afile)
    with pytest.raises(CalfarmError, match="is a file"):
        export_folder(robot, afile / "sub")
    assert main(["export", "--out", str(afile)]) == 2
    assert "is a file" in capsys.readouterr().err
    with pytest.raises(CalfarmError, match="Name <email"):
        export_folder(robot, tmp_path / "ros", ros=True, maintainer="nobody")
    assert not (tmp_path / "ros").exists()  # checked before anything is written
    assert main(["sim", "export", str(tmp_path / "model.txt")]) == 2


def test_cli_export_creates_missing_parents(tmp_path, capsys):
    out = tmp_path / "a" / "b" / "robot"
    assert main(["export", "--out", str(out), "--ros"]) == 0
    assert (out / "package.xml").is_file() and (out / SRDF_FILE).is_file()
    assert "exported go2_calfarm" in capsys.readouterr().out
