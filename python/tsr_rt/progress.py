"""Progress bars (tqdm) for the long runs: elapsed time, rate and ETA on stderr.

A bar appears only after ``delay`` seconds, so short runs stay silent; ``enabled=False``
(``--quiet``) gives a bar that draws nothing but still counts.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from tqdm import tqdm

#: Seconds before a bar is drawn: runs shorter than this print nothing.
DELAY_S = 2.0


def bar(total: int, desc: str, *, enabled: bool = True, unit: str = "it",
        stream: TextIO | None = None, delay: float = DELAY_S, **kw: Any) -> tqdm:
    """A tqdm bar of ``total`` steps on ``stream`` (default stderr)."""
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr if stream is None else stream,
                disable=not enabled, delay=delay, dynamic_ncols=True, smoothing=0.1, **kw)
