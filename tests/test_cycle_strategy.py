"""The efficient CVT strategy's gear choice (the ``hcvt.cycle_control`` plugin's, plugin/cycle_control.c):
its hysteresis band and least dwell, on the strategy alone, the target speed scripted (the
plugin's exported ``hcvt_cycle_efficient_gear``, called through ctypes on a model's data)."""

from __future__ import annotations

import ctypes
import math

import mujoco
import numpy as np
import pytest

from hcvt_mj.model.plugin import load
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.params import ranger
from hcvt_mj.scenarios.cycle import control as cc
from hcvt_mj.scenarios.cycle.model import build_cycle_model

DESIGN = ranger()
FUEL = FuelModel(DESIGN.engine)
DT = cc.CONTROL_DT
EDGE_GEAR = 2                     # the 3rd gear (Nt = 1.5)
RATIOS = DESIGN.ratios("as_built")
K = RATIOS.K * DESIGN.hydrostat.Vp / DESIGN.hydrostat.Vm    # D = 1 - K alpha (Eq. 26)

_gear = load().hcvt_cycle_efficient_gear
_gear.restype = ctypes.c_int
_gear.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_int,
                  ctypes.c_double, ctypes.c_double]
# a driver's power no gear carries (above the line's cap): the gear choice without the shift's
# cost weighed (the band, the middle gear and the hold alone, as the tests of those rules want)
UNCARRIED = math.inf


class Strategy:
    """The plugin's efficient gear choice on a fresh model and data (no shift yet, so no shift
    back to hold), the target speed and the driver's power given at each update."""

    def __init__(self) -> None:
        self.model = build_cycle_model(DESIGN, "cvt")
        self.data = mujoco.MjData(self.model)
        self.instance = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)

    def gear(self, w: float, gear: int, we_target: float, power: float = UNCARRIED) -> int:
        g = _gear(self.model._address, self.data._address, self.instance, w, gear, we_target, power)
        assert g >= 0
        return g


def alpha_for(w: float, Nt: float, we: float) -> float:
    """alpha that turns the engine at ``we`` at wheel speed ``w`` in gear ``Nt`` (Eq. 26)."""
    return (1.0 - RATIOS.nd * Nt * w / (RATIOS.P1 * we)) / K


def _drive(targets, w: float, gear: int) -> list[int]:
    s = Strategy()
    gears = []
    for we in targets:
        gear = s.gear(w, gear, float(we))
        gears.append(gear)
    return gears


def _edge() -> tuple[float, float]:
    """(w, we): a wheel speed that puts 2500 rpm at the low edge of the 3rd gear (alpha = -1)."""
    we = 2500.0 * cc.RPM
    c = RATIOS.nd * DESIGN.gear_ratios[EDGE_GEAR] / RATIOS.P1
    return we * (1.0 + K) / c, we


def _dither(we: float, depth: float, period: float, seconds: float) -> np.ndarray:
    t = np.arange(int(round(seconds / DT))) * DT
    return we * (1.0 + depth * np.sign(np.sin(2 * np.pi * t / period)))


def test_a_target_dithering_on_a_gear_edge_within_the_band_makes_no_shift():
    # the target on the 3rd gear's low edge, 3 % either way every 0.5 s for 60 s: below the edge
    # the 3rd gives the edge speed, 3 % above the target, inside the 5 % band: N = 0 shifts
    w, we = _edge()
    assert alpha_for(w, DESIGN.gear_ratios[EDGE_GEAR], we) == pytest.approx(-1.0)
    gears = _drive(_dither(we, 0.03, 1.0, 60.0), w, EDGE_GEAR)
    assert set(gears) == {EDGE_GEAR}


def test_without_the_band_the_same_dither_shifts_once_into_the_middle_gear(monkeypatch):
    # the test above can fail: with no band the first dip below the edge (after the dwell) shifts
    # into the gear whose alpha holds the target nearest its middle, which holds the whole dither
    # (+-3 % against its reach of 1.33 up and 1.25 down): N = 1 shift, then none
    monkeypatch.setattr(cc, "SPEED_BAND", 0.0)     # the config of the model built next
    w, we = _edge()
    gears = _drive(_dither(we, 0.03, 8.0, 60.0), w, EDGE_GEAR)
    assert int(np.count_nonzero(np.diff(gears))) == 1
    new = DESIGN.gear_ratios[gears[-1]]
    for target in (0.97 * we, 1.03 * we):
        assert abs(alpha_for(w, new, target)) < 1.0


def test_a_target_that_leaves_the_band_shifts_at_once_into_the_middle_gear():
    # the target 10 % below the edge (outside the band) from the start: one shift, at the first
    # update (no shift before it to hunt against), into the gear of least |alpha|, and no other
    w, we = _edge()
    gears = _drive(np.full(6000, 0.9 * we), w, EDGE_GEAR)
    alphas = [abs(alpha_for(w, r, 0.9 * we)) for r in DESIGN.gear_ratios]
    best = min((a, g) for g, a in enumerate(alphas) if a <= 1.0)[1]
    assert best != EDGE_GEAR and set(gears) == {best}


def _unit_wheel_speed(u: float) -> float:
    """The wheel speed at which gear Nt at alpha = 0 turns the engine at Nt u (Eq. 26, D = 1)."""
    return u * RATIOS.P1 / RATIOS.nd


def test_no_shift_back_comes_within_the_dwell():
    # a random target every update for 200 s between 1.55 u and 2.25 u (u = 1200 rpm): the 3rd
    # gives 1.2-2.0 u, the 2nd 1.76-2.93 u (Eq. 26, D = 1 -+ k), so the target keeps crossing from
    # one gear's reach to the other's: every shift reverses the one before it, and each comes at
    # least HOLD_TIME after it (no A B A)
    u = 1200.0 * cc.RPM
    top_3rd, low_2nd = 1.5 / (1.0 - K), 2.2 / (1.0 + K)            # x u, Eq. 26 at alpha = +-1
    assert 1.55 < low_2nd / (1.0 + cc.SPEED_BAND) and top_3rd * (1.0 + cc.SPEED_BAND) < 2.25
    rng = np.random.default_rng(1)
    gears = np.array(_drive(rng.uniform(1.55, 2.25, 20000) * u, _unit_wheel_speed(u), EDGE_GEAR))
    assert set(gears) == {EDGE_GEAR - 1, EDGE_GEAR}
    at = np.flatnonzero(np.diff(gears))
    assert at.size >= 10                             # the target does move the gear, back and forth
    assert np.all(np.diff(at) * DT >= cc.HOLD_TIME - DT)


def test_a_shift_back_waits_for_the_dwell_however_far_off_and_a_shift_on_goes_at_once():
    # into the 2nd (target 2.2 u: the 3rd reaches 2.0 u) at once (no shift before it), then a
    # target of 1.4 u: the 2nd's least speed, 1.76 u, is 26 % above it, yet the shift back to the
    # 3rd waits until HOLD_TIME after the first; a target of 3.5 u instead (beyond the 2nd's 2.93
    # u) is a shift on, down into the 1st, at once
    u = 1200.0 * cc.RPM
    w = _unit_wheel_speed(u)
    for second, to, wait in ((1.4, EDGE_GEAR, cc.HOLD_TIME), (3.5, EDGE_GEAR - 2, 0.0)):
        s = Strategy()
        assert s.gear(w, EDGE_GEAR, 2.2 * u) == EDGE_GEAR - 1
        assert abs(alpha_for(w, DESIGN.gear_ratios[to], second * u)) < 1.0
        gear, n = EDGE_GEAR - 1, 0
        while gear == EDGE_GEAR - 1 and n < 600:
            gear, n = s.gear(w, gear, second * u), n + 1
        assert gear == to
        assert n * DT == pytest.approx(max(wait, DT), abs=1.5 * DT)


def test_the_hook_refuses_the_stock_truck_and_a_gear_out_of_range():
    s = Strategy()
    assert _gear(s.model._address, s.data._address, s.instance, 10.0, len(DESIGN.gear_ratios),
                 200.0, 0.0) == -1
    stock = build_cycle_model(DESIGN, "stock")
    data = mujoco.MjData(stock)
    i = mujoco.mj_name2id(stock, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)
    assert _gear(stock._address, data._address, i, 10.0, 0, 200.0, 0.0) == -1


@pytest.mark.parametrize("kw", [4.0, 6.0, 10.0, 15.0])
def test_within_the_band_the_map_s_fuel_at_the_same_power_rises_little(kw):
    # the band's price (hcvt_mj.scenarios.cycle.control): 5 % off the optimal line's speed, the fuel
    # rate of the same power at most 2.2 % higher from 4 to 15 kW (measured 2.17 % at 6 kW, the
    # largest, on the map's own full load and the indicated bound of hcvt_mj.paper.fuel)
    e = DESIGN.engine
    P = kw * 1e3
    w0 = max(cc.W_FLOOR, FUEL.lowest_bsfc_point(P, cc.W_FLOOR, e.max_power_speed)[0])
    r0 = float(FUEL.rate(w0, P / w0))
    for x in (1.0 / (1.0 + cc.SPEED_BAND), 1.0 + cc.SPEED_BAND):
        w = w0 * x
        assert float(FUEL.rate(w, P / w)) <= 1.022 * r0


# --- the cost of a shift (ShiftPays, ShiftCost, FuelRate) ------------------------------------------

_rate = load().hcvt_cycle_fuel_rate
_cost = load().hcvt_cycle_shift_cost
for _f, _n in ((_rate, 2), (_cost, 3)):
    _f.restype = ctypes.c_double
    _f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int] + [ctypes.c_double] * _n


class Costs(Strategy):
    """The plugin's fuel rate and shift cost, the gear choice's, on a fresh model and data."""

    def rate(self, we: float, Te: float) -> float:
        return _rate(self.model._address, self.data._address, self.instance, we, Te)

    def cost(self, we_now: float, we_new: float, power: float) -> float:
        return _cost(self.model._address, self.data._address, self.instance, we_now, we_new, power)

    def saved(self, we_now: float, we_new: float, power: float) -> float:
        """kg: the shift's saving over SHIFT_HORIZON at the same power (P > 0)."""
        return cc.SHIFT_HORIZON * (self.rate(we_now, power / we_now) - self.rate(we_new, power / we_new))


def _at_edge(gear: int, we_now: float, low: bool) -> float:
    """The wheel speed at which ``gear``'s lowest (``low``) or highest engine speed is ``we_now``."""
    return we_now * ((1.0 + K) if low else (1.0 - K)) * RATIOS.P1 / (RATIOS.nd * DESIGN.gear_ratios[gear])


def _middle_gear(w: float, we: float) -> int:
    return min((abs(alpha_for(w, r, we)), g) for g, r in enumerate(DESIGN.gear_ratios)
               if abs(alpha_for(w, r, we)) <= 1.0)[1]


def test_the_gear_choice_s_fuel_rate_is_the_fuel_model_s_sampled():
    # at the grid's own points the model's rate (the config's repr reads back exactly; 1e-12:
    # the bilinear weights' round-off at a node); between them, below the full load from 1.15 x
    # idle to the rated speed, within 2.5 % (the grid's largest error, 2.4 %, is at the map's
    # lowest torque column, where the model's light-load line meets the map's bilinear: a kink
    # inside a cell; 99 % of the points within 0.8 %)
    c = Costs()
    ws, Ts, _ = cc.fuel_grid(DESIGN.engine)
    for i in range(0, len(ws), 9):
        for j in range(0, len(Ts), 7):
            assert c.rate(ws[i], Ts[j]) == pytest.approx(float(FUEL.rate(ws[i], Ts[j])), rel=1e-12,
                                                         abs=1e-15)
    rng = np.random.default_rng(5)
    e = DESIGN.engine
    for _ in range(2000):
        w = rng.uniform(cc.NEUTRAL_MARGIN * e.idle_speed, e.max_power_speed)
        T = rng.uniform(2.0, float(FUEL.full_load(w)))
        assert c.rate(w, T) == pytest.approx(float(FUEL.rate(w, T)), rel=0.025)
    # the closed throttle: no fuel above the fuel cut, the idle's fuel per radian below it
    # (1e-12: round-off; the cell across the cut speed itself is left out)
    T_mot = FUEL.motoring_torque
    assert c.rate(e.fuel_cut_speed + 60.0 * cc.RPM, -T_mot) == pytest.approx(0.0, abs=1e-15)
    w = e.fuel_cut_speed - 60.0 * cc.RPM
    assert c.rate(w, -T_mot) == pytest.approx(FUEL.idle_fuel_per_rad * w, rel=1e-12)


def test_a_shift_s_cost_is_its_flywheel_s_rev_match_and_gap_and_at_most_the_full_slip_more():
    # the cost's parts by physics, not by its own formula: at least the flywheel's energy change
    # J |we_new^2 - we_now^2| / 2 at the marginal fuel per joule plus the declutched gap's
    # SHIFT_SLIP_IN s at the model's no-load rate (2.5 %: the grid's error, as above); at most
    # that plus a clutch that slips the whole speed difference d off the flywheel (J d^2 / 2)
    # while the demand's torque T rises through it at SLIP_IN_RATE (T d (T / rate) / 2)
    c = Costs()
    e, f = DESIGN.engine, cc.fuel_per_joule(DESIGN.engine)
    J = e.inertia
    for we_now, we_new in ((2400.0, 1500.0), (1500.0, 2400.0), (1800.0, 1700.0)):
        we_now, we_new = we_now * cc.RPM, we_new * cc.RPM
        for P in (0.0, 5e3, 20e3):
            d, T = abs(we_new - we_now), P / we_new
            base = 0.5 * J * abs(we_new ** 2 - we_now ** 2) * f
            gap = float(FUEL.rate(we_now, 0.0)) * cc.SHIFT_SLIP_IN
            most = (0.5 * J * d * d + 0.5 * T * d * T / cc.SLIP_IN_RATE) * f
            cost = c.cost(we_now, we_new, P)
            assert base + 0.975 * gap <= cost <= base + 1.025 * gap + most
    # a higher power costs more slip-in work
    assert c.cost(2400 * cc.RPM, 1500 * cc.RPM, 20e3) > c.cost(2400 * cc.RPM, 1500 * cc.RPM, 5e3)


def _no_pay_case(c: Costs):
    """(w, we_target, we_now, power): the 3rd's lowest speed 8 % above a 1800 rpm target (out of
    the band: an upshift is due) at a power where the shift saves fuel over the horizon, but less
    than it costs (the flat map's valley: the present gear's higher speed burns nearly as little)."""
    target = 1800.0 * cc.RPM
    we_now = 1.08 * target
    w = _at_edge(EDGE_GEAR, we_now, low=True)
    assert we_now > (1.0 + cc.SPEED_BAND) * target
    assert abs(alpha_for(w, DESIGN.gear_ratios[_middle_gear(w, target)], target)) < 1.0
    for P in np.arange(2e3, 15e3, 50.0):
        saved = c.saved(we_now, target, P)
        if 0.0 < saved < c.cost(we_now, target, P) and P / we_now < FUEL.full_load(we_now):
            return w, target, we_now, float(P)
    raise AssertionError("no power where the shift saves less than it costs")


def test_a_shift_out_of_the_band_that_does_not_pay_for_itself_is_not_taken():
    # a positive saving below the cost: the gear is kept, update after update (the saving and
    # the cost do not change while the target and the wheels stand still); the same look with a
    # power the gear cannot carry shifts at once, into the middle gear
    c = Costs()
    w, target, we_now, P = _no_pay_case(c)
    s = Strategy()
    assert [s.gear(w, EDGE_GEAR, target, P) for _ in range(500)] == [EDGE_GEAR] * 500
    assert Strategy().gear(w, EDGE_GEAR, target) == _middle_gear(w, target)


def test_a_shift_out_of_the_band_that_pays_for_itself_is_taken_and_not_with_a_shorter_horizon(
        monkeypatch):
    # the same gear and target at a light load: the saving (the present gear's higher speed's
    # friction) is more than the cost, and the shift goes at once into the middle gear. With the
    # horizon cut to where that saving falls below the same cost the gear stays: the choice
    # weighs the two
    c = Costs()
    w, target, we_now, _ = _no_pay_case(c)
    P = 3e3
    saved, cost = c.saved(we_now, target, P), c.cost(we_now, target, P)
    assert saved > cost > 0.0
    assert Strategy().gear(w, EDGE_GEAR, target, P) == _middle_gear(w, target)
    monkeypatch.setattr(cc, "SHIFT_HORIZON", 0.5 * cc.SHIFT_HORIZON * cost / saved)
    short = Costs()
    assert short.saved(we_now, target, P) < short.cost(we_now, target, P)
    assert Strategy().gear(w, EDGE_GEAR, target, P) == EDGE_GEAR


def test_a_gear_that_cannot_carry_the_demand_shifts_whatever_the_shift_costs():
    # the 3rd's highest speed 8 % below a 2000 rpm target (a downshift is due) at two powers
    # where the shift saves less than it costs (the lower gear's higher speed burns more): the
    # one the 3rd's full load carries keeps the gear; the one above its full load there shifts
    # at once, into the middle gear
    c = Costs()
    target = 2000.0 * cc.RPM
    we_now = target / 1.08
    w = _at_edge(EDGE_GEAR, we_now, low=False)
    full = float(FUEL.full_load(we_now)) * we_now          # W: the 3rd's most at we_now
    carried, uncarried = 0.8 * full, 1.15 * full
    for P in (carried, uncarried):
        assert c.saved(we_now, target, P) < c.cost(we_now, target, P), P
    assert Strategy().gear(w, EDGE_GEAR, target, carried) == EDGE_GEAR
    assert Strategy().gear(w, EDGE_GEAR, target, uncarried) == _middle_gear(w, target)


def test_an_engine_past_its_rated_speed_shifts_whatever_the_shift_costs():
    # coasting (no power asked, the target the overrun speed): in the 1st past the rated speed
    # and in the 2nd at 3000 rpm the closed throttle burns nothing either way (both above the
    # fuel cut), so a shift saves nothing and costs its gap and rev-match: the 2nd keeps its
    # gear, the 1st past the rated speed shifts
    e = DESIGN.engine
    c = Costs()
    target = cc.overrun_speed(e)
    for gear, we_now, kept in ((1, 3000.0 * cc.RPM, True), (0, 1.05 * e.max_power_speed, False)):
        w = _at_edge(gear, we_now, low=True)
        new = _middle_gear(w, target)
        assert c.rate(we_now, -FUEL.motoring_torque) == 0.0 and c.rate(target, -FUEL.motoring_torque) == 0.0
        assert c.cost(we_now, target, 0.0) > 0.0
        assert Strategy().gear(w, gear, target, 0.0) == (gear if kept else new)
