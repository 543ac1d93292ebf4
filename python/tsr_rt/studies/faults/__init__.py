"""The fault campaign (``tsr-rt faults``): the Monte Carlo's cases, each flown with one fault
and without it. The faults (schedule.KINDS): a thruster axis lost or derated (the controller
told after a detection delay), the TM stuck, navigation outages, tension-sensor dropouts, a
slack interval, a tether snap, and a processor reset with a restore or a cold start. Local
processes or Dask, as the Monte Carlo."""

from .campaign import run_fault_campaign, run_fault_case, summarize
from .cli import build_parser, run_faults_cli
from .schedule import KINDS, Fault, draw_fault

__all__ = ["KINDS", "Fault", "build_parser", "draw_fault", "run_fault_campaign", "run_fault_case", "run_faults_cli",
           "summarize"]
