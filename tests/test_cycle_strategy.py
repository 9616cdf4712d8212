"""The efficient CVT strategy's gear choice (the ``hcvt.cycle_control`` plugin's, plugin/cycle_control.c):
its hysteresis band and least dwell, on the strategy alone, the target speed scripted (the
plugin's exported ``hcvt_cycle_efficient_gear``, called through ctypes on a model's data)."""

from __future__ import annotations

import ctypes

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
                  ctypes.c_double]


class Strategy:
    """The plugin's efficient gear choice on a fresh model and data (no shift yet, so no shift
    back to hold), the target speed given at each update."""

    def __init__(self) -> None:
        self.model = build_cycle_model(DESIGN, "cvt")
        self.data = mujoco.MjData(self.model)
        self.instance = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)

    def gear(self, w: float, gear: int, we_target: float) -> int:
        g = _gear(self.model._address, self.data._address, self.instance, w, gear, we_target)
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
                 200.0) == -1
    stock = build_cycle_model(DESIGN, "stock")
    data = mujoco.MjData(stock)
    i = mujoco.mj_name2id(stock, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)
    assert _gear(stock._address, data._address, i, 10.0, 0, 200.0) == -1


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
