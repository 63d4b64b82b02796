"""`python -m calfarm_kin.cli` is `calfarm`."""

import sys

from calfarm_kin.cli import main

sys.exit(main())
