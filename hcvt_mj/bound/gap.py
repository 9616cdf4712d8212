"""Where a forward drive burns more than its bound: its fuel and the bound's, side by side.

A forward drive (the MuJoCo car or the twin) follows the cycle's trace within a lag; its bound
(:func:`hcvt_mj.bound.optimum.fuel_bound`) follows it exactly. Both are split the same ways, so
that the difference of their fuels falls into parts that add up to the whole:

* by the trace's **phase**, one-second windows of the cycle's own schedule: ``stop`` (the trace
  below :data:`STOP_SPEED`), ``accel`` and ``decel`` (its speed rising or falling by more than
  :data:`PHASE_DV` over the second), ``cruise`` (the rest);
* by the bound's **mode** (:data:`hcvt_mj.bound.optimum.MODES`: stop, neutral, slip, locked), the
  forward drive's fuel summed over the bound's steps;
* the forward drive's **braking** where its clutch is locked and the driver asks to slow
  (:func:`braking`): at part throttle between the motoring torque and zero (what a fuel cut
  cannot give, it burns), at the motoring torque below the fuel-cut speed (no cut there), at a
  positive torque (the flywheel's spin-up through a ratio change, the driver's lag);
* the forward drive's own fuel by its powertrain state in each phase (:func:`by_state`), with the
  part where the driver asks for a positive force;
* the running difference over the cycle (:func:`cumulative`), window by window: where along the
  cycle the gap builds up.

The windows are the cycle's, not the drive's: a drive that lags its trace burns its launch's fuel
partly in the trace's stop window before it (the driver's preview). Numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hcvt_mj.paper.cycles import Cycle
from hcvt_mj.bound.optimum import MODES, Bound

Array = NDArray[np.float64]
PHASES = ("stop", "accel", "cruise", "decel")
STOP_SPEED = 0.1     # m/s: the trace at a standstill (a window's mean speed below it)
PHASE_DV = 0.15      # m/s in a second: the trace accelerating or decelerating (the cruises of the
                     # EPA schedules drift by less than 0.1 m/s a second, their ramps by 0.3 or more)
WINDOW = 1.0         # s: the windows (the EPA schedules' own resolution)


@dataclass(frozen=True)
class Part:
    """One part of the split: its name, its seconds (the windows' or the bound's steps'), the
    forward drive's fuel and the reference's (g), and their difference; where given, the engine's
    positive work in the part, the forward drive's and the reference's (kJ; NaN elsewhere)."""

    name: str
    seconds: float
    forward_g: float
    reference_g: float
    forward_kj: float = float("nan")
    reference_kj: float = float("nan")

    @property
    def diff_g(self) -> float:
        return self.forward_g - self.reference_g


def _windows(cycle: Cycle) -> tuple[Array, NDArray[np.str_]]:
    """The windows' edges (s) and each window's phase."""
    edges = np.arange(0.0, cycle.duration + 1e-9, WINDOW)
    if edges[-1] < cycle.duration - 1e-9:
        edges = np.r_[edges, cycle.duration]
    mid = 0.5 * (edges[1:] + edges[:-1])
    v = cycle.speed(mid)
    dv = (cycle.speed(edges[1:]) - cycle.speed(edges[:-1])) * (WINDOW / np.diff(edges))
    return edges, np.select([v < STOP_SPEED, dv > PHASE_DV, dv < -PHASE_DV],
                            ["stop", "accel", "decel"], "cruise")


def _sums(t: Array, h: Array, rate: Array, edges: Array) -> Array:
    """The integral in each interval of ``edges`` of a rate held over steps of length ``h``
    centred at ``t``: each step's amount in the interval holding its centre."""
    return np.histogram(t, edges, weights=rate * h)[0]


def _steps(t: ArrayLike, rate: ArrayLike) -> tuple[Array, Array, Array]:
    """The samples as steps: times, lengths (each sample holds until the next, the last as the
    one before it) and rates; ValueError for samples that do not run forward in time."""
    t, rate = np.asarray(t, float), np.asarray(rate, float)
    if t.ndim != 1 or t.shape != rate.shape or t.size < 2:
        raise ValueError("the forward drive needs one rate per time, at two times or more")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(rate)) and np.all(np.diff(t) > 0)):
        raise ValueError("the forward drive's times must rise and its rates be finite")
    h = np.diff(t, append=2.0 * t[-1] - t[-2])
    return t + 0.5 * h, h, rate


def _windowed_fuel(cycle: Cycle, t: ArrayLike, rate: ArrayLike, reference: Bound):
    """The windows' edges (s) and phases, and in each window the forward drive's fuel and
    ``reference``'s (g)."""
    mid, h, rate = _steps(t, rate)
    edges, phase = _windows(cycle)
    d = reference.demand
    return (edges, phase, 1e3 * _sums(mid, h, rate, edges),
            1e3 * _sums(d.t, d.h, reference.rate, edges))


def by_phase(cycle: Cycle, t: ArrayLike, rate: ArrayLike, reference: Bound,
             power: ArrayLike | None = None) -> list[Part]:
    """The forward drive's fuel (``rate`` kg/s from sample time ``t`` s to the next) against
    ``reference``'s (a bound or a schedule of the same cycle) by the trace's phase
    (module docstring), then ``all``; with the forward engine's ``power`` (W, Te we at each
    sample) the engine's positive work too, the forward drive's and the reference's. A drive
    that lags its trace does part of a phase's work in the next window: the work shows it."""
    edges, phase, fw, ref = _windowed_fuel(cycle, t, rate, reference)
    nan = np.full(phase.size, np.nan)
    fw_kj, ref_kj = nan, nan
    if power is not None:
        mid, h, _ = _steps(t, rate)
        d = reference.demand
        fw_kj = 1e-3 * _sums(mid, h, np.maximum(np.asarray(power, float), 0.0), edges)
        ref_kj = 1e-3 * _sums(d.t, d.h, np.maximum(reference.Te, 0.0) * reference.we, edges)
    parts = [(p, phase == p) for p in PHASES] + [("all", np.ones(phase.size, bool))]
    return [Part(p, float(np.sum(np.diff(edges)[m])), float(fw[m].sum()), float(ref[m].sum()),
                 float(fw_kj[m].sum()), float(ref_kj[m].sum())) for p, m in parts]


def cumulative(cycle: Cycle, t: ArrayLike, rate: ArrayLike, reference: Bound) -> tuple[Array, Array, NDArray[np.str_]]:
    """The forward drive's fuel less ``reference``'s, summed from the start: (the windows' ends, s;
    the running difference at each, g; each window's phase). Its last value is
    :func:`by_phase`'s ``all`` difference."""
    edges, phase, fw, ref = _windowed_fuel(cycle, t, rate, reference)
    return edges[1:], np.cumsum(fw - ref), phase


def by_mode(t: ArrayLike, rate: ArrayLike, reference: Bound) -> list[Part]:
    """The forward drive's fuel against ``reference``'s over the reference's steps of each of its
    modes (:data:`MODES`), then ``all``."""
    mid, h, rate = _steps(t, rate)
    d = reference.demand
    edges = np.r_[d.t - 0.5 * d.h, d.t[-1] + 0.5 * d.h[-1]]
    fw = 1e3 * _sums(mid, h, rate, edges)
    ref = reference.rate * d.h * 1e3
    out = [Part(m, float(d.h[reference.mode == i].sum()), float(fw[reference.mode == i].sum()),
                float(ref[reference.mode == i].sum())) for i, m in enumerate(MODES)]
    return out + [Part("all", float(d.h.sum()), float(fw.sum()), float(ref.sum()))]


def braking(t: ArrayLike, rate: ArrayLike, locked: ArrayLike, slowing: ArrayLike, Te: ArrayLike,
            we: ArrayLike, motoring_torque: float, fuel_cut_speed: float,
            idle_rate: float) -> list[Part]:
    """The forward drive's fuel where its clutch is ``locked`` and the driver is ``slowing`` (asks
    for a negative force), by the engine's torque ``Te`` (N m) and speed ``we`` (rad/s):
    ``part throttle`` (between -``motoring_torque`` and 0), ``motoring below the cut`` (at the
    motoring torque, slower than ``fuel_cut_speed``), ``positive torque``, ``fuel cut`` (the
    rest), then ``all``. A part's reference is what idling declutched would have burned over the
    same time (``idle_rate`` kg/s): the part of the fuel a declutch could save, before the cost
    of slipping in again."""
    _, h, rate = _steps(t, rate)
    locked, slowing = np.asarray(locked, bool), np.asarray(slowing, bool)
    Te, we = np.asarray(Te, float), np.asarray(we, float)
    b = locked & slowing
    tol = 1e-6 * max(motoring_torque, 1.0)        # the clip at -Tm to round-off
    parts = {"part throttle": b & (Te > -motoring_torque + tol) & (Te < 0.0),
             "motoring below the cut": b & (Te <= -motoring_torque + tol) & (we <= fuel_cut_speed),
             "positive torque": b & (Te >= 0.0)}
    parts["fuel cut"] = b & ~(parts["part throttle"] | parts["motoring below the cut"]
                              | parts["positive torque"])
    parts["all"] = b
    g = rate * h * 1e3
    return [Part(k, float(h[m].sum()), float(g[m].sum()), float(idle_rate * h[m].sum() * 1e3))
            for k, m in parts.items()]


def by_state(cycle: Cycle, t: ArrayLike, rate: ArrayLike, state: ArrayLike, names: tuple[str, ...],
             pushing: ArrayLike) -> dict[str, dict[str, tuple[float, float, float]]]:
    """The forward drive's own fuel by its powertrain state (``state`` an index into ``names``)
    in each of the trace's phases: {phase: {state: (s, g, g where ``pushing``, the driver asking
    for a positive force)}}, each phase's states adding up to its fuel in :func:`by_phase`."""
    mid, h, rate = _steps(t, rate)
    state, pushing = np.asarray(state), np.asarray(pushing, bool)
    edges, phase = _windows(cycle)
    inside = (mid >= edges[0]) & (mid <= edges[-1])
    w = np.clip(np.searchsorted(edges, mid, side="right") - 1, 0, phase.size - 1)
    g = rate * h * 1e3
    out: dict[str, dict[str, tuple[float, float, float]]] = {}
    for p in PHASES:
        m = inside & (phase[w] == p)
        out[p] = {n: (float(h[m & (state == i)].sum()), float(g[m & (state == i)].sum()),
                      float(g[m & (state == i) & pushing].sum())) for i, n in enumerate(names)}
    return out


def state_table(title: str, split: dict[str, dict[str, tuple[float, float, float]]]) -> list[str]:
    """A markdown table of :func:`by_state`: a row per state, per phase its s, g and g pushing."""
    phases = list(split)
    states = list(split[phases[0]])
    out = [title, "", "| state | " + " | ".join(f"{p}: s, g (pushing g)" for p in phases) + " |",
           "|---|" + "---:|" * len(phases)]
    out += [f"| {n} | " + " | ".join(f"{split[p][n][0]:.1f}, {split[p][n][1]:.1f} ({split[p][n][2]:.1f})"
                                      for p in phases) + " |" for n in states]
    return out + [""]


def table(title: str, parts: list[Part], forward: str, reference: str) -> list[str]:
    """A markdown table of the parts: seconds, the two fuels and their difference (g), and the
    engine's positive work (kJ) where the parts have it."""
    work = all(np.isfinite(p.forward_kj) for p in parts)
    extra = f" {forward} kJ | {reference} kJ |" if work else ""
    out = [f"{title}", "", f"| part | s | {forward} g | {reference} g | difference g |{extra}",
           "|---|---:|---:|---:|---:|" + ("---:|---:|" if work else "")]
    out += [f"| {p.name} | {p.seconds:.1f} | {p.forward_g:.1f} | {p.reference_g:.1f} | "
            f"{p.diff_g:+.1f} |" + (f" {p.forward_kj:.0f} | {p.reference_kj:.0f} |" if work else "")
            for p in parts]
    return out + [""]
