"""The EPA driving schedules and their speed tolerance (numpy only).

The schedules ``udds``, ``hwfet`` and ``us06`` are the US EPA's dynamometer driving schedules at
1 Hz (public-domain data of the US government, as redistributed in NREL's FASTSim; see
``hcvt_mj/data/cycles/README.md``). A schedule may also be any CSV with the same columns
(``cycSecs`` in s, ``cycMps`` in m/s; further columns are ignored) or with two columns
``t_s, v_mps``.

Speed tolerance (40 CFR 86.115-78(c)): the driven speed must stay within 2 mph of the highest
schedule speed within 1 s of the moment (upper limit) and of the lowest within 1 s (lower limit).
:func:`tolerance_band` builds that band on any time grid; :func:`trace_errors` measures a trace
against it.

The rule's 1 s window stands for a driver's timing; on a schedule that changes faster than a car
can, it would widen the band without bound (0 to 100 m/s and back at 1 Hz: every 2 s window
holds both, so the band holds every speed). :func:`clip_band` therefore keeps the band within
the schedule's own speed +- (:data:`BAND_ACCELERATION` x 1 s + 2 mph): the most the window can add
on a schedule no steeper than :data:`BAND_ACCELERATION`. The EPA's schedules are (at most
3.76 m/s^2, US06), so their band is the rule's to the last bit.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hcvt_mj.paper.files import read_text
from hcvt_mj.paper.plausibility import PEAK_ACCELERATION

Array = NDArray[np.float64]
CYCLE_DIR = Path(__file__).resolve().parents[1] / "data" / "cycles"
NAMED = ("udds", "hwfet", "us06")
MPH = 0.44704                   # m/s per mph (exact)
SPEED_TOLERANCE = 2.0 * MPH     # m/s
TIME_TOLERANCE = 1.0            # s
# m/s^2: the steepest schedule whose band is the EPA rule's unclipped (module docstring): the
# plausibility bound on a ramp's acceleration, 0.5 g, above every EPA schedule's 3.76 m/s^2
BAND_ACCELERATION = PEAK_ACCELERATION


class CycleError(ValueError):
    """A drive-cycle file is missing, malformed or holds impossible speeds."""


@dataclass(frozen=True)
class Cycle:
    """A speed schedule v(t) (m/s at s), t from 0, strictly increasing."""

    name: str
    t: Array
    v: Array
    source: str

    @property
    def duration(self) -> float:
        """s."""
        return float(self.t[-1])

    @property
    def distance(self) -> float:
        """m, trapezoidal (the schedule is piecewise linear between its points)."""
        return float(np.sum(0.5 * (self.v[1:] + self.v[:-1]) * np.diff(self.t)))

    def speed(self, t: ArrayLike) -> Array:
        """v (m/s) at ``t`` (s), linear between the points, the end points' speeds outside."""
        return np.interp(t, self.t, self.v)

    def segment(self, t0: float, t1: float) -> Cycle:
        """The part from t0 to t1 (s), shifted to start at 0 (for short tests)."""
        keep = (self.t >= t0) & (self.t <= t1)
        if np.count_nonzero(keep) < 2:
            raise CycleError(f"{self.name}: no segment between {t0} s and {t1} s")
        if self.t[keep][-1] - self.t[keep][0] < MIN_DURATION:
            raise CycleError(f"{self.name}: the segment between {t0:g} s and {t1:g} s lasts less "
                             f"than {MIN_DURATION:g} s")
        return Cycle(f"{self.name}[{t0:g}-{t1:g} s]", self.t[keep] - self.t[keep][0], self.v[keep],
                     self.source)


# Bounds of a cycle file, checked before any work (each with its reason). The EPA's schedules are
# 1 Hz tables of 600-1400 rows and 10-25 kB.
MAX_CYCLE_BYTES = 4 << 20       # 4 MiB: a day at 1 Hz with four columns is ~2.5 MB; past it, no cycle
MAX_DURATION = 86_400.0         # s: a day; a 1 Hz schedule written in milliseconds lasts 1000 x longer
MIN_DURATION = 1.0              # s: a schedule shorter than a second (100 control periods) drives nothing
MIN_GAP = 1e-3                  # s: points closer than 1 ms (a tenth of the 10 ms control period)
MAX_GAP = 600.0                 # s: ten minutes' idle as two points; a 1 Hz schedule in ms has 1000 s gaps
# m/s: 250 km/h, the ramp's top-speed bound (plausibility.py); US06's top is 80.3 mph = 35.9 m/s,
# a schedule written in km/h (or mph) instead of m/s reaches 129 (80) at the same moment
MAX_SPEED = 250.0 / 3.6
# m/s^2: 1 g; a car's tyres give at most ~1 g (US06's hardest is 3.8 m/s^2), a schedule whose
# times are in ms (or whose speeds are in mm/s) asks for 1000 x its acceleration
MAX_ACCELERATION = 9.81
# a number as a CSV writer (Python's csv, numpy, pandas, a spreadsheet) writes it: no '1_0' (which
# float() reads as 10), no 'nan' or 'inf', no hex
_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"(?i:[+-]?(?:nan|inf|infinity))")
_SHOWN = re.compile(rf"[0-9eExX.+_-]{{1,24}}|{_NONFINITE.pattern}")   # a cell safe to repeat


def _cell(text: str) -> str:
    """How an error names a cell: itself if it looks like a number (never other file content)."""
    return repr(text) if _SHOWN.fullmatch(text) else f"a text of {len(text)} characters"


def load_cycle(which: str | Path) -> Cycle:
    """One of :data:`NAMED` or a CSV path (module docstring), within the bounds above; CycleError
    with one line otherwise, naming the line and the value (never other content of the file)."""
    name = str(which)
    path = CYCLE_DIR / f"{name}.csv" if name in NAMED else Path(which)
    source = ("US EPA dynamometer driving schedule via NREL FASTSim (hcvt_mj/data/cycles/README.md)"
              if name in NAMED else str(path))
    text = read_text(path, what="cycle file", limit=MAX_CYCLE_BYTES, error=CycleError,
                     missing=f" (or name one of {', '.join(NAMED)})")
    rows = [(n, ln.strip()) for n, ln in enumerate(text.splitlines(), start=1) if ln.strip()]
    if len(rows) < 3:
        raise CycleError(f"{path}: a cycle needs a header and at least two rows")
    head = [h.strip() for h in rows[0][1].split(",")]
    if "cycSecs" in head and "cycMps" in head:
        it, iv = head.index("cycSecs"), head.index("cycMps")
    elif head[:2] == ["t_s", "v_mps"]:
        it, iv = 0, 1
    else:
        raise CycleError(f"{path}, line {rows[0][0]}: expected columns cycSecs, cycMps (or t_s, "
                         f"v_mps) in the header")
    cols = (head[it], head[iv])
    t, v = np.empty(len(rows) - 1), np.empty(len(rows) - 1)
    for k, (n, ln) in enumerate(rows[1:]):
        cells = ln.split(",")
        for out, i, col in ((t, it, cols[0]), (v, iv, cols[1])):
            if i >= len(cells):
                raise CycleError(f"{path}, line {n}: no column {col} (the row has {len(cells)} "
                                 f"columns)")
            cell = cells[i].strip()
            if not _NUMBER.fullmatch(cell):
                what = ("time and speed must be finite" if _NONFINITE.fullmatch(cell)
                        else "not a number as a CSV holds it")
                raise CycleError(f"{path}, line {n}, {col}: {_cell(cell)}: {what}")
            out[k] = float(cell)
            if not math.isfinite(out[k]):      # 1e999
                raise CycleError(f"{path}, line {n}, {col}: {cell!r}: time and speed must be finite")
    line = [n for n, _ in rows[1:]]
    neg = np.flatnonzero(v < 0)
    if neg.size:
        k = int(neg[0])
        raise CycleError(f"{path}, line {line[k]}: negative speed {v[k]!r} m/s")
    fast = np.flatnonzero(v > MAX_SPEED)
    if fast.size:
        k = int(fast[0])
        raise CycleError(f"{path}, line {line[k]}: speed {v[k]:g} m/s ({v[k] * 3.6:g} km/h) is above "
                         f"{MAX_SPEED * 3.6:g} km/h; the speeds are in m/s")
    gaps = np.diff(t)
    back = np.flatnonzero(gaps <= 0)
    if back.size:
        k = int(back[0]) + 1
        raise CycleError(f"{path}, line {line[k]}: times must increase ({t[k]:g} s after "
                         f"{t[k - 1]:g} s)")
    duration = float(t[-1] - t[0])
    if duration > MAX_DURATION:
        raise CycleError(f"{path}, line {line[-1]}: the cycle lasts {duration:g} s, more than a day "
                         f"({MAX_DURATION:g} s); the times are in s")
    if duration < MIN_DURATION:
        raise CycleError(f"{path}, line {line[-1]}: the cycle lasts {duration:g} s, less than "
                         f"{MIN_DURATION:g} s")
    slack = 1e-9    # relative: 0.010 - 0.009 is 0.000999999... in binary, still 1 ms
    for bad, what in ((gaps < MIN_GAP * (1 - slack), f"less than {MIN_GAP:g} s"),
                      (gaps > MAX_GAP * (1 + slack), f"more than {MAX_GAP:g} s")):
        if bad.any():
            k = int(np.flatnonzero(bad)[0]) + 1
            raise CycleError(f"{path}, line {line[k]}: {t[k] - t[k - 1]:g} s after the previous "
                             f"point, {what}; the times are in s")
    accel = np.abs(np.diff(v)) / gaps
    hard = np.flatnonzero(accel > MAX_ACCELERATION)
    if hard.size:
        k = int(hard[0]) + 1
        raise CycleError(f"{path}, line {line[k]}: the speed changes by {v[k] - v[k - 1]:g} m/s in "
                         f"{gaps[k - 1]:g} s, {accel[k - 1]:.3g} m/s^2, above the "
                         f"{MAX_ACCELERATION:g} m/s^2 (1 g) a car's tyres give; the times are in s "
                         "and the speeds in m/s")
    return Cycle(path.stem if name not in NAMED else name, t - t[0], v, source)


def clip_band(v: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> tuple[Array, Array]:
    """The band (``lower``, ``upper``, m/s) kept within the schedule's speed ``v`` (m/s) +-
    (BAND_ACCELERATION x 1 s + 2 mph) (module docstring)."""
    v = np.asarray(v, dtype=float)
    reach = BAND_ACCELERATION * TIME_TOLERANCE + SPEED_TOLERANCE
    return np.maximum(lower, v - reach), np.minimum(upper, v + reach)


def tolerance_band(cycle: Cycle, t: ArrayLike) -> tuple[Array, Array]:
    """(lower, upper) speed limits (m/s) at ``t``: the schedule's min / max within +-1 s, -+ 2 mph,
    clipped (:func:`clip_band`)."""
    t = np.asarray(t, dtype=float)
    offsets = np.linspace(-TIME_TOLERANCE, TIME_TOLERANCE, 21)     # 0.1 s apart
    window = cycle.speed(np.clip(t[:, None] + offsets[None, :], 0.0, cycle.duration))
    return clip_band(cycle.speed(t), window.min(axis=1) - SPEED_TOLERANCE,
                     window.max(axis=1) + SPEED_TOLERANCE)


def trace_errors(cycle: Cycle, t: ArrayLike, v: ArrayLike) -> tuple[float, float, Array]:
    """(largest |v - v_schedule| in m/s, seconds outside the tolerance band, mask of the samples
    outside) of a trace sampled at the uniform times ``t`` (s)."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    lo, hi = tolerance_band(cycle, t)
    outside = (v < lo) | (v > hi)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    return float(np.max(np.abs(v - cycle.speed(t)))), float(np.count_nonzero(outside) * dt), outside


def mpg_us(litres_per_100km: float) -> float:
    """Miles per US gallon of a consumption in L/100 km."""
    return 100.0 * 3.785411784 / (1.609344 * litres_per_100km) if litres_per_100km > 0 else math.inf
