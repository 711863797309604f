"""``python -m co_sim.cli``: the ``ftc-cosim`` command line."""

import sys

from co_sim.cli import main

sys.exit(main())
