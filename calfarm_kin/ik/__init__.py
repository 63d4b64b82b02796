"""Position IK of one arm's pinch point over (q1, q2, q3): the paper's DLS, QP, closed form, batch.

Every solver moves only one side's slider, pitch and yaw, holds legs, base and grippers at the
given q, never returns a configuration outside the joint limits, and reports an `IKResult` whose
`residual_m` is the true distance between the pinch point and the target. Unreachable targets are
not errors: the result is the best effort with `success=False`.
"""

from calfarm_kin.ik.analytic import solve_analytic
from calfarm_kin.ik.analytic_batch import solve_analytic_batch
from calfarm_kin.ik.batch import solve_dls_batch
from calfarm_kin.ik.bimanual import solve_bimanual
from calfarm_kin.ik.checks import check_targets
from calfarm_kin.ik.distance import workspace_distance
from calfarm_kin.ik.dls import solve_dls, track_step
from calfarm_kin.ik.qp import solve_qp
from calfarm_kin.ik.results import (
    DEFAULT_TOL_M,
    BatchIKResult,
    BimanualResult,
    IKResult,
)

__all__ = [
    "check_targets",
    "DEFAULT_TOL_M",
    "IKResult",
    "BatchIKResult",
    "BimanualResult",
    "solve_analytic",
    "solve_analytic_batch",
    "solve_dls",
    "track_step",
    "solve_qp",
    "workspace_distance",
    "solve_dls_batch",
    "solve_bimanual",
]
