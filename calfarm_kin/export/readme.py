"""Text files of an exported folder: its README, the meshes' NOTICE, ROS package.xml/CMakeLists."""

from __future__ import annotations

from calfarm_kin.export.layout import MJCF_FILE, ROBOT_NAME, SRDF_FILE, URDF_FILE

__all__ = ["folder_readme", "notice", "package_xml", "cmake_lists"]

_MPL_EXHIBIT_A = (
    "This Source Code Form is subject to the terms of the Mozilla Public License, v. 2.0. If a "
    "copy of the MPL was not distributed with this file, You can obtain one at "
    "https://mozilla.org/MPL/2.0/."
)


def notice(dist: str, version: str, license_file: str, descriptions: list[str]) -> str:
    """Where the meshes come from and under which terms they travel."""
    readmes = ", ".join(f"`{d}/README.md`" for d in descriptions)
    return f"""# Meshes: origin and terms

Every file under `meshes/` is an unmodified copy from the Python distribution `{dist}`
{version} (https://github.com/Gepetto/example-robot-data), which packages them from Unitree's
robot descriptions. Only the files the URDF and the MJCF reference are copied.

- `{license_file}`: the licence of `{dist}`, copied from its installed distribution.
- {readmes}: `{dist}`'s notes on each robot description: its upstream source and licence
  (for the Go2: Unitree's `unitree_ros` `go2_description`, MPL-2.0).

For the MPL-2.0 files: {_MPL_EXHIBIT_A}
"""


def folder_readme(version: str, files: list[str], n_meshes: int, n_pairs: int, ros: bool) -> str:
    """The folder's README.md: what each file is and how each tool loads it."""
    listing = "\n".join(f"- `{f}`" for f in files if not f.startswith("meshes/go2_description/"))
    ros_note = (
        f"""
## ROS 2

This folder is the ROS 2 package `{ROBOT_NAME}` (`package.xml`, an ament `CMakeLists.txt` that
installs `urdf/ mjcf/ srdf/ meshes/`). Put it in a workspace as `src/{ROBOT_NAME}` (the folder
name must be the package name for `package://` to resolve), `colcon build`, source the workspace,
then e.g. `robot_state_publisher` with the URDF text and RViz. Mesh references are
`package://{ROBOT_NAME}/meshes/...`; Pinocchio resolves them with the folder's *parent* as the
package directory.
"""
        if ros
        else ""
    )
    mesh_form = (
        f"`package://{ROBOT_NAME}/meshes/...`" if ros else "mesh paths relative to the URDF file"
    )
    pin_dirs, pin_note = (
        ("[str(folder.resolve().parent)]", "package:// resolves in the folder's parent")
        if ros
        else ('[str(folder / "urdf")]', "mesh paths are relative to the URDF's folder")
    )
    return f"""# {ROBOT_NAME}: Unitree Go2 with calf-integrated arms

The modified Go2 of "Calf-Integrated Arms for Bimanual Quadruped Loco-Manipulation": each front
calf carries a prismatic slider, a pitch and a yaw joint and a parallel gripper. Written by
`calfarm export` (calfarm-kin {version}); self-contained, with no absolute path in any file, so
the folder can be copied anywhere.

## Files

{listing}
- `meshes/go2_description/...`: the {n_meshes} stock Go2 meshes the URDF and MJCF reference

`{URDF_FILE}` is the kinematic and inertial description: `.dae` visuals and `.stl` collisions
({mesh_form}), the arm's parts as boxes and cylinders, the fingers a mimic pair. The floating
base is implicit: add a free joint at link `base`.

`{MJCF_FILE}` is the simulator's model as calfarm-kin runs it: floor, free joint `root_joint`,
position actuators with the toolkit's gains and limits, armature and friction, pinch-point sites,
the head RGB-D camera `head_camera`, and the contact excludes. Mesh paths are relative to it;
numbers are written at full precision.

`{SRDF_FILE}` names the groups (legs, `left_arm`/`right_arm` chains to the pinch points, grippers,
`arms`, `whole_body`), two states, `standing` (the stance with feet on the floor, arms in the hold
pose, grippers closed; `root_joint` as x y z qx qy qz qw) and `hold` (the arms' hold pose), the
end effectors, and {n_pairs} disabled collision pairs: the stock Go2's adjacent links and the arm
link pairs calfarm-kin's collision checker ignores (reason "User").

## Loading it

```python
import mujoco
model = mujoco.MjModel.from_xml_path("{MJCF_FILE}")

import pinocchio as pin
from pathlib import Path
folder = Path(".")
urdf = str(folder / "{URDF_FILE}")
# {pin_note}
model, collision, visual = pin.buildModelsFromUrdf(urdf, {pin_dirs}, pin.JointModelFreeFlyer())
pin.loadReferenceConfigurations(model, str(folder / "{SRDF_FILE}"))
q = model.referenceConfigurations["standing"]
```

`check_urdf {URDF_FILE}` (urdfdom) parses it. Other URDF importers (Isaac Lab, PyBullet, RViz)
resolve mesh paths relative to the file or through `package://`; calfarm-kin's tests check
urdfdom, Pinocchio and MuJoCo on a copy of this folder, not those tools.
{ros_note}
## Licences

calfarm-kin's generated files: BSD-3-Clause. The meshes keep their own terms; see
`meshes/NOTICE.md`, which names the licence files copied beside them.
"""


_SCHEMA = (
    '<?xml-model href="http://download.ros.org/schema/package_format3.xsd" '
    'schematypens="http://www.w3.org/2001/XMLSchema"?>'
)


def package_xml(version: str, maintainer: str, email: str) -> str:
    """ROS 2 package manifest (format 3) of the exported folder."""
    return f"""<?xml version="1.0"?>
{_SCHEMA}
<package format="3">
  <name>{ROBOT_NAME}</name>
  <version>{version}</version>
  <description>Unitree Go2 with calf-integrated arms: URDF, SRDF, MJCF and meshes, written by
    calfarm export.</description>
  <maintainer email="{email}">{maintainer}</maintainer>
  <license>BSD-3-Clause</license>
  <license>BSD-2-Clause</license>
  <license>MPL-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
"""


def cmake_lists() -> str:
    """ament_cmake build file that installs the description folders into share/<package>."""
    return f"""cmake_minimum_required(VERSION 3.8)
project({ROBOT_NAME} NONE)
find_package(ament_cmake REQUIRED)
install(DIRECTORY urdf srdf mjcf meshes DESTINATION share/${{PROJECT_NAME}})
ament_package()
"""
