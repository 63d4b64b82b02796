"""Both grippers on the two handles of a box at the centreline, the body helping (whole-body).

python examples/bimanual_lift.py
"""

import calfarm_kin as ck
from calfarm_kin import wholebody

robot = ck.load_robot()
targets = wholebody.cooperative_lift_targets(robot)  # {"left": xyz, "right": xyz}
res = wholebody.solve_wholebody(robot, targets)
print(res.report())
print("base height [m]:", round(float(res.q[2]), 3), " feet drift [m]:", res.max_foot_drift_m)
