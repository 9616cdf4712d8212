"""The fuel bound's schedule as a feed-forward: the gear and the engine speed to hold at any time (numpy only).

The ``optimal`` strategy of the forward cars (the MuJoCo car's ``hcvt.cycle_control`` plugin,
``OptimalGear`` and ``OptimalAlpha``; the twin, :mod:`hcvt_mj.twin.forward`) follows the
least-fuel schedule of :func:`hcvt_mj.bound.optimum.fuel_bound` for the same car, config and
cycle: per bound step (its ``h``, 0.25 s on the EPA cycles) a gear and an engine speed.

* ``gear``: 0-based index of the vehicle file's gears where the bound drives (clutch locked or
  slipping, the engine's torque positive), -1 where it is declutched, stopped or braking: no gear
  asked, the car keeps its own (a gear the bound takes to brake in costs the car a declutched
  shift for no fuel: the fuel is cut either way);
* ``we``: the engine speed (rad/s) where the bound's clutch is engaged (it drives, or brakes on
  the engine: above the fuel cut's speed the engine burns nothing there, and the car held at
  the last driven speed, below the cut, burned 29-35 g of UDDS's 620-800 g while braking);
  elsewhere the last such step's (held: the CVT's stroke keeps the engine where it was while the
  car slows in gear), the idle speed before the first. The CVT's stroke is the one that puts the engine at
  ``we`` at the car's own wheel speed (Eq. 26), so a car a little off the schedule's speed still
  runs its engine at the bound's speed (and torque, within the driver's demand).

The bound changes gear as it likes (a shift costs it only the flywheel's energy); the car's shift
declutches, rev-matches and slips in, and a gear held for a second between two spells of another
is gear hunting (hcvt_mj.run.verdict). So a spell of a gear shorter than ``least_run`` seconds
with the same gear before and after it (A B A) asks for A instead (:func:`without_blips`); runs
that go on up or down (A B C) are kept, however short. On UDDS 0-300 s (realistic) the stock
truck on the bound's gears as they are shifted 42 times, more than 20 a minute somewhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
NONE = -1                      # no gear asked


@dataclass(frozen=True)
class Feedforward:
    """The schedule (module docstring): the steps' start times ``start`` (s, rising), ``gear``
    (0-based, :data:`NONE`) and ``we`` (rad/s), one entry per step; ``knots``: (times, speeds)
    of the engine speed asked, piecewise linear (:func:`ramped`), or None: ``we`` step by step."""

    start: Array
    gear: NDArray[np.int64]
    we: Array
    knots: tuple[Array, Array] | None = None

    def at(self, t) -> tuple[NDArray[np.int64], Array]:
        """(gear, we) at each time ``t`` (s): the gear of the step that holds it (before the
        first step: the first's, after the last: the last's), the engine speed on the knots
        where there are (held at their ends), else the step's."""
        t = np.asarray(t, float)
        i = np.clip(np.searchsorted(self.start, t, side="right") - 1, 0, self.start.size - 1)
        if self.knots is None:
            return self.gear[i], self.we[i]
        return self.gear[i], np.interp(t, *self.knots)


def ramped(start: Array, we: Array, rate: float, we0: float) -> tuple[Array, Array]:
    """The knots (times s, speeds rad/s) of an engine speed that follows the steps' speeds ``we``
    (each from its step's ``start``) from ``we0`` at ``start[0]``, moving at most ``rate`` rad/s
    per s: it reaches each step's speed as soon as that rate allows, or moves toward it for the
    whole step. The schedule's speed jumps between its decision steps (the DP spreads the
    flywheel's energy over a step, the car cannot jump); the car's stroke following a jump at
    once asks the flywheel for more torque than the engine has, and the line takes the rest
    (docs/optimum.md)."""
    t_out, y_out = [float(start[0])], [float(we0)]
    y = float(we0)
    ends = np.r_[start[1:], start[-1] + (start[-1] - start[-2] if start.size > 1 else 1.0)]
    for t0, t1, target in zip(start, ends, we):
        d = float(target) - y
        reach = abs(d) / rate if rate > 0 else np.inf
        if reach < t1 - t0:               # there, then held to the step's end
            y = float(target)
            t_out.append(float(t0) + reach)
            y_out.append(y)
            t_out.append(float(t1))
        else:
            y += np.sign(d) * rate * (t1 - t0)
            t_out.append(float(t1))
        y_out.append(y)
    return np.asarray(t_out), np.asarray(y_out)


def without_blips(start: Array, gear: NDArray[np.int64], least_run: float) -> NDArray[np.int64]:
    """``gear`` (per step starting at ``start``, :data:`NONE` for none asked) with each spell of
    a gear shorter than ``least_run`` s between two spells of one other gear asking for that
    other gear (module docstring); the steps with no gear asked stay so and do not end a spell."""
    g = gear.copy()
    if least_run <= 0 or g.size == 0:
        return g
    t_end = np.r_[start[1:], start[-1] + (start[-1] - start[-2] if start.size > 1 else 0.0)]
    for _ in range(g.size):
        held = g.copy()                          # the gear the car is in: the last one asked
        idx = np.where(held >= 0, np.arange(held.size), -1)
        idx = np.maximum.accumulate(idx)
        held = np.where(idx >= 0, g[np.maximum(idx, 0)], NONE)
        edges = np.flatnonzero(np.diff(held) != 0) + 1
        bounds = np.r_[0, edges, held.size]
        runs = [(bounds[j], bounds[j + 1]) for j in range(bounds.size - 1)]
        changed = False
        for j in range(1, len(runs) - 1):
            (a0, a1), (b0, b1), (c0, _) = runs[j - 1], runs[j], runs[j + 1]
            A, B, C = held[a0], held[b0], held[c0]
            if A >= 0 and A == C and B != A and t_end[b1 - 1] - start[b0] < least_run:
                seg = g[b0:b1]
                seg[seg >= 0] = A
                changed = True
                break                             # the runs change: find them again
        if not changed:
            break
    return g


def of_bound(bound, idle_speed: float, least_run: float = 0.0,
             rate: float | None = None) -> Feedforward:
    """The feed-forward of a :class:`hcvt_mj.bound.optimum.Bound` (module docstring);
    ``idle_speed``: rad/s, the engine speed asked before the bound's first driven step;
    ``least_run``: s, the shortest spell of a gear between two of another (:func:`without_blips`);
    ``rate``: rad/s per s, the fastest the engine speed asked moves (:func:`ramped`; None: it
    steps with the schedule)."""
    from hcvt_mj.bound.optimum import MODES

    d = bound.demand
    driven = (bound.mode >= MODES.index("slip")) & (bound.Te > 0.0)
    gear = np.where(driven & (bound.gear > 0), bound.gear - 1, NONE).astype(np.int64)
    # the bound's engine speed wherever its clutch is engaged (driving, or braking on the engine:
    # above the fuel cut's speed it burns nothing there, the car held below it burned), the last
    # such step's held elsewhere
    engaged = driven | (bound.mode == MODES.index("locked"))
    last = np.maximum.accumulate(np.where(engaged, np.arange(d.t.size), -1))
    we = np.where(last >= 0, bound.we[np.maximum(last, 0)], idle_speed)
    start = d.t - 0.5 * d.h
    we = we.astype(float)
    knots = ramped(start, we, rate, idle_speed) if rate is not None else None
    return Feedforward(start, without_blips(start, gear, least_run), we, knots)
