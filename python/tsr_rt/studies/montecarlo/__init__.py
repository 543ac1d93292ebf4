"""Monte Carlo robustness campaign: K closed-loop cases with model error and noise.

Each case draws, from ``numpy.random.default_rng([seed, index])`` only (so a case is a pure
function of (base scenario, seed, index, perturbations, duration), whatever runs it):

- inertia error: each principal moment scaled by U(1 - a, 1 + a) (a = ``inertia_rel``, 20%),
  plus products of inertia J_ij = U(-p, p) sqrt(J_ii J_jj) (p = ``inertia_products_rel``);
  redrawn until J is positive definite and physically realisable (triangle inequality of its
  principal moments);
- capture-point error: C + U(-c, c) per axis [m] (which also moves the true equilibrium);
- tension error: true |T| scaled by U(1 - t, 1 + t) and its direction tilted by U(0, d) deg
  about a random axis; per-step measurement noise on the tension fed to the controller
  (relative magnitude and direction, Gaussian);
- navigation noise: the controller sees sigma composed with a random small rotation (MRP
  components N(0, s)) and omega + N(0, w) [rad/s] each step; the plant keeps the truth;
- initial state: attitude uniform over SO(3), rates U(-r, r) deg/s per axis.

Settling is judged on the true state: the attitude relative to the equilibrium that the
controller regulates to given a noise-free tension (nominal lever arm, true T, the point of
that circle nearest the nominal sigma_eq) and the true rate; |x| < 1e-2 from some time on.
(The controller's own sigma_eq follows the noisy tension measurement and jitters by about
the tension noise; measured against it, noise alone would push |x| over the tolerance.)

The controller is built on the nominal ``base`` scenario; the plant integrates the perturbed
one (``simulate(..., plant_scenario=...)``): that is the model error. A case succeeds when it
settles (|x| < 1e-2 for good before the end, x = the true state relative to the equilibrium
the controller regulates to) and every step returned status 0.

``run_campaign`` runs the cases on any executor with the ``concurrent.futures`` interface:
by default local processes (:mod:`tsr_rt.studies.pool`); a Dask cluster through
``distributed.Client(...).get_executor()`` (see :func:`dask_executor`) runs the same code.

The parts, one job each: ``draw`` (the random case and the navigation noise), ``run`` (one
case, the campaign, the executors), ``stats`` (campaign statistics), ``report`` (the result:
table, JSON, plots; the progress bar) and ``cli`` (``tsr-rt montecarlo``).
"""

from .cli import build_parser, run_montecarlo_cli
from .draw import Navigation, Perturbations, draw_case
from .report import CampaignResult
from .run import DEFAULT_DURATION, DEFAULT_SUBSTEPS, dask_executor, run_campaign, run_case
from .stats import DETERMINISTIC_KEYS, summarize

__all__ = ["CampaignResult", "DEFAULT_DURATION", "DEFAULT_SUBSTEPS", "DETERMINISTIC_KEYS", "Navigation",
           "Perturbations", "build_parser", "dask_executor", "draw_case", "run_campaign", "run_case",
           "run_montecarlo_cli", "summarize"]
