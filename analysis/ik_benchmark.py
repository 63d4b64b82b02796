"""Position-IK benchmark against pink, placo, mink and ikpy (same as `calfarm bench ik`).

    python analysis/ik_benchmark.py [--reachable 1000] [--unreachable 200] [--out out]

The benchmark itself lives in `calfarm_kin.ik_benchmark` so the command works from any install.
"""

import sys

from calfarm_kin.ik_benchmark import main

if __name__ == "__main__":
    sys.exit(main())
