"""The least-fuel drive of a whole cycle by dynamic programming (Bellman's backward principle, run forward).

The cycle is a sequence of steps k (:mod:`hcvt_mj.quasistatic.demand`); in each, the powertrain is in
one of S states s: a gear with a swash-plate stroke from a grid (the CVT), a gear (the stock truck),
or ``neutral`` (declutched, the engine idling). A state fixes the engine speed ``we[k, s]`` and the
torque the drive line needs at the gearbox input ``Te[k, s]`` (:mod:`hcvt_mj.quasistatic.driveline`;
with the clutch slipping at a launch the engine's own speed, see :mod:`hcvt_mj.bound.optimum`).
What the state before adds is the engine's inertia J: the flywheel's kinetic energy changes by
dE = J (we^2 - we_prev^2) / 2 over the step, which the engine supplies at its speed over the step's
length h, a torque dE / (we h) on top of the drive's:

* same gear, clutch engaged before and after: the flywheel exchanges its energy with the drive both
  ways (slowing down, it gives its energy to the wheels);
* a gear change, or from neutral: the shift is declutched and rev-matched (as the MuJoCo car's
  controllers do it): the engine pays for a speed rise, and a speed drop gives nothing back (the
  flywheel's energy goes into the engine's own friction). No clutch slip after a rev-matched shift,
  no torque gap: the drive's demand is met during the shift too.

Engine torque: T = Te + dE / (we h) must not exceed the full load at we (``FuelModel.full_load``).
Below -Tm, Tm the motoring torque (``FuelModel.motoring_torque``), the car is braked: the engine
closes its throttle and brakes with -Tm, the brakes take the rest, and it burns
``FuelModel.rate(we, -Tm)`` (nothing above the fuel-cut speed). Between -Tm and 0 the engine is
throttled: a fuel cut would brake it with all of Tm, more than the wheels ask, so it burns the
fuel model's light-load (Willans) line between its rates at -Tm and at 0,
rate(we, -Tm) + (rate(we, 0) - rate(we, -Tm)) (T + Tm) / Tm (the fuel model's own rate at a
negative torque above the fuel-cut speed is 0: a cut at any negative torque, which would let an
engine that gives -0.1 N m run on no fuel; a DP finds and exploits that, 4.5 % on HWFET at
0.5 s decision steps, by pulsing the flywheel). From T = 0 up, ``FuelModel.rate(we, T)``. Neutral burns
the idle rate (``FuelModel.idle_rate``); at a standstill the car is in neutral.

The state is decided once per decision step (an interval of the schedule, :func:`optimise`) and
held over its substeps, in which the engine follows the wheels; a change of state's flywheel
energy is spread over the decision step. The cost of a decision step is its substeps' fuel;
V_k(s) = min over s' of V_{k-1}(s') + cost(s', s), and the optimal sequence follows the back
pointers from the least V at the end. It sees the whole cycle ahead: no driver can. The recursion
is one vectorised (states x states x substeps) minimum per decision step, over the states that are
feasible in it and the one before.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hcvt_mj.paper.fuel import FuelModel

Array = NDArray[np.float64]
NEUTRAL = -1          # the gear index of the neutral state


class Infeasible(ValueError):
    """No state of a step can meet the cycle's demand (one line, names the time)."""


@dataclass(frozen=True)
class Engine:
    """What the recursion needs of the engine: its fuel model (``FuelModel``: ``rate``,
    ``full_load``, ``motoring_torque``, ``idle_rate``), its rotating inertia J (kg m^2) and its idle
    speed (rad/s, neutral's). ``returns``: the flywheel gives its energy to the drive when it
    slows in gear (the physics; False only to measure how much of the bound that is worth)."""

    fuel: FuelModel
    inertia: float
    idle_speed: float
    returns: bool = True     # False: a flywheel slowing in gear gives the drive nothing (a study)


@dataclass(frozen=True)
class Path:
    """The optimal sequence: ``state[k]`` (index into the states), the engine's speed ``we`` (rad/s)
    and brake torque ``Te`` (N m, its inertia's share included; -motoring when braked), the fuel
    rate (kg/s) and the total fuel (kg)."""

    state: NDArray[np.int64]
    we: Array
    Te: Array
    rate: Array
    fuel: float


def kinetic(engine: Engine, we_p: ArrayLike, gear_p: ArrayLike, we_c: ArrayLike,
            gear_c: ArrayLike) -> Array:
    """J: what the engine must give its flywheel to go from speed ``we_p`` (rad/s) in gear
    ``gear_p`` to ``we_c`` in ``gear_c`` (module docstring): J (we_c^2 - we_p^2) / 2 in the same gear,
    engaged (negative: the flywheel gives it to the drive); across a shift or from neutral its
    positive part only. Broadcasts."""
    dE = 0.5 * engine.inertia * (np.asarray(we_c, float) ** 2 - np.asarray(we_p, float) ** 2)
    gp = np.asarray(gear_p)
    engaged = (gp == np.asarray(gear_c)) & (gp != NEUTRAL) & engine.returns
    return np.where(engaged, dE, np.maximum(dE, 0.0))


def engine_fuel(engine: Engine, we: ArrayLike, T: ArrayLike, h: ArrayLike) -> tuple[Array, Array]:
    """(fuel kg over ``h`` s, the engine's brake torque N m) of an engine at ``we`` (rad/s) asked
    for the torque ``T`` (N m, the drive's and the flywheel's; module docstring): inf fuel above
    the full load; below -Tm braked at -Tm. Broadcasts."""
    f = engine.fuel
    we, T = np.asarray(we, float), np.asarray(T, float)
    ok = T <= f.full_load(we)
    Tm = f.motoring_torque
    T = np.maximum(T, -Tm)                      # braked below: the brakes take the rest
    r0, cut = f.rate(we, 0.0), f.rate(we, -Tm)  # at we's own shape: the broadcast comes after
    rate = f.rate(*np.broadcast_arrays(we, np.maximum(T, 0.0)))
    rate = np.where(T >= 0.0, rate, cut + (r0 - cut) * (T + Tm) / Tm)    # throttled, T < 0
    return np.where(ok, rate * h, np.inf), T


def optimise(we: Array, Te: Array, ok: NDArray[np.bool_], gear: NDArray, h: Array, t: Array,
             engine: Engine, substeps: int = 1,
             progress: Callable[[float, float], None] | None = None,
             idling: NDArray[np.bool_] | None = None, shift_cost: float = 0.0) -> Path:
    """The least-fuel sequence (module docstring) over steps i of length ``h[i]`` at times ``t[i]``
    (s, for messages and progress) and states s: ``we[i, s]``, ``Te[i, s]`` (the drive's torque at
    the gearbox input), ``ok[i, s]`` (the state can be in step i), ``gear[s]`` (the gear index of
    state s; :data:`NEUTRAL` for neutral, whose speed and torque are ignored: the engine idles
    declutched). The state is chosen once per ``substeps`` consecutive steps (a decision step, of
    length H) and held over them. Inside it the engine follows the wheels in that state (its
    inertia exchanged with the drive, substep by substep); the flywheel's energy for the change of
    state at its start (:func:`kinetic`) is spread over the decision step, a torque
    dE / (H we) in each substep. ``idling[i, s]``: in step i the state's clutch is open, its engine
    idling (a gear state below the idle speed with the wheels braked): the idle fuel, no flywheel
    exchange. ``progress(t, t_end)`` is called now and then. Infeasible if a decision step has no
    state. ``shift_cost``: kg of fuel charged to each change between two different gears (not
    into or out of neutral) on top of its flywheel's energy, what the forward car's declutched
    shift costs it (:data:`hcvt_mj.bound.optimum.SHIFT_COST_KG`); 0 for the bound. The
    path's ``fuel`` is its own fuel, without the charges (V less the charges of its shifts)."""
    if not (shift_cost >= 0.0 and np.isfinite(shift_cost)):
        raise ValueError(f"the shift cost must be a finite number >= 0 kg, got {shift_cost!r}")
    N, S = we.shape
    n = int(substeps)
    if n < 1 or N % n:
        raise ValueError(f"{N} steps are not whole decision steps of {n} substeps")
    K = N // n
    gear = np.asarray(gear)
    drive_s = gear != NEUTRAL
    idle_fuel = engine.fuel.idle_rate()
    usable = drive_s[None, :] & ok              # elsewhere placeholders, never chosen
    we = np.where(usable, we, engine.idle_speed)
    Te = np.where(usable, Te, 0.0)
    h = np.asarray(h, float)
    we3, h2 = we.reshape(K, n, S), h.reshape(K, n)
    H = h2.sum(axis=1)
    # the drive's torque and the flywheel's inside each decision step (the state held)
    T_in = Te.reshape(K, n, S).copy()
    if n > 1:
        T_in[:, 1:] += kinetic(engine, we3[:, :-1], gear, we3[:, 1:], gear) / (we3[:, 1:] * h2[:, 1:, None])
    okd = ok.reshape(K, n, S).all(axis=1)
    idling = np.zeros((N, S), bool) if idling is None else np.asarray(idling, bool) & usable
    idle3 = idling.reshape(K, n, S)
    back = np.full((K, S), -1, dtype=np.int64)
    V = np.full(S, np.inf)
    t_first = np.asarray(t, float).reshape(K, n)[:, 0]
    total = float(t[-1]) if N else 0.0
    every = max(1, K // 50)
    for k in range(K):
        if progress is not None and k % every == 0:
            progress(float(t_first[k]), total)
        cur = np.flatnonzero(okd[k])
        drive, idle = cur[drive_s[cur]], cur[~drive_s[cur]]
        V_new = np.full(S, np.inf)
        prev = np.flatnonzero(np.isfinite(V)) if k else np.zeros(0, dtype=np.int64)
        if drive.size and k == 0:     # the start: no state before it, no flywheel change
            fuel, _ = engine_fuel(engine, we3[0][:, drive], T_in[0][:, drive], h2[0][:, None])
            fuel = np.where(idle3[0][:, drive], idle_fuel * h2[0][:, None], fuel)
            V_new[drive] = fuel.sum(axis=0)
        elif drive.size:
            dE = kinetic(engine, we3[k - 1, -1, prev][:, None], gear[prev][:, None],
                         we3[k, 0, drive][None, :], gear[drive][None, :])         # (P, C)
            w = we3[k][:, drive]                                                  # (n, C)
            T = T_in[k][:, drive][:, None, :] + dE[None] / (H[k] * w[:, None, :])  # (n, P, C)
            fuel, _ = engine_fuel(engine, w[:, None, :], T, h2[k][:, None, None])
            fuel = np.where(idle3[k][:, drive][:, None, :], idle_fuel * h2[k][:, None, None], fuel)
            total_cost = V[prev][:, None] + fuel.sum(axis=0)
            if shift_cost > 0.0:
                gp, gc = gear[prev][:, None], gear[drive][None, :]
                total_cost = total_cost + shift_cost * ((gp != gc) & (gp != NEUTRAL))
            j = np.argmin(total_cost, axis=0)
            V_new[drive] = total_cost[j, np.arange(drive.size)]
            back[k, drive] = prev[j]
        if idle.size:
            V_new[idle] = idle_fuel * H[k] + (float(V[prev].min()) if k else 0.0)
            if k:
                back[k, idle] = prev[int(np.argmin(V[prev]))]
        V_new[~np.isfinite(V_new)] = np.inf
        if not np.isfinite(V_new).any():
            raise Infeasible(f"from t = {float(t_first[k] - h2[k, 0] / 2):.1f} s to "
                             f"{float(t_first[k] - h2[k, 0] / 2 + H[k]):.1f} s no gear (and stroke) "
                             "meets the demand within the engine's full load, its speed range and "
                             "the line's Pmax")
        V = V_new
    if progress is not None:
        progress(total, total)
    # back along the pointers
    decided = np.empty(K, dtype=np.int64)
    decided[-1] = int(np.argmin(V))
    for k in range(K - 1, 0, -1):
        decided[k - 1] = back[k, decided[k]]
    fuel_total = float(V[decided[-1]])
    if shift_cost > 0.0:          # the path's own fuel: V less the charges of its shifts
        g = gear[decided]
        fuel_total -= shift_cost * int(np.count_nonzero((g[1:] != g[:-1]) & (g[:-1] != NEUTRAL)
                                                        & (g[1:] != NEUTRAL)))
    # the path's own engine torques and rates, step by step, as the recursion costed them
    state = np.repeat(decided, n)
    steps = np.arange(N)
    we_path = we[steps, state]
    before = np.r_[decided[0], decided[:-1]]
    last_before = np.r_[we3[0, 0, decided[0]], we3[np.arange(K - 1), -1, decided[:-1]]]
    dE = kinetic(engine, last_before, gear[before], we3[np.arange(K), 0, decided], gear[decided])
    T = T_in.reshape(N, S)[steps, state] + np.repeat(dE / H, n) / we_path
    fuel, Te_path = engine_fuel(engine, we_path, T, h)
    driving = drive_s[state] & ~idling[steps, state]
    rate = np.where(driving, fuel / h, idle_fuel)
    return Path(state, we_path, np.where(driving, Te_path, 0.0), rate, fuel_total)
