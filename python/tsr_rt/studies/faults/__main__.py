"""``python -m tsr_rt.studies.faults``: the same as ``tsr-rt faults``."""

import sys

from .cli import run_faults_cli

sys.exit(run_faults_cli())
