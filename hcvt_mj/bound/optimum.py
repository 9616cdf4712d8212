"""The fuel-optimal bound of a drive cycle: the quasi-static car (:mod:`~hcvt_mj.quasistatic.demand`,
:mod:`~hcvt_mj.quasistatic.driveline`) driven by the dynamic programme (:mod:`~hcvt_mj.bound.dp`).

States of a step: for the CVT every gear of the vehicle file with every stroke of a uniform grid of
``n_alpha`` strokes in [-1, 1], for the stock truck every gear; and neutral. A gear state is

* ``locked`` (clutch engaged) where the gearbox input's speed, kinematic from the wheels (Eq. 26),
  lies in [idle, rated-power speed] of the vehicle file's [engine], the line within Pmax and the
  engine within its full load;
* ``slip`` in 1st gear only, where the wheels are driven and the gearbox input turns slower than the
  idle speed (a launch): the clutch slips and passes the gearbox's torque; the engine turns at the
  speed of least fuel for that torque on a grid from idle to the rated-power speed (:data:`SLIP_SPEEDS`
  points); the clutch dissipates the torque times the slip. Slipping in a higher gear needs a larger
  torque at the same engine speeds (Eq. 26), hence more fuel: 1st gear is enough.

* ``declutched`` below the idle speed while the wheels are braked: the engine idles (the car
  rolling to a stop in gear).

And :data:`HELD_SLIP_SPEEDS` states of 1st gear whose clutch slips with the engine held at a fixed
speed, idle to the rated-power speed, wherever the gearbox input turns no faster than it (at both
ends of the step too) and the engine's full load there gives the drive's torque: a launch that
accelerates harder than the full load at the gearbox input's own low speed allows (the map's
full load falls to a third of its peak at idle) is driven so, as the forward car's driver does it,
the engine held up while the clutch slips in; the CVT takes, step by step, the 1st-gear stroke
that needs least torque there.

Neutral (declutched, idling) is a state where the wheels need no drive (the brakes hold or slow
the car), the only one at a standstill. The costs are taken at each step's midpoint, the
constraints there and at both ends of the step (the schedule's speed is linear in a step: a gear
that holds the idle speed at the midpoint may not at the end). The state is decided once per
interval of the schedule and held over its ``substeps`` cost steps (:func:`hcvt_mj.bound.dp.optimise`):
decisions at the schedule's own resolution, which bounds how fast the DP can pulse the CVT's
flywheel (docs/optimum.md).

What the bound leaves out, so that it is a bound for what the forward car can do
(:data:`LEAVES_OUT`): it sees the whole cycle ahead; the drive's demand is met during a shift (no
torque gap) and a rev-matched shift slips nothing; quasi-static: no drive-line dynamics, the
drive line's own rotating inertia (shafts, gears) left out, the wheels follow the schedule exactly.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from hcvt_mj.paper.cycles import Cycle, mpg_us
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.params import Design, driven_design
from hcvt_mj.quasistatic.demand import Demand, wheel_demand
from hcvt_mj.quasistatic.driveline import config_losses, cvt_points, stock_points
from hcvt_mj.bound.dp import NEUTRAL, Engine, Path, optimise

Array = NDArray[np.float64]
TRANSMISSIONS = ("cvt", "stock")
CONFIGS = ("paper", "realistic")
N_ALPHA = 21           # strokes on the CVT's grid (0.1 apart); halving the spacing: docs/optimum.md
SUBSTEPS = 4           # cost steps per schedule interval (0.25 s for the EPA's; at 2, halving
                       # them moved UDDS's bound by up to 0.39 %, at 4 by up to 0.26 %): docs/optimum.md
SLIP_SPEEDS = 40       # engine speeds tried while the clutch slips, idle to the rated-power speed
HELD_SLIP_SPEEDS = 12  # 1st-gear states with the engine held while the clutch slips (module docstring)
MODES = ("stop", "neutral", "slip", "locked")
LEAVES_OUT = ("it sees the whole cycle ahead", "no torque gap in a shift (the demand is met "
              "during it) and no slip after a rev-matched one", "quasi-static: no drive-line "
              "dynamics, the drive line's own rotating inertia left out, the schedule followed exactly")


@dataclass(frozen=True)
class Bound:
    """The least-fuel drive of a cycle and its schedule (SI arrays, one entry per step).

    ``gear``: 1-based, 0 in neutral; ``alpha``: the CVT's stroke (NaN for the stock truck and in
    neutral); ``mode``: index into :data:`MODES`; ``we``, ``Te``: the engine's speed (rad/s) and
    brake torque (N m); ``rate``: fuel, kg/s; ``fuel_kg``: the total.
    """

    cycle: str
    transmission: str
    config: str
    demand: Demand
    gear: NDArray[np.int64]
    alpha: Array
    mode: NDArray[np.int64]
    we: Array
    Te: Array
    rate: Array
    fuel_kg: float
    fuel_density: float
    n_alpha: int
    substeps: int
    wall_time: float = 0.0

    @property
    def fuel_l(self) -> float:
        """Fuel, L."""
        return self.fuel_kg / self.fuel_density * 1e3

    @property
    def distance_km(self) -> float:
        return self.demand.distance / 1e3

    @property
    def l_per_100km(self) -> float:
        return self.fuel_l / (self.demand.distance / 1e5)

    @property
    def mpg_us(self) -> float:
        return mpg_us(self.l_per_100km)

    @property
    def shifts(self) -> int:
        """Gear changes between driven gears (into or out of neutral not counted)."""
        g = self.gear[self.gear > 0]
        return int(np.count_nonzero(np.diff(g)))


def _drive(design: Design, transmission: str, losses, w: Array, T: Array, n_alpha: int):
    """The drive line's points (:mod:`~hcvt_mj.quasistatic.driveline`) at wheel speeds ``w`` and
    torques ``T`` (any leading shape) for every state: arrays of shape (..., states), and the states'
    gear indices and strokes."""
    G = len(design.gear_ratios)
    if transmission == "cvt":
        alpha = np.linspace(-1.0, 1.0, n_alpha)
        p = cvt_points(design, losses, w[..., None, None], T[..., None, None], alpha,
                       np.asarray(design.gear_ratios)[:, None])
        flat = [x.reshape(*w.shape, G * n_alpha) for x in (p.we, p.Te, p.line_ok)]
        return (*flat, np.repeat(np.arange(G), n_alpha), np.tile(alpha, G))
    p = stock_points(design, losses, w[..., None], T[..., None], np.arange(G))
    return p.we, p.Te, p.line_ok, np.arange(G), np.full(G, np.nan)


def states(design: Design, transmission: str, config: str, d: Demand, n_alpha: int,
           fuel: FuelModel, held_slip: int = HELD_SLIP_SPEEDS,
           lock_speed: float | None = None) -> tuple[Array, ...]:
    """(we, Te, ok, gear, alpha, slip, idling) of every step x state (module docstring), the costs
    at the steps' midpoints, the constraints there and at both ends; the last state is neutral.
    ``lock_speed``: rad/s, the lowest speed of a locked engine (None: the idle speed; below it
    the clutch slips or is open, as below idle)."""
    e = design.engine
    lo = e.idle_speed if lock_speed is None else max(float(lock_speed), e.idle_speed)
    losses = config_losses(config, design)
    we, Te, line_ok, gear, alpha_s = _drive(design, transmission, losses, d.w, d.T, n_alpha)
    moving = ~d.stopped[:, None]
    first = (gear == 0)[None, :]

    def allowed(we, Te, line_ok, T):
        """(locked, slipping in 1st, declutched) where the state can be at one point."""
        locked = line_ok & (we >= lo) & (we <= e.max_power_speed) & (Te <= fuel.full_load(we))
        below = we < lo
        return locked, line_ok & below & first & (T[:, None] > 0.0), below & (T[:, None] <= 0.0)

    locked, slip, idling = allowed(we, Te, line_ok, d.T)
    ends_ok = np.ones_like(locked)
    ends = []
    for w_end, T_end in zip(d.w_ends, d.T_ends):
        we_x, Te_x, line_x = _drive(design, transmission, losses, w_end, T_end, n_alpha)[:3]
        ends_ok &= np.logical_or.reduce(allowed(we_x, Te_x, line_x, T_end))
        ends.append((we_x, Te_x, line_x, T_end))
    held = _held_slip(e, fuel, d, we, Te, line_ok, ends, first[0], alpha_s, held_slip)
    locked &= moving & ends_ok
    slip &= moving & ends_ok
    idling &= moving & ends_ok
    we_eng = np.where(idling, e.idle_speed, we)
    Te = np.where(idling, 0.0, Te)
    if slip.any():
        speeds = np.linspace(e.idle_speed, e.max_power_speed, SLIP_SPEEDS)
        T_in = Te[slip][:, None]
        r = np.where(T_in <= fuel.full_load(speeds)[None, :], fuel.rate(speeds[None, :], T_in), np.inf)
        j = np.argmin(r, axis=1)
        we_eng[slip] = speeds[j]
        slip[slip] = np.isfinite(r[np.arange(j.size), j])
    ok = locked | slip | idling
    neutral_ok = d.stopped | ((d.T <= 0.0) & np.all(d.T_ends <= 0.0, axis=0))
    K = len(d)
    col = np.zeros((K, 1), bool)
    h_we, h_Te, h_ok, h_alpha = held
    J = h_we.shape[1]
    alpha = np.column_stack((np.broadcast_to(alpha_s, (K, alpha_s.size)), h_alpha, np.full(K, np.nan)))
    return (np.column_stack((we_eng, h_we, np.full(K, e.idle_speed))),
            np.column_stack((Te, h_Te, np.zeros(K))),
            np.column_stack((ok, h_ok, neutral_ok)), np.r_[gear, np.zeros(J, int), NEUTRAL],
            alpha, np.hstack((slip, h_ok, col)),
            np.hstack((idling, np.zeros((K, J), bool), col)))


def _held_slip(e, fuel: FuelModel, d: Demand, we: Array, Te: Array, line_ok: NDArray[np.bool_],
               ends: list, first: NDArray[np.bool_], alpha_s: Array, n: int
               ) -> tuple[Array, Array, NDArray[np.bool_], Array]:
    """``n`` held-slip states of 1st gear (module docstring): (engine speed, torque, ok, stroke) per
    step x held speed. Of the 1st-gear columns (``alpha_s`` their strokes, NaN for the stock truck)
    whose input turns no faster than the held speed at the midpoint and both ends, with the line
    within Pmax and the torque within the full load there, the one of least torque."""
    speeds = np.linspace(e.idle_speed, e.max_power_speed, n)
    full = fuel.full_load(speeds)
    cols = np.flatnonzero(first)

    def fits(we_c, Te_c, line_c, T):        # (K, columns of 1st gear, held speeds)
        return (line_c[:, cols, None] & (we_c[:, cols, None] <= speeds) & (Te_c[:, cols, None] <= full)
                & (T[:, None, None] > 0.0))

    good = fits(we, Te, line_ok, d.T) & ~d.stopped[:, None, None]
    for we_x, Te_x, line_x, T_x in ends:
        good &= fits(we_x, Te_x, line_x, T_x)
    torque = np.where(good, Te[:, cols, None], np.inf)
    best = np.argmin(torque, axis=1)                                   # (K, held speeds)
    k = np.arange(len(d))[:, None]
    T_best = torque[k, best, np.arange(speeds.size)[None, :]]
    ok = np.isfinite(T_best)
    return (np.broadcast_to(speeds, ok.shape).copy(), np.where(ok, T_best, 0.0), ok,
            np.where(ok, alpha_s[cols][best], np.nan))


def fuel_bound(cycle: Cycle, design: Design, transmission: str = "cvt", config: str = "paper",
               n_alpha: int = N_ALPHA, substeps: int = SUBSTEPS,
               progress: Callable[[float, float], None] | None = None,
               flywheel_returns: bool = True, held_slip: int = HELD_SLIP_SPEEDS,
               lock_speed: float | None = None, shift_cost: float = 0.0) -> Bound:
    """The least fuel ``design``'s car can burn on ``cycle`` (module docstring): ``transmission``
    ``cvt`` or ``stock``, ``config`` ``paper`` (ideal parts) or ``realistic`` (every loss);
    ``n_alpha`` strokes on the CVT's grid, ``substeps`` steps per schedule interval. ValueError
    (one line) for a bad argument; :class:`hcvt_mj.bound.dp.Infeasible` where the car cannot
    follow the schedule. ``flywheel_returns`` False: the engine's flywheel gives the drive nothing
    when it slows in gear (not the physics: to measure what the DP's pulsing of it is worth,
    docs/optimum.md). ``held_slip``: the held-slip states of 1st gear (module docstring; 0: none,
    for the tests that search every state sequence)."""
    if transmission not in TRANSMISSIONS:
        raise ValueError(f"unknown transmission {transmission!r}; expected one of {TRANSMISSIONS}")
    if config not in CONFIGS:
        raise ValueError(f"unknown config {config!r}; expected one of {CONFIGS}")
    if isinstance(n_alpha, bool) or not isinstance(n_alpha, (int, np.integer)) or n_alpha < 2:
        raise ValueError(f"the stroke grid needs a whole number >= 2 of points, got {n_alpha!r}")
    if design.engine is None:
        raise ValueError(f"{design.name}: the vehicle file has no [engine] section (the bound needs "
                         "the engine's fuel map)")
    start = time.perf_counter()
    design = driven_design(design, transmission, config)     # the realistic CVT's retrofit mass
    d = wheel_demand(cycle, design, substeps)
    fuel = FuelModel(design.engine)
    we, Te, ok, gear, alpha, slip, idling = states(design, transmission, config, d, n_alpha, fuel,
                                                   held_slip, lock_speed)
    engine = Engine(fuel, design.engine.inertia, design.engine.idle_speed, flywheel_returns)
    path: Path = optimise(we, Te, ok, gear, d.h, d.t, engine, substeps, progress, idling,
                          shift_cost)
    s, ks = path.state, np.arange(len(d))
    g = gear[s]
    mode = np.where(d.stopped, 0, np.where((g == NEUTRAL) | idling[ks, s], 1,
                                           np.where(slip[ks, s], 2, 3)))
    return Bound(cycle.name, transmission, config, d, np.where(g == NEUTRAL, 0, g + 1), alpha[ks, s],
                 mode, path.we, path.Te, path.rate, path.fuel, design.engine.fuel_density,
                 n_alpha if transmission == "cvt" else 1, substeps,
                 wall_time=time.perf_counter() - start)
