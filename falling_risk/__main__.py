"""``python -m falling_risk``: the ``falling-risk`` command line (:mod:`falling_risk.cli`)."""

import sys

from falling_risk.cli import main

sys.exit(main())
