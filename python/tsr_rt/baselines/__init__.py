"""Reference controllers for checking the SQP-RTI controller: ``ipopt`` (the same OCP solved
to convergence by CasADi + IPOPT every sample) on ``model`` (the CasADi error model, the one
symbolic definition of the dynamics, which codegen also exports to C). Needs casadi."""

from .ipopt import MODEL, IpoptController, IpoptInfo

__all__ = ["MODEL", "IpoptController", "IpoptInfo"]
