"""The cycle controller's laws one by one (the ``hcvt.cycle_control`` plugin, plugin/cycle_control.c),
called alone through its exported functions (ctypes) on a model's data, each against the
formula it stands for written out here from the design's data: the post-shift slip-in's lock
condition and engine speed, the stock driver's kick-down, the driver's force (Eq. 1 + feed-forward + integral, and rebuilt
from recorded rows), the efficient band's edges, the brake blend's torque balance and the full
load; and, on a drive, the clutch energy per post-shift slip-in against the stock truck's."""

from __future__ import annotations

import ctypes
import math

import mujoco
import numpy as np
import pytest

from hcvt_mj.model.plugin import load
from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.params import ranger
from hcvt_mj.scenarios.cycle import control as cc
from hcvt_mj.scenarios.cycle.drive import run_cycle
from hcvt_mj.scenarios.cycle.compare import post_shift_slip_ins
from hcvt_mj.scenarios.cycle.optimum import followable_limits
from hcvt_mj.scenarios.cycle.model import build_cycle_model

DESIGN = ranger()
ENGINE = DESIGN.engine
FUEL = FuelModel(ENGINE)
RPM = cc.RPM
T_MOT = ENGINE.motoring_mep * ENGINE.displacement / (4.0 * math.pi)

_lib = load()
_D, _I, _P = ctypes.c_double, ctypes.c_int, ctypes.c_void_p
for name, restype, args in (
        ("hcvt_cycle_efficient_gear", _I, [_D, _I, _D, _D]),
        ("hcvt_cycle_fuel_rate", _D, [_D, _D]),
        ("hcvt_cycle_shift_cost", _D, [_D, _D, _D]),
        ("hcvt_cycle_stock_gear", _I, [_D, _I, _D, _D]),
        ("hcvt_cycle_we_target", _D, [_D, _D]),
        ("hcvt_cycle_driver_force", _D, [_D, _D, _D, _D]),
        ("hcvt_cycle_effective_mass", _D, [_I, _I, _D]),
        ("hcvt_cycle_slip_in_locks", _I, [_D, _D]),
        ("hcvt_cycle_launch_speed", _D, [_I, _I, _D, _D]),
        ("hcvt_cycle_launch_locks", _I, [_I, _I, _D, _D, _D]),
        ("hcvt_cycle_kinetic_pull", _D, [_I, _D, _D, _D, _D, _D]),
        ("hcvt_cycle_braking_slip_in", _I, [_I, _I, _D]),
        ("hcvt_cycle_full_load", _D, [_D]),
        ("hcvt_cycle_brake_blend", _I, [_D, _D, _D, _D, ctypes.POINTER(_D)])):
    f = getattr(_lib, name)
    f.restype, f.argtypes = restype, [_P, _P, _I, *args]


class Laws:
    """The plugin's laws on a model's data (``data``: an armed run's, or a fresh one)."""

    def __init__(self, transmission: str = "cvt", model=None, data=None) -> None:
        self.model = model or build_cycle_model(DESIGN, transmission)
        self.data = data or mujoco.MjData(self.model)
        self.instance = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)
        self._a = (self.model._address, self.data._address, self.instance)

    def gear(self, w, gear, we_target, power=math.inf):
        """(``power`` inf: a demand no gear carries, the shift's cost not weighed)"""
        return _lib.hcvt_cycle_efficient_gear(*self._a, w, gear, we_target, power)

    def fuel_rate(self, we, Te):
        return _lib.hcvt_cycle_fuel_rate(*self._a, we, Te)

    def shift_cost(self, we_now, we_new, power):
        return _lib.hcvt_cycle_shift_cost(*self._a, we_now, we_new, power)

    def stock_gear(self, w, gear, T_wheels, over):
        return _lib.hcvt_cycle_stock_gear(*self._a, w, gear, T_wheels, over)

    def we_target(self, power, w=10.0):
        """The target after one period at the driver's power ``power`` and wheel speed ``w``
        (rad/s; 10: any, on the engine's own line, the default, one row for every wheel speed)."""
        return _lib.hcvt_cycle_we_target(*self._a, w, power)

    def force(self, v, v_ahead, m_eff, I):
        return _lib.hcvt_cycle_driver_force(*self._a, v, v_ahead, m_eff, I)

    def effective_mass(self, locked, gear, alpha=0.0):
        return _lib.hcvt_cycle_effective_mass(*self._a, int(locked), int(gear), alpha)

    def locks(self, we, w_gearbox):
        return _lib.hcvt_cycle_slip_in_locks(*self._a, we, w_gearbox)

    def launch_speed(self, rolling, demand, w_gearbox, strategy="efficient"):
        return _lib.hcvt_cycle_launch_speed(*self._a, cc.STRATEGIES.index(strategy), int(rolling),
                                            demand, w_gearbox)

    def launch_locks(self, strategy, rolling, we, w_gearbox, we_locked):
        return _lib.hcvt_cycle_launch_locks(*self._a, cc.STRATEGIES.index(strategy), int(rolling),
                                            we, w_gearbox, we_locked)

    def kinetic_pull(self, strategy, J, we, w_gearbox, T_wheels, ratio):
        return _lib.hcvt_cycle_kinetic_pull(*self._a, cc.STRATEGIES.index(strategy), J, we,
                                            w_gearbox, T_wheels, ratio)

    def braking_slip_in(self, strategy, rolling, w_gearbox):
        return _lib.hcvt_cycle_braking_slip_in(*self._a, cc.STRATEGIES.index(strategy),
                                               int(rolling), w_gearbox)

    def full_load(self, we):
        return _lib.hcvt_cycle_full_load(*self._a, we)

    def blend(self, we, T_wheels, ratio, extra=0.0):
        out = (_D * 2)()
        assert _lib.hcvt_cycle_brake_blend(*self._a, we, T_wheels, ratio, extra, out) == 0
        return out[0], out[1]


LAWS = Laws()
STOCK_LAWS = Laws("stock")


# --- the post-shift slip-in ---------------------------------------------------------------------

@pytest.mark.parametrize("w_gearbox_rpm", [1100.0, 1800.0, 3000.0])
def test_the_slip_in_locks_just_inside_the_lock_slip_and_not_just_outside(w_gearbox_rpm):
    wg = w_gearbox_rpm * RPM
    for sign in (1.0, -1.0):
        assert LAWS.locks(wg + sign * 0.999 * cc.SLIP_LOCK, wg) == 1
        assert LAWS.locks(wg + sign * 1.001 * cc.SLIP_LOCK, wg) == 0
    # the gearbox side below the speed at which the locked powertrain declutches (neutral_margin
    # x idle): no lock, else it would lock and declutch again at once (a chatter)
    edge = cc.NEUTRAL_MARGIN * ENGINE.idle_speed
    assert LAWS.locks(0.999 * edge, 0.999 * edge) == 0 and LAWS.locks(1.001 * edge, 1.001 * edge) == 1


def test_under_braking_the_efficient_and_optimal_cvt_slip_in_after_a_shift_and_lock():
    """BrakingSlipIn: after a shift (rolling), with the driver braking, the efficient and the
    optimal CVT and the optimal stock truck slip the clutch in and lock on the closed throttle
    (the optimal strategy's overrun shifts down to keep the engine above the fuel cut), where the
    gearbox side turns at or above the neutral margin (1.15 x idle); the paper strategy and the
    stock truck's manual driver declutch, and no launch from standstill slips in under braking."""
    edge = cc.NEUTRAL_MARGIN * ENGINE.idle_speed
    for strategy in ("efficient", "optimal"):
        assert LAWS.braking_slip_in(strategy, True, 1.001 * edge) == 1
        assert LAWS.braking_slip_in(strategy, True, 0.999 * edge) == 0
        assert LAWS.braking_slip_in(strategy, False, 2000 * RPM) == 0
    assert LAWS.braking_slip_in("paper", True, 2000 * RPM) == 0
    assert STOCK_LAWS.braking_slip_in("optimal", True, 1.001 * edge) == 1
    assert STOCK_LAWS.braking_slip_in("optimal", True, 0.999 * edge) == 0
    assert STOCK_LAWS.braking_slip_in("optimal", False, 2000 * RPM) == 0
    assert STOCK_LAWS.braking_slip_in("paper", True, 2000 * RPM) == 0   # the manual driver


@pytest.mark.parametrize("demand", [10.0, 60.0, 150.0])
def test_after_a_shift_the_engine_is_held_at_the_gearbox_sides_speed(demand):
    """Rolling after a shift the engine's target is the gearbox side's speed (so the clutch locks
    as soon as the engine matches it), not the standstill launch line (1200-2000 rpm, with which
    the clutch rode for up to 20 s at 1100 rpm after an upshift)."""
    for rpm in (1000.0, 1100.0, 1500.0, 2500.0):
        wg = rpm * RPM
        assert LAWS.launch_speed(True, demand, wg) == wg
    # from standstill: the launch line, at least the speed whose full load gives the demand
    lo, hi = (x * RPM for x in cc.LAUNCH_RPM)
    line = lo + min(demand / ENGINE.max_torque, 1.0) * (hi - lo)
    w = LAWS.launch_speed(False, demand, 0.0)
    assert w >= line * (1 - 1e-12)
    assert float(FUEL.full_load(w)) >= demand * (1 - 1e-9) or w == pytest.approx(line, rel=1e-12)
    # rolling too slowly to lock (below neutral_margin x idle): as from standstill
    for slow in (0.5 * ENGINE.idle_speed, 0.999 * cc.NEUTRAL_MARGIN * ENGINE.idle_speed):
        assert LAWS.launch_speed(True, demand, slow) == LAWS.launch_speed(False, demand, slow)


@pytest.mark.parametrize("transmission", ["cvt", "stock"])
def test_the_optimal_strategy_launches_from_its_schedules_lowest_locked_speed_up(transmission):
    """From standstill the optimal strategy holds the engine at the lowest speed whose full load
    gives the clutch's demand, at least its schedule's lowest locked speed (NEUTRAL_MARGIN x (1 +
    SPEED_BAND) x idle, followable_limits), below the 1200-2000 rpm launch line the other
    strategies hold; rolling after a shift it holds the gearbox side's speed as they do."""
    laws = LAWS if transmission == "cvt" else STOCK_LAWS
    lock = followable_limits(DESIGN)[0]
    seen = set()
    for demand in np.linspace(0.0, 0.95 * ENGINE.max_torque, 20):   # demands the full load gives
        w = laws.launch_speed(False, demand, 0.0, "optimal")
        if w == pytest.approx(lock, rel=1e-12):      # (the same product in C and Python)
            assert laws.full_load(lock) >= demand
            seen.add("lock speed")
        else:
            # the full load's table inverted: it gives the demand there (linear segments, so to
            # round-off) and not 0.1 rpm lower
            assert w > lock
            assert laws.full_load(w) == pytest.approx(demand, rel=1e-9)
            assert laws.full_load(w - 0.1 * RPM) < demand
            seen.add("full load")
        line = laws.launch_speed(False, demand, 0.0, "efficient")
        assert w <= line                 # the same where the full load's speed passes the line's
        if w < line:
            seen.add("below the line")
        wg = 1500.0 * RPM
        assert laws.launch_speed(True, demand, wg, "optimal") == wg
        assert laws.launch_speed(False, demand, wg, "optimal") == max(w, wg)
    assert seen == {"lock speed", "full load", "below the line"}


@pytest.mark.parametrize("transmission", ["cvt", "stock"])
def test_the_optimal_launch_locks_at_its_schedules_lowest_locked_speed(transmission):
    """Every strategy's slip-in locks on the match above the neutral margin (SlipInLocks); the
    optimal strategy's launch from standstill only where the engine locked there (the ratio times
    the wheel speed) turns at its schedule's lowest locked speed or faster; after a shift as the
    others."""
    laws = LAWS if transmission == "cvt" else STOCK_LAWS
    lock = followable_limits(DESIGN)[0]
    wg = lock * 0.99                             # matched, above the neutral margin
    assert wg > cc.NEUTRAL_MARGIN * ENGINE.idle_speed
    for strategy in cc.STRATEGIES:
        for rolling in (False, True):
            assert laws.launch_locks(strategy, rolling, wg, wg, 1.01 * lock) == 1
            held = strategy == "optimal" and not rolling
            assert laws.launch_locks(strategy, rolling, wg, wg, 0.99 * lock) == int(not held)
            # not matched, or the gearbox side below the margin: no strategy locks
            assert laws.launch_locks(strategy, rolling, wg + 2 * cc.SLIP_LOCK, wg, 1.01 * lock) == 0
            slow = 0.99 * cc.NEUTRAL_MARGIN * ENGINE.idle_speed
            assert laws.launch_locks(strategy, rolling, slow, slow, 1.01 * lock) == 0


def test_the_optimal_stock_trucks_braking_downshift_spins_the_engine_up_on_the_cars_energy():
    """The clutch's capacity in a braking downshift's slip-in (KineticPull): the optimal stock
    truck's is the motoring torque plus J (w_gearbox - we) / SYNC_TIME, within what the driver's
    braking asks at the engine; none (0: the engine rev-matches on fuel) where the driver does not
    brake, the gearbox side does not turn faster, the braking cannot turn a closed-throttle engine
    faster, for the other strategies and for the CVT (its line opened the relief valve)."""
    J, we, wg, ratio = ENGINE.inertia, 1200.0 * RPM, 1800.0 * RPM, 12.0
    want = T_MOT + J * (wg - we) / cc.SYNC_TIME
    brake = -3.0 * want * ratio                       # the driver brakes three times that
    assert STOCK_LAWS.kinetic_pull("optimal", J, we, wg, brake, ratio) == pytest.approx(want, rel=1e-12)
    # within the driver's braking at the engine: at 0.8 x want, that much
    light = -0.8 * want * ratio
    assert STOCK_LAWS.kinetic_pull("optimal", J, we, wg, light, ratio) == pytest.approx(0.8 * want, rel=1e-12)
    # braking that cannot turn the closed-throttle engine faster, no braking, an upshift: none
    assert STOCK_LAWS.kinetic_pull("optimal", J, we, wg, -0.99 * T_MOT * ratio, ratio) == 0.0
    assert STOCK_LAWS.kinetic_pull("optimal", J, we, wg, 0.0, ratio) == 0.0
    assert STOCK_LAWS.kinetic_pull("optimal", J, wg, we, brake, ratio) == 0.0
    for strategy in ("paper", "efficient"):
        assert STOCK_LAWS.kinetic_pull(strategy, J, we, wg, brake, ratio) == 0.0
    assert LAWS.kinetic_pull("optimal", J, we, wg, brake, ratio) == 0.0


def _slip_ins(c) -> np.ndarray:
    """Clutch energy (J) of each post-shift slip-in of a drive's columns."""
    return np.array([e for _, e in post_shift_slip_ins(c)])


def test_a_post_shift_slip_in_burns_no_more_in_the_clutch_than_the_stock_trucks():
    """UDDS 0-720 s with ideal parts: the efficient CVT's clutch energy per post-shift slip-in
    at most the stock truck's. The old slip-in held the engine at the 1200-2000 rpm launch line
    and rode the clutch (UDDS 108 slip-ins, 110.7 kJ, against the stock truck's 12.6 kJ); on this
    segment, with the map's full load, it averaged 517 J a slip-in, the slip-ins at 586, 602 and
    705 s 7-9 kJ each; the stock truck's average over the whole UDDS is 142 J."""
    segment = load_cycle("udds").segment(0.0, 720.0)
    per = {}
    for transmission, strategy in (("stock", "paper"), ("cvt", "efficient")):
        e = _slip_ins(run_cycle(segment, transmission, strategy, "paper", DESIGN).columns)
        assert e.size >= 5                   # the segment has slip-ins to judge
        per[transmission] = float(np.mean(e))
    assert per["cvt"] <= per["stock"]


# --- the driver ---------------------------------------------------------------------------------

def _eq1_force(v, v_ahead, m_eff, I):
    """Eq. 1's road load at v, the feed-forward toward v_ahead over the preview, the integral."""
    veh = DESIGN.vehicle
    drag = 0.5 * veh.air_density * veh.drag_coefficient * veh.frontal_area
    rolling = veh.rolling_resistance * veh.mass * veh.gravity
    return (drag * v * abs(v) + rolling * math.tanh(v / 0.01) + m_eff * (v_ahead - v) / cc.PREVIEW
            + veh.mass * cc.DRIVER_KI * I)


@pytest.mark.parametrize("v, v_ahead, m_eff, I", [
    (0.0, 0.5, 1500.0, 0.0), (5.0, 5.5, 1600.0, 0.3), (20.0, 19.0, 1450.0, -0.8),
    (30.0, 30.0, 1400.0, 0.0), (0.02, 0.0, 1500.0, 1.5)])
def test_the_drivers_force_is_eq_1_plus_the_feed_forward_plus_the_integral(v, v_ahead, m_eff, I):
    assert LAWS.force(v, v_ahead, m_eff, I) == pytest.approx(_eq1_force(v, v_ahead, m_eff, I),
                                                             rel=1e-12, abs=1e-9)


def test_the_recorded_drivers_force_is_rebuilt_from_its_row():
    """UDDS 0-60 s, stock truck: each row's F from the row's own speeds, the schedule 0.6 s
    ahead, the effective mass of the last period's clutch and gear and the speed error's
    integral summed from the rows (frozen while the last period was at a stop)."""
    cycle = load_cycle("udds").segment(0.0, 60.0)
    model = build_cycle_model(DESIGN, "stock")
    seen = {}
    r = run_cycle(cycle, "stock", "paper", "paper", DESIGN, model=model,
                  observer=lambda t, data: seen.setdefault("data", data))
    laws = Laws(model=model, data=seen["data"])
    c = r.columns
    dt = cc.CONTROL_DT
    stop = cc.STATES.index("stop")
    prev_state = np.concatenate(([stop], c["state"][:-1]))
    I = np.cumsum(np.where(prev_state != stop, (c["v_ref"] - c["v"]) * dt, 0.0))
    v_ahead = cycle.speed(c["t"] + cc.PREVIEW)
    np.testing.assert_array_equal(c["v_ref"], cycle.speed(c["t"]))   # the rows' schedule
    prev_locked = np.concatenate(([0.0], c["locked"][:-1]))
    prev_gear = np.concatenate(([0.0], c["gear"][:-1])).astype(int)
    rebuilt = np.array([laws.force(c["v"][k], v_ahead[k],
                                   laws.effective_mass(prev_locked[k] > 0.5, prev_gear[k]), I[k])
                        for k in range(c["t"].size)])
    assert np.ptp(c["F"]) > 1000.0                    # the driver did ask for something
    # the same numbers in the same order: equal but for the integral's summation (1e-9 N)
    np.testing.assert_allclose(c["F"], rebuilt, rtol=1e-12, atol=1e-9)
    # and the effective mass is the car's, the wheels' and, locked, the flywheel's through nd Nt
    m_base = laws.effective_mass(False, 0)
    assert DESIGN.vehicle.mass < m_base < 1.1 * DESIGN.vehicle.mass
    Je = ENGINE.inertia
    for g, Nt in enumerate(DESIGN.gear_ratios):
        ratio = DESIGN.nd * Nt
        # Je here: M's diagonal at the engine (its own inertia plus the declutched parts on it)
        extra = laws.effective_mass(True, g) - m_base
        assert extra == pytest.approx(Je * ratio**2 / DESIGN.vehicle.tire_radius**2, rel=0.05)


# --- the efficient band -------------------------------------------------------------------------

def _edge():
    """(w, lo): a wheel speed and the slowest engine speed the 3rd gear gives there (alpha = -1)."""
    r, hs = DESIGN.ratios("as_built"), DESIGN.hydrostat
    k = r.K * hs.Vp / hs.Vm
    c = r.nd * DESIGN.gear_ratios[2] / r.P1
    w = 2500.0 * RPM * (1.0 + k) / c
    return w, c * w / (1.0 + k)


@pytest.mark.parametrize("inside, expect_shift", [(1.0 + 1e-6, False), (1.0 - 1e-6, True)])
def test_the_efficient_band_keeps_the_gear_just_inside_its_edge_and_shifts_just_outside(
        inside, expect_shift):
    """Past the dwell, the 3rd gear gives at least ``lo``: a target at lo / (1 + b) (times
    1 +- 1e-6) is just inside (outside) the band b = SPEED_BAND: keep (shift)."""
    laws = Laws()
    w, lo = _edge()
    for _ in range(int(round(cc.HOLD_TIME / cc.CONTROL_DT)) + 1):    # the dwell passes in the band
        assert laws.gear(w, 2, lo) == 2
    g = laws.gear(w, 2, lo / (1.0 + cc.SPEED_BAND) * inside)
    assert (g != 2) == expect_shift


def _engine_in(gear: int, w: float, we: float) -> float:
    """The engine speed gear ``gear`` gives nearest ``we`` at wheel speed ``w`` (Eq. 26, D = 1 - k
    alpha with alpha in [-1, 1])."""
    r, hs = DESIGN.ratios("as_built"), DESIGN.hydrostat
    k = r.K * hs.Vp / hs.Vm
    c = r.nd * DESIGN.gear_ratios[gear] / r.P1 * w
    return min(max(we, c / (1.0 + k)), c / (1.0 - k))


def test_slowing_down_the_efficient_gear_shifts_down_at_once_each_time_its_stroke_runs_out():
    """The target held at 1400 rpm (the overrun's) while the wheels slow at about 2 m/s^2 from
    the speed where the 3rd holds it at alpha = 0: each time the gear's stroke runs out the next
    gear down takes over at that update, twice within HOLD_TIME (a shift on in the same direction
    is not held), so the engine never leaves the speed band. The dwell that held every gear
    HOLD_TIME after a shift kept the 2nd while the engine fell below the band (and, past the
    neutral margin, declutched)."""
    laws = Laws()
    r = DESIGN.ratios("as_built")
    we = 1400.0 * RPM
    w0 = we * r.P1 / (r.nd * DESIGN.gear_ratios[2])
    b = 1.0 + cc.SPEED_BAND
    gear, shifts = 2, []
    for i, w in enumerate(np.linspace(w0, 0.4 * w0, 300)):      # 3 s at the control period
        new = laws.gear(float(w), gear, we)
        if new != gear:
            shifts.append((i, new))
        gear = new
        # (1e-12: Eq. 26's round-off at the edge)
        assert we / b <= _engine_in(gear, float(w), we) * (1 + 1e-12), (i, gear)
    assert [g for _, g in shifts] == [1, 0]
    assert (shifts[1][0] - shifts[0][0]) * cc.CONTROL_DT < cc.HOLD_TIME


def test_after_a_launch_the_efficient_gear_leaves_a_1st_far_above_its_target_at_once():
    """A launch's lock in 1st at a wheel speed where 1st's least engine speed (alpha = -1) is
    2834 rpm and the line asks for 2000 rpm (UDDS 408 s, the paper config): the first look shifts
    into the gear whose alpha holds 2000 rpm nearest its middle. The earlier dwell held 1st for
    HOLD_TIME whatever the target."""
    laws = Laws()
    r, hs = DESIGN.ratios("as_built"), DESIGN.hydrostat
    k = r.K * hs.Vp / hs.Vm
    w = 2834.0 * RPM * (1.0 + k) * r.P1 / (r.nd * DESIGN.gear_ratios[0])
    target = 2000.0 * RPM
    assert _engine_in(0, w, target) == pytest.approx(2834.0 * RPM, rel=1e-12)
    alphas = [abs((1.0 - r.nd * Nt * w / (r.P1 * target)) / k) for Nt in DESIGN.gear_ratios]
    best = min((a, g) for g, a in enumerate(alphas) if a <= 1.0)[1]
    assert best > 0 and laws.gear(w, 0, target) == best


# --- the efficient target where the driver asks for no power -------------------------------------

def test_with_no_power_asked_the_efficient_target_climbs_at_its_rate_to_the_overrun_speed():
    """From a fresh state (target 0) at power 0 the target rises OOL_RATE x CONTROL_DT per period
    and stops at the fuel cut's speed + OVERRUN_MARGIN_RPM, above the fuel cut; a power asked
    for then takes it back to the operating line's speed for that (filtered) power."""
    laws = Laws()
    step = cc.OOL_RATE * cc.CONTROL_DT
    w_o = cc.overrun_speed(ENGINE)
    assert w_o > ENGINE.fuel_cut_speed
    n = int(math.ceil(w_o / step))
    for k in range(1, n):
        assert laws.we_target(0.0) == pytest.approx(k * step, rel=1e-12)   # the sum's round-off
    assert laws.we_target(0.0) == w_o
    for _ in range(3000):                                       # 30 s at 10 kW: the filter settles
        target = laws.we_target(10e3)
    ool = cc.operating_line(ENGINE)
    assert target == ool[int(round(10e3 / cc.OOL_POWER_STEP)) - 1] != w_o


# --- the stock driver's kick-down ---------------------------------------------------------------

def _stock_laws() -> Laws:
    """The stock truck's laws, its upshift wheel speeds in the userdata (as the loop writes them)."""
    laws = Laws("stock")
    for g, x in enumerate(cc.stock_upshifts(DESIGN)):
        laws.data.userdata[cc.UPSHIFT + g] = x
    return laws


def _top_gear_point():
    """A wheel speed in the schedule's 5th (80 km/h) and the wheel torque (both wheels) at which
    the engine needs exactly 5th's full load there: T = nd Nt5 T_full(nd Nt5 w)."""
    w = 80.0 / 3.6 / DESIGN.vehicle.tire_radius
    assert w > cc.stock_upshifts(DESIGN)[-1] + cc.DOWNSHIFT_BAND_MPH * cc.MPH / DESIGN.vehicle.tire_radius
    r5 = DESIGN.nd * DESIGN.gear_ratios[4]
    return w, r5 * float(FUEL.full_load(r5 * w))


@pytest.mark.parametrize("factor, over, expect", [
    (1.0 - 1e-6, 10.0, 4),                     # within the full load: no kick-down however long
    (1.0 + 1e-6, cc.KICKDOWN_DELAY, 3),        # beyond it for the delay: one gear down
    (1.0 + 1e-6, cc.KICKDOWN_DELAY - 0.01, 4)])   # not yet for the delay
def test_the_kick_down_takes_one_gear_down_past_the_full_load_and_the_delay(factor, over, expect):
    laws = _stock_laws()
    w, T_full = _top_gear_point()
    assert laws.stock_gear(w, 4, factor * T_full, over) == expect


@pytest.mark.parametrize("factor, expect", [(1.0 + 1e-6, 3), (1.0 - 1e-6, 4)])
def test_after_a_kick_down_the_upshift_waits_for_the_release_share_of_the_full_load(factor, expect):
    """Kicked down into 4th at a speed whose schedule gear is 5th: the upshift waits while the
    demand is above KICKDOWN_RELEASE of 5th's full load (x 1 +- 1e-6: just above, just below)."""
    laws = _stock_laws()
    w, T_full = _top_gear_point()
    assert laws.stock_gear(w, 3, factor * cc.KICKDOWN_RELEASE * T_full, 0.0) == expect


def test_no_kick_down_that_would_pass_the_rated_speed():
    """In 2nd at 70 km/h 1st would turn the engine above its rated-power speed: no kick-down,
    however much the demand."""
    laws = _stock_laws()
    w = 70.0 / 3.6 / DESIGN.vehicle.tire_radius
    assert DESIGN.nd * DESIGN.gear_ratios[0] * w > ENGINE.max_power_speed
    assert laws.stock_gear(w, 1, 1e5, 10.0) == 1


def test_a_held_upshift_never_keeps_the_engine_past_its_rated_speed():
    """Kicked down into 1st at 70 km/h (1st past the rated-power speed there) with a demand no
    gear can give: the upshift is not held in 1st; the gear it takes turns the engine below the
    rated speed (on US06 the held 1st reached 7885 rpm)."""
    laws = _stock_laws()
    w = 70.0 / 3.6 / DESIGN.vehicle.tire_radius
    assert DESIGN.nd * DESIGN.gear_ratios[0] * w > ENGINE.max_power_speed
    g = laws.stock_gear(w, 0, 1e5, 0.0)
    assert g >= 1 and DESIGN.nd * DESIGN.gear_ratios[g] * w < ENGINE.max_power_speed


# --- brake blending -----------------------------------------------------------------------------

@pytest.mark.parametrize("we_rpm, ratio", [(1500.0, 4.0), (2500.0, 12.7), (3500.0, 6.5)])
def test_the_brake_blend_gives_exactly_the_wheel_torque_asked_for(we_rpm, ratio):
    """Te ratio - brake = T_wheels whenever the wheels ask to slow: the closed throttle first
    (down to -T_motoring), the brakes for the rest; none while the wheels pull."""
    we = we_rpm * RPM
    for T_wheels in (-5.0, -50.0, -200.0, -1500.0, -4000.0):
        for extra in (0.0, 3.0, -2.0):
            Te, brake = LAWS.blend(we, T_wheels, ratio, extra)
            assert -T_MOT * (1 + 1e-12) <= Te <= float(FUEL.full_load(we))
            assert brake >= 0.0
            want = max(T_wheels / ratio + extra, -T_MOT)
            assert Te == pytest.approx(want, rel=1e-12, abs=1e-12)
            if brake > 0.0:
                assert Te * ratio - brake == pytest.approx(T_wheels, rel=1e-12, abs=1e-9)
            else:                            # the engine alone brakes at least as asked
                assert Te * ratio <= T_wheels + 1e-9
        # a heavy stop: the engine at its motoring torque, the brakes the rest
        Te, brake = LAWS.blend(we, -4000.0, ratio)
        assert Te == pytest.approx(-T_MOT, rel=1e-12) and brake == pytest.approx(
            4000.0 - T_MOT * ratio, rel=1e-12)
    Te, brake = LAWS.blend(we, 300.0, ratio)
    assert brake == 0.0 and Te == pytest.approx(min(300.0 / ratio, float(FUEL.full_load(we))))


# --- the full load ------------------------------------------------------------------------------

@pytest.mark.parametrize("transmission", ["stock", "cvt"])
def test_the_controllers_full_load_is_the_fuel_models(transmission):
    laws = Laws(transmission)
    for rpm in np.linspace(500.0, 5500.0, 101):
        assert laws.full_load(rpm * RPM) == pytest.approx(float(FUEL.full_load(rpm * RPM)),
                                                          rel=1e-12)
    assert laws.full_load(1211.0 * RPM) == pytest.approx(57.2, abs=0.1)   # the map's, not 183 N m


def test_the_efficient_filter_takes_a_rising_power_at_once_and_a_falling_one_over_power_time():
    """From the overrun speed, one update at 10 kW moves the target a full rate step toward the
    line's speed for 10 kW (the rise taken at once: low-passed, the filter would ask for the
    line's speed at 100 W, the floor); then 4 kW asked: the filter falls by (10 - 4) kW x
    CONTROL_DT / POWER_TIME per update, so the target heads for the line's speed at 9.94 kW."""
    laws = Laws()
    step = cc.OOL_RATE * cc.CONTROL_DT
    w_o = cc.overrun_speed(ENGINE)
    while laws.we_target(0.0) != w_o:
        pass
    ool = cc.operating_line(ENGINE)

    def line(p):                      # the table's speed at power p (its bisect_left)
        return ool[min(int(math.ceil(p / cc.OOL_POWER_STEP)) - 1, len(ool) - 1)]

    want = line(10e3)
    assert abs(want - w_o) > step
    t1 = laws.we_target(10e3)
    # (relative 1e-12: one sum's round-off in the plugin's arithmetic)
    assert t1 == pytest.approx(w_o + math.copysign(step, want - w_o), rel=1e-12)
    p = 10e3 + (4e3 - 10e3) * cc.CONTROL_DT / cc.POWER_TIME
    want = line(p)
    t2 = laws.we_target(4e3)
    assert t2 == pytest.approx(t1 + max(-step, min(step, want - t1)), rel=1e-12)
