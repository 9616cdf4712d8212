"""The quasi-static car and its least-fuel dynamic programme (hcvt_mj.quasistatic), on cases whose
answer is known without the DP: the closed forms at steady points, a constant-speed cycle against a
brute-force search over the controls, shifts that pay and that do not against every gear sequence."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from hcvt_mj.paper.closed_form import path_powers, pressure, shafts_from_wheel
from hcvt_mj.paper.cycles import Cycle, load_cycle
from hcvt_mj.paper.fuel import FuelModel
from hcvt_mj.paper.loss_sets import loss_set
from hcvt_mj.paper.params import default_design, ranger
from hcvt_mj.paper.vehicle_dynamics import steady_tyre_torque
from hcvt_mj.bound.optimum import MODES, fuel_bound, states
from hcvt_mj.quasistatic.demand import effective_mass, wheel_demand
from hcvt_mj.bound.dp import NEUTRAL, Engine, Infeasible, engine_fuel, kinetic
from hcvt_mj.quasistatic.driveline import cvt_points, stock_points

DESIGN = ranger()
FUEL = FuelModel(DESIGN.engine)
ENGINE = Engine(FUEL, DESIGN.engine.inertia, DESIGN.engine.idle_speed)
KMH = 1.0 / 3.6
RT = 1e-12         # round-off: the same arithmetic in another order


def _cycle(t, v_kmh, name="test") -> Cycle:
    return Cycle(name, np.asarray(t, float), np.asarray(v_kmh, float) * KMH, "constructed")


# --- the twin against the closed forms ---------------------------------------------------------

def test_the_ideal_cvt_is_eqs_26_to_33_at_steady_points():
    r, hs = DESIGN.ratios("as_built"), DESIGN.hydrostat
    w = np.array([20.0, 50.0, 80.0])[:, None, None]
    T = np.array([60.0, 150.0, 300.0])[:, None, None]
    alpha = np.linspace(-1, 1, 9)[None, None, :]
    Nt = np.array(DESIGN.gear_ratios)[None, :, None]
    p = cvt_points(DESIGN, loss_set("paper"), w, T, alpha, Nt)
    s = shafts_from_wheel(w, T, alpha, Nt, r, hs)
    np.testing.assert_allclose(p.we, s.we, rtol=RT)                 # Eq. 26: we = nd Nt w / (P1 D)
    np.testing.assert_allclose(p.Te, s.Te, rtol=RT)                 # Eq. 26: Te = P1 D 2T / (nd Nt)
    np.testing.assert_allclose(p.P, pressure(s, hs), rtol=RT)       # Eq. 30 with Eq. 8
    pw = path_powers(s)
    # ideal parts: the engine's power is the wheels' (efficiency 1), the paths add up to it
    np.testing.assert_allclose(p.Te * p.we, 2 * T * w * np.ones_like(p.we), rtol=RT)
    np.testing.assert_allclose(pw.mechanical + pw.hydraulic, p.Te * p.we, rtol=1e-12)
    # the ratio: D = 1 - K Nh with Nh = alpha (Vp = Vm)
    np.testing.assert_allclose(p.we, r.nd * Nt * w / (r.P1 * (1 - r.K * alpha)), rtol=RT)


def test_the_realistic_cvt_loses_and_its_line_carries_eq_30s_pressure():
    w, T = np.array([[60.0]]), np.array([[200.0]])
    alpha = np.linspace(-1, 1, 5)[None, :]
    p = cvt_points(DESIGN, loss_set("realistic"), w, T, alpha, 1.0)
    ideal = cvt_points(DESIGN, loss_set("paper"), w, T, alpha, 1.0)
    eff = 2 * T * w / (p.Te * p.we)
    assert np.all((eff > 0.80) & (eff < 1.0))      # every mesh, the planetary and the hydrostat lose
    # the line carries the wheels' torque through the ring (Eq. 30), whatever the stroke for ideal
    # parts; with the losses between wheels and motor (final drive 3 %, planet and ring meshes
    # 2-3 %) and the motor's own (Wilson: up to about 10 % of its torque, either way with the
    # power's direction) it stays within 20 % of it
    assert np.all(np.abs(p.P / ideal.P - 1) < 0.2)
    np.testing.assert_allclose(ideal.P, ideal.P[0, 0], rtol=RT)


def test_the_drive_line_takes_an_axis_of_designs():
    # a screening's designs as one axis of the ratios' and the hydrostat's fields: each design's
    # slice is that design's own evaluation, bit for bit
    r, hs = DESIGN.ratios("as_built"), DESIGN.hydrostat
    nd = np.array([3.2, 3.55, 3.9])[:, None, None, None]
    Pmax = np.array([30e6, 40e6, 45e6])[:, None, None, None]
    many = cvt_points(DESIGN, loss_set("realistic"), np.array([20.0, 60.0])[:, None, None], 400.0,
                      np.linspace(-1, 1, 5), np.array(DESIGN.gear_ratios)[:, None],
                      ratios=dataclasses.replace(r, nd=nd),
                      hydrostat=dataclasses.replace(hs, Pmax=Pmax))
    assert many.we.shape == (3, 2, 5, 5)
    for i in range(3):
        one = cvt_points(DESIGN, loss_set("realistic"), np.array([20.0, 60.0])[:, None, None], 400.0,
                         np.linspace(-1, 1, 5), np.array(DESIGN.gear_ratios)[:, None],
                         ratios=dataclasses.replace(r, nd=float(nd[i, 0, 0, 0])),
                         hydrostat=dataclasses.replace(hs, Pmax=float(Pmax[i, 0, 0, 0])))
        for field in ("we", "Te", "P", "line_ok"):
            np.testing.assert_array_equal(getattr(many, field)[i], getattr(one, field))
    assert not many.line_ok.all() and many.line_ok.any()     # the Pmax axis bites somewhere


def test_the_stock_truck_by_hand():
    # ideal: we = nd Nt w, Te = 2 T / (nd Nt) (Eq. 26 without the CVT's path)
    w, T = 50.0, 120.0
    for g, Nt in enumerate(DESIGN.gear_ratios):
        p = stock_points(DESIGN, loss_set("paper"), w, T, g)
        assert float(p.we) == pytest.approx(DESIGN.nd * Nt * w, rel=RT)
        assert float(p.Te) == pytest.approx(2 * T / (DESIGN.nd * Nt), rel=RT)
    # every loss: the final drive's and the gear's efficiency, the spin drag on engine and shaft 3
    m = loss_set("realistic").meshes
    for g, Nt in enumerate(DESIGN.gear_ratios):
        eta = m.gearbox_direct if Nt == 1.0 else m.gearbox
        w3 = DESIGN.nd * w
        drive = ((2 * T / DESIGN.nd / m.final_drive + m.drag * w3) / Nt / eta + m.drag * Nt * w3)
        brake = ((-2 * T / DESIGN.nd * m.final_drive + m.drag * w3) / Nt * eta + m.drag * Nt * w3)
        assert float(stock_points(DESIGN, loss_set("realistic"), w, T, g).Te) == pytest.approx(drive, rel=RT)
        assert float(stock_points(DESIGN, loss_set("realistic"), w, -T, g).Te) == pytest.approx(brake, rel=RT)


def test_a_coast_downs_road_load_holds_the_final_drives_spin_drag():
    # the EPA-style truck's road load is a coast-down's, which already measured the final drive's
    # spin drag: the quasi-static drive line (bound, twin) turns it off exactly where the MuJoCo
    # model does (hcvt_mj.model.driveline.held_by_road_load), and keeps every other mesh's
    from hcvt_mj.model.driveline import held_by_road_load
    from hcvt_mj.quasistatic.driveline import config_losses

    for design in (DESIGN, default_design("realistic")):
        m = config_losses("realistic", design).meshes
        assert m.drag > 0
        assert (m.fd_drag == 0.0) == ("final_drive" in held_by_road_load(design))
    epa = default_design("realistic")
    assert epa.vehicle.road_load.coastdown            # else this test checks nothing
    m = config_losses("realistic", epa).meshes
    w, T = 50.0, 120.0
    for g, Nt in enumerate(epa.gear_ratios):
        eta = m.gearbox_direct if Nt == 1.0 else m.gearbox
        w3 = epa.nd * w
        drive = (2 * T / epa.nd / m.final_drive) / Nt / eta + m.drag * Nt * w3    # no c w3
        assert float(stock_points(epa, config_losses("realistic", epa), w, T, g).Te) == pytest.approx(drive, rel=RT)
    # the CVT's (L2): the sun's own drag gone (its spin loss c ws^2 less), the sun-planet meshes' kept
    from hcvt_mj.paper.losses import lossy_shafts_from_wheel

    held = config_losses("realistic", epa)
    full = dataclasses.replace(held.meshes, final_drive_drag=None)
    args = (w, T, 0.5, epa.gear_ratios[2], epa.ratios("as_built"), epa.hydrostat, held.units)
    a, b = lossy_shafts_from_wheel(*args, full), lossy_shafts_from_wheel(*args, held.meshes)
    # 1e-3: the smaller torque lowers the line's pressure, its leak and so the other shafts'
    # speeds (Eq. 26 with leakage) and their drags a little; the sun's speed nd w is fixed
    assert float(a.spin - b.spin) == pytest.approx(full.drag * (epa.nd * w) ** 2, rel=1e-3)
    assert float(b.shafts.Te) < float(a.shafts.Te)


def test_the_demand_is_eq_1_with_the_wheels_inertia():
    c = load_cycle("udds").segment(0.0, 130.0)
    d = wheel_demand(c, DESIGN, substeps=3)
    assert d.distance == pytest.approx(c.distance, rel=1e-12)     # v h summed: the schedule's, exactly
    steady = wheel_demand(_cycle([0, 10], [50, 50]), DESIGN)
    np.testing.assert_allclose(steady.T, steady_tyre_torque(steady.w, DESIGN.vehicle), rtol=RT)
    m = effective_mass(DESIGN)
    assert m == pytest.approx(DESIGN.vehicle.mass + 4 * DESIGN.chassis.wheel_inertia
                              / DESIGN.vehicle.tire_radius**2, rel=RT)
    ramp = wheel_demand(_cycle([0, 10], [0, 36]), DESIGN)           # 1 m/s^2
    np.testing.assert_allclose(ramp.T - steady_tyre_torque(ramp.w, DESIGN.vehicle),
                               0.5 * DESIGN.vehicle.tire_radius * m * 1.0, rtol=1e-9)


# --- the DP against searches that need no DP ---------------------------------------------------

NO_FLYWHEEL = dataclasses.replace(DESIGN, engine=dataclasses.replace(DESIGN.engine, inertia=0.0))


@pytest.mark.parametrize("transmission", ["cvt", "stock"])
def test_a_constant_speed_is_the_least_fuel_point_on_the_reachable_line(transmission):
    # at a steady 60 km/h, with no flywheel to store energy in, the best is to sit at the cheapest
    # (gear, stroke) all along: the DP's fuel is the duration times the least fuel rate that a
    # brute-force search over every gear and every stroke of the same grid finds, to round-off
    c = _cycle(np.arange(0, 31), np.full(31, 60.0))
    b = fuel_bound(c, NO_FLYWHEEL, transmission, "realistic", n_alpha=21)
    d = b.demand
    alpha = np.linspace(-1, 1, 21) if transmission == "cvt" else None
    best = math.inf
    for g, Nt in enumerate(DESIGN.gear_ratios):
        p = (cvt_points(DESIGN, loss_set("realistic"), d.w[0], d.T[0], alpha, Nt)
             if transmission == "cvt" else stock_points(DESIGN, loss_set("realistic"), d.w[0], d.T[0], g))
        we, Te = np.atleast_1d(p.we), np.atleast_1d(p.Te)
        ok = (we >= DESIGN.engine.idle_speed) & (we <= DESIGN.engine.max_power_speed) & np.atleast_1d(p.line_ok)
        fuel, _ = engine_fuel(ENGINE, we, Te, 1.0)
        best = min(best, float(np.min(np.where(ok, fuel, np.inf))))
    assert b.fuel_kg == pytest.approx(best * c.duration, rel=1e-12)
    assert b.shifts == 0
    # with the engine's flywheel the CVT's DP may pulse it (store energy at a good point, give it
    # back at a lower speed: docs/optimum.md), never worse than sitting still; the stock truck
    # cannot (its engine speed is the wheels' in a gear)
    real = fuel_bound(c, DESIGN, transmission, "realistic", n_alpha=21)
    if transmission == "cvt":
        assert real.fuel_kg <= b.fuel_kg * (1 + 1e-12)
    else:
        assert real.fuel_kg == pytest.approx(b.fuel_kg, rel=1e-12)
    # and the same search on a stroke grid 8 times finer gains less than 0.3 % (converged)
    if transmission == "cvt":
        fine = np.linspace(-1, 1, 161)
        rates = []
        for Nt in DESIGN.gear_ratios:
            p = cvt_points(DESIGN, loss_set("realistic"), d.w[0], d.T[0], fine, Nt)
            ok = (p.we >= DESIGN.engine.idle_speed) & (p.we <= DESIGN.engine.max_power_speed)
            rates.append(np.where(ok, engine_fuel(ENGINE, p.we, p.Te, 1.0)[0], np.inf))
        assert best * (1 - 3e-3) < float(np.min(rates)) <= best


def _exhaustive(c: Cycle, transmission: str, config: str) -> tuple[float, np.ndarray]:
    """The least fuel over every sequence of states (one a second), costed step by step with the
    model's own pieces (the flywheel's energy, the engine's fuel), and that sequence: no DP."""
    cost, _, seqs = _every_sequence(c, transmission, config)
    best = int(np.argmin(cost))
    return float(cost[best]), seqs[best]


def _every_sequence(c: Cycle, transmission: str, config: str):
    """(fuel, gear changes between two gears, the sequence) of every sequence of states, one a
    second (:func:`_exhaustive`)."""
    d = wheel_demand(c, DESIGN, substeps=1)
    # without the held-slip states (18^K sequences would not fit): fuel_bound(..., held_slip=0)
    we, Te, ok, gear, _, _, idling = states(DESIGN, transmission, config, d, 3, FUEL, held_slip=0)
    K, S = we.shape
    idle = FUEL.idle_rate()
    we = np.where(gear[None, :] == NEUTRAL, DESIGN.engine.idle_speed, we)
    seqs = np.array(list(itertools.product(range(S), repeat=K)))
    cost = np.zeros(len(seqs))
    for k in range(K):
        s = seqs[:, k]
        p = seqs[:, k - 1] if k else s
        w_prev = we[k - 1, p] if k else we[k, s]
        dE = kinetic(ENGINE, w_prev, gear[p], we[k, s], gear[s])
        fuel, _ = engine_fuel(ENGINE, we[k, s], Te[k, s] + dE / (we[k, s] * d.h[k]), d.h[k])
        fuel = np.where((gear[s] == NEUTRAL) | idling[k, s], idle * d.h[k], fuel)
        cost += np.where(ok[k, s], fuel, np.inf)
    g = gear[seqs]
    shifts = np.count_nonzero((g[:, 1:] != g[:, :-1]) & (g[:, 1:] != NEUTRAL) & (g[:, :-1] != NEUTRAL), axis=1)
    return cost, shifts, seqs


def _gentle(n_accel: int) -> Cycle:
    """4 s at 40 km/h, then ``n_accel`` s gaining 0.85 km/h each second."""
    t = np.arange(0, 5 + n_accel, dtype=float)
    return _cycle(t, np.where(t <= 4, 40.0, 40.0 + 0.85 * (t - 4)))


@pytest.mark.parametrize("n_accel, shifts", [(1, 0), (3, 1)])
def test_a_shift_pays_only_when_it_is_held_long_enough(n_accel, shifts):
    # at 40 km/h 5th gear is the cheapest; a gentle acceleration is cheaper in 4th, but the
    # downshift must spin the flywheel up (paid in fuel): held for 1 s it does not pay, held for
    # 3 s it does (constructed on this map, its light-load bound and this road load: 0.85 km/h/s
    # sits just above the gain where 4th starts to pay at all, 0.84). The DP's fuel and gear sequence are the
    # least of every gear sequence (6^steps of them)
    c = _gentle(n_accel)
    b = fuel_bound(c, DESIGN, "stock", "paper", substeps=1, held_slip=0)
    fuel, seq = _exhaustive(c, "stock", "paper")
    assert b.fuel_kg == pytest.approx(fuel, rel=1e-12)
    gear = np.r_[np.arange(1, len(DESIGN.gear_ratios) + 1), 0]      # the states' gears, neutral 0
    np.testing.assert_array_equal(b.gear, gear[seq])
    assert b.shifts == shifts
    assert b.gear[0] == 5 and (shifts == 0 or b.gear[-1] == 4)


def test_a_shift_cost_is_the_least_over_every_sequence_with_the_charge():
    # the followable schedule (fuel_bound(..., shift_cost=)): the DP's sequence is the least of
    # every sequence's fuel plus the charge per shift, and its fuel_kg that sequence's own fuel.
    # On the known answer above (a gentle acceleration: one downshift to 4th pays, 3 s held) a
    # charge larger than the downshift's gain keeps 5th; none gives the bound's answer
    c = _gentle(3)
    free = fuel_bound(c, DESIGN, "stock", "paper", substeps=1, held_slip=0)
    cost, shifts_of, seqs = _every_sequence(c, "stock", "paper")
    gain = float(np.min(cost[shifts_of == 0])) - free.fuel_kg      # what the downshift saves
    assert free.shifts == 1 and gain > 0
    gear = np.r_[np.arange(1, len(DESIGN.gear_ratios) + 1), 0]
    for charge, shifts in ((0.0, 1), (0.5 * gain, 1), (2.0 * gain, 0)):
        b = fuel_bound(c, DESIGN, "stock", "paper", substeps=1, held_slip=0, shift_cost=charge)
        best = int(np.argmin(cost + charge * shifts_of))
        fuel, seq = float(cost[best]), seqs[best]
        assert b.fuel_kg == pytest.approx(fuel, rel=1e-12)
        np.testing.assert_array_equal(b.gear, gear[seq])
        assert b.shifts == shifts
        assert b.fuel_kg >= free.fuel_kg * (1 - 1e-12)          # never below the bound
        assert float(np.sum(b.rate * b.demand.h)) == pytest.approx(b.fuel_kg, rel=1e-12)


def test_the_followable_schedule_locks_no_slower_than_asked_and_stays_above_the_bound():
    # UDDS's first hill, realistic: with a lowest lock speed and a shift charge the schedule
    # locks only at or above that speed, shifts less, and burns at least the bound's fuel (its
    # own, the charges left out: the path's fuel summed step by step)
    c = load_cycle("udds").segment(0.0, 130.0)
    b = fuel_bound(c, DESIGN, "cvt", "realistic")
    lock = 1.2 * DESIGN.engine.idle_speed
    f = fuel_bound(c, DESIGN, "cvt", "realistic", lock_speed=lock, shift_cost=0.3e-3)
    locked = f.mode == MODES.index("locked")
    assert np.all(f.we[locked] >= lock * (1 - 1e-12))
    assert np.any(b.we[b.mode == MODES.index("locked")] < lock)       # else nothing was checked
    assert f.fuel_kg >= b.fuel_kg and f.shifts < b.shifts
    assert float(np.sum(f.rate * f.demand.h)) == pytest.approx(f.fuel_kg, rel=1e-12)
    with pytest.raises(ValueError, match="shift cost"):
        fuel_bound(c, DESIGN, "cvt", "realistic", shift_cost=-1.0)


def test_the_cvt_dp_is_the_least_over_every_sequence():
    # 3 strokes x 5 gears + neutral, 4 steps: 16^4 sequences, the DP's answer among them the least
    c = _cycle([0, 1, 2, 3, 4], [30, 33, 38, 38, 36])
    b = fuel_bound(c, DESIGN, "cvt", "paper", n_alpha=3, substeps=1, held_slip=0)
    assert b.fuel_kg == pytest.approx(_exhaustive(c, "cvt", "paper")[0], rel=1e-12)


def test_the_path_costs_what_the_recursion_said():
    b = fuel_bound(load_cycle("udds").segment(0.0, 130.0), DESIGN, "cvt", "realistic")
    assert float(np.sum(b.rate * b.demand.h)) == pytest.approx(b.fuel_kg, rel=1e-12)
    # the engine within its limits wherever it drives; idle at the stops
    driven = b.mode >= 2
    e = DESIGN.engine
    assert np.all(b.we[driven] >= e.idle_speed * (1 - 1e-12))
    assert np.all(b.we[driven] <= e.max_power_speed * (1 + 1e-12))
    assert np.all(b.Te[driven] <= FUEL.full_load(b.we[driven]) + 1e-9)
    assert np.all(b.rate[b.mode == 0] == FUEL.idle_rate())


def test_the_bound_is_converged_on_the_first_hill():
    # halving the stroke grid's spacing and the cost steps each moves the bound by at most 0.3 %
    # (the project's convergence limit; docs/optimum.md has the full cycles)
    c = load_cycle("udds").segment(0.0, 130.0)
    base = fuel_bound(c, DESIGN, "cvt", "realistic")
    finer_alpha = fuel_bound(c, DESIGN, "cvt", "realistic", n_alpha=2 * base.n_alpha - 1)
    finer_t = fuel_bound(c, DESIGN, "cvt", "realistic", substeps=2 * base.substeps)
    assert abs(finer_alpha.fuel_kg / base.fuel_kg - 1) <= 3e-3
    assert abs(finer_t.fuel_kg / base.fuel_kg - 1) <= 3e-3


def test_bad_arguments_are_one_line_errors():
    c = _cycle([0, 1, 2], [0, 5, 10])
    for kwargs in ({"transmission": "auto"}, {"config": "ideal"}, {"n_alpha": 1},
                   {"substeps": 0}, {"substeps": 1.5}):
        with pytest.raises(ValueError) as e:
            fuel_bound(c, DESIGN, **kwargs)
        assert "\n" not in str(e.value)


@pytest.mark.parametrize("transmission, truck, config, start", [
    ("stock", "paper", "paper", 160.0),          # UDDS's hardest launch: 0 to 24 km/h in 4.5 s
    ("cvt", "epa", "realistic", 15.0)])           # the first launch, the heavier EPA-style truck
def test_a_hard_launch_slips_the_clutch_with_the_engine_held_up(transmission, truck, config, start):
    # in 1st with the clutch locked the engine turns with the gearbox input, about 1000 rpm, where
    # the map's full load (57 N m) is below the demand plus the flywheel's acceleration (the CVT's
    # stroke cannot raise it enough on the heavier truck); the held-slip states keep the engine up
    # while the clutch slips, as a driver does. Without them the bound has no way through
    design = DESIGN if truck == "paper" else default_design("realistic")
    c = load_cycle("udds").segment(start, start + 15.0)
    with pytest.raises(Infeasible):
        fuel_bound(c, design, transmission, config, held_slip=0)
    b = fuel_bound(c, design, transmission, config)
    slipping = b.mode == MODES.index("slip")
    assert slipping.any() and np.all(b.gear[slipping] == 1)
    d, losses = b.demand, loss_set(config)
    w, T = d.w[slipping], d.T[slipping]
    if transmission == "stock":
        we_in = stock_points(design, losses, w, T, 0).we
    else:
        we_in = cvt_points(design, losses, w, T, b.alpha[slipping], design.gear_ratios[0]).we
    # the slip is >= 0 (the engine at least as fast as the gearbox input) and the engine within
    # its full load (1e-9: round-off of the same numbers)
    assert np.all(b.we[slipping] >= we_in - 1e-9)
    assert np.all(b.Te[slipping] <= FUEL.full_load(b.we[slipping]) + 1e-9)
