"""Where each file of an exported robot folder lives, and where each stock mesh goes in it."""

from __future__ import annotations

from pathlib import PurePosixPath

from calfarm_kin.errors import CalfarmError

__all__ = [
    "ROBOT_NAME",
    "URDF_FILE",
    "MJCF_FILE",
    "SRDF_FILE",
    "MESH_DIR",
    "README_FILE",
    "PACKAGE_XML",
    "CMAKE_LISTS",
    "ENTRIES",
    "STOCK_PREFIX",
    "mesh_destination",
]

ROBOT_NAME = "go2_calfarm"  # also the ROS package name of `--ros`
URDF_FILE = f"urdf/{ROBOT_NAME}.urdf"
MJCF_FILE = f"mjcf/{ROBOT_NAME}.xml"
SRDF_FILE = f"srdf/{ROBOT_NAME}.srdf"
MESH_DIR = "meshes"
README_FILE = "README.md"
PACKAGE_XML = "package.xml"
CMAKE_LISTS = "CMakeLists.txt"
# every top-level entry an export writes; `--force` replaces exactly these
ENTRIES = ("urdf", "mjcf", "srdf", MESH_DIR, README_FILE, PACKAGE_XML, CMAKE_LISTS)

# meshes of the stock Go2 inside example-robot-data's share folder
STOCK_PREFIX = PurePosixPath("example-robot-data/robots")


def mesh_destination(share_relative: str) -> PurePosixPath:
    """`meshes/...` path in the folder of a mesh given relative to example-robot-data's share.

    `example-robot-data/robots/go2_description/visuals/base.dae` -> `meshes/go2_description/...`.
    """
    rel = PurePosixPath(share_relative)
    if ".." in rel.parts or rel.is_absolute():
        raise CalfarmError(
            f"mesh path {share_relative!r} must be relative to example-robot-data's "
            "share folder, without '..'"
        )
    try:
        inner = rel.relative_to(STOCK_PREFIX)
    except ValueError:
        raise CalfarmError(
            f"mesh {share_relative!r} is not one of example-robot-data's robot "
            f"meshes (expected a path under {STOCK_PREFIX}/)"
        ) from None
    return PurePosixPath(MESH_DIR) / inner
