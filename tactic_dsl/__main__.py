"""`python -m tactic_dsl`: the `tactic` command."""

import sys

from tactic_dsl.cli import main

sys.exit(main())
