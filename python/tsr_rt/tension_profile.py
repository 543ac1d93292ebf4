"""Tension profiles: the tether tension T(t) (LVLH, N) as a list of segments.

A profile starts at the scenario's tension ``T`` (the *level*) and applies its segments in
time order. Outside the segments the level is held. Segments are plain dicts (TOML
``[[tension_profile]]`` tables); every time is in seconds from the start of the run:

``{type = "step", start = t0, T = [x, y, z]}``
    From ``t0`` the level is ``T``. Instead of ``T``, ``magnitude = M`` keeps the current
    direction and sets |T| = M.
``{type = "ramp", start = t0, end = t1, T = [x, y, z]}`` (or ``magnitude = M``)
    Linear in the vector from the level at ``t0`` to the target at ``t1``; then held.
``{type = "sinusoid", start = t0, end = t1, amplitude = A, period = P, phase = 0.0}``
    |T| = |level| + A sin(2 pi (t - t0) / P + phase) along the level's direction on
    [t0, t1) (``end`` may be omitted or ``inf``: to the end of the run). Needs A <= |level|:
    a tether cannot push. The level itself does not change.
``{type = "slack", start = t0, end = t1, magnitude = 0.0}``
    A slack tether on [t0, t1): |T| = ``magnitude`` (default 0; must be below the
    controller's slack threshold, 1 N) along the level's direction. At ``t1`` the tension
    is back at the level (a step: the tether snaps taut).
``{type = "direction", start = t0, end = t1, direction = [x, y, z]}``
    Turns the level's direction to ``direction`` (normalised; any length > 0) at constant
    magnitude, by a uniform rotation on [t0, t1] (``end`` omitted or equal to ``start``:
    at once). The equilibrium moves: the controller follows it (nearest point of the new
    circle of equilibria). Turns of 180 deg are refused (no unique rotation; split them).

Segments must be in time order and must not overlap (a segment may start where the
previous one ends). A segment with an unknown type or key, a missing key, a non-finite
number (``end = inf`` aside), a wrong shape or an impossible value is an error naming the
segment and the key. :func:`normalize` returns the canonical form (every key filled, floats
and lists of floats) that Scenario stores and writes to TOML.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

Arr = NDArray[np.float64]

from .schema import BY_NAME

SLACK_TENSION = BY_NAME["slack_tension"].default  # N: the default slack threshold (the schema's)

# type -> (required keys, optional keys with their defaults). "target" = exactly one of T, magnitude.
_KEYS: dict[str, tuple[tuple[str, ...], dict[str, Any]]] = {
    "step": (("start", "target"), {}),
    "ramp": (("start", "end", "target"), {}),
    "sinusoid": (("start", "amplitude", "period"), {"end": math.inf, "phase": 0.0}),
    "slack": (("start", "end"), {"magnitude": 0.0}),
    "direction": (("start", "direction"), {"end": None}),  # None: = start
}
_ORDER = ("type", "start", "end", "T", "magnitude", "amplitude", "period", "phase", "direction")


class TensionProfileError(ValueError):
    """An invalid tension profile (a ValueError, so Scenario's callers catch it as usual)."""


def _err(i: int, seg: Mapping[str, Any], msg: str) -> TensionProfileError:
    kind = seg.get("type", "?") if isinstance(seg, Mapping) else "?"
    return TensionProfileError(f"tension_profile[{i}] ({kind}): {msg}")


def _num(i: int, seg: Mapping[str, Any], key: str, *, allow_inf: bool = False) -> float:
    v = seg[key]
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise _err(i, seg, f"'{key}' must be a number, got {v!r}")
    f = float(v)
    if math.isnan(f) or (math.isinf(f) and not (allow_inf and f > 0)):
        raise _err(i, seg, f"'{key}' must be finite{' (or +inf)' if allow_inf else ''}, got {f}")
    return f


def _vec(i: int, seg: Mapping[str, Any], key: str) -> list[float]:
    v = seg[key]
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        raise _err(i, seg, f"'{key}' must be 3 numbers, got {v!r}") from None
    if a.shape != (3,) or isinstance(v, (str, bytes)):
        raise _err(i, seg, f"'{key}' must be 3 numbers, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise _err(i, seg, f"'{key}' must be finite, got {a.tolist()}")
    return [float(x) for x in a]


def normalize(segments: Iterable[Mapping[str, Any]] | None, base_T: ArrayLike,
              slack_tension: float = SLACK_TENSION) -> tuple[dict[str, Any], ...]:
    """Validate segments against the starting tension ``base_T``; return the canonical tuple."""
    if segments is None:
        return ()
    if isinstance(segments, (Mapping, str, bytes)):
        raise TensionProfileError("tension_profile must be a list of segments (tables), "
                                  f"got {type(segments).__name__}")
    level = np.asarray(base_T, dtype=float)
    out: list[dict[str, Any]] = []
    prev_end = 0.0
    for i, seg in enumerate(segments):
        if not isinstance(seg, Mapping):
            raise TensionProfileError(f"tension_profile[{i}]: a segment must be a table (dict), got {seg!r}")
        kind = seg.get("type")
        if kind not in _KEYS:
            raise _err(i, seg, f"'type' must be one of {sorted(_KEYS)}, got {kind!r}")
        required, optional = _KEYS[kind]
        allowed = {"type", *optional, *(k for k in required if k != "target")}
        if "target" in required:
            allowed |= {"T", "magnitude"}
        unknown = set(seg) - allowed
        if unknown:
            raise _err(i, seg, f"unknown key(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
        for k in required:
            if k == "target":
                if ("T" in seg) == ("magnitude" in seg):
                    raise _err(i, seg, "give exactly one of 'T' (a vector) or 'magnitude' (keeps the direction)")
            elif k not in seg:
                raise _err(i, seg, f"missing key '{k}'")
        d: dict[str, Any] = {"type": kind}
        d["start"] = _num(i, seg, "start")
        if d["start"] < 0.0:
            raise _err(i, seg, f"'start' must be >= 0, got {d['start']}")
        if d["start"] < prev_end:
            raise _err(i, seg, f"starts at {d['start']} s, before the previous segment ends ({prev_end} s): "
                               "segments must be in time order and must not overlap")
        for k, default in optional.items():
            if k not in seg:
                d[k] = default
        if "end" in required or ("end" in seg):
            d["end"] = _num(i, seg, "end", allow_inf=(kind in ("sinusoid", "slack")))
        if kind == "direction" and d.get("end") is None:
            d["end"] = d["start"]
        lvl_norm = float(np.linalg.norm(level))
        if kind in ("step", "ramp"):
            if kind == "ramp" and not d["end"] > d["start"]:
                raise _err(i, seg, f"'end' ({d['end']}) must be after 'start' ({d['start']})")
            if "T" in seg:
                d["T"] = _vec(i, seg, "T")
                level = np.array(d["T"])
            else:
                d["magnitude"] = _num(i, seg, "magnitude")
                if d["magnitude"] < 0.0:
                    raise _err(i, seg, f"'magnitude' must be >= 0, got {d['magnitude']}")
                if lvl_norm == 0.0:
                    raise _err(i, seg, "'magnitude' keeps the current direction, but the tension before "
                                       "it is zero: give 'T'")
                level = level / lvl_norm * d["magnitude"]
        elif kind == "sinusoid":
            d["amplitude"] = _num(i, seg, "amplitude")
            d["period"] = _num(i, seg, "period")
            d["phase"] = _num(i, seg, "phase") if "phase" in seg else 0.0
            if not d["end"] > d["start"]:
                raise _err(i, seg, f"'end' ({d['end']}) must be after 'start' ({d['start']})")
            if d["amplitude"] < 0.0:
                raise _err(i, seg, f"'amplitude' must be >= 0, got {d['amplitude']}")
            if not d["period"] > 0.0:
                raise _err(i, seg, f"'period' must be > 0, got {d['period']}")
            if d["amplitude"] > lvl_norm:
                raise _err(i, seg, f"'amplitude' {d['amplitude']} N exceeds the tension {lvl_norm:g} N: "
                                   "a tether cannot push")
        elif kind == "slack":
            if not d["end"] > d["start"]:
                raise _err(i, seg, f"'end' ({d['end']}) must be after 'start' ({d['start']})")
            if "magnitude" in seg:
                d["magnitude"] = _num(i, seg, "magnitude")
            if not 0.0 <= d["magnitude"] < slack_tension:
                raise _err(i, seg, f"'magnitude' must be in [0, {slack_tension:g}) N (the slack threshold), "
                                   f"got {d['magnitude']}; use a step for a low but taut tension")
            if d["magnitude"] > 0.0 and lvl_norm == 0.0:
                raise _err(i, seg, "a nonzero slack 'magnitude' needs a direction, but the tension before it is zero")
        elif kind == "direction":
            d["end"] = float(d["end"])
            if d["end"] < d["start"]:
                raise _err(i, seg, f"'end' ({d['end']}) must not be before 'start' ({d['start']})")
            v = np.array(_vec(i, seg, "direction"))
            nv = float(np.linalg.norm(v))
            if nv == 0.0:
                raise _err(i, seg, "'direction' must be nonzero")
            if lvl_norm == 0.0:
                raise _err(i, seg, "turns the direction, but the tension before it is zero (no direction to turn)")
            u = v / nv
            cosang = float(np.clip(level @ u / lvl_norm, -1.0, 1.0))
            if cosang < -1.0 + 1e-9:
                raise _err(i, seg, "a 180 deg turn has no unique rotation: split it into two segments")
            d["direction"] = [float(x) for x in v]  # as given (normalised where used): idempotent
            level = u * lvl_norm
        prev_end = d["end"] if "end" in d else d["start"]
        out.append({k: d[k] for k in _ORDER if k in d})
    return tuple(out)


def _unit(v: Any) -> Arr:
    a = np.array(v, dtype=float)
    return a / np.linalg.norm(a)


def _slerp(a: Arr, b: Arr, f: float) -> Arr:
    """Unit vector a turned towards unit vector b by the fraction f of the angle between them."""
    c = float(np.clip(a @ b, -1.0, 1.0))
    ang = math.acos(c)
    if ang < 1e-12:
        return b.copy()
    s = math.sin(ang)
    return (math.sin((1.0 - f) * ang) * a + math.sin(f * ang) * b) / s


class TensionProfile:
    """T(t) from a scenario's tension and its (normalised) segments; call it with t [s]."""

    def __init__(self, segments: Iterable[Mapping[str, Any]] | None, base_T: ArrayLike,
                 slack_tension: float = SLACK_TENSION) -> None:
        self.base = np.array(base_T, dtype=float)
        self.segments = normalize(segments, self.base, slack_tension)
        # The level before each segment (and after the last): precomputed once.
        self._before: list[Arr] = []
        level = self.base.copy()
        for d in self.segments:
            self._before.append(level.copy())
            level = self._after(d, level)
        self._final = level

    @classmethod
    def of(cls, scenario: Any) -> "TensionProfile":
        return cls(scenario.tension_profile, scenario.T, scenario.slack_tension)

    @staticmethod
    def _target(d: Mapping[str, Any], level: Arr) -> Arr:
        if "T" in d:
            return np.array(d["T"], dtype=float)
        n = np.linalg.norm(level)
        return level / n * d["magnitude"]

    def _after(self, d: Mapping[str, Any], level: Arr) -> Arr:
        kind = d["type"]
        if kind in ("step", "ramp"):
            return self._target(d, level)
        if kind == "direction":
            return _unit(d["direction"]) * np.linalg.norm(level)
        return level  # sinusoid, slack: the level is unchanged

    @property
    def constant(self) -> bool:
        """No segments: T(t) is the scenario's T throughout."""
        return not self.segments

    def __call__(self, t: float) -> Arr:
        t = float(t)
        for d, level in zip(self.segments, self._before):
            t0 = d["start"]
            if t < t0:
                return level.copy()
            kind = d["type"]
            if kind == "step":
                continue
            t1 = d["end"]
            if t >= t1:
                continue
            if kind == "ramp":
                f = (t - t0) / (t1 - t0)
                return level + f * (self._target(d, level) - level)
            n = float(np.linalg.norm(level))
            if kind == "direction":
                dirn = _slerp(level / n, _unit(d["direction"]), (t - t0) / (t1 - t0))
                return dirn * n
            if kind == "sinusoid":
                m = n + d["amplitude"] * math.sin(2.0 * math.pi * (t - t0) / d["period"] + d["phase"])
                return level / n * max(m, 0.0)
            if kind == "slack":
                return level / n * d["magnitude"] if n > 0.0 else np.zeros(3)
        return self._final.copy()

    def sample(self, times: ArrayLike) -> Arr:
        """T at each time, shape (len(times), 3)."""
        return np.array([self(t) for t in np.asarray(times, dtype=float)]).reshape(-1, 3)
