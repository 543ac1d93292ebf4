"""``python -m tsr_rt.studies.montecarlo``: the same as ``tsr-rt montecarlo``."""

import sys

from .cli import run_montecarlo_cli

sys.exit(run_montecarlo_cli())
