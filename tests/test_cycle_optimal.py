"""The ``optimal`` strategy: the fuel bound's schedule as feed-forward in the forward car.

The plugin's law alone through its exported function (``hcvt_cycle_optimal_command``, ctypes, on
a model's data): a target just reached, a gear change asked, no gear asked; the feed-forward made
of a bound (:mod:`hcvt_mj.bound.feedforward`); and a 200-s slice of UDDS driven with it
against its bound."""

from __future__ import annotations

import ctypes
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from hcvt_mj.model.plugin import load
from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.params import ranger
from hcvt_mj.bound.optimum import MODES
from hcvt_mj.bound.feedforward import NONE, of_bound, without_blips
from hcvt_mj.scenarios.cycle import control as cc
from hcvt_mj.scenarios.cycle.drive import assess, run_cycle
from hcvt_mj.scenarios.cycle.optimum import optimal_feedforward
from hcvt_mj.scenarios.cycle.model import build_cycle_model, driven_design

DESIGN = ranger()
RPM = cc.RPM
_lib = load()
_f = _lib.hcvt_cycle_optimal_command
_f.restype = ctypes.c_int
_f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_int,
               ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_double)]


class Law:
    """The optimal strategy's law on a fresh model's data."""

    def __init__(self, transmission: str) -> None:
        self.model = build_cycle_model(DESIGN, transmission)
        self.data = mujoco.MjData(self.model)
        inst = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)
        self._a = (self.model._address, self.data._address, inst)

    def __call__(self, w, gear, gear_ff, we_ff):
        alpha = ctypes.c_double(np.nan)
        g = _f(*self._a, w, gear, gear_ff, we_ff, ctypes.byref(alpha))
        return g, alpha.value


CVT, STOCK = Law("cvt"), Law("stock")
R = DESIGN.ratios("as_built")
k = R.K * DESIGN.hydrostat.Vp / DESIGN.hydrostat.Vm


def ratio(alpha, gear):
    """we / w in gear index ``gear`` at stroke ``alpha`` (Eq. 26 with D = 1 - k alpha)."""
    return R.nd * DESIGN.gear_ratios[gear] / (R.P1 * (1.0 - k * alpha))


@pytest.mark.parametrize("alpha0", [-0.8, 0.0, 0.55])
def test_a_target_just_reached_keeps_the_gear_and_the_stroke_that_holds_it(alpha0):
    """The engine already at the schedule's speed: the same gear, the stroke whose Eq. 26 ratio
    gives that speed at this wheel speed (to rounding: 1e-12)."""
    w, gear = 30.0, 2
    g, alpha = CVT(w, gear, gear, ratio(alpha0, gear) * w)
    assert g == gear
    assert alpha == pytest.approx(alpha0, abs=1e-12)


def test_a_gear_change_asked_is_taken_where_the_present_gear_cannot_hold_the_speed():
    w, gear = 30.0, 2
    # the schedule's speed beyond the present gear's stroke range (alpha > 1), reachable in 2nd
    # (index 1) at alpha 0.3: the shift is taken, the new gear's stroke holds the speed
    we_ff = ratio(0.3, 1) * w
    assert ratio(1.0, gear) * w < we_ff
    g, alpha = CVT(w, gear, 1, we_ff)
    assert g == 1
    assert ratio(alpha, 1) * w == pytest.approx(we_ff, rel=1e-12)
    # within the present gear's range the CVT keeps its gear (a shift declutches; the stroke does it)
    we_in = ratio(0.9, gear) * w
    g, alpha = CVT(w, gear, 1, we_in)
    assert g == gear and alpha == pytest.approx(0.9, abs=1e-12)
    # the stock truck takes the schedule's gear, it has no stroke (0); but not one that puts its
    # engine below the neutral margin (it would declutch there): the highest gear at or below it
    # that does not, an upshift with the manual driver's downshift band on the wheel speed
    lo = cc.NEUTRAL_MARGIN * DESIGN.engine.idle_speed
    band = cc.DOWNSHIFT_BAND_MPH * cc.MPH / DESIGN.vehicle.tire_radius
    top = len(DESIGN.gear_ratios) - 1
    w5 = lo / (DESIGN.nd * DESIGN.gear_ratios[top])          # 5th at the margin exactly
    for ask in (0, 3, 4):
        assert STOCK(60.0, 2, ask, 2000 * RPM) == (ask, 0.0)
    assert STOCK(1.01 * w5, top, top, 0.0)[0] == top          # in 5th already: kept
    assert STOCK(0.99 * w5, top, top, 0.0)[0] == top - 1      # below: 4th
    assert STOCK(w5 + 0.99 * band, top - 1, top, 0.0)[0] == top - 1   # up into 5th: the band
    assert STOCK(w5 + 1.01 * band, top - 1, top, 0.0)[0] == top


def test_no_gear_asked_keeps_the_present_one_and_rest_takes_full_stroke():
    for bad in (NONE, -3.0, float(len(DESIGN.gear_ratios)), np.nan):
        assert CVT(30.0, 3, bad, ratio(0.2, 3) * 30.0)[0] == 3
        assert STOCK(30.0, 3, bad, 2000 * RPM)[0] == 3
    # at rest no stroke gives a finite engine speed: the full stroke, as the other strategies
    assert CVT(0.0, 0, 0, 1500 * RPM) == (0, 1.0)
    # a target beyond the range in every gear: the stroke at its end
    assert CVT(30.0, 0, 0, 1e5)[1] == 1.0
    assert CVT(30.0, 4, 4, 1.0)[1] == -1.0


_o = _lib.hcvt_cycle_optimal_overrun
_o.restype = ctypes.c_int
_o.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_int,
               ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_double),
               ctypes.POINTER(ctypes.c_int)]


class Period:
    """The optimal strategy's period (``hcvt_cycle_optimal_overrun``) on a fresh model's data of
    the ``transmission``'s car, its state carried from call to call as the plugin carries it:
    (gear, target, overrun)."""

    def __init__(self, transmission: str = "cvt") -> None:
        self.law = Law(transmission)

    def __call__(self, w, gear, gear_ff, we_ff, power):
        target, over = ctypes.c_double(np.nan), ctypes.c_int(-1)
        g = _o(*self.law._a, w, gear, gear_ff, we_ff, power, ctypes.byref(target), ctypes.byref(over))
        return g, target.value, bool(over.value)


W_OVERRUN = cc.overrun_speed(DESIGN.engine)


def test_the_optimal_cvt_overruns_where_no_power_and_no_gear_are_asked():
    """Where the driver asks no power and the schedule no gear (the bound declutched or braking)
    the CVT takes the efficient strategy's gear at the overrun speed (above the fuel cut's): from
    5th, whose stroke at its end gives 1000 rpm at this wheel speed (below the cut), into the gear
    whose stroke holds the overrun speed nearest its middle (Eq. 26). A gear asked, or power
    asked: no overrun, the schedule's gear."""
    top = len(DESIGN.gear_ratios) - 1
    w = 1000.0 * RPM / ratio(1.0, top)
    a = [(1.0 - R.nd * Nt * w / (R.P1 * W_OVERRUN)) / k for Nt in DESIGN.gear_ratios]
    best = int(np.argmin([abs(x) if -1.0 <= x <= 1.0 else np.inf for x in a]))
    assert best < top
    g, _, over = Period()(w, top, NONE, 1000.0 * RPM, 0.0)
    assert over and g == best
    for gear_ff, power in ((2, 0.0), (NONE, 5000.0)):
        g, _, over = Period()(w, top, gear_ff, ratio(0.0, 2) * w, power)
        assert not over and g == (2 if gear_ff == 2 else top)


def test_the_optimal_stock_truck_overruns_in_its_highest_gear_above_the_overrun_speed():
    """Where the driver asks no power and the schedule no gear, the stock truck takes its highest
    gear at or below the present one whose engine turns at the overrun speed (the fuel cut's + a
    margin) or faster, nd Nt w: at a wheel speed where 5th and 4th turn below it and 3rd above,
    3rd from 5th, and 3rd kept from 3rd (a downshift only: 2nd turns faster still); below it in
    every gear, the present gear. A gear asked, or power asked: the schedule's gear, no overrun."""
    Nt = DESIGN.gear_ratios
    w = 0.5 * (W_OVERRUN / (R.nd * Nt[2]) + W_OVERRUN / (R.nd * Nt[3]))   # 3rd above, 4th below
    assert R.nd * Nt[3] * w < W_OVERRUN <= R.nd * Nt[2] * w
    top = len(Nt) - 1
    for start, want in ((top, 2), (2, 2), (1, 1)):
        g, _, over = Period("stock")(w, start, NONE, 1000.0 * RPM, 0.0)
        assert over and g == want, start
    slow = 0.9 * W_OVERRUN / (R.nd * Nt[0])                           # below it even in 1st
    g, _, over = Period("stock")(slow, 2, NONE, 1000.0 * RPM, 0.0)
    assert over and g == 2
    for gear_ff, power in ((3, 0.0), (NONE, 5000.0)):
        g, _, over = Period("stock")(w, top, gear_ff, 2000.0 * RPM, power)
        assert not over and g == (3 if gear_ff == 3 else top)


def test_the_optimal_cvt_s_engine_speed_moves_at_its_rate():
    """The engine speed the stroke holds (OptimalTarget) moves toward the schedule's at
    OPTIMAL_RATE per second, one control period a call, and holds it once there; from the period
    after the overrun begins, toward the overrun speed at the same rate (no jump of the stroke)."""
    step = cc.OPTIMAL_RATE * cc.CONTROL_DT
    p, w, we_ff = Period(), 30.0, 2000.0 * RPM
    x = 0.0                                       # a fresh data's state (not armed)
    for _ in range(int(we_ff / step) + 3):
        _, target, _ = p(w, 2, 2, we_ff, 1000.0)
        x = min(x + step, we_ff)
        assert target == pytest.approx(x, rel=1e-12)      # (round-off of the sums)
    assert target == we_ff
    _, target, over = p(w, 2, NONE, we_ff, 0.0)  # the overrun begins: the target still moves
    assert over and target == we_ff              # with the last period's
    for _ in range(int((we_ff - W_OVERRUN) / step) + 3):
        _, target, _ = p(w, 2, NONE, we_ff, 0.0)
        x = max(x - step, W_OVERRUN)
        assert target == pytest.approx(x, rel=1e-12)
    assert target == pytest.approx(W_OVERRUN, rel=1e-12)


def test_the_feed_forward_of_a_bound_asks_gears_where_it_drives_and_holds_its_speed_elsewhere():
    """A five-step bound: stop, slip in 1st, locked in 3rd, braking in 3rd (negative torque),
    neutral: gears asked only where the engine drives, the engine speed the bound's wherever its
    clutch is engaged (braking too: above the fuel cut's speed it burns nothing) and held from
    the last such step elsewhere."""
    slip, locked, stop = MODES.index("slip"), MODES.index("locked"), MODES.index("stop")
    neutral = MODES.index("neutral")
    b = SimpleNamespace(demand=SimpleNamespace(t=np.array([0.125, 0.375, 0.625, 0.875, 1.125]),
                                               h=np.full(5, 0.25)),
                        mode=np.array([stop, slip, locked, locked, neutral]),
                        gear=np.array([0, 1, 3, 3, 0]),
                        we=np.array([78.0, 130.0, 160.0, 250.0, 78.0]),
                        Te=np.array([0.0, 50.0, 20.0, -10.0, 0.0]))
    ff = of_bound(b, 78.5)
    assert ff.gear.tolist() == [NONE, 0, 2, NONE, NONE]
    assert ff.we.tolist() == [78.5, 130.0, 160.0, 250.0, 250.0]
    # each time in the step that holds it, before and after the schedule its ends
    g, we = ff.at([-1.0, 0.0, 0.3, 0.5, 0.74, 0.8, 9.0])
    assert g.tolist() == [NONE, NONE, 0, 2, 2, NONE, NONE]
    assert we.tolist() == [78.5, 78.5, 130.0, 160.0, 160.0, 250.0, 250.0]


def test_the_engine_speed_asked_moves_no_faster_than_its_rate():
    """The ramped feed-forward (of_bound(..., rate)): from the idle speed it follows the steps'
    speeds at most ``rate`` rad/s per s, reaches each as soon as that allows and holds it to its
    step's end, moves toward it the whole step where it cannot; the gears are the steps' own."""
    slip, locked = MODES.index("slip"), MODES.index("locked")
    b = SimpleNamespace(demand=SimpleNamespace(t=np.arange(5) * 0.25 + 0.125, h=np.full(5, 0.25)),
                        mode=np.array([slip, locked, locked, locked, locked]),
                        gear=np.array([1, 2, 2, 3, 3]), we=np.array([100.0, 200.0, 200.0, 50.0, 60.0]),
                        Te=np.full(5, 20.0))
    rate = 150.0
    ff = of_bound(b, 80.0, rate=rate)
    step = of_bound(b, 80.0)
    t = np.linspace(0.0, 1.25, 1251)
    g, we = ff.at(t)
    np.testing.assert_array_equal(g, step.at(t)[0])
    # 1e-9: the speeds are interpolated, the rate is reached exactly on the slopes
    assert np.all(np.abs(np.diff(we)) <= rate * np.diff(t) * (1 + 1e-9))
    assert float(ff.at(0.0)[1]) == 80.0
    assert float(ff.at(0.2)[1]) == pytest.approx(100.0, rel=1e-12)   # 20 rad/s in 0.133 s, held
    assert float(ff.at(0.5)[1]) == pytest.approx(100.0 + rate * 0.25, rel=1e-12)   # on its way up
    assert float(ff.at(0.75)[1]) == pytest.approx(100.0 + rate * 0.5, rel=1e-12)
    assert float(ff.at(1.0)[1]) == pytest.approx(175.0 - rate * 0.25, rel=1e-12)   # turned down
    # no rate: the steps' speeds as they are
    assert step.knots is None and step.at(0.3)[1] == 200.0


def test_a_short_spell_of_a_gear_between_two_of_another_is_not_asked_for():
    """Steps of 0.5 s: 2 (1 s) 3 (1 s) 2: the 3 asks for 2; 2 3 4 (a run going on) is kept; a
    spell as long as the least run is kept; steps with no gear asked stay so, inside a spell."""
    t = np.arange(10) * 0.5
    g = np.array([2, 2, 3, 3, 2, 2, 3, 4, 4, 4])
    assert without_blips(t, g, 1.5).tolist() == [2, 2, 2, 2, 2, 2, 3, 4, 4, 4]
    assert without_blips(t, g, 1.0).tolist() == g.tolist()
    g = np.array([2, 2, 3, NONE, 3, 2, 2, 2, 2, 2])
    assert without_blips(t, g, 2.0).tolist() == [2, 2, 2, NONE, 2, 2, 2, 2, 2, 2]
    assert without_blips(t, g, 0.0).tolist() == g.tolist()


SEGMENT = load_cycle("udds").segment(0.0, 200.0)


def test_the_stock_trucks_optimal_drive_is_valid_and_burns_no_less_than_its_bound():
    """UDDS 0-160 s, ideal parts, ending at a stop (so the car ends with the trace's energy: on
    0-200 s it ended 0.28 km/h behind at 67 km/h, 2 kJ short, and 0.31 % below the bound): the
    stock truck on its bound's gears valid, at or above the bound's fuel (the least any drive of
    this car can burn), and at most 2 % above it (measured 0.12 %, 1.52 % with the optimal launch
    but before the braking downshift on the car's energy; a guard on both, not the goal: the 1 %
    goal is the whole cycles' in validation/optimum.py)."""
    segment = load_cycle("udds").segment(0.0, 160.0)
    assert segment.speed(np.array([segment.duration]))[0] == 0.0
    ff, b, _ = optimal_feedforward(segment, DESIGN, "stock", "paper")
    r = run_cycle(segment, "stock", "optimal", "paper", DESIGN, feedforward=ff)
    assert r.strategy == "optimal"
    assert assess(r, driven_design(DESIGN, "stock", "paper")).exit_status == 0
    gap = r.figures["fuel_l"] / b.fuel_l - 1.0
    assert 0.0 <= gap <= 0.02


def test_the_cvts_optimal_drive_follows_the_bounds_gears_and_burns_no_less_than_it():
    """UDDS 0-200 s, ideal parts: the CVT on the followable schedule drives every gear it asks
    for, valid, and burns at least the bound's fuel (the bound is the least any drive of this
    car can burn; docs/optimum.md)."""
    ff, b, _ = optimal_feedforward(SEGMENT, DESIGN, "cvt", "paper")
    r = run_cycle(SEGMENT, "cvt", "optimal", "paper", DESIGN, feedforward=ff)
    # less than 2 s outside the band in all, so no excursion the EPA's rule refuses (2 s or
    # longer); with the slip-in's torque ramp after a lock it leaves the band for 0.06 s
    assert r.figures["trace_outside_tolerance_s"] < 2.0
    assert r.figures["fuel_l"] >= b.fuel_l
    # valid: the engine speed asked ramps (OPTIMAL_RATE) and the stroke follows it through a shift,
    # so no lock after a shift jerks the rigid line past Pmax (it reached 4.4 x Pmax, the tyres
    # 75 % slip on the whole cycle without them)
    assert assess(r, driven_design(DESIGN, "cvt", "paper")).exit_status == 0
    asked = set(ff.gear[ff.gear >= 0].tolist())
    assert asked <= set(np.unique(r.columns["gear"]).astype(int).tolist())


@pytest.mark.parametrize("transmission", ["cvt", "stock"])
def test_the_twins_optimal_law_is_the_plugins(transmission):
    """The twin's mirror (twin/forward.py) against the plugin's exported law on a grid of
    wheel speeds, present and asked gears and engine speeds (the stroke's engine speed caught up
    with the schedule's): the same gear, the same stroke (to rounding, 1e-12)."""
    from hcvt_mj.bound.feedforward import Feedforward
    from hcvt_mj.twin.forward import DesignSet, _Strategy
    from hcvt_mj.scenarios.cycle.twin import controls

    law = CVT if transmission == "cvt" else STOCK
    G = len(DESIGN.gear_ratios)
    for w in (3.0, 12.0, 30.0, 60.0):
        for gear in range(G):
            for ask in (NONE, *range(G)):
                for rpm in (800.0, 1500.0, 2600.0):
                    ff = Feedforward(np.array([0.0]), np.array([ask]), np.array([rpm * RPM]))
                    st = _Strategy(DesignSet.of([DESIGN]), transmission, "optimal",
                                   controls(DESIGN), 0.1, ff)
                    st.target = np.array([rpm * RPM])   # OptimalTarget caught up with it
                    g, alpha = law(w, gear, float(ask), rpm * RPM)
                    got = st.optimal_gear(w, np.array([gear]))
                    assert int(got[0]) == g, (w, gear, ask, rpm)
                    assert float(st.optimal_alpha(w, got)[0]) == pytest.approx(alpha, abs=1e-12)


def _csv(path, v_top: float, rise_s: float):
    """A tiny schedule as a CSV cycle: rest 2 s, up to ``v_top`` m/s in ``rise_s`` s, held 4 s,
    down in 10 s, rest 2 s (whole seconds, the schedule's own resolution)."""
    t = np.arange(0, int(18 + rise_s) + 1, dtype=float)
    v = np.interp(t, [0.0, 2.0, 2.0 + rise_s, 6.0 + rise_s, 16.0 + rise_s, 18.0 + rise_s],
                  [0.0, 0.0, v_top, v_top, 0.0, 0.0])
    path.write_text("cycSecs,cycMps\n" + "".join(f"{a:g},{b:.6f}\n" for a, b in zip(t, v)))
    return path


@pytest.mark.parametrize("model", ["mujoco", "quasistatic"])
def test_the_cli_computes_the_bound_first_and_says_so(tmp_path, capsys, model):
    from hcvt_mj.scenarios.cycle.cli import main as hcvt_cycle

    csv = _csv(tmp_path / "tiny.csv", 10.0, 8.0)
    status = hcvt_cycle([str(csv), "--model", model, "--transmission", "stock", "--strategy",
                         "optimal", "--no-record"])
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("optimal: the fuel bound of this car on tiny first (stock [paper]")
    assert out[1].startswith("  bound ") and "gear changes, in" in out[1]
    assert "the schedule the car can follow" in out[1]      # and its own fuel, not the bound's
    assert "[optimal, paper]" in out[2]
    assert status in (0, 3)              # the drive's verdict decides; here a bad input it is not


def test_a_bound_with_no_way_through_is_one_line_and_exit_3(tmp_path, capsys):
    """0 to 27 m/s in 3 s (0.92 g): beyond the engine's full load in every gear, the bound stops."""
    from hcvt_mj.scenarios.cycle.cli import main as hcvt_cycle

    csv = _csv(tmp_path / "hard.csv", 27.0, 3.0)
    assert hcvt_cycle([str(csv), "--transmission", "stock", "--strategy", "optimal",
                       "--no-record"]) == 3
    err = capsys.readouterr().err
    assert err.startswith("error: the bound: ") and err.count("\n") == 1


def test_the_optimal_strategy_refuses_losses_other_than_its_bounds(tmp_path, capsys):
    from hcvt_mj.scenarios.cycle.cli import main as hcvt_cycle

    csv = _csv(tmp_path / "tiny.csv", 10.0, 8.0)
    assert hcvt_cycle([str(csv), "--strategy", "optimal", "--losses", "realistic",
                       "--no-record"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--losses realistic" in err
