"""The efficient strategy's operating line with the transmission's own losses (``--line
losses``; hcvt_mj.scenarios.cycle.control.wheel_line, by wheel power, and operating_table, by the
driver's power as the plugin has it): its entries against a search over gears x strokes written
out here through the quasi-static drive line (cvt_points, FuelModel.rate), the ideal parts' line
against the engine's own, the realistic line against the ideal one on the realistic car's fuel,
the table by the driver's power against the line by wheel power, and the plugin's lookup (its
exported WeTarget, ctypes) against the table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcvt_mj.paper.closed_form import shafts_from_wheel
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.params import driven_design, ranger
from hcvt_mj.quasistatic.driveline import config_losses, cvt_points
from hcvt_mj.scenarios.cycle import control as cc

BASE = ranger()
REAL = driven_design(BASE, "cvt", "realistic")
PAPER = driven_design(BASE, "cvt", "paper")
FUEL = FuelModel(BASE.engine)
STROKES = np.linspace(-1.0, 1.0, cc.OOL_STROKES)


def _candidates(design, config: str, w: float, power: float):
    """Every gear x stroke at wheel speed ``w`` and wheel power ``power``, one at a time through
    cvt_points with the config's losses: (kinematic speed, fuel rate or inf, within the reserve,
    engine torque), the rule's limits applied (engine speed, full load, P_MARGIN Pmax)."""
    losses = config_losses(config, design)
    r, hs, e = design.ratios("as_built"), design.hydrostat, design.engine
    T = power / (2.0 * w)
    out = []
    for Nt in design.gear_ratios:
        for a in STROKES:
            p = cvt_points(design, losses, w, T, a, Nt)
            we, Te, P = float(p.we), float(p.Te), float(p.P)
            kin = float(shafts_from_wheel(w, T, a, Nt, r, hs).we)       # Eq. 26: the stroke's speed
            full = float(FUEL.full_load(we))
            ok = (cc.W_FLOOR <= we <= e.max_power_speed and Te <= full
                  and abs(P) <= cc.P_MARGIN * hs.Pmax)
            rate = float(FUEL.rate(we, Te)) if ok else math.inf
            out.append((kin, rate, ok and Te <= cc.OOL_RESERVE * full, Te))
    return out


def _rule(cands, fallback: float) -> tuple[float, float | None]:
    """The line's rule on the candidates: the lowest speed within OOL_FUEL_SHARE of the least
    fuel with its torque within the reserve, else the least-fuel one, else ``fallback``; and the
    chosen one's engine torque (None for the fallback)."""
    least = min(c[1] for c in cands)
    if not math.isfinite(least):
        return fallback, None
    band = [c for c in cands if c[2] and c[1] <= (1.0 + cc.OOL_FUEL_SHARE) * least]
    pick = min(band or [c for c in cands if c[1] == least], key=lambda c: c[0])
    return pick[0], pick[3]


def _table(design, config: str):
    return cc.design_table(design, config_losses(config, design))


def _wheel_line(design, losses):
    return cc.wheel_line(design.engine, tuple(design.gear_ratios), design.vehicle.tire_radius,
                         design.ratios("as_built"), design.hydrostat, losses)


POINTS = [(i, p) for i in (1, 2, 4, 6, 9, 13) for p in (1.5e3, 5e3, 12e3, 25e3, 45e3)]


@pytest.mark.parametrize("config", ["paper", "realistic"])
def test_each_entry_is_the_search_over_gears_and_strokes_through_the_drive_line(config):
    """The line's entry at (wheel speed node, wheel power) is the rule applied to every gear x
    stroke evaluated one by one through cvt_points (the drive line with the config's losses, 8
    fixed-point iterations against the table's 4), and its request the chosen one's engine
    torque times its speed (the plugin's F v); where none passes, the engine's own line at the
    wheel power as its own request."""
    design = PAPER if config == "paper" else REAL
    speeds, requests = _wheel_line(design, config_losses(config, design))
    W = cc.line_wheel_speeds(design.vehicle.tire_radius)
    ool = cc.operating_line(design.engine)
    for i, power in POINTS:
        j = int(round(power / cc.OOL_POWER_STEP)) - 1
        want, Te = _rule(_candidates(design, config, float(W[i]), power), ool[j])
        # relative 1e-9: the leaking line's fixed point at 4 against 8 iterations moves the engine's
        # speed and torque by about 1e-7 of themselves and the kinematic speed not at all; an
        # entry on a band's edge could flip to another stroke (a 2.5 % step), which it does not
        assert speeds[i, j] == pytest.approx(want, rel=1e-9), (config, i, power)
        asked = power if Te is None else Te * want
        assert requests[i, j] == pytest.approx(asked, rel=1e-6), (config, i, power)   # (the same)


@pytest.mark.parametrize("config", ["paper", "realistic"])
def test_the_table_by_the_drivers_power_is_the_line_at_the_least_wheel_power_it_asks_for(config):
    """The plugin's driver asks for the engine's power at the ideal ratio (F v: its engine torque
    is the driver's wheel torque over the overall ratio, the losses made up by the driver's
    integral), so each entry at the driver's power p is the line's speed at the least wheel power
    whose request (or a smaller wheel power's) reaches p; with ideal parts the line itself."""
    design = PAPER if config == "paper" else REAL
    losses = config_losses(config, design)
    speeds, requests = _wheel_line(design, losses)
    tab = cc.design_table(design, losses)
    n = speeds.shape[1]
    for i in range(speeds.shape[0]):
        for k in range(n):
            p = cc.OOL_POWER_STEP * (k + 1)
            j = next((j for j in range(n) if max(requests[i, :j + 1]) >= p * (1.0 - 1e-9)), n - 1)
            assert tab[i, k] == speeds[i, j], (i, k)
    if config == "paper":
        np.testing.assert_array_equal(tab, speeds)
    else:           # the losses ask for more than the wheel power: the line read further down
        assert np.count_nonzero(tab != speeds) > tab.size // 4


def test_where_no_gear_carries_the_power_the_entry_is_the_engines_own_line():
    """At rest (the first wheel speed) and at a power beyond the line's cap at a low wheel speed
    (the Eq. 30 torque of P_MARGIN Pmax at 2.5 m/s carries about 9 kW), the engine's line."""
    tab, _ = _wheel_line(REAL, config_losses("realistic", REAL))
    ool = np.asarray(cc.operating_line(REAL.engine))
    np.testing.assert_array_equal(tab[0], ool[:tab.shape[1]])
    W = cc.line_wheel_speeds(REAL.vehicle.tire_radius)
    r, hs = REAL.ratios("as_built"), REAL.hydrostat
    cap = 2.0 * hs.Pmax * hs.Vm * r.nd / (2.0 * r.nh * r.nr) * W[1]      # W: both wheels at Pmax
    j = int(math.ceil(1.2 * cap / cc.OOL_POWER_STEP))
    assert all(not math.isfinite(c[1]) for c in _candidates(REAL, "realistic", float(W[1]),
                                                              cc.OOL_POWER_STEP * (j + 1)))
    assert tab[1, j] == ool[j]


def test_with_ideal_parts_the_line_is_the_engines_on_the_speeds_the_strokes_reach():
    """Paper config (ideal parts): the engine's power is the wheel power, so each entry is
    operating_line's rule (engine BSFC alone) on the speeds the gears x strokes reach, and within
    the two grids' spacing of operating_line itself where several gears reach its speed."""
    tab, _ = _wheel_line(PAPER, config_losses("paper", PAPER))
    W = cc.line_wheel_speeds(PAPER.vehicle.tire_radius)
    ool = cc.operating_line(PAPER.engine)
    e = PAPER.engine
    k = PAPER.ratios("as_built").K * PAPER.hydrostat.Vp / PAPER.hydrostat.Vm
    # the stroke grid's largest step in engine speed (Eq. 26: we ~ 1 / (1 - k alpha), at alpha 1)
    # and operating_line's own speed grid's step: the lowest speed in the band moves by at most one
    spacing = (1.0 / (1.0 - k) - 1.0 / (1.0 - k * (1.0 - 2.0 / (cc.OOL_STROKES - 1))))
    grid = (e.max_power_speed - cc.W_FLOOR) / (cc.OOL_GRID - 1)
    compared = 0
    for i in (3, 4, 5, 6):                     # 7.5-15 m/s: 2nd to 4th reach 1100-2500 rpm
        for p in (2e3, 4e3, 7e3, 10e3, 15e3, 20e3):
            j = int(round(p / cc.OOL_POWER_STEP)) - 1
            cands = []
            for Nt in PAPER.gear_ratios:
                for a in STROKES:
                    we = float(shafts_from_wheel(W[i], 1.0, a, Nt, PAPER.ratios("as_built"),
                                                 PAPER.hydrostat).we)
                    T = p / we
                    full = float(FUEL.full_load(we))
                    ok = cc.W_FLOOR <= we <= e.max_power_speed and T <= full
                    cands.append((we, float(FUEL.rate(we, T)) if ok else math.inf,
                                  ok and T <= cc.OOL_RESERVE * full, T))
            # relative 1e-12: the closed form's speed with ideal parts is Eq. 26's to round-off
            assert tab[i, j] == pytest.approx(_rule(cands, ool[j])[0], rel=1e-12), (i, p)
            lo, hi = min(c[0] for c in cands), max(c[0] for c in cands)
            if lo < ool[j] < hi:
                compared += 1
                assert abs(tab[i, j] - ool[j]) <= spacing * ool[j] + grid, (i, p)
    assert compared >= 12


def _realistic_fuel(w: float, power: float, target: float) -> float:
    """The realistic car's least fuel rate at wheel speed ``w`` and wheel power ``power`` with the
    engine at ``target`` (Eq. 26's stroke for it in each gear that reaches it)."""
    losses = config_losses("realistic", REAL)
    r, hs = REAL.ratios("as_built"), REAL.hydrostat
    k = r.K * hs.Vp / hs.Vm
    best = math.inf
    for Nt in REAL.gear_ratios:
        a = (1.0 - r.nd * Nt * w / (r.P1 * target)) / k
        if -1.0 - 1e-9 <= a <= 1.0 + 1e-9:
            p = cvt_points(REAL, losses, w, power / (2.0 * w), float(np.clip(a, -1.0, 1.0)), Nt)
            if float(p.Te) <= float(FUEL.full_load(p.we)) and abs(float(p.P)) <= cc.P_MARGIN * hs.Pmax:
                best = min(best, float(FUEL.rate(p.we, p.Te)))
    return best


def test_the_realistic_line_differs_from_the_engines_and_burns_less_on_the_realistic_car():
    """By wheel power, with every loss the line moves off the ideal parts' (the engine's) line by
    more than a stroke step at some points, and there its speed costs the realistic car less fuel
    for the same wheel power than the ideal line's speed; nowhere more than the rule's share
    above it."""
    real = _wheel_line(REAL, config_losses("realistic", REAL))[0]
    ideal = _wheel_line(REAL, None)[0]                          # ideal parts
    W = cc.line_wheel_speeds(REAL.vehicle.tire_radius)
    better = 0
    for i in (2, 3, 4, 5, 6, 8):
        for p in (2e3, 4e3, 6e3, 9e3, 12e3, 18e3, 25e3):
            j = int(round(p / cc.OOL_POWER_STEP)) - 1
            f_real = _realistic_fuel(float(W[i]), p, float(real[i, j]))
            f_ideal = _realistic_fuel(float(W[i]), p, float(ideal[i, j]))
            if not (math.isfinite(f_real) and math.isfinite(f_ideal)):
                continue
            # the rule keeps within OOL_FUEL_SHARE of the least over the strokes, the ideal
            # line's speed among them (relative 1e-9 for the fixed point's iterations)
            assert f_real <= (1.0 + cc.OOL_FUEL_SHARE) * f_ideal * (1.0 + 1e-9), (i, p)
            if abs(real[i, j] / ideal[i, j] - 1.0) > 0.05 and f_real < 0.99 * f_ideal:
                better += 1
    assert better >= 3


def test_the_plugins_target_is_the_table_interpolated_in_wheel_speed():
    """The plugin's WeTarget (exported, ctypes) on the realistic car, held at a wheel speed and a
    power until its filter and slew settle: the table's entries linear in wheel speed between its
    nodes (and the end rows outside them), as the Python table has them."""
    from hcvt_mj.scenarios.cycle.model import build_cycle_model
    from tests.test_cycle_laws import Laws

    laws = Laws(model=build_cycle_model(BASE, "cvt", "realistic", line="losses"))
    tab = _table(REAL, "realistic")
    W = cc.line_wheel_speeds(REAL.vehicle.tire_radius)
    rng = np.random.default_rng(3)
    speeds = [0.0, float(W[5]), float(W[-1]), 1.2 * float(W[-1]), *rng.uniform(0.5, W[-1], 12)]
    for w in speeds:
        for p in (3e3, 11e3, 27e3):
            j = int(math.ceil(p / cc.OOL_POWER_STEP)) - 1
            if w <= W[0]:
                want = tab[0, j]
            elif w >= W[-1]:
                want = tab[-1, j]
            else:
                i = int(np.searchsorted(W, w, side="right")) - 1
                f = (w - W[i]) / (W[i + 1] - W[i])
                want = tab[i, j] + f * (tab[i + 1, j] - tab[i, j])
            for _ in range(200):               # the filter down below p: p is then taken at once
                laws.we_target(0.0, w)
            for _ in range(5000):
                t = laws.we_target(p, w)
                if abs(t - want) <= 1e-9 * want:
                    break
            # relative 1e-12: the slew's last step lands on the entry within a sum's round-off
            assert t == pytest.approx(want, rel=1e-12), (w, p)


def test_the_drivers_power_is_the_engines_at_the_ideal_ratio():
    """The premise of the table's index: in drive the plugin's engine torque is the driver's wheel
    torque F R over the overall ratio (its exported brake blend, within the full load and with
    no damping), so F v = Te (ratio v / R), the engine's power at Eq. 26's speed."""
    from tests.test_cycle_laws import LAWS

    for T_wheels, ratio, we in ((600.0, 11.0, 200.0), (300.0, 4.0, 300.0), (1500.0, 14.0, 250.0)):
        Te, brake = LAWS.blend(we, T_wheels, ratio)
        assert brake == 0.0 and Te * ratio == pytest.approx(T_wheels, rel=1e-12)


@pytest.mark.parametrize("model", ["mujoco", "quasistatic"])
def test_the_line_option_is_the_efficient_cvt_strategys_alone(model, capsys) -> None:
    """``--line losses`` on another strategy or on the stock truck is refused with the reason,
    before any drive (exit 1)."""
    from hcvt_mj.scenarios.cycle.cli import main

    for extra in (["--strategy", "paper"], ["--transmission", "stock", "--strategy", "optimal"]):
        assert main(["udds", "--model", model, "--line", "losses", "--no-record", *extra]) == 1
        assert "--line losses is the CVT's efficient strategy's" in capsys.readouterr().err


def test_an_unknown_line_is_refused_by_the_builders() -> None:
    from hcvt_mj.paper.cycles import load_cycle
    from hcvt_mj.scenarios.cycle.model import build_cycle_model
    from hcvt_mj.scenarios.cycle.twin import run_twin

    with pytest.raises(ValueError, match="unknown operating line 'map'"):
        build_cycle_model(BASE, "cvt", "paper", line="map")
    with pytest.raises(ValueError, match="unknown operating line 'map'"):
        run_twin(load_cycle("udds").segment(0.0, 60.0), [BASE], "cvt", "efficient", line="map")


def test_the_twins_drive_on_the_losses_line_says_so_and_takes_the_designs_own_table(tmp_path) -> None:
    """The twin's ``--line losses`` drive names its line in the JSON, and its batch takes each
    design's own table: two designs a batch apart drive as each does alone."""
    import dataclasses as dc
    import json

    from hcvt_mj.paper.cycles import load_cycle
    from hcvt_mj.scenarios.cycle.twin import main, run_twin

    out = tmp_path / "twin.json"
    assert main(["udds", "--strategy", "efficient", "--config", "realistic", "--line", "losses",
                 "--json", str(out)]) == 0
    assert json.loads(out.read_text())["line"] == "losses"
    hill = load_cycle("udds").segment(0.0, 200.0)
    other = dc.replace(BASE, name="other", nd=BASE.nd * 1.1)
    both = run_twin(hill, [BASE, other], "cvt", "efficient", "realistic", line="losses")
    for i, d in enumerate((BASE, other)):
        alone = run_twin(hill, [d], "cvt", "efficient", "realistic", line="losses")
        assert both.fuel_kg[i] == alone.fuel_kg[0]           # to the bit: the same arithmetic
    engine = run_twin(hill, [BASE, other], "cvt", "efficient", "realistic")
    assert not np.array_equal(both.fuel_kg, engine.fuel_kg)  # the line changed the drive
