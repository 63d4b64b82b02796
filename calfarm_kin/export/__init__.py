"""A portable robot description: URDF, MJCF, SRDF and meshes in one folder (`calfarm export`).

`export_folder(robot, out)` writes it; `write_mjcf_file(robot, path)` writes only the MJCF and its
meshes (`calfarm sim export`). Neither writes an absolute path, so the output can be copied.
"""

from calfarm_kin.export.folder import ExportResult, export_folder, license_notices, write_mjcf_file
from calfarm_kin.export.layout import MJCF_FILE, ROBOT_NAME, SRDF_FILE, URDF_FILE
from calfarm_kin.export.mjcf import portable_mjcf
from calfarm_kin.export.srdf import disabled_collision_pairs, generate_srdf
from calfarm_kin.export.urdf import portable_urdf

__all__ = [
    "ExportResult",
    "export_folder",
    "write_mjcf_file",
    "license_notices",
    "portable_urdf",
    "portable_mjcf",
    "generate_srdf",
    "disabled_collision_pairs",
    "URDF_FILE",
    "MJCF_FILE",
    "SRDF_FILE",
    "ROBOT_NAME",
]
