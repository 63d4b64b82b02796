"""First steps: load the robot, read the stance, solve an arm IK, check it in MuJoCo.

python examples/quickstart.py
"""

import numpy as np

import calfarm_kin as ck
from calfarm_kin import ik, sim

robot = ck.load_robot()
q = robot.standing_configuration()
print("arm joints:", robot.arm_joint_names("left"))
print("left arm base z [m]:", round(float(robot.arm_base_point(q, "left")[2]), 4))

# a floor-level grasp point in front of the left foot: paper's DLS in reach mode
target = np.array([0.24, 0.10, 0.03])
res = ik.solve_dls(robot, target, "left", q=q, mode="reach")
print(
    f"IK success {res.success}, residual {res.residual_m * 1e3:.3f} mm, arm q {res.arm_q.round(3)}"
)
exact = ik.solve_analytic(robot, target, "left", q=q)
print("exact solutions (q1, q2, q3):", [s.arm_q.round(3).tolist() for s in exact])

# the same pose held by the position actuators for 2 s in MuJoCo
report = sim.hold_configuration(robot, res.q, 2.0)
print(
    f"MuJoCo: four feet {report.all_feet_in_contact}, base drift {report.base_drift_m * 1e3:.2f} mm"
)
