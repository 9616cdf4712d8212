"""The quasi-static twin driven forward (hcvt_mj.twin.forward): its steady points against
the closed forms, a design alone and inside a batch of 1000 (the same bits), its strategies'
decisions against the plugins' exported functions (ctypes), and its settings' one source."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from hcvt_mj.paper.closed_form import shafts_from_wheel
from hcvt_mj.paper.cycles import Cycle, load_cycle
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.params import ranger
from hcvt_mj.paper.ramp_study import UPSHIFTS
from hcvt_mj.twin.forward import DRIVE, DesignSet, _Strategy, drive, hysteresis_gear
from hcvt_mj.scenarios.cycle import control as cc
from hcvt_mj.scenarios.ramp.controllers import SHIFT_BAND
from hcvt_mj.scenarios.cycle.twin import controls, run_twin

DESIGN = ranger()
CONTROLS = controls(DESIGN)


def _variant(i: int, r32: float, nd: float, scale: float, pmax: float):
    """The Ranger with another split (r32, r2 = Ch - r32: Eq. 37), final drive, displacements
    and Pmax."""
    d = DESIGN
    return dc.replace(d, name=f"v{i}", nd=nd, radii=dc.replace(d.radii, r32=r32, r2=d.centres.Ch - r32),
                      hydrostat=dc.replace(d.hydrostat, Vp=d.hydrostat.Vp * scale,
                                           Vm=d.hydrostat.Vm * scale, Pmax=d.hydrostat.Pmax * pmax))


def _cruise(kmh: float = 50.0) -> Cycle:
    """Rest, a 20-s ramp to ``kmh`` and 40 s at it."""
    v = kmh / 3.6
    return Cycle("cruise", np.array([0.0, 2.0, 22.0, 62.0]), np.array([0.0, 0.0, v, v]), "test")


@pytest.mark.parametrize("strategy", ["paper", "efficient"])
def test_a_steady_cruise_in_drive_is_the_closed_form_to_round_off(strategy):
    """Paper config (ideal parts): at the steady end of a cruise, locked, the engine's speed and
    torque are Eqs. 26-33 (closed_form.shafts_from_wheel) at the wheels' demand, gear and stroke,
    and its fuel FuelModel.rate of them."""
    r = run_twin(_cruise(), [DESIGN], "cvt", strategy, "paper", series=True)
    s = r.series
    k = -1
    assert s["state"][k, 0] == DRIVE
    w = s["v"][k, 0] / DESIGN.vehicle.tire_radius
    T = s["T"][k, 0]
    Nt = DESIGN.gear_ratios[int(s["gear"][k, 0])]
    ref = shafts_from_wheel(w, T, s["alpha"][k, 0], Nt, DESIGN.ratios("as_built"), DESIGN.hydrostat)
    # the flywheel's share over the last step, J (we_k^2 - we_k-1^2) / (2 we_k h)
    h = s["t"][k, 0] - s["t"][k - 1, 0]
    fly = 0.5 * DESIGN.engine.inertia * (s["we"][k, 0] ** 2 - s["we"][k - 1, 0] ** 2) / (s["we"][k, 0] * h)
    # relative 1e-12: the two evaluations take different but exact routes (the lossy form's
    # fixed point with no losses against the closed form), a few ulps apart
    assert s["we"][k, 0] == pytest.approx(float(ref.we), rel=1e-12)
    assert s["Te"][k, 0] == pytest.approx(float(ref.Te) + fly, rel=1e-12)
    assert s["rate"][k, 0] == FuelModel(DESIGN.engine).rate(s["we"][k, 0], s["Te"][k, 0])


def test_the_stock_truck_cruising_burns_eq_1_s_power_through_its_gear():
    """Paper config: the stock truck's engine at nd Nt w with Te we = 2 T w (ideal gears)."""
    r = run_twin(_cruise(), [DESIGN], "stock", "paper", "paper", series=True)
    s = r.series
    w = s["v"][-1, 0] / DESIGN.vehicle.tire_radius
    Nt = DESIGN.gear_ratios[int(s["gear"][-1, 0])]
    T = s["T"][-1, 0]
    h = s["t"][-1, 0] - s["t"][-2, 0]
    fly = 0.5 * DESIGN.engine.inertia * (s["we"][-1, 0] ** 2 - s["we"][-2, 0] ** 2) / h
    assert s["we"][-1, 0] == pytest.approx(DESIGN.nd * Nt * w, rel=1e-13)
    # rel 1e-12: the same power by another product order
    assert s["Te"][-1, 0] * s["we"][-1, 0] == pytest.approx(2.0 * T * w + fly, rel=1e-12)


@pytest.mark.parametrize("strategy", ["paper", "efficient"])
def test_a_design_alone_and_inside_a_batch_of_1000_burn_the_same_fuel_to_the_bit(strategy):
    c = load_cycle("udds")
    hill = Cycle("hill", c.t[c.t <= 120.0], c.v[c.t <= 120.0], c.source)
    grid = np.array(np.meshgrid(np.linspace(0.026, 0.033, 10), np.linspace(3.2, 3.9, 10),
                                np.linspace(0.8, 1.25, 5), np.linspace(0.8, 1.2, 2))).reshape(4, -1).T
    designs = [_variant(i, *x) for i, x in enumerate(grid)]
    assert len(designs) == 1000
    batch = drive(hill, designs, "cvt", strategy, "realistic", controls=CONTROLS)
    for i in (0, 437, 999):
        alone = drive(hill, [designs[i]], "cvt", strategy, "realistic", controls=CONTROLS)
        assert alone.fuel_kg[0] == batch.fuel_kg[i]
        assert alone.losses_J["hydrostat"][0] == batch.losses_J["hydrostat"][i]
    assert np.unique(batch.fuel_kg).size > 100          # the designs do differ


def test_the_shift_rule_is_the_plugins_hysteresis():
    """Eq. 44 with the band (the CVT paper strategy's) against hcvt_ramp_next_gear (the plugins'
    shared HcvtHysteresisGear), over speeds across every shift point and every gear."""
    from tests.ramp_laws import RampLaws

    laws = RampLaws()
    for w_hat in np.linspace(0.0, 1.3, 263):
        for gear in range(5):
            mine = int(hysteresis_gear(np.asarray(UPSHIFTS), np.array([w_hat]), np.array([gear]),
                                       SHIFT_BAND)[0])
            assert mine == laws.next_gear(float(w_hat), gear), (w_hat, gear)


def test_the_efficient_gear_choice_is_the_plugins_band_hold_and_shift_cost():
    """Targets dithering across a gear's edge and leaving the band, crossing between two gears'
    reach (the hold against a shift back), and a constant target while the wheels slow (shifts
    on in one direction), each with the driver's power a demand no gear carries (the shift's cost
    unweighed), random from coasting to beyond the full load (45 kW: the full load at 2400 rpm,
    the 3rd's top here, gives 40 kW), or none (coasting); and targets
    out of the band at powers swept across where a shift stops paying for itself: fed to the
    twin's EfficientGear and to the plugin's exported hcvt_cycle_efficient_gear at its period,
    the same gear at every update (the hold's clock and last direction included)."""
    from tests.test_cycle_strategy import Strategy, _at_edge, _dither, _edge, _unit_wheel_speed

    w, we = _edge()
    w_top = _at_edge(2, 2000.0 * cc.RPM / 1.08, low=False)     # the 3rd's top 8 % below 2000 rpm
    u = 1200.0 * cc.RPM
    rng = np.random.default_rng(3)
    n_dither = int(round(10.0 / cc.CONTROL_DT)) + 300
    dither = np.r_[_dither(we, 0.04, 1.0, 5.0), _dither(we * 1.3, 0.1, 0.7, 5.0), np.full(300, we * 0.7)]
    cross = rng.uniform(1.55, 2.25, 3000) * u
    sweep = np.repeat(np.linspace(0.0, 30e3, 61), 50)        # W, each held 0.5 s
    scripts = [
        (np.full(n_dither, w), 2, dither, np.full(n_dither, np.inf)),
        (np.full(n_dither, w), 2, dither, rng.uniform(0.0, 30e3, n_dither)),
        (np.full(3000, _unit_wheel_speed(u)), 2, cross, np.full(3000, np.inf)),
        (np.full(3000, _unit_wheel_speed(u)), 2, cross, rng.uniform(0.0, 45e3, 3000)),
        (np.linspace(w, 0.3 * w, 400), 3, np.full(400, we * 0.6), np.full(400, np.inf)),
        (np.linspace(w, 0.3 * w, 400), 3, np.full(400, cc.overrun_speed(DESIGN.engine)), np.zeros(400)),
        (np.full(sweep.size, w), 2, np.full(sweep.size, we / 1.08), sweep),
        (np.full(sweep.size, w_top), 2, np.full(sweep.size, 2000.0 * cc.RPM), sweep),
    ]
    total = 0
    for ws, g0, targets, powers in scripts:
        plugin = Strategy()
        twin = _Strategy(DesignSet.of([DESIGN]), "cvt", "efficient", CONTROLS, cc.CONTROL_DT)
        g_p = g_t = g0
        changes = 0
        for wk, x, p in zip(ws, targets, powers):
            new = plugin.gear(float(wk), g_p, float(x), float(p))
            changes += new != g_p
            g_p = new
            g_t = int(twin.efficient_gear(float(wk), np.array([g_t]), np.array([x]),
                                          np.array([True]), np.array([p]))[0])
            assert g_t == g_p
        assert changes >= 1             # each sequence does shift (and both agree on when)
        total += changes
    assert total >= 12                  # the crossings and the slowing shift more than once


def test_the_optimal_cvt_s_overrun_and_speed_are_the_plugins():
    """The twin's optimal CVT (its _Strategy's OptimalTarget and, in the overrun, the efficient
    gear at the overrun speed) against the plugin's exported hcvt_cycle_optimal_overrun at its
    period: a schedule that asks a gear and a speed, then none while the driver coasts and
    brakes and the car slows, then again, the driver's power random around zero: the same gear,
    engine speed and overrun at every update."""
    from types import SimpleNamespace

    from tests.test_cycle_optimal import Period

    rng = np.random.default_rng(5)
    n = 3000
    t = np.arange(n) * cc.CONTROL_DT
    w = np.r_[np.linspace(60.0, 20.0, n // 2), np.linspace(20.0, 50.0, n - n // 2)]
    gear_ff = np.where((t > 5.0) & (t < 20.0), -1, np.where(t < 5.0, 3, 2))
    we_ff = np.where(t < 12.0, 2200.0, 1500.0) * cc.RPM
    power = np.where((t > 4.0) & (t < 21.0), rng.uniform(-2e3, 0.0, n), rng.uniform(0.0, 8e3, n))
    ff = SimpleNamespace(at=lambda now: (int(gear_ff[int(round(now / cc.CONTROL_DT))]),
                                         float(we_ff[int(round(now / cc.CONTROL_DT))])))
    twin = _Strategy(DesignSet.of([DESIGN]), "cvt", "optimal", CONTROLS, cc.CONTROL_DT, ff)
    twin.target = np.zeros(1)                    # the plugin's fresh (unarmed) state
    plugin = Period()
    g_p = g_t = 3
    overruns = 0
    for i in range(n):
        twin.now = float(t[i])
        twin.optimal_target()
        g_t = int(twin.gear(float(w[i]), np.array([g_t]), np.array([max(power[i], 0.0)]),
                            np.array([True]))[0])
        g_p, target, over = plugin(float(w[i]), g_p, float(gear_ff[i]), float(we_ff[i]),
                                   max(float(power[i]), 0.0))
        assert (g_t, bool(twin.overrun[0])) == (g_p, over), t[i]
        assert float(twin.target[0]) == pytest.approx(target, rel=1e-12), t[i]   # round-off
        overruns += over
    assert overruns > 100 and g_p != 3          # it overran, and shifted


def test_the_optimal_stock_truck_s_overrun_is_the_plugins():
    """The twin's optimal stock truck (its _Strategy's gear: the schedule's, or in the overrun the
    highest gear at or below the present one above the overrun speed) against the plugin's
    exported hcvt_cycle_optimal_overrun at its period, through a schedule that asks gears, then
    none while the driver coasts and brakes and the car slows, then again: the same gear and
    overrun at every update, and it shifts down in the overrun."""
    from types import SimpleNamespace

    from tests.test_cycle_optimal import Period

    rng = np.random.default_rng(11)
    n = 3000
    t = np.arange(n) * cc.CONTROL_DT
    w = np.r_[np.linspace(70.0, 8.0, n // 2), np.linspace(8.0, 50.0, n - n // 2)]
    gear_ff = np.where((t > 5.0) & (t < 20.0), -1, np.where(t < 5.0, 4, 2))
    power = np.where((t > 4.0) & (t < 21.0), rng.uniform(-2e3, 0.0, n), rng.uniform(0.0, 8e3, n))
    ff = SimpleNamespace(at=lambda now: (int(gear_ff[int(round(now / cc.CONTROL_DT))]), 200.0))
    twin = _Strategy(DesignSet.of([DESIGN]), "stock", "optimal", CONTROLS, cc.CONTROL_DT, ff)
    plugin = Period("stock")
    g_p = g_t = 4
    seen = set()
    for i in range(n):
        twin.now = float(t[i])
        p = max(float(power[i]), 0.0)
        g_t = int(twin.gear(float(w[i]), np.array([g_t]), np.array([p]), np.array([True]))[0])
        g_p_was = g_p
        g_p, _, over = plugin(float(w[i]), g_p, float(gear_ff[i]), 200.0, p)
        assert (g_t, bool(twin.overrun[0])) == (g_p, over), t[i]
        if over:
            seen.add(g_p - g_p_was)
    assert -1 in seen and 0 in seen            # it overran, in gear and shifting down


@pytest.mark.parametrize("config, line", [("paper", "engine"), ("realistic", "engine"),
                                          ("paper", "losses"), ("realistic", "losses")])
def test_the_efficient_target_is_the_plugins_with_and_without_power(config, line):
    """The twin's WeTarget (its _Strategy's filter, line and target) against the plugin's
    exported hcvt_cycle_we_target at its period: both brought to the overrun speed at no power,
    then a power that comes and goes (coasting between pulls) at a wheel speed that wanders over
    the line's table and past its ends: the same target at every update, on either car, on the
    engine's own line and on the line with the car's losses (the design's own table)."""
    from hcvt_mj.paper.params import default_design, driven_design
    from hcvt_mj.quasistatic.driveline import config_losses
    from hcvt_mj.scenarios.cycle.model import build_cycle_model
    from tests.test_cycle_laws import Laws

    base = default_design(config)
    laws = Laws(model=build_cycle_model(base, "cvt", config, line=line))
    design = driven_design(base, "cvt", config)
    c = controls(design, line_losses=config_losses(config, design) if line == "losses" else None)
    twin = _Strategy(DesignSet.of([design]), "cvt", "efficient", c, cc.CONTROL_DT)
    one = np.array([True])
    for _ in range(2000):
        laws.we_target(0.0, 10.0)
        twin.gear(10.0, np.array([2]), 0.0, one)
    rng = np.random.default_rng(7)
    powers = np.repeat(np.where(rng.random(40) < 0.3, 0.0, rng.uniform(1e3, 30e3, 40)), 50)
    top = 40.0 / design.vehicle.tire_radius            # the loss table's top wheel speed
    speeds = np.repeat(rng.uniform(-0.05 * top, 1.1 * top, 200), 10)
    seen = set()
    for p, w in zip(powers, speeds):
        plugin = laws.we_target(float(p), float(w))
        twin.gear(float(w), np.array([2]), float(p), one)
        # relative 1e-12: the same filter, interpolation and rate limit in C and numpy, a few
        # ulps apart at most
        assert float(twin.target[0]) == pytest.approx(plugin, rel=1e-12)
        seen.add(plugin == cc.overrun_speed(design.engine))
    assert seen == {True, False}


def test_the_settings_are_the_plugins():
    """The twin's settings are cycle_control's (one source): the ones the plugin's config has."""
    cfg = cc.plugin_config(DESIGN, "cvt")
    c = CONTROLS
    assert [float(x) for x in cfg["launch_speed"].split()] == list(c.launch_speed)
    assert [float(x) for x in cfg["ool_speeds"].split()] == list(c.ool_speeds)
    assert [float(x) for x in cfg["ool_wheel_speeds"].split()] == list(c.ool_wheel_speeds)
    assert [float(x) for x in cfg["full_load_speeds"].split()] == list(c.full_load_speeds)
    assert [float(x) for x in cfg["full_load_torques"].split()] == list(c.full_load_torques)
    for key in ("fuel_speeds", "fuel_torques", "fuel_rates"):
        assert [float(x) for x in cfg[key].split()] == list(getattr(c, key)), key
    assert float(cfg["engine_inertia"]) == DESIGN.engine.inertia
    for key, value in (("slip_lock", c.slip_lock), ("neutral_margin", c.neutral_margin),
                       ("preview", c.preview), ("hold_time", c.hold_time),
                       ("speed_band", c.speed_band), ("ool_rate", c.ool_rate),
                       ("optimal_rate", c.optimal_rate),
                       ("w_floor", c.w_floor), ("shift_band", c.shift_band),
                       ("downshift_band", c.downshift_band), ("driver_ki", c.driver_ki),
                       ("kickdown_release", c.kickdown_release),
                       ("kickdown_delay", c.kickdown_delay), ("w_overrun", c.w_overrun),
                       ("shift_slip_in", c.shift_slip_in), ("shift_timeout", c.shift_timeout),
                       ("sync_time", c.sync_time), ("slip_in_rate", c.slip_in_rate),
                       ("fuel_per_joule", c.fuel_per_joule), ("shift_horizon", c.shift_horizon)):
        assert float(cfg[key]) == value, key


def test_a_batch_must_share_the_vehicle_and_a_bad_step_is_refused():
    other = dc.replace(DESIGN, name="heavy", vehicle=dc.replace(DESIGN.vehicle, mass=2000.0))
    with pytest.raises(ValueError, match="vehicle"):
        DesignSet.of([DESIGN, other])
    with pytest.raises(ValueError, match="dt"):
        drive(_cruise(), [DESIGN], controls=CONTROLS, dt=0.37)


def test_hcvt_cycle_model_quasistatic_prints_the_drive_s_lines_and_json_keys(tmp_path, capsys):
    import json

    from hcvt_mj.scenarios.cycle.drive import JSON_KEYS as MUJOCO_KEYS
    from hcvt_mj.scenarios.cycle.cli import main

    out = tmp_path / "twin.json"
    # the paper strategy, a drive both models call valid. Not the efficient one (it was, against
    # the older controller): on the map's own full load (57 N m at 1211 rpm, 103 N m at 1793 rpm)
    # its operating line rides that full load, and the MuJoCo car's HWFET with it is outside
    # validity itself (|P| 1.17 Pmax, `hcvt cycle hwfet --strategy efficient`), the twin's with
    # 3.8 s at full load (exit 3, as a drive outside validity should)
    assert main(["hwfet", "--model", "quasistatic", "--strategy", "paper", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    for start in ("cycle hwfet: cvt [paper, paper]", "  distance ", "  fuel ", "  energy: engine ",
                  "  losses: ", "  verdict: valid"):
        assert any(line.startswith(start) for line in text.splitlines()), start
    j = json.loads(out.read_text())
    # the twin has every MuJoCo key but the trace's error and the energy balance's residual
    # (it follows the driver's trace by construction: docs/twin.md)
    missing = set(MUJOCO_KEYS) - set(j)
    assert missing == {"trace_max_error_mps", "trace_outside_tolerance_s", "energy_balance_residual"}
    assert j["model"] == "quasistatic" and j["verdict"]["exit_status"] == 0
    assert set(j["E_losses_kJ"]) == {"couplings", "gear_meshes", "brakes", "clutch", "tyres", "hydrostat"}


def test_hcvt_cycle_model_quasistatic_bad_input_is_one_line_and_status_1(capsys):
    from hcvt_mj.scenarios.cycle.cli import main

    assert main(["no_such_cycle", "--model", "quasistatic"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "no_such_cycle" in err and len(err.splitlines()) == 1


def test_a_car_that_cannot_give_the_demand_finishes_outside_validity(capsys):
    """US06 with the realistic stock truck (the heavier EPA-style truck): even with its driver's
    kick-down its engine's full load leaves the trace's band for seconds at a time: exit 3 (the
    paper's lighter truck now follows it)."""
    from hcvt_mj.scenarios.cycle.cli import main

    assert main(["us06", "--model", "quasistatic", "--transmission", "stock",
                 "--config", "realistic"]) == 3
    assert "FLAG trace" in capsys.readouterr().out


def test_hcvt_sweep_model_quasistatic_ranks_the_fuel_sweep_s_designs(tmp_path, capsys):
    """validation/sweep_fuel.toml (3 x 3 designs, UDDS and HWFET) on the twin: every design
    ranked, each cycle's fuel in the table; a ramp sweep is refused (exit 1, one line)."""
    import csv

    from hcvt_mj.commands.checkout import root
    from hcvt_mj.paper.ftp import CITY_SHARE
    from hcvt_mj.sweeps.sweep import main

    out = tmp_path / "twin"
    assert main([str(root() / "validation" / "sweep_fuel.toml"), "--model", "quasistatic",
                 "--out", str(out)]) == 0
    rows = [r for r in csv.DictReader(open(out / "twin.csv")) if r["rank"]]   # not the references
    assert sorted(int(r["design"]) for r in rows) == list(range(9))
    # ranked by verdict (valid first), then by the 55 / 45 combined fuel (full UDDS and HWFET)
    key = [(r["verdict"] != "valid", r["pareto"] != "yes",
            CITY_SHARE * float(r["udds cvt L/100 km"])
            + (1 - CITY_SHARE) * float(r["hwfet cvt L/100 km"]))
           for r in rows]
    assert key == sorted(key) and len({k[2] for k in key}) == 9
    capsys.readouterr()
    assert main([str(root() / "validation" / "sweep_example.toml"), "--model", "quasistatic",
                 "--out", str(tmp_path / "ramp")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "cycle" in err and len(err.splitlines()) == 1


def test_the_stock_truck_shifts_up_at_the_schedule_s_speeds():
    """A slow ramp to 90 km/h: each upshift comes at the first step whose start's speed (the
    decision's, the series' v_start: the car's own, which loses speed in each shift's gap)
    reaches the manual driver's upshift speed (the vehicle file's, Design.upshift_speeds)."""
    a = 0.2                                             # m/s^2
    ramp = Cycle("ramp", np.array([0.0, 2.0, 2.0 + 25.0 / a]), np.array([0.0, 0.0, 25.0]), "test")
    r = run_twin(ramp, [DESIGN], "stock", "paper", "paper", series=True)
    s = r.series
    g, start = s["gear"][:, 0].astype(int), s["v_start"][:, 0]
    ups = DESIGN.upshift_speeds
    assert ups is not None and len(ups) == len(DESIGN.gear_ratios) - 1 and ups[-1] < 25.0
    for k, mps in enumerate(ups):
        first = int(np.argmax(g >= k + 1))
        assert g[first] == k + 1
        assert start[first] >= mps > start[first - 1], (k, start[first - 1:first + 1])


def test_the_stock_kick_down_is_the_plugins():
    """The twin's stock_gear against the plugin's exported hcvt_cycle_stock_gear (ctypes, through
    tests/test_cycle_laws.py's stock Laws) over wheel speeds from 10 to 130 km/h, every gear,
    demands from none to twice the full load's peak through the top gear and times above the
    full load on both sides of the delay: the same gear everywhere, and every branch taken."""
    from hcvt_mj.twin.forward import stock_gear
    from tests.test_cycle_laws import _stock_laws

    laws = _stock_laws()
    c, e = CONTROLS, DESIGN.engine
    Nt = np.asarray(DESIGN.gear_ratios, float)
    R = DESIGN.vehicle.tire_radius
    seen = set()
    for kmh in np.linspace(10.0, 130.0, 25):
        w = kmh / 3.6 / R
        for gear in range(Nt.size):
            for T in np.linspace(0.0, 2.0 * max(c.full_load_torques) * DESIGN.nd * Nt[-1], 23):
                for over in (0.0, c.kickdown_delay - 0.01, c.kickdown_delay):
                    twin = int(stock_gear(c, DESIGN.nd, Nt, e.max_power_speed, w, gear, T, over))
                    assert twin == laws.stock_gear(w, gear, float(T), over), (kmh, gear, T, over)
                    schedule = int(hysteresis_gear(np.asarray(c.stock_upshifts), np.array([w]),
                                                   np.array([gear]), c.downshift_band)[0])
                    seen.add(np.sign(twin - schedule))
    assert seen == {-1, 0}               # the kick-down (or a held upshift) and the schedule alone


def test_the_launch_speed_and_the_full_load_are_the_plugins():
    """The twin's launch_speed (standstill and a shift's slip-in) and full_load against the
    plugin's exported hcvt_cycle_launch_speed and hcvt_cycle_full_load (ctypes, through
    tests/test_cycle_laws.py's Laws) over demands from none to past the full load's peak and
    gearbox speeds from below 0.9 x idle to 4000 rpm."""
    from hcvt_mj.twin.forward import full_load, launch_speed
    from tests.test_cycle_laws import LAWS

    e = DESIGN.engine
    demands = np.linspace(0.0, 1.2 * max(CONTROLS.full_load_torques), 25)
    gearbox = np.r_[0.0, 0.8 * e.idle_speed, np.linspace(e.idle_speed, 4000.0 * cc.RPM, 12)]
    seen = set()
    for strategy in ("efficient", "optimal"):
        for rolling in (False, True):
            for T in demands:
                for wg in gearbox:
                    twin = float(launch_speed(CONTROLS, e.max_torque, e.idle_speed, rolling, T, wg,
                                              strategy == "optimal"))
                    plugin = LAWS.launch_speed(rolling, float(T), float(wg), strategy)
                    # relative 1e-12: the same formula in C and numpy, a few ulps apart at most
                    assert twin == pytest.approx(plugin, rel=1e-12), (strategy, rolling, T, wg)
                    seen.add((strategy, round(twin / max(wg, 1e-9), 6) == 1.0))
    # both branches of both: held at the gearbox side's and above it
    assert seen == {(s, b) for s in ("efficient", "optimal") for b in (True, False)}
    speeds = np.linspace(0.0, 1.2 * CONTROLS.full_load_speeds[-1], 200)
    twin = full_load(CONTROLS, speeds)
    plugin = np.array([LAWS.full_load(float(x)) for x in speeds])
    np.testing.assert_allclose(twin, plugin, rtol=1e-12, atol=0.0)


def test_the_twin_s_trace_verdict_is_the_mujoco_drive_s_rule_on_its_own_speed():
    """The twin judges its trace as the MuJoCo drive does (hcvt_mj.run.verdict.trace_missed: the
    EPA's 2 mph / 1 s band, excursions of 2 s or more) on each design's own lagged speed. A
    schedule no truck can follow (0 to 100 km/h in 5 s, 5.6 m/s^2) leaves the band for seconds;
    the twin's CVT on the paper's truck with every loss has its demand unmet for more than 2 s on
    UDDS (at full load or its torque cap in the launches, a few seconds in all) yet stays within
    the band, as the MuJoCo car does on the same drive (0.0 s outside the band)."""
    from hcvt_mj.scenarios.cycle.twin import verdict

    hard = Cycle("hard", np.array([0.0, 2.0, 7.0, 30.0]), np.array([0.0, 0.0, 27.8, 27.8]), "test")
    r = run_twin(hard, [DESIGN], "stock", "paper", "paper")
    flags = {f.name: f for f in verdict(r, DESIGN, cycle=hard).flags}
    assert "trace_missed" in flags and flags["trace_missed"].value >= 2.0
    udds = load_cycle("udds")       # the whole cycle: its first 400 s have less than 2 s unmet
    r = run_twin(udds, [DESIGN], "cvt", "efficient", "realistic")
    assert r.missed_s[0] > 2.0
    assert "trace_missed" not in {f.name for f in verdict(r, DESIGN, cycle=udds).flags}


def test_the_drivers_mass_is_the_plugins():
    """The twin's driver_mass against the plugin's exported hcvt_cycle_effective_mass (ctypes,
    through tests/test_cycle_laws.py's Laws): declutched the car and its wheels alone, locked
    plus the flywheel through the overall ratio of each gear and stroke (Eq. 26)."""
    from hcvt_mj.quasistatic.demand import effective_mass
    from hcvt_mj.scenarios.cycle.drive import run_cycle
    from hcvt_mj.scenarios.cycle.model import build_cycle_model
    from hcvt_mj.twin.forward import driver_mass
    from tests.test_cycle_laws import Laws

    # an armed run's data (the plugin takes the car's masses from the model when it arms)
    model, seen = build_cycle_model(DESIGN, "cvt"), {}
    run_cycle(load_cycle("udds").segment(0.0, 2.0), "cvt", "paper", "paper", DESIGN, model=model,
              observer=lambda t, data: seen.setdefault("data", data))
    LAWS = Laws(model=model, data=seen["data"])
    ds = DesignSet.of([DESIGN])
    st = _Strategy(ds, "cvt", "paper", CONTROLS, 0.1)
    m_eff, Je, R = effective_mass(DESIGN), DESIGN.engine.inertia, DESIGN.vehicle.tire_radius
    base = LAWS.effective_mass(False, 0)
    # relative 2e-4: the plugin's car and wheels are the model's mass matrix (the wheels'
    # diagonal carries the parts turning with them: 0.12 kg more in 1390 on the paper's truck),
    # the twin's the vehicle file's mass and wheel inertia
    assert float(driver_mass(m_eff, Je, R, False, 9.0)) == pytest.approx(base, rel=2e-4)
    for g in range(len(DESIGN.gear_ratios)):
        for alpha in (-1.0, 0.0, 0.7):
            ratio = float(st.ratio(np.array([alpha]), np.array([g]))[0])
            twin = float(driver_mass(m_eff, Je, R, True, ratio)) - m_eff
            plugin = LAWS.effective_mass(True, g, alpha) - base
            # relative 0.05: the plugin's Je is M's diagonal at the engine, its own inertia plus
            # the declutched parts on its shaft (tests/test_cycle_laws.py's bound); the twin's the
            # vehicle file's engine inertia
            assert twin == pytest.approx(plugin, rel=0.05), (g, alpha)


def test_the_gaps_rev_matching_is_the_plugins_law_integrated():
    """_rev_match's closed form against the plugin's kShift law (J dwe/dt = J (target - we) /
    SYNC_TIME within [-Tm, the full load]) integrated by explicit Euler at 1e-5 s: from far above
    the target (an upshift: at -Tm, then exponential), near it, and far below it (a downshift at
    the full load), over one and several twin steps."""
    from hcvt_mj.twin.forward import _rev_match

    e = DESIGN.engine
    Je, tau = e.inertia, cc.SYNC_TIME
    Tm = e.motoring_mep * e.displacement / (4.0 * np.pi)
    Tf = 150.0                                      # N m, a full load held over the step
    down, up = Tm / Je, Tf / Je
    for x0 in (200.0, 30.0, 2.0, -5.0, -40.0, -300.0):
        for h in (0.1, 0.3):
            x, k = x0, 1e-5
            for _ in range(int(round(h / k))):
                x += k * min(max(-x / tau, -down), up)
            # absolute 1e-3 rad/s: explicit Euler's error at 1e-5 s over 0.3 s (first order,
            # k / tau = 1e-4 of the exponential's change, at most 0.03 rad/s x 0.03)
            assert float(_rev_match(np.array([x0]), h, tau, down, up)[0]) == pytest.approx(x, abs=1e-3), (x0, h)


def test_a_shift_is_declutched_for_the_plugins_gap():
    """The stock truck's upshifts on a brisk ramp: each shift leaves drive for the gap (the
    plugin's kShift, SHIFT_SLIP_IN at least), no drive force in it (the car's speed falls), the
    engine slowing toward the new gear's speed at most at the motoring torque over its inertia,
    then slips the new gear in."""
    from hcvt_mj.twin.forward import LAUNCH, SHIFT

    ramp = Cycle("ramp", np.array([0.0, 2.0, 42.0, 52.0]), np.array([0.0, 0.0, 27.0, 27.0]), "test")
    r = run_twin(ramp, [DESIGN], "stock", "paper", "paper", series=True)
    s = r.series
    st, v, we = s["state"][:, 0].astype(int), s["v_start"][:, 0], s["we"][:, 0]
    g = s["gear"][:, 0].astype(int)
    h = float(s["t"][1, 0] - s["t"][0, 0])
    e = DESIGN.engine
    Tm = e.motoring_mep * e.displacement / (4.0 * np.pi)
    starts = np.flatnonzero((st[1:] == SHIFT) & (st[:-1] == DRIVE)) + 1
    ups = [k for k in starts if g[k] > g[k - 1]]
    assert len(ups) >= len(DESIGN.gear_ratios) - 1            # every upshift (and a kick-down)
    for k in starts:
        n = int(np.argmax(st[k:] != SHIFT))
        assert n * h >= cc.SHIFT_SLIP_IN - 1e-9 and st[k + n] in (LAUNCH, DRIVE)
        assert np.all(np.diff(v[k:k + n + 1]) < 0.0)         # coasting: no drive force
        # the rev-matching's torque: at least -Tm (1e-9 N m: the closed form's round-off)
        assert np.all(s["Te"][k:k + n, 0] >= -Tm - 1e-9)
        if k in ups:
            assert we[k + n - 1] < we[k - 1]                # the engine slowed


@pytest.mark.parametrize("config", ["paper", "realistic"])
def test_a_cvt_launch_at_its_torque_cap_slips_below_the_capped_demands_speed(config):
    """The plugin's kLaunch asks the clutch for the driver's wheel torque within the CVT's cap
    (T_wheels_max, the line at P_MARGIN Pmax) through the ratio: far behind a schedule no truck
    can follow (0-100 km/h in 5 s), its driver asking for several times the cap, the efficient
    strategy's slipping engine stays at or below the launch speed of the capped demand (the
    twin held its launch to 4850-4980 rpm before, the uncapped demand's speed), the gearbox side
    below it too, and the clutch locks where the engine has come down to the gearbox side's
    speed (SlipInLocks), below 2500 rpm."""
    from hcvt_mj.paper.params import driven_design
    from hcvt_mj.twin.forward import LAUNCH, _capacity, launch_speed

    hard = Cycle("hard", np.array([0.0, 2.0, 7.0, 30.0]), np.array([0.0, 0.0, 27.8, 27.8]), "test")
    r = run_twin(hard, [DESIGN], "cvt", "efficient", config, series=True)
    s = r.series
    k = int(np.argmax(s["state"][:, 0] == DRIVE))
    ds = DesignSet.of([driven_design(DESIGN, "cvt", config)])
    e, R, c = ds.base.engine, DESIGN.vehicle.tire_radius, CONTROLS
    T_cap = float(_capacity(ds, "cvt", config, c)[0][0]) * R        # both wheels, N m
    ratio = _Strategy(ds, "cvt", "efficient", c, 0.1).ratio(s["alpha"][:k + 1, 0],
                                                            s["gear"][:k + 1, 0].astype(int))
    we_kin = ratio * s["v_start"][:k + 1, 0] / R
    demand = np.minimum(T_cap / ratio, c.clutch_launch_max * e.max_torque)
    speed = launch_speed(c, e.max_torque, e.idle_speed, False, demand, 0.0)
    slipping = s["state"][:k, 0] == LAUNCH
    assert slipping.sum() >= 5                                    # a launch of half a second or more
    assert np.all(we_kin[:k][slipping] < speed[:k][slipping])
    # the idle loop's overshoot (IDLE_KP, IDLE_KI: damping 0.71, 4.3 % at most)
    assert np.all(s["we"][:k, 0][slipping] <= 1.043 * speed[:k][slipping])
    assert s["we"][k - 1, 0] - we_kin[k] < c.slip_lock and we_kin[k] < 2500.0 * cc.RPM


@pytest.mark.parametrize("config", ["paper", "realistic"])
def test_a_hard_launch_s_engine_sags_as_the_mujoco_car_s_does(config):
    """The same hard launch in both models: the slipping clutch passes its capacity whatever the
    engine gives, and the scaled map's full load at low speed (57 N m up to 1211 rpm) is below
    it, so the MuJoCo car's engine sags below the launch line's lowest speed (1200 rpm) until the
    clutch locks. The twin's does the same (it held the launch speed before, so that on US06 its
    engine ran 300-500 rpm slower than the MuJoCo car's after each hard launch, from a later lock
    in a higher gear: -2.7 % fuel, the efficient CVT, paper config): its lowest slipping speed
    after the spin-up within 50 rpm of the MuJoCo car's (the car's samples are 0.01 s apart, the twin's 0.1 s: a
    lowest point between them) and its lock within 0.3 s (three twin steps: its decisions at the
    steps' starts, the MuJoCo drive line's own inertia in the realistic config)."""
    from hcvt_mj.scenarios.cycle.drive import run_cycle
    from hcvt_mj.twin.forward import LAUNCH

    hard = Cycle("hard", np.array([0.0, 2.0, 7.0, 30.0]), np.array([0.0, 0.0, 27.8, 27.8]), "test")
    mj = run_cycle(hard, "cvt", "efficient", config, DESIGN).columns
    t, st, we = (np.asarray(mj[k]) for k in ("t", "state", "we"))
    first = int(np.argmax(st == cc.STATES.index("launch")))
    lock_mj = int(first + np.argmax(st[first:] == cc.STATES.index("drive")))
    s = run_twin(hard, [DESIGN], "cvt", "efficient", config, series=True).series
    k = int(np.argmax(s["state"][:, 0] == DRIVE))
    slipping = s["state"][:k, 0] == LAUNCH
    def sag(x):                     # the lowest speed after the spin-up's peak
        return x[int(np.argmax(x)):].min()

    low_mj, low_tw = sag(we[first:lock_mj]), sag(s["we"][:k, 0][slipping])
    assert low_mj < 1200.0 * cc.RPM and low_tw < 1200.0 * cc.RPM
    assert abs(low_tw - low_mj) < 50.0 * cc.RPM
    # the twin's lock: at the start of its first step in drive
    assert abs((s["t"][k, 0] - 0.05) - t[lock_mj]) < 0.3


def test_a_slipping_launch_gives_the_full_load_at_the_engines_launch_speed():
    """The plugin holds the launching engine at its launch speed (LaunchSpeed: at least the speed
    whose full load gives the clutch's demand), so the engine can give the full load there, not
    the full load at the gearbox side's slower speed (57 N m at 1211 rpm on the scaled map).
    HWFET's first 30 s, the efficient CVT with every loss on the EPA-style truck, its target
    slewing at 40 rad/s^2 (a setting tried for the strategy, where the car leans on the launch
    most): the MuJoCo car's drive stays within the EPA's band; the twin whose launch was held to
    the gearbox side's full load locked at 7.6 s and fell 7 km/h behind (3.1 s outside the band)."""
    from hcvt_mj.paper.params import RANGER_EPA_TOML, driven_design, load_design
    from hcvt_mj.scenarios.cycle.twin import verdict

    truck = load_design(RANGER_EPA_TOML)
    hwfet = load_cycle("hwfet").segment(0.0, 30.0)
    ds = DesignSet.of([driven_design(truck, "cvt", "realistic")])
    slow = dc.replace(controls(ds.base), ool_rate=40.0)
    r = drive(hwfet, ds, "cvt", "efficient", "realistic", controls=slow)
    assert "trace_missed" not in {f.name for f in verdict(r, truck, cycle=hwfet).flags}


def _slip(x0, w_gearbox, asked, steps: int = 1):
    """The twin's slipping engine (_slipping_engine) from ``x0`` (rad/s, each entry a design) at
    the gearbox side's ``w_gearbox`` with the clutch's demand ``asked`` (N m, no slew: the stock
    truck's), over ``steps`` twin steps of ten controller periods: (speed, mean torque) per step."""
    from hcvt_mj.twin.forward import _slipping_engine

    c, e = CONTROLS, DESIGN.engine
    Tm = e.motoring_mep * e.displacement / (4.0 * np.pi)
    x, integral = np.asarray(x0, float), np.zeros(len(x0))
    n = len(x0)
    out = []
    for _ in range(steps):
        x, integral, Te, _clutch = _slipping_engine(
            c, x, integral, np.asarray(w_gearbox, float), np.asarray(asked, float),
            np.zeros(n), np.inf, c.control_dt, 10, e.inertia, Tm, e.max_torque, e.idle_speed,
            np.zeros(n, bool))
        out.append((x.copy(), Te.copy()))
    return out


def test_a_slipping_engine_short_of_the_clutchs_capacity_sags_and_stops_at_the_gearbox_side():
    """The plugin's kLaunch: the clutch passes its capacity whatever the engine gives, so where
    the full load is below it the flywheel pays the difference, J dwe/dt = full load - capacity
    (the idle loop asks for more and is clipped at the full load), down to the gearbox side's
    speed (the lock), never below it. At 3200 rpm on the scaled map's flat 180.8 N m (2919-3450
    rpm) with 200 N m asked, one 0.1-s step: a constant rate, which explicit Euler integrates
    exactly; from 3000 rpm with the gearbox side 10 rpm below, the sag stops there."""
    from hcvt_mj.twin.forward import full_load

    rpm, Je = cc.RPM, DESIGN.engine.inertia
    x0, wg, cap = np.array([3200.0 * rpm, 3000.0 * rpm]), np.array([2000.0 * rpm, 2990.0 * rpm]), 200.0
    FL = float(full_load(CONTROLS, x0[0]))
    assert float(full_load(CONTROLS, x0[0] - 15.0)) == FL        # flat over the step's sag
    (we, Te), = _slip(x0, wg, [cap, cap])
    # 1e-12 relative: round-off of ten additions
    assert we[0] == pytest.approx(x0[0] - (cap - FL) / Je * 0.1, rel=1e-12)
    assert Te[0] == pytest.approx(FL, rel=1e-12)
    assert we[1] == wg[1]


def test_a_slipping_engine_with_torque_to_spare_settles_at_the_launch_speed():
    """Where its full load exceeds the clutch's capacity the idle loop (IDLE_KP, IDLE_KI, the
    plugin's Idle) takes the engine from idle to the launch speed (LaunchSpeed: the launch line at
    40 N m, 1200 + 800 x 40 / T_max rpm) and holds it there: the speed rises, and after 3 s it
    is within 1 rpm and the torque the capacity within 0.1 N m (J s^2 + IDLE_KP s + IDLE_KI
    decays at IDLE_KP / 2 J = 5 /s: 3 s is fifteen of its time constants after a spin-up at the
    full load's spare torque of about 1 s)."""
    from hcvt_mj.twin.forward import launch_speed

    c, e = CONTROLS, DESIGN.engine
    cap = 40.0
    target = float(launch_speed(c, e.max_torque, e.idle_speed, False, np.array([cap]), 0.0)[0])
    assert target == pytest.approx((1200.0 + 800.0 * cap / e.max_torque) * cc.RPM)
    steps = _slip([e.idle_speed], [0.0], [cap], steps=30)
    speeds = np.array([x[0] for x, _ in steps])
    assert np.all(np.diff(speeds[:5]) > 0.0)                    # spinning up
    assert abs(speeds[-1] - target) < 1.0 * cc.RPM
    assert steps[-1][1][0] == pytest.approx(cap, abs=0.1)
