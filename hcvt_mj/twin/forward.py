"""The quasi-static twin of the MuJoCo cycle car, driven forward along a cycle, over many designs at once.

The same driver's decisions as the ``hcvt.cycle_control`` plugin (its specification:
``hcvt_mj.scenarios.cycle.control``'s docstring), taken causally step by step, on the quasi-static car
of :mod:`~hcvt_mj.quasistatic.demand` and :mod:`~hcvt_mj.quasistatic.driveline` (the bound's):

* the wheels follow the driver's trace of the schedule (:func:`driver_trace`: the MuJoCo car's
  driver with its preview and integral on a car that gives the acceleration asked for; Eq. 1
  with the wheels' inertia at each step's midpoint) while the car can give the force its driver
  asks for; where the line's torque cap or the engine's full load (through the line's efficiency
  at full load, :func:`_capacity`, an estimate; the full load the plugin's table,
  :func:`full_load`) cannot, the design's car falls behind the trace
  (its lag, a state of the step loop) and its driver's preview error and integral (linear in
  the lag) ask for more until it catches up, as the MuJoCo car's driver does; the time its
  demand is not met is counted (``missed_s``);
* the ratio strategies: the stock truck's upshift wheel speeds with the downshift band and the kick-down; the CVT's
  ``paper`` strategy (Eq. 44 gears with the hysteresis band on w / wo, Eq. 43 alpha); its
  ``efficient`` one (the optimal operating line at the low-passed power, moving at most
  ``ool_rate``; the speed band and the hold against hunting; the gear whose alpha holds the target
  nearest its middle): the plugin's ``HcvtHysteresisGear``, ``WeTarget`` and ``EfficientGear``;
  either car's ``optimal`` one (the fuel bound's gear and engine speed as feed-forward,
  :mod:`~hcvt_mj.bound.feedforward`; the CVT keeps its gear while its stroke can hold the
  bound's engine speed; where no power and no gear are asked, the overrun): the plugin's
  ``OptimalGear``, ``OptimalAlpha``, ``OptimalOverrun`` and ``StockOverrunGear``;
* the powertrain's states ``stop`` (declutched, idling, braked), ``launch`` (the clutch slipping
  at the torque the gearbox asks for; from standstill the engine at the launch speed: LAUNCH_RPM
  from light to full demand, at least the speed whose full load gives the demand, or the gearbox
  side's if faster; the optimal strategy's from its schedule's lowest locked speed up; after a
  shift at the gearbox side's speed; locked once the gearbox side reaches it),
  ``drive`` (locked: the engine's torque the drive line's, Eqs. 26-33 with the config's losses,
  plus its flywheel's J we dwe/dt; closed throttle and the brakes below the motoring torque),
  ``neutral`` (rolling declutched where the locked engine would turn below NEUTRAL_MARGIN x idle).
  ``shift`` (the plugin's kShift: declutched, no drive force, the engine rev-matching toward
  the new gear's speed, :func:`_rev_match`, for at least shift_slip_in s until within 25 % of
  it, at most shift_timeout s), then the new gear slipped in as the plugin's ``launch`` does
  (the engine held at the gearbox side's speed, so it locks at once); the flywheel's energy
  across it is paid by fuel when the engine must speed up and lost when it slows (the bound's
  rule, :func:`hcvt_mj.bound.dp.kinetic`). Locked, the flywheel spins up with the car out of the
  engine's torque (the driver's mass :func:`driver_mass`, and the car's where the full load or
  the cap binds); the CVT's clutch capacity, then its engine torque, rise at most slip_in_rate
  after each launch, its launch demand within the driver's wheel-torque cap (the plugin's);
* fuel: :meth:`hcvt_mj.paper.fuel.FuelModel.rate` of the engine's speed and torque, as the MuJoCo
  drive integrates it (fuel cut on overrun above its speed, the idle rate declutched).

What it leaves out against the MuJoCo car (docs/twin.md measures each): the slip-in's slip after
a shift's gap (the idle loop's pull onto the gearbox side), the tyres' slip, the drive line's own rotating inertia (shafts, gears), the
compressible line's dynamics (its pressure follows the torque at once).

Vectorised over designs: every design of a :class:`DesignSet` shares the vehicle, the engine and
the gearbox; the ratios, the displacements and Pmax vary. The strategy is causal with state
(gear, the powertrain's state, the efficient strategy's filter, target and dwell clock, the lag
and its integral), so the decisions are one loop over the time steps with numpy over the designs
(the least an honest causal strategy needs; a few vector operations a step); everything after it
(the drive line's torques, losses and fuel) is numpy over designs x steps, in blocks of designs.
Every operation is elementwise over designs and every sum along time a sequential cumulative
sum, so a design alone and the same design inside a batch give the same bits.

Numpy only, SI inside. The controller's settings are not numbers of this module: the caller gives
them (:class:`Controls`, built from ``hcvt_mj.scenarios.cycle.control`` by ``hcvt_mj.scenarios.cycle.twin``).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from hcvt_mj.paper.cycles import Cycle
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.losses import lossy_shafts_from_wheel
from hcvt_mj.paper.params import Design, Hydrostat, Ratios
from hcvt_mj.quasistatic.demand import effective_mass, road_force, wheel_demand
from hcvt_mj.quasistatic.driveline import RATIO_SET, config_losses, line_torque_limit, stock_points

Array = NDArray[np.float64]
STRATEGIES = ("manual", "paper", "efficient", "optimal")   # the stock truck's; the CVT's two;
                                                           # either car's bound feed-forward
TRANSMISSIONS = ("cvt", "stock")
CONFIGS = ("paper", "realistic")
# the powertrain's states, indices of hcvt_mj.scenarios.cycle.control.STATES
STOP, LAUNCH, DRIVE, SHIFT, NEUTRAL = 0, 1, 2, 3, 4
CHUNK = 16            # designs per block of the vectorised drive line (arrays of CHUNK x steps:
                      # 16 ran 1.5 x faster than 64 and 256 on UDDS, the arrays nearer the cache)
LINE_ITERATIONS = 4   # the leaking line's fixed point (lossy_shafts_from_wheel): 4 against its
                      # default 8 move UDDS's fuel by 3.4e-7 (realistic, efficient, 64 designs)
LOSS_PARTS = ("couplings", "gear_meshes", "brakes", "clutch", "tyres", "hydrostat")


@dataclass(frozen=True)
class Controls:
    """The cycle controller's settings (``hcvt_mj.scenarios.cycle.control``, SI): the driver's preview
    (s), integral gain (1/s^2) and period (s); the launch speeds (rad/s, light and full demand), the lock's slip (rad/s), the neutral
    margin (x idle), the clutch's largest capacity (x peak torque); the engine's full-load table
    (speeds rad/s, rising; torques N m: the plugin's ``full_load_speeds``, ``full_load_torques``); the stock truck's upshift wheel
    speeds and downshift band (rad/s), its kick-down's release share (-) and delay (s; the
    defaults: no kick-down); the CVT's Eq. 44 upshifts (w / wo) and band; the efficient
    strategy's operating line (rad/s at ool_power_step, 2 ool_power_step, ... W of the driver's
    power, one row per wheel speed of ool_wheel_speeds, rad/s; ool_table: the caller's function
    of a :class:`DesignSet` giving each design's own rows, shape (designs, wheel speeds,
    powers), None: ool_speeds for every design), its rate (rad/s per s), floor (rad/s), power
    filter (s), hold against a shift back (s) and speed band (-), its
    target where the driver asks for no power (rad/s; 0: the floor's); the CVT's torque cap (x
    Pmax); the idle speed loop's gains (N m per rad/s, N m per rad), which hold the engine at the
    launch speed while the clutch slips; the shift's declutched gap (the plugin's kShift: at least shift_slip_in s, ended once
    the engine's rev-matching, time constant sync_time s, is within 25 % of the new gear's speed,
    or at shift_timeout s; the defaults: no gap) and the CVT's clutch and engine torque slew
    after a launch or a shift (N m/s; the default: a step); the efficient gear choice's shift
    cost (the plugin's ShiftPays): the fuel rate's regular grid (speeds rad/s, torques N m, rates
    kg/s speed-major: the plugin's ``fuel_speeds``, ``fuel_torques``, ``fuel_rates``), the fuel
    per joule of work (kg/J) and the saving's horizon (s; the defaults: no table, every shift out
    of the band goes, the cost unweighed)."""

    preview: float
    driver_ki: float
    control_dt: float
    launch_speed: tuple[float, float]
    slip_lock: float
    neutral_margin: float
    clutch_launch_max: float
    full_load_speeds: tuple[float, ...]
    full_load_torques: tuple[float, ...]
    stock_upshifts: tuple[float, ...]
    downshift_band: float
    cvt_upshifts: tuple[float, ...]
    shift_band: float
    ool_speeds: tuple[float, ...]
    ool_power_step: float
    ool_rate: float
    w_floor: float
    power_time: float
    hold_time: float
    speed_band: float
    p_margin: float
    idle_kp: float
    idle_ki: float
    kickdown_release: float = 1.0
    kickdown_delay: float = math.inf
    w_overrun: float = 0.0
    shift_slip_in: float = 0.0
    shift_timeout: float = 0.0
    sync_time: float = 0.0
    slip_in_rate: float = math.inf
    ool_wheel_speeds: tuple[float, ...] = (0.0,)
    ool_table: object = None
    fuel_speeds: tuple[float, ...] = ()
    fuel_torques: tuple[float, ...] = ()
    fuel_rates: tuple[float, ...] = ()
    fuel_per_joule: float = 0.0
    shift_horizon: float = 0.0
    optimal_rate: float = math.inf

    @functools.cached_property
    def arrays(self) -> SimpleNamespace:
        """The tables as numpy arrays, made once (the step loop reads them at every step):
        ``full_w``, ``full_T``, ``fuel_rates``."""
        return SimpleNamespace(full_w=np.asarray(self.full_load_speeds, float),
                               full_T=np.asarray(self.full_load_torques, float),
                               fuel_rates=np.asarray(self.fuel_rates, float))


@dataclass(frozen=True)
class DesignSet:
    """Designs that share a vehicle, an engine and a gearbox, their CVT data stacked: ``ratios``
    and ``hydrostat`` with arrays of shape (designs,) in their fields (the as-built ratios)."""

    names: tuple[str, ...]
    base: Design
    ratios: Ratios
    hydrostat: Hydrostat
    wo: Array

    @classmethod
    def of(cls, designs: list[Design] | tuple[Design, ...]) -> DesignSet:
        """Stack ``designs`` (ValueError, one line, if they differ in what they must share)."""
        designs = list(designs)
        if not designs:
            raise ValueError("no designs to drive")
        b = designs[0]
        if b.engine is None:
            raise ValueError(f"{b.name}: the vehicle file has no [engine] section (the twin needs "
                             "the engine's fuel map)")
        for d in designs[1:]:
            for what in ("vehicle", "engine", "gear_ratios", "chassis"):
                if getattr(d, what) != getattr(b, what):
                    raise ValueError(f"design {d.name!r} differs from {b.name!r} in its {what}: a "
                                     "batch shares the vehicle, the engine and the gearbox")
        rs = [d.ratios(RATIO_SET) for d in designs]
        stack = {f: np.array([getattr(r, f) for r in rs], float)
                 for f in ("n1", "n2", "nm", "nh", "na", "nr", "nd")}
        hs = Hydrostat(*(np.array([getattr(d.hydrostat, f) for d in designs], float)
                         for f in ("Vp", "Vm", "Pmax")))
        return cls(tuple(d.name for d in designs), b, Ratios(RATIO_SET, **stack), hs,
                   np.array([d.wo for d in designs], float))

    def __len__(self) -> int:
        return len(self.names)

    def take(self, idx) -> DesignSet:
        """The designs at ``idx`` (an index array or slice)."""
        r = self.ratios
        sub = {f: np.asarray(getattr(r, f))[idx] for f in ("n1", "n2", "nm", "nh", "na", "nr", "nd")}
        h = self.hydrostat
        return DesignSet(tuple(np.asarray(self.names, object)[idx]), self.base,
                         Ratios(RATIO_SET, **sub), Hydrostat(h.Vp[idx], h.Vm[idx], h.Pmax[idx]),
                         self.wo[idx])


@dataclass(frozen=True)
class TwinRun:
    """The twin's drive of one cycle for every design (arrays of shape (designs,), SI) and, with
    ``series``, its per-step series (shape (steps, designs)): ``t``, ``v``, ``T`` (one rear
    wheel's demand, N m), ``we``, ``Te``,
    ``gear`` (0-based), ``alpha``, ``state``, ``P``, ``rate`` (kg/s), ``v_start`` (m/s, the speed
    at the step's start, the decision's)."""

    cycle: str
    transmission: str
    strategy: str
    config: str
    names: tuple[str, ...]
    fuel_kg: Array
    distance_m: Array                   # m, each design's (it may lag the trace)
    duration_s: float
    energy_J: dict[str, Array]          # engine, road_load, tractive_pos, brakes
    losses_J: dict[str, Array]          # LOSS_PARTS
    shifts: Array
    peak_P: Array                       # Pa, |P| at its largest (0 for the stock truck)
    peak_we: Array                      # rad/s
    peak_power: Array                   # W
    missed_s: Array                     # s the demand was not met (full load, torque cap)
    full_load_s: Array                  # s at the engine's full load
    fuel_density: float
    wall_time: float = 0.0
    series: dict[str, Array] = field(default_factory=dict)
    # each design's own speed (m/s) on its lagged trace at the steps' midpoints t_s (steps x
    # designs): the speed trace a verdict judges against the schedule (sim.cycle_twin)
    t_s: Array | None = None
    speed: Array | None = None

    @property
    def fuel_l(self) -> Array:
        return self.fuel_kg / self.fuel_density * 1e3

    @property
    def l_per_100km(self) -> Array:
        return self.fuel_l / (self.distance_m / 1e5)


def hysteresis_gear(up: Array, x: Array, gear: NDArray[np.int64], band: float) -> NDArray[np.int64]:
    """Eq. 44's shift rule with hysteresis (the plugin's ``HcvtHysteresisGear``, plugin/car.c):
    the gear of the upshift points ``up`` below ``x`` (bisect right) if that is not lower than
    ``gear``; else the gear of ``x + band``, if lower than ``gear``. Elementwise over ``x``, ``gear``."""
    target = np.searchsorted(up, x, side="right")
    down = np.searchsorted(up, x + band, side="right")
    return np.where(target >= gear, target, np.minimum(gear, down))


def _alpha_for(cvt_nd, Nt, P1, k, w, we):
    """The stroke that puts the engine at ``we`` at wheel speed ``w`` in gear ``Nt`` (Eq. 26)."""
    return (1.0 - cvt_nd * Nt * w / (P1 * we)) / k


class _Strategy:
    """The ratio strategy's state over the designs (the plugin's StrategyGear, WeTarget,
    EfficientGear), stepped by :meth:`gear`."""

    def __init__(self, ds: DesignSet, transmission: str, strategy: str, c: Controls, dt: float,
                 feedforward=None):
        self.cvt, self.eff = transmission == "cvt", strategy == "efficient"
        self.ff = feedforward if strategy == "optimal" else None
        self.now = 0.0                                    # s: the step's start (the optimal's)
        self.c, self.dt, n = c, dt, len(ds)
        self.Nt = np.asarray(ds.base.gear_ratios, float)
        r, hs = ds.ratios, ds.hydrostat
        self.k = r.K * hs.Vp / hs.Vm                      # D = 1 - k alpha
        self.cvt_nd, self.P1, self.wo = r.nd, r.P1, ds.wo
        self.vp_vm, self.K = hs.Vp / hs.Vm, r.K
        self.stock_up = np.asarray(c.stock_upshifts, float)
        self.cvt_up = np.asarray(c.cvt_upshifts, float)
        # the operating line (designs, wheel speeds, powers): each design's own where the caller
        # gives its function (the line with the losses depends on the ratios, the displacements
        # and Pmax), else ool_speeds' rows for every design
        self.ool_w = np.asarray(c.ool_wheel_speeds, float)
        if c.ool_table is not None and self.cvt and self.eff:
            self.ool = np.asarray(c.ool_table(ds), float)
        else:
            rows = np.asarray(c.ool_speeds, float).reshape(self.ool_w.size, -1)
            self.ool = np.broadcast_to(rows, (n, *rows.shape))
        self.ool_p = c.ool_power_step * np.arange(1, self.ool.shape[2] + 1)
        self.rows = np.arange(n)
        self.power = np.zeros(n)
        self.target = np.full(n, c.w_floor)
        self.in_gear = np.zeros(n)
        self.last_dir = np.zeros(n)                       # the last shift's direction (+1 up)
        self.w_rated = ds.base.engine.max_power_speed
        self.idle = ds.base.engine.idle_speed
        self.nd_stock = ds.base.nd
        self.over = np.zeros(n)                           # s the demand is above the full load
        self.overrun = np.zeros(n, bool)                  # the optimal strategy's overrun (gear())
        # the efficient gear choice's shift cost: the line's cap on the tyre torque (the
        # plugin's wheel_torque_max, both wheels), the flywheel, the motoring torque
        self.T_wheels_max = 2.0 * c.p_margin * line_torque_limit(r, hs)
        e = ds.base.engine
        self.Je, self.T_mot = e.inertia, e.motoring_mep * e.displacement / (4.0 * math.pi)

    def ratio(self, alpha: Array, gear: NDArray[np.int64]) -> Array:
        """we / w: nd Nt (stock); nd Nt / (P1 (1 - k alpha)) (Eq. 26)."""
        if not self.cvt:
            return self.cvt_nd * self.Nt[gear]
        return self.cvt_nd * self.Nt[gear] / (self.P1 * (1.0 - self.k * alpha))

    def alpha(self, w: float, gear: NDArray[np.int64]) -> Array:
        """The plugin's StrategyAlpha: Eq. 43 (paper), the target's alpha (efficient), in [-1, 1]."""
        if self.ff is not None:
            return self.optimal_alpha(w, gear)
        if not self.cvt:
            return np.zeros(gear.shape)
        if self.eff:
            return np.clip(_alpha_for(self.cvt_nd, self.Nt[gear], self.P1, self.k, w, self.target),
                           -1.0, 1.0)
        return np.clip((1.0 / self.vp_vm) * (1.0 - self.Nt[gear] * (w / self.wo) / self.P1) / self.K,
                       -1.0, 1.0)

    def gear(self, w: float, gear: NDArray[np.int64], power: float, mask: NDArray[np.bool_],
             from_rest: bool = False, T_wheels: Array | float = 0.0) -> NDArray[np.int64]:
        """The next gear where ``mask`` (the plugin's StrategyGear at wheel speed ``w``, the power
        the driver asks for ``power``); the efficient strategy's filter, target and clock move
        only there, as the plugin calls it only in those states. ``from_rest``: the stock truck's
        choice out of neutral (the upshift speeds, no band); else the kick-down with the driver's
        wheel torque ``T_wheels`` (both wheels, :meth:`stock_gear`)."""
        c = self.c
        if self.ff is not None:
            if from_rest:                  # the plugin's OptimalRestart: the others' choice first
                x = np.broadcast_to(np.asarray(w, float), gear.shape)
                base = (hysteresis_gear(self.cvt_up, x / self.wo, gear, 0.0) if self.cvt
                        else hysteresis_gear(self.stock_up, x, gear, 0.0))
                self.overrun = np.where(mask, False, self.overrun)
                return np.where(mask, self.optimal_gear(w, base), gear)
            g = np.where(mask, self.optimal_gear(w, gear), gear)
            g_ff, _ = self.ff.at(self.now)          # the plugin's OptimalOverrun
            self.overrun = np.where(mask, (np.asarray(power) <= 0.0) & ~(0 <= g_ff < self.Nt.size),
                                    self.overrun)
            over = mask & self.overrun
            if over.any():          # the CVT's efficient gear at the overrun speed; the stock truck's
                eg = (self.efficient_gear(w, gear, np.full(gear.shape, c.w_overrun), over, power)
                      if self.cvt else self.stock_overrun_gear(w, gear))
                g = np.where(over, eg, g)
            return g
        if not self.cvt:
            if from_rest:
                return np.where(mask, hysteresis_gear(self.stock_up, np.full(gear.shape, w), gear,
                                                      0.0), gear)
            return self.stock_gear(w, gear, np.broadcast_to(T_wheels, gear.shape), mask)
        if not self.eff:
            return np.where(mask, hysteresis_gear(self.cvt_up, w / self.wo, gear, c.shift_band), gear)
        # WeTarget: the power filtered (a rise at once, a fall low-passed), the line's speed at
        # it, the rate limit
        a = min(self.dt / c.power_time, 1.0)
        self.power = np.where(mask, np.where(power > self.power, power,
                                             self.power + (power - self.power) * a), self.power)
        j = np.minimum(np.searchsorted(self.ool_p, self.power, side="left"), self.ool_p.size - 1)
        want = np.where(self.power > 0, self.line_speed(w, j), c.w_floor)
        if c.w_overrun > 0:              # the driver asks for no power: above the fuel cut
            want = np.where(power > 0, want, c.w_overrun)
        step = c.ool_rate * self.dt
        self.target = np.where(mask, self.target + np.clip(want - self.target, -step, step),
                               self.target)
        return self.efficient_gear(w, gear, self.target, mask, power)

    def line_speed(self, w, j: NDArray[np.int64]) -> Array:
        """The plugin's LineSpeed: each design's line at wheel speed ``w`` in power column ``j``,
        linear between the table's wheel speeds (its arithmetic), the end rows outside them."""
        W, tab, rows = self.ool_w, self.ool, self.rows
        first = tab[rows, 0, j]
        if W.size == 1:
            return first
        w = np.broadcast_to(np.asarray(w, float), rows.shape)
        i = np.clip(np.searchsorted(W, w, side="right") - 1, 0, W.size - 2)
        f = (w - W[i]) / (W[i + 1] - W[i])
        a, b = tab[rows, i, j], tab[rows, i + 1, j]
        out = np.where(w >= W[-1], tab[rows, -1, j], a + f * (b - a))
        return np.where(w > W[0], out, first)

    def optimal_gear(self, w, gear: NDArray[np.int64]) -> NDArray[np.int64]:
        """The plugin's OptimalGear at wheel speed ``w`` at the step's start :attr:`now`: the
        schedule's gear where it asks for one (else the present gear); the CVT keeps the present
        gear while its stroke holds the engine within the speed band of the schedule's speed; the
        stock truck takes the highest gear at or below the asked one whose engine turns above the
        neutral margin (into a higher gear with the downshift band on ``w``)."""
        g_ff, we_ff = self.ff.at(self.now)
        if not (0 <= g_ff < self.Nt.size):
            return gear
        asked = np.full(gear.shape, int(g_ff))
        w = np.broadcast_to(np.asarray(w, float), gear.shape)
        if self.cvt:
            with np.errstate(divide="ignore", invalid="ignore"):
                a = np.where((we_ff > 0) & (w > 0),
                             _alpha_for(self.cvt_nd, self.Nt[gear], self.P1, self.k, w, we_ff), 0.0)
            we_now = self.ratio(np.clip(a, -1.0, 1.0), gear) * w
            b = 1.0 + self.c.speed_band
            keep = (asked != gear) & (we_ff / b <= we_now) & (we_now <= we_ff * b)
            return np.where(keep, gear, asked)
        lo = self.c.neutral_margin * self.idle
        g = asked.copy()
        for _ in range(self.Nt.size):
            x = np.where(g > gear, w - self.c.downshift_band, w)
            low = (g > 0) & (self.cvt_nd * self.Nt[g] * x < lo)
            if not low.any():
                break
            g = np.where(low, g - 1, g)
        return g

    def stock_overrun_gear(self, w, gear: NDArray[np.int64]) -> NDArray[np.int64]:
        """The plugin's StockOverrunGear: the highest gear at or below ``gear`` whose engine turns
        at the overrun speed or faster at wheel speed ``w`` (nd Nt w), the present one where none
        does."""
        x = np.broadcast_to(np.asarray(w, float), gear.shape)
        g, found = gear.copy(), np.zeros(gear.shape, bool)
        for k in range(self.Nt.size - 1, -1, -1):
            fits = ~found & (k <= gear) & (self.cvt_nd * self.Nt[k] * x >= self.c.w_overrun)
            g, found = np.where(fits, k, g), found | fits
        return g

    def optimal_target(self) -> None:
        """The plugin's OptimalTarget, once a step at :attr:`now` (the CVT's): the engine speed
        its stroke holds moves toward the schedule's, in the overrun (:meth:`gear`) the overrun
        speed, at most optimal_rate per second."""
        _, we_ff = self.ff.at(self.now)
        want = np.where(self.overrun, self.c.w_overrun, we_ff)
        step = self.c.optimal_rate * self.dt
        self.target = self.target + np.clip(want - self.target, -step, step)

    def optimal_alpha(self, w, gear: NDArray[np.int64]) -> Array:
        """The plugin's OptimalAlpha: the stroke that puts the engine at the speed of
        :meth:`optimal_target` (Eq. 26) within [-1, 1], the full stroke at rest; 0 for the stock
        truck."""
        if not self.cvt:
            return np.zeros(gear.shape)
        we_ff = self.target
        w = np.broadcast_to(np.asarray(w, float), gear.shape)
        ok = (w > 0) & (we_ff > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            a = _alpha_for(self.cvt_nd, self.Nt[gear], self.P1, self.k, w, we_ff)
        return np.where(ok, np.clip(a, -1.0, 1.0), 1.0)
    def stock_gear(self, w, gear: NDArray[np.int64], T_wheels: Array,
                   mask: NDArray[np.bool_]) -> NDArray[np.int64]:
        """The stock truck's gear where ``mask`` (:func:`stock_gear`) with the time the demand has
        been above the present gear's full load, kept as the plugin's StrategyGear keeps it."""
        c, nd, Nt = self.c, self.nd_stock, self.Nt
        w = np.broadcast_to(np.asarray(w, float), gear.shape)
        r = nd * Nt[gear]
        self.over = np.where(mask, np.where(T_wheels / r > full_load(c, r * w), self.over + self.dt,
                                            0.0), self.over)
        g = stock_gear(c, nd, Nt, self.w_rated, w, gear, T_wheels, self.over)
        self.over = np.where(mask & (g != gear), 0.0, self.over)
        return np.where(mask, g, gear)

    def efficient_gear(self, w: float, gear: NDArray[np.int64], we: Array,
                       mask: NDArray[np.bool_], power: Array | float = math.inf) -> NDArray[np.int64]:
        """The plugin's EfficientGear at wheel speed ``w`` with the target engine speeds ``we``
        and the driver's power ``power`` (W) where ``mask``: keep the gear within the speed band,
        else the gear whose alpha holds the target nearest its middle, else one gear towards it; a
        shift back against the last one waits for the hold time after it; and a shift goes only
        where it pays (:meth:`shift_pays`; ``power`` inf: a demand no gear carries, every shift
        out of the band goes)."""
        c = self.c
        self.in_gear = np.where(mask, self.in_gear + self.dt, self.in_gear)
        we_now = self.gear_speed(w, gear, we)
        b = 1.0 + c.speed_band
        out = mask & ~((we / b <= we_now) & (we_now <= we * b))
        if not out.any():                         # most updates: every design keeps its gear
            return gear
        a_g = _alpha_for(self.cvt_nd, self.Nt[:, None], self.P1, self.k, w, we)     # (gears, designs)
        score = np.where((a_g >= -1.0) & (a_g <= 1.0), np.abs(a_g), np.inf)
        best = np.argmin(score, axis=0)
        G = self.Nt.size
        step_g = np.where(we_now > we, np.minimum(gear + 1, G - 1), np.maximum(gear - 1, 0))
        new = np.where(np.isfinite(score.min(axis=0)), best, step_g)
        d = np.sign(new - gear).astype(float)
        hold = ((d * self.last_dir < 0) & (self.in_gear < c.hold_time)
                & (0.9 * c.w_floor < we_now) & (we_now < self.w_rated))
        change = out & (new != gear) & ~hold
        if change.any():
            change = change & self.shift_pays(w, we_now, self.gear_speed(w, new, we), power)
        self.in_gear = np.where(change, 0.0, self.in_gear)
        self.last_dir = np.where(change, d, self.last_dir)
        return np.where(change, new, gear)

    def gear_speed(self, w: float, gear: NDArray[np.int64], we: Array) -> Array:
        """The plugin's GearSpeed: the engine speed nearest ``we`` that ``gear``'s stroke gives at
        wheel speed ``w`` (Eq. 26, alpha within [-1, 1])."""
        cw = self.cvt_nd * self.Nt[gear] / self.P1 * w
        return np.minimum(np.maximum(we, cw * (1.0 / (1.0 + self.k))), cw * (1.0 / (1.0 - self.k)))

    def fuel_rate(self, we: Array, Te: Array) -> Array:
        """The plugin's FuelRate: the fuel rate (kg/s) bilinear on the controls' grid (speeds
        held at its ends, torques held at its first and carried on the last cell's slope past
        its last)."""
        c = self.c
        ws, Ts = c.fuel_speeds, c.fuel_torques
        nw, nT = len(ws), len(Ts)
        rate = c.arrays.fuel_rates
        dw = (ws[nw - 1] - ws[0]) / (nw - 1)
        dT = (Ts[nT - 1] - Ts[0]) / (nT - 1)
        x = (np.asarray(we, float) - ws[0]) / dw
        y = (np.asarray(Te, float) - Ts[0]) / dT
        x = np.where(x > 0, np.where(x < nw - 1, x, float(nw - 1)), 0.0)
        y = np.where(y > 0, y, 0.0)
        i = np.minimum(x.astype(np.int64), nw - 2)
        j = np.minimum(y.astype(np.int64), nT - 2)
        fw, fT = x - i, y - j
        k = i * nT + j
        return ((1.0 - fw) * (1.0 - fT) * rate[k] + fw * (1.0 - fT) * rate[k + nT]
                + (1.0 - fw) * fT * rate[k + 1] + fw * fT * rate[k + nT + 1])

    def shift_cost(self, we_now: Array, we_new: Array, power: Array) -> Array:
        """The plugin's ShiftCost (kg): the declutched gap at the no-load rate, the flywheel's
        rev-match and the slip-in's clutch work at the fuel per joule (an estimate:
        hcvt_mj.scenarios.cycle.control, SHIFT_HORIZON)."""
        c, J = self.c, self.Je
        t = c.shift_slip_in
        d = np.abs(we_new - we_now)
        gap = self.fuel_rate(we_now, np.zeros(np.shape(we_now))) * t
        rev = 0.5 * J * np.abs(we_new * we_new - we_now * we_now)
        reach = np.where(we_new < we_now, self.T_mot, full_load(c, we_now)) / J * t
        slip = d * math.exp(-t / c.sync_time)
        slip = np.where(slip > d - reach, slip, d - reach)
        with np.errstate(divide="ignore", invalid="ignore"):
            T = np.where(power > 0, power / we_new, 0.0)
        clutch = 0.5 * J * slip * slip + 0.5 * T * slip * (T / c.slip_in_rate)
        return gap + (rev + clutch) * c.fuel_per_joule

    def shift_pays(self, w: float, we_now: Array, we_new: Array, power: Array | float) -> NDArray[np.bool_]:
        """The plugin's ShiftPays: a shift out of the band goes at once where the present gear
        cannot carry the demand (the line's cap at ``w``, the full load at ``we_now``) or its
        engine leaves [neutral_margin x idle, rated speed]; else where its saving over the
        horizon, the fuel rate at ``we_now`` less the new gear's at ``we_new`` at the same power,
        is more than its cost (:meth:`shift_cost`). Without the controls' fuel table every shift
        goes."""
        c = self.c
        power = np.broadcast_to(np.asarray(power, float), np.shape(we_now))
        if not c.fuel_rates:
            return np.ones(np.shape(we_now), bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            forced = ((power > self.T_wheels_max * w) | (we_now < c.neutral_margin * self.idle)
                      | (we_now > self.w_rated) | ((power > 0) & (power / we_now > full_load(c, we_now))))
            T_now = np.where(power > 0, power / we_now, -self.T_mot)
            T_new = np.where(power > 0, power / we_new, -self.T_mot)
        finite = np.where(forced, 0.0, power)        # (the forced ones' own numbers unused)
        saved = c.shift_horizon * (self.fuel_rate(we_now, np.where(forced, 0.0, T_now))
                                   - self.fuel_rate(we_new, np.where(forced, 0.0, T_new)))
        return forced | (saved > self.shift_cost(we_now, we_new, finite))


def stock_gear(c: Controls, nd: float, Nt: Array, w_rated: float, w, gear, T_wheels, over):
    """The plugin's StockGear: the stock truck's gear at wheel speeds ``w`` in ``gear`` with the
    driver's wheel torque ``T_wheels`` (both wheels), the demand above the present gear's full
    load for ``over`` s. The upshift speeds with the downshift band; an upshift waits while the
    gear above could not give the demand within kickdown_release of its full load (unless the
    engine would pass its rated-power speed ``w_rated`` in the gear below); one gear down
    where the demand is above the schedule gear's full load and has been for kickdown_delay s in
    the present gear (unless the engine would pass its rated-power speed ``w_rated``)."""
    w, gear, T_wheels, over = np.broadcast_arrays(np.asarray(w, float), np.asarray(gear),
                                                  np.asarray(T_wheels, float), np.asarray(over, float))
    g = hysteresis_gear(np.asarray(c.stock_upshifts, float), w, gear, c.downshift_band)
    for _ in range(Nt.size):
        r = nd * Nt[g]
        hold = (T_wheels / r > c.kickdown_release * full_load(c, r * w)) & (
            nd * Nt[np.maximum(g - 1, 0)] * w < w_rated)
        g = np.where((g > gear) & hold, g - 1, g)
    r = nd * Nt[g]
    below = nd * Nt[np.maximum(g - 1, 0)] * w < w_rated
    kick = (g > 0) & (T_wheels / r > full_load(c, r * w)) & ((g < gear) | (over >= c.kickdown_delay)) & below
    return np.where(kick, g - 1, g)


def full_load(c: Controls, we) -> Array:
    """The plugin's FullLoad: the table's torque at engine speed ``we``, linear between its
    speeds, held at its end values outside them."""
    return np.interp(we, c.arrays.full_w, c.arrays.full_T)


def full_load_speed(c: Controls, T) -> Array:
    """The plugin's FullLoadSpeed: the lowest speed at which the full load reaches ``T`` (the
    table's first speed at or below its first torque, its last speed if it never does): on the
    first segment whose end reaches it, as the plugin's loop, elementwise."""
    T = np.asarray(T, float)
    w, TT = c.arrays.full_w, c.arrays.full_T
    flat = T.reshape(-1)
    hit = TT[None, 1:] >= flat[:, None]                  # (values, segments)
    i = hit.argmax(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = w[i] + (w[i + 1] - w[i]) * (flat - TT[i]) / (TT[i + 1] - TT[i])
    out = np.where(flat <= TT[0], w[0], np.where(hit.any(axis=1), x, w[-1]))
    return out.reshape(T.shape)


def optimal_lock_speed(c: Controls, idle: float) -> float:
    """The plugin's OptimalLockSpeed: the optimal strategy's lowest locked engine speed, its
    schedule's (neutral_margin x (1 + speed_band) x ``idle``, rad/s), where its launch locks."""
    return c.neutral_margin * (1.0 + c.speed_band) * idle


def launch_speed(c: Controls, T_max: float, idle: float, rolling, demand, w_gearbox,
                 optimal: bool = False) -> Array:
    """The plugin's LaunchSpeed: the engine speed held while the clutch slips in at capacity
    ``demand``. From standstill (``rolling`` false) the launch line (LAUNCH_RPM from no demand to
    the peak torque), at least the lowest speed whose full load gives the demand, at least the
    gearbox side's ``w_gearbox``; rolling after a shift the gearbox side's speed, so that the
    clutch locks as soon as the engine matches it (below neutral_margin x idle as from standstill).
    The ``optimal`` strategy launches as the schedule it follows: at the lowest speed whose full
    load gives the demand, from the schedule's lowest locked speed up, neutral_margin x (1 +
    speed_band) x ``idle`` (the full load held at its first speed's below it)."""
    demand = np.asarray(demand, float)
    if optimal:
        lock = optimal_lock_speed(c, idle)
        w = np.where(demand <= full_load(c, np.float64(lock)), lock, full_load_speed(c, demand))
    else:
        frac = np.minimum(demand / T_max, 1.0)
        w = np.maximum(c.launch_speed[0] + frac * (c.launch_speed[1] - c.launch_speed[0]),
                       full_load_speed(c, demand))
    w = np.maximum(w, w_gearbox)
    return np.where(np.asarray(rolling, bool) & (w_gearbox >= c.neutral_margin * idle), w_gearbox, w)


def _decide(ds: DesignSet, transmission: str, strategy: str, c: Controls, dt: float, w: Array,
            a: Array, v: Array, stopping: NDArray[np.bool_], R: float, road, m_eff: float,
            cap: Array, eta: Array, t: Array | None = None, feedforward=None, Tm: float = 0.0):
    """The causal decisions, one step at a time (the plugin's Powertrain without the shift's
    gap), and each design's lag behind the driver's trace (module docstring): (state, gear,
    alpha, and whether a launch is rolling: a shift's slip-in, the plugin's kSRolling) of shape
    (steps, designs) and the lag (m/s) at the steps' ends, shape (steps + 1,
    designs). ``w``, ``a``, ``v``: the trace's wheel speed, acceleration and speed at the steps'
    starts; ``road(v)``: the road force; ``cap``: the most tractive force the drive line may pass
    (the CVT's torque cap, per design; inf for the stock truck); ``eta``: the line's efficiency
    at full load (gears x designs), for the force the engine's full load can give; ``t``: the
    steps' starts (s) and ``feedforward`` the optimal strategy's schedule; ``Tm``: the engine's
    motoring torque (N m), the shift's rev-matching's floor."""
    n, N = len(ds), w.size
    st = _Strategy(ds, transmission, strategy, c, dt, feedforward)
    kinetic_shifts = st.ff is not None and not st.cvt     # (KineticPull's: the optimal stock truck)
    e = ds.base.engine
    idle, lock_slip = e.idle_speed, c.slip_lock
    states = np.empty((N, n), np.int8)
    gears = np.empty((N, n), np.int64)
    alphas = np.empty((N, n))
    rolls = np.zeros((N, n), bool)
    lags = np.zeros((N + 1, n))
    mode = np.full(n, STOP, np.int8)
    gear = np.zeros(n, np.int64)
    roll = np.zeros(n, bool)                     # the launch is a shift's slip-in
    lag, J = np.zeros(n), np.zeros(n)
    T_max = e.max_torque
    Je = e.inertia
    JR = Je / R**2                               # the flywheel at the wheels per ratio^2
    locked_was = np.zeros(n, bool)               # the last step's lock, gear and ratio (the
    gear_was, ratio_was = gear.copy(), np.ones(n)  # plugin's driver reads them before its update)
    # the shift's gap: its clock (s) and the declutched engine's speed (rad/s); the engine's
    # speed at each gap step's end and its mean torque there (the fuel's, in drive())
    gap_t, we_gap = np.zeros(n), np.full(n, float(e.idle_speed))
    gap_we, gap_Te = np.zeros((N, n)), np.zeros((N, n))
    # the slipping clutch's engine (the plugin's kLaunch): its speed (rad/s) and the idle loop's
    # integral; each launch step's end speed, mean torque (N m) and the clutch's mean slip power (W)
    we_l, idle_I = np.full(n, float(e.idle_speed)), np.zeros(n)
    lau_we, lau_Te, lau_clutch = np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n))
    sub = max(1, round(dt / c.control_dt))       # the controller's periods in a step
    # the CVT's slipping clutch's capacity and, locked, the engine torque's ceiling (N m): from
    # 0 at each launch, rising at most slip_in_rate (the plugin's kSCapacity, kSTeCeiling)
    slew = c.slip_in_rate if transmission == "cvt" else math.inf
    ceiling = np.zeros(n)
    Tp, ki = c.preview, c.driver_ki
    cols = np.arange(n)

    def launch(m, rolling: bool, we_start) -> None:
        """The designs ``m`` start to slip the clutch in (the plugin's To(kLaunch)): from rest or
        neutral (``rolling`` false) or after a shift's gap (true, the plugin's kSRolling), the
        engine at ``we_start``, the capacity from 0, the idle loop's integral cleared."""
        nonlocal mode, roll, ceiling, we_l, idle_I
        mode = np.where(m, LAUNCH, mode)
        roll = (roll | m) if rolling else (roll & ~m)
        ceiling = np.where(m, 0.0, ceiling)
        we_l, idle_I = np.where(m, we_start, we_l), np.where(m, 0.0, idle_I)

    for i in range(N):
        if t is not None:
            st.now = float(t[i])
        if st.ff is not None and st.cvt:
            st.optimal_target()
        halt = bool(stopping[i])
        vd = v[i] - lag                          # each design's speed and the driver's demand
        wd = vd / R
        a_cmd = a[i] + lag / Tp + ki * J
        # the plugin's driver: m_eff with, clutch locked, the flywheel through the last ratio
        F_road = road(vd)
        Fd = driver_mass(m_eff, Je, R, locked_was, ratio_was) * a_cmd + F_road
        power = np.maximum(Fd * vd, 0.0)
        go = ~halt & (Fd > 0)
        s = (mode == STOP) & go                  # stop -> launch in 1st
        gear = np.where(s, 0, gear)
        st.last_dir = np.where(s, 0.0, st.last_dir)     # a launch: no shift to hunt against
        launch(s, False, float(idle))
        neu = mode == NEUTRAL
        if neu.any():
            mode = np.where(neu & (vd < 0.05) & halt, STOP, mode)
            up = neu & go
            if up.any():
                st.last_dir = np.where(up, 0.0, st.last_dir)
                gear = np.where(up, st.gear(wd, np.zeros(n, np.int64), power, up, True), gear)
                launch(up, False, float(idle))
        gap0 = mode == SHIFT        # in the gap since an earlier step (its end: below)
        drive = mode == DRIVE
        if drive.any():             # a shift: declutched for the gap, then slipped in (launch)
            new = st.gear(wd, gear, power, drive, T_wheels=Fd * R)
            shifted = drive & (new != gear)
            if c.shift_slip_in > 0:
                mode = np.where(shifted, SHIFT, mode)
                gap_t = np.where(shifted, 0.0, gap_t)
                we_gap = np.where(shifted, ratio_was * wd, we_gap)
            else:
                launch(shifted, True, ratio_was * wd)
            gear = new
        alpha = st.alpha(wd, gear)
        ratio = st.ratio(alpha, gear)
        we_kin = ratio * wd
        # the optimal stock truck's braking downshift on the car's kinetic energy (the plugin's
        # KineticPull): the engine idles through the gap, then the slip-in locks (the flywheel's
        # speed rise taken from the drive's braking)
        kinetic = ((mode == SHIFT) & (Fd < 0) & (we_kin > we_gap)
                   & (-Fd * R / np.maximum(ratio, 1e-12) > Tm)) if kinetic_shifts else False
        if gap0.any():              # the gap's end: the driver lets the clutch slip the rest in
            gap_t = np.where(gap0, gap_t + dt, gap_t)
            ends = gap0 & ((gap_t >= c.shift_timeout - 1e-9) | ((gap_t >= c.shift_slip_in - 1e-9)
                                                               & (kinetic | (np.abs(we_gap - we_kin) < 0.25 * we_kin))))
            launch(ends, True, we_gap)
        gap = mode == SHIFT
        if gap.any():               # declutched: the engine rev-matches toward the new gear
            x = np.where(gap, we_gap - we_kin, 0.0)
            x_end = _rev_match(x, dt, c.sync_time, Tm / Je, full_load(c, we_gap) / Je)
            if kinetic_shifts:
                x_end = np.where(kinetic & gap, np.maximum(we_gap - Tm / Je * dt, idle) - we_kin,
                                 x_end)
            gap_Te[i] = np.where(gap, Je * (x_end - x) / dt, 0.0)
            we_gap = np.where(gap, we_kin + x_end, we_gap)
            gap_we[i] = np.where(gap, we_gap, 0.0)
        lau = lau0 = mode == LAUNCH
        if lau.any():
            # the efficient and optimal CVT's and the optimal stock truck's slip-in after a shift
            # while the driver brakes: locked (the plugin's BrakingSlipIn) where the engine turns
            # above the neutral margin
            brake_in = (lau & roll & (Fd <= 0) & (we_kin >= c.neutral_margin * idle)
                        if st.ff is not None or (st.cvt and st.eff) else np.zeros(n, bool))
            mode = np.where(brake_in, DRIVE, np.where(lau & (Fd <= 0), NEUTRAL, mode))
            # the plugin's kLaunch: the driver's wheel torque within the CVT's cap, through the
            # ratio, within the clutch's largest capacity; the CVT's slewed from the last capacity
            asked = np.minimum(np.minimum(Fd, cap) * R / ratio, c.clutch_launch_max * T_max)
            demand = np.minimum(asked, ceiling + slew * dt) if slew < math.inf else asked
            # the plugin's SlipInLocks: the engine down to the gearbox side's speed (or the
            # gearbox side up to the engine's), the gearbox side above the neutral margin
            locks = (lau & (Fd > 0) & (we_l - we_kin < lock_slip)
                     & (we_kin >= c.neutral_margin * idle))
            if st.ff is not None:     # the optimal's launch: at its schedule's lowest locked speed
                locks &= (roll > 0) | (we_kin >= optimal_lock_speed(c, idle))
            mode = np.where(locks, DRIVE, mode)
            slips = mode == LAUNCH
            if slips.any():
                j = np.flatnonzero(slips)
                x_j, I_j, lau_Te[i, j], lau_clutch[i, j] = _slipping_engine(
                    c, we_l[j], idle_I[j], we_kin[j], asked[j], ceiling[j], slew, dt / sub, sub,
                    Je, Tm, T_max, idle, roll[j], st.ff is not None)
                we_l[j], idle_I[j], lau_we[i, j] = x_j, I_j, x_j
        mode = np.where((mode == DRIVE) & (we_kin < c.neutral_margin * idle), NEUTRAL, mode)
        # the car: the force the driver asks for, within what the line and the engine can give
        # (locked: the engine's flywheel turns with the car, J we' = J (ratio a / R + w ratio'),
        # from the engine's torque before the line: the plugin's engine command, T_wheels / ratio
        # plus J w ratio', within the full load; the wheels get the rest through the line)
        et = eta[gear, cols]
        we_f = np.maximum(we_kin, c.launch_speed[0])
        locked = mode == DRIVE
        spin = (np.where(locked & locked_was & (gear == gear_was), Je * wd * (ratio - ratio_was) / dt, 0.0)
                if st.cvt else 0.0)                   # the stock truck's ratio is its gear's
        full = (full_load(c, we_f) - spin) * ratio * et / R
        if lau0.any():            # slipping: the clutch passes its capacity, whatever the engine
            held = np.minimum(asked, ceiling + 0.5 * slew * dt) if slew < math.inf else asked
            full = np.where(mode == LAUNCH, np.maximum(held, 0.0) * ratio * et / R, full)
        F_most = np.minimum(cap * et, full)
        lau = mode == LAUNCH
        if slew < math.inf:       # the CVT's clutch capacity, then its engine torque, slewed
            F_most = np.minimum(F_most, (ceiling + 0.5 * slew * dt) * ratio * et / R)
            ceiling = np.where(lau0, np.maximum(demand, 0.0) if lau0.any() else 0.0,
                               ceiling + (slew * dt) * locked)
        fuelled = locked | lau
        a_most = (F_most - F_road) / (m_eff + np.where(locked, JR * ratio * ratio * et, 0.0))
        short = fuelled & (a_cmd > a_most)
        a_car = np.where(short, a_most, a_cmd)
        if gap.any():                                       # declutched: coasting
            a_car = np.where(gap & (Fd > 0), -F_road / m_eff, a_car)
        locked_was, gear_was, ratio_was = locked, gear, ratio
        if halt:
            lag, J = np.where(mode == STOP, 0.0, lag), np.where(mode == STOP, 0.0, J)
        J = J + lag * dt
        lag = lag + (a[i] - a_car) * dt
        lag = np.where(mode == STOP, 0.0, lag)
        states[i], gears[i], alphas[i], rolls[i], lags[i + 1] = mode, gear, alpha, roll, lag
    return states, gears, alphas, rolls, lags, gap_we, gap_Te, lau_we, lau_Te, lau_clutch


def _slipping_engine(c: Controls, we, integral, w_gearbox, asked, ceiling, slew: float,
                     h: float, k: int, Je: float, Tm: float, T_max: float, idle: float, rolling,
                     optimal: bool = False):
    """The engine over one step while the clutch slips (the plugin's kLaunch, at each of the
    ``k`` controller periods of ``h`` s): the clutch passes its capacity, the demand ``asked``
    (N m) reached from ``ceiling`` at ``slew`` N m/s (the CVT's) whatever the engine gives; the
    idle loop (IDLE_KP, IDLE_KI, the plugin's Idle with its anti-windup) holds the engine toward
    the launch speed with the capacity as its feed-forward, within [-Tm, the full load]; the
    engine's flywheel takes the difference, J dwe/dt = Te - capacity, so where the full load is
    below the capacity the engine sags toward the gearbox side's speed ``w_gearbox``, which it
    does not pass (the lock). Elementwise over the slipping designs: returns the engine's speed
    and integral at the step's end, its mean torque and the clutch's mean slip power, W."""
    x, I = we.copy(), integral.copy()
    Te_sum, clutch_sum = np.zeros_like(x), np.zeros_like(x)
    if Je <= 0.0:          # no flywheel: at the launch speed where its full load gives the
        # capacity, else pulled down to the gearbox side at once (locked)
        cap = np.maximum(np.minimum(asked, ceiling + slew * k * h) if slew < math.inf else asked, 0.0)
        wl = launch_speed(c, T_max, idle, rolling, cap, w_gearbox, optimal)
        x = np.where(full_load(c, wl) >= cap, wl, w_gearbox)
        return x, I, np.minimum(cap, full_load(c, x)), cap * (x - w_gearbox)
    # the clutch's capacity and the launch speed at each period (one call for all k)
    steps = np.arange(1, k + 1, dtype=float)[:, None]
    caps = np.maximum(np.minimum(asked, ceiling + slew * steps * h) if slew < math.inf
                      else np.broadcast_to(asked, (k, x.size)), 0.0)
    targets = launch_speed(c, T_max, idle, rolling, caps, w_gearbox, optimal)
    for j in range(k):
        cap = caps[j]
        e = targets[j] - x
        cmd = cap + c.idle_kp * e + c.idle_ki * (I + e * h)
        hi = full_load(c, x)
        I = np.where(((-Tm < cmd) & (cmd < hi)) | ((cmd >= hi) & (e < 0)) | ((cmd <= -Tm) & (e > 0)),
                     I + e * h, I)
        Te = np.clip(cmd, -Tm, hi)
        x = np.maximum(x + (Te - cap) * h / Je, w_gearbox)
        Te_sum += Te
        clutch_sum += cap * (x - w_gearbox)
    return x, I, Te_sum / k, clutch_sum / k


def driver_mass(m_eff, Je, R, locked, ratio):
    """The mass the plugin's driver accelerates (its ``hcvt_cycle_effective_mass``): the car and
    its wheels ``m_eff`` and, clutch ``locked``, the engine's flywheel ``Je`` through the overall
    ``ratio`` (we / w) on tyres of radius ``R``: m_eff + Je ratio^2 / R^2. Elementwise."""
    ratio = np.asarray(ratio, float)
    return m_eff + (Je / R**2) * np.where(locked, ratio * ratio, 0.0)


def _rev_match(x, h, tau, down, up):
    """The declutched engine's speed error after ``h`` s of the plugin's rev-matching (kShift:
    J dwe/dt = J (target - we) / tau within [-Tm, the full load], so dx/dt = -x / tau within
    [-down, up] for x = we - target, the target held over the step): linear at its bound, then
    exponential. Elementwise."""
    xd, xu = down * tau, up * tau
    t_d = np.where(x > xd, (x - xd) / down, 0.0)
    t_u = np.where(x < -xu, (-xu - x) / np.where(up > 0, up, 1.0), 0.0)
    return np.where(x > xd, np.where(h <= t_d, x - down * h, xd * np.exp(-(h - t_d) / tau)),
                    np.where(x < -xu, np.where(h <= t_u, x + up * h, -xu * np.exp(-(h - t_u) / tau)),
                             x * np.exp(-h / tau)))


def driver_trace(cycle: Cycle, design: Design, c: Controls, dt: float) -> Cycle:
    """The speed the MuJoCo car's driver makes of ``cycle`` (``hcvt_mj.scenarios.cycle.control``: the
    acceleration (v_ref(t + T_p) - v) / T_p plus the integral ki I of the speed error, I frozen
    and the car held at a stop) on a car that gives the acceleration asked for, integrated at
    the controller's period and sampled every ``dt`` s: a :class:`Cycle`. On UDDS its positive
    tractive energy (Eq. 1) is 4740 kJ against the MuJoCo car's 4746 kJ and the schedule's own
    4803 kJ (docs/twin.md)."""
    n_sub = max(1, int(round(dt / c.control_dt)))
    h = dt / n_sub
    K = int(round(cycle.duration / h))
    t = np.arange(K + 1) * h
    vr, va = cycle.speed(t).tolist(), cycle.speed(t + c.preview).tolist()
    share = design.vehicle.mass / effective_mass(design)     # m ki I over m_eff
    v = [0.0] * (K + 1)
    x, integral, Tp, ki = 0.0, 0.0, c.preview, c.driver_ki
    for k in range(K):                 # scalar: one trace for every design
        if vr[k] == 0.0 and va[k] == 0.0:
            integral, x = 0.0, 0.0
        else:
            integral += (vr[k] - x) * h
            x = max(x + ((va[k] - x) / Tp + share * ki * integral) * h, 0.0)
        v[k + 1] = x
    return Cycle(cycle.name, t[::n_sub].copy(), np.asarray(v)[::n_sub].copy(),
                 f"{cycle.source} (the driver's trace)")


def _capacity(ds: DesignSet, transmission: str, config: str, c: Controls) -> tuple[Array, Array]:
    """(the most tractive force the line may pass, N, per design: the CVT's torque cap of
    P_MARGIN Pmax (Eq. 30), inf for the stock truck; the line's efficiency at the engine's full
    load, gears x designs: wheel power over engine power at the peak torque, alpha = 0, the
    engine at its rated-power speed, an estimate of the efficiency the car has where its full
    load binds)."""
    b = ds.base
    R, n, G = b.vehicle.tire_radius, len(ds), len(b.gear_ratios)
    r, hs = ds.ratios, ds.hydrostat
    if transmission == "cvt":
        cap = 2.0 * c.p_margin * line_torque_limit(r, hs) / R          # both wheels (Eq. 30)
        Nt = np.asarray(b.gear_ratios, float)[:, None]
        w = b.engine.max_power_speed * r.P1 / (r.nd * Nt) * np.ones((G, n))       # alpha = 0
    else:
        cap = np.full(n, np.inf)
        w = b.engine.max_power_speed / (r.nd * np.asarray(b.gear_ratios, float)[:, None]) * np.ones((G, n))
    g = np.repeat(np.arange(G)[:, None], n, axis=1)
    r_p, hs_p = _at(ds, np.tile(np.arange(n), (G, 1)))
    T = 0.5 * b.engine.max_torque * (b.engine.max_power_speed / w)   # Te = T_max, ideal line
    we, Te, _, _ = _drive_line(b, r_p, hs_p, transmission, config, w, T, np.zeros((G, n)), g)
    return cap, (2.0 * T * w) / (Te * we)


def _cumsum_last(x: Array) -> Array:
    """The sum along time (axis 0) by a sequential cumulative sum: the same bits for a design
    alone as inside a batch (numpy's pairwise sum of a contiguous column would not be)."""
    return np.cumsum(x, axis=0)[-1] if x.shape[0] else np.zeros(x.shape[1:])


def _drive_line(base: Design, ratios: Ratios, hs: Hydrostat, transmission: str, config: str,
                w, T, alpha, gear):
    """The gearbox input's speed and torque, the line pressure and the losses by part (W) at
    points of wheel speed ``w``, torque ``T`` (one wheel), stroke and gear index, each with its
    design's ``ratios`` and ``hs`` (fields of the points' shape): the bound's drive line (Eqs. 26-33
    with the config's losses, the charge pump of a retrofitted design; the stock truck's gearbox
    and final drive)."""
    losses = config_losses(config, base)
    Nt = np.asarray(base.gear_ratios, float)[gear]
    if transmission == "stock":
        p = stock_points(SimpleNamespace(nd=ratios.nd, gear_ratios=base.gear_ratios), losses,
                         w, T, gear)
        lost = p.Te * p.we - 2.0 * T * w
        return p.we, p.Te, np.zeros_like(p.we), {"gear_meshes": lost, "hydrostat": 0.0 * lost}
    s = lossy_shafts_from_wheel(w, T, alpha, Nt, ratios, hs, losses.units, losses.meshes,
                                iterations=LINE_ITERATIONS)
    meshes = s.gearbox + s.spur + s.planetary + s.final_drive + s.spin
    return s.shafts.we, s.shafts.Te, s.P, {"gear_meshes": meshes, "hydrostat": s.hydrostat}


def _at(ds: DesignSet, cols: NDArray[np.int64]) -> tuple[Ratios, Hydrostat]:
    """The ratios and the hydrostat of the designs ``cols`` (one entry a point)."""
    r, h = ds.ratios, ds.hydrostat
    return (Ratios(RATIO_SET, **{f: np.asarray(getattr(r, f))[cols]
                                 for f in ("n1", "n2", "nm", "nh", "na", "nr", "nd")}),
            Hydrostat(h.Vp[cols], h.Vm[cols], h.Pmax[cols]))


def drive(cycle: Cycle, designs: DesignSet | list[Design], transmission: str = "cvt",
          strategy: str = "paper", config: str = "paper", *, controls: Controls,
          dt: float = 0.1, series: bool = False, chunk: int = CHUNK, feedforward=None) -> TwinRun:
    """Drive ``cycle`` with every design (module docstring) at control steps of ``dt`` s (whole
    controller periods, a whole number of them in the cycle); ``strategy`` ``paper`` or ``efficient`` for the
    CVT (ignored for the stock truck: ``manual``), or ``optimal`` for either car with its
    ``feedforward`` (:class:`hcvt_mj.bound.feedforward.Feedforward`, the bound of the one
    design driven). ValueError (one line) for a bad argument."""
    start = time.perf_counter()
    if transmission not in TRANSMISSIONS:
        raise ValueError(f"unknown transmission {transmission!r}; expected one of {TRANSMISSIONS}")
    if config not in CONFIGS:
        raise ValueError(f"unknown config {config!r}; expected one of {CONFIGS}")
    if strategy == "optimal":
        if feedforward is None:
            raise ValueError("the optimal strategy needs the bound's feed-forward")
    elif transmission == "cvt" and strategy not in ("paper", "efficient"):
        raise ValueError(f"unknown strategy {strategy!r}; expected paper, efficient or optimal")
    strategy = strategy if transmission == "cvt" or strategy == "optimal" else "manual"
    ds = designs if isinstance(designs, DesignSet) else DesignSet.of(designs)
    if strategy == "optimal" and len(ds) != 1:
        raise ValueError(f"the optimal strategy drives one design (its bound's), got {len(ds)}")
    steps = cycle.duration / dt if isinstance(dt, (int, float)) and dt > 0 else math.nan
    ctl = controls.control_dt
    if not (steps >= 1 and abs(steps - round(steps)) < 1e-9 * steps
            and abs(dt / ctl - round(dt / ctl)) < 1e-9 * dt / ctl):
        raise ValueError(f"dt = {dt!r} s must cut the cycle's {cycle.duration:g} s into whole steps "
                         f"of whole controller periods ({ctl:g} s)")
    b = ds.base
    e, veh = b.engine, b.vehicle
    R = veh.tire_radius
    d = wheel_demand(driver_trace(cycle, b, controls, dt), b, 1)
    fuel = FuelModel(e)
    h = d.h
    m_eff = effective_mass(b)
    t0 = d.t - 0.5 * h                             # the steps' starts
    v0 = d.v - 0.5 * h * d.a                       # the trace's speed there (linear in a step)
    stopping = (cycle.speed(d.t) == 0.0) & (cycle.speed(d.t + controls.preview) == 0.0)
    cap, eta = _capacity(ds, transmission, config, controls)
    state, gear, alpha, rolling, lag, gap_we, gap_Te, lau_we, lau_Te, lau_clutch = _decide(ds, transmission, strategy, controls, float(np.median(h)),
                                      v0 / R, d.a, v0, stopping, R, lambda x: road_force(b, x),
                                      m_eff, cap, eta, t0, feedforward, fuel.motoring_torque)
    # each design's own speed, acceleration and wheel demand (Eq. 1) on its lagged trace
    v_all = d.v[:, None] - 0.5 * (lag[1:] + lag[:-1])
    a_all = d.a[:, None] - np.diff(lag, axis=0) / h[:, None]
    T_all = np.where(d.stopped[:, None], 0.0, 0.5 * R * (m_eff * a_all + road_force(b, v_all)))
    w_all = v_all / R
    n, N = len(ds), len(d)
    out = {k: np.zeros(n) for k in ("fuel", "engine", "brakes", "clutch", "gear_meshes",
                                    "hydrostat", "missed", "full", "peak_P", "peak_we",
                                    "peak_power")}
    keep = {} if not series else {k: np.zeros((N, n)) for k in ("we", "Te", "P", "rate")}
    Tm = fuel.motoring_torque
    Je = e.inertia
    idle = e.idle_speed
    idle_rate = float(fuel.rate(np.array([idle]), np.array([0.0]))[0])     # as an array's entry
    L = controls
    for a in range(0, n, max(1, int(chunk))):
        sl = slice(a, min(a + chunk, n))
        sub_ds = ds.take(np.arange(sl.start, sl.stop))
        st, g, al = state[:, sl], gear[:, sl], alpha[:, sl]
        gap = st == SHIFT                # declutched, the engine rev-matching (_decide's)
        m = st.shape[1]
        w, T = w_all[:, sl], T_all[:, sl]
        fuelled = (st == DRIVE) | (st == LAUNCH)
        # the CVT's torque cap: P_MARGIN Pmax on the line (Eq. 30), the brakes' part below -Pmax
        if transmission == "cvt":
            r, hs = sub_ds.ratios, sub_ds.hydrostat
            # the plugin caps the engine's command at the cap's ideal torque (T_wheels / ratio):
            # the wheels get it through the line's losses (its efficiency at full load, an
            # estimate, _capacity)
            T_brk = line_torque_limit(r, hs)             # one wheel at Pmax (Eq. 30)
            T_cap = L.p_margin * T_brk * eta[g, a + np.arange(m)]
            T_line = np.clip(T, -T_brk, T_cap)
        else:
            T_line = T + 0.0 * w
        capped = fuelled & (T_line < T)
        # the drive line where the clutch is closed or slipping (elsewhere the engine idles)
        rows, cols = np.nonzero(fuelled)
        r_p, hs_p = _at(sub_ds, cols)
        pts = _drive_line(b, r_p, hs_p, transmission, config, w[rows, cols], T_line[rows, cols],
                          al[rows, cols], g[rows, cols])
        we_gb, Te_gb, P = (np.zeros((N, m)) for _ in range(3))
        lost = {k: np.zeros((N, m)) for k in pts[3]}
        we_gb[rows, cols], Te_gb[rows, cols], P[rows, cols] = pts[:3]
        for k, x in pts[3].items():
            lost[k][rows, cols] = x
        # launch: the slipping clutch's engine (_decide's: its speed at the step's end, its mean
        # torque, flywheel included, and the clutch's slip power)
        launch = st == LAUNCH
        we = np.where(fuelled, np.where(launch, lau_we[:, sl], we_gb), np.where(gap, gap_we[:, sl], idle))
        Te = np.where(fuelled, Te_gb, 0.0)
        # the flywheel: J (we_k^2 - we_{k-1}^2) / 2 over the step; given back (to the drive or
        # the slipping clutch) only in the same gear, clutched on both sides; paid by fuel
        # whenever the engine must speed up
        we_prev = np.vstack((np.full((1, m), idle), we[:-1]))
        dE = 0.5 * Je * (we**2 - we_prev**2)
        same = np.vstack((np.zeros((1, m), bool), fuelled[1:] & fuelled[:-1] & (g[1:] == g[:-1])))
        dE = np.where(same, dE, np.maximum(dE, 0.0))
        Te = np.where(launch, lau_Te[:, sl],
                      np.where(fuelled, Te + dE / (we * h[:, None]), np.where(gap, gap_Te[:, sl], Te)))
        full = fuel.full_load(we)
        over = fuelled & ~launch & (Te > full)      # (slipping, the clutch passes its capacity)
        Te_eng = np.where(over, full, Te)
        # braking below the motoring torque: the engine at -Tm, the brakes the rest; the line's
        # losses scaled by the engine's share (an estimate: losses proportional in the back flow)
        below = fuelled & (Te_eng < -Tm)
        share = np.where(below, -Tm / np.where(below, Te_eng, -Tm), 1.0)
        Te_eng = np.where(below, -Tm, Te_eng)
        rate = np.full((N, m), idle_rate)
        rate[rows, cols] = fuel.rate(we[rows, cols], Te_eng[rows, cols])
        if gap.any() or launch.any():    # at the gap's or the launch's mean speed over the step
            gr, gc = np.nonzero(gap | launch)
            rate[gr, gc] = fuel.rate(0.5 * (we[gr, gc] + we_prev[gr, gc]), Te_eng[gr, gc])
        # where the wheels are braked: 2 T w < 0 not carried by the engine's drive line
        wheel_p = 2.0 * T * w
        line_p = np.where(fuelled, 2.0 * T_line * w * share, 0.0)
        brakes = np.where(wheel_p < 0, line_p - wheel_p, 0.0)
        clutch = np.where(launch, lau_clutch[:, sl], 0.0)
        hh = h[:, None]
        Pe = Te_eng * we
        out["fuel"][sl] = _cumsum_last(rate * hh)
        out["engine"][sl] = _cumsum_last(Pe * hh)
        out["brakes"][sl] = _cumsum_last(brakes * hh)
        out["clutch"][sl] = _cumsum_last(clutch * hh)
        for part in ("gear_meshes", "hydrostat"):
            out[part][sl] = _cumsum_last(np.where(fuelled, lost[part] * share, 0.0) * hh)
        unmet = ~fuelled & (T > 0.0)       # declutched where the wheels need a drive
        out["missed"][sl] = _cumsum_last((over | capped | unmet) * hh)
        out["full"][sl] = _cumsum_last(over * hh)
        out["peak_P"][sl] = np.max(np.where(fuelled, np.abs(P), 0.0), axis=0)
        out["peak_we"][sl] = np.max(we, axis=0)
        out["peak_power"][sl] = np.max(Pe, axis=0)
        if series:
            keep["we"][:, sl], keep["Te"][:, sl] = we, Te_eng
            keep["P"][:, sl], keep["rate"][:, sl] = np.where(fuelled, P, 0.0), rate
    Fv = (m_eff * a_all + road_force(b, v_all)) * v_all
    energy = {"engine": out["engine"],
              "road_load": _cumsum_last(road_force(b, v_all) * v_all * h[:, None]),
              "tractive_pos": _cumsum_last(np.maximum(Fv, 0.0) * h[:, None]),
              "brakes": out["brakes"]}
    losses = {k: out[k] if k in out else np.zeros(n) for k in LOSS_PARTS}
    if series:
        keep.update(t=np.broadcast_to(d.t[:, None], (N, n)).copy(), v=v_all, T=T_all,
                    v_start=v0[:, None] - lag[:-1],
                    gear=gear.astype(float),
                    alpha=alpha, state=state.astype(float))
    shifts = np.count_nonzero(np.diff(gear, axis=0), axis=0).astype(float)
    return TwinRun(cycle.name, transmission, strategy, config, ds.names, out["fuel"],
                   _cumsum_last(v_all * h[:, None]), float(cycle.duration), energy, losses, shifts, out["peak_P"],
                   out["peak_we"], out["peak_power"], out["missed"], out["full"],
                   e.fuel_density, time.perf_counter() - start, keep, d.t, v_all)
