"""The ``hcvt.cycle_control`` plugin (plugin/cycle_control.c): its sample row against the Python
probes on the same data, its config checks, and its dormancy until the loop arms it."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.params import ranger
from hcvt_mj.scenarios.cycle import control as cc
from hcvt_mj.scenarios.cycle.drive import COLUMNS, run_cycle
from hcvt_mj.scenarios.cycle.model import build_cycle_model
from hcvt_mj.run.probe import CarProbe

DESIGN = ranger()
SEGMENT = load_cycle("udds").segment(0.0, 40.0)     # rest, launch, shifts, the first hill


def test_the_row_has_the_tables_columns():
    assert len(COLUMNS) == cc.ROW
    model = build_cycle_model(DESIGN, "stock")
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)
    assert int(model.plugin_statenum[i]) > cc.ROW          # the row, then the controllers' state


@pytest.mark.parametrize("transmission, config", [("stock", "paper"), ("cvt", "paper"),
                                                  ("cvt", "realistic")])
def test_the_plugins_probe_reads_what_the_python_probe_reads(transmission, config):
    """At every sample, the row's speeds, torques, pressure and hydrostat powers equal
    :class:`hcvt_mj.run.probe.CarProbe`'s on the same data (the rigid line's P from its equality
    row, the compressible one's from the plugin's state)."""
    model = build_cycle_model(DESIGN, transmission, config)
    probe = CarProbe(model)
    seen = []

    def observe(t, data):
        wl, wr, we, v = probe.speeds(data)
        T, P = probe.torques(data, DESIGN.hydrostat.Vm)
        seen.append((v, wl, wr, we, T, P, *probe.hydrostat_power(data), probe.relief(data)))
    r = run_cycle(SEGMENT, transmission, "paper", config, DESIGN, model=model, observer=observe)
    ours = np.column_stack([r.columns[k] for k in ("v", "wl", "wr", "we", "T", "P", "hyd_in",
                                                   "hyd_out", "relief")])
    theirs = np.array(seen)
    assert np.ptp(ours[:, 4]) > 10.0 and np.ptp(ours[:, 3]) > 100.0   # the car drove and pulled
    # row 0 is read before any step (no constraint force yet: T and the rigid line's P are 0);
    # from row 1 the same numbers from the same arrays: rounding of the sums' order only
    np.testing.assert_allclose(ours[1:], theirs[1:], rtol=1e-12, atol=1e-9)


def test_a_bad_config_key_is_refused_naming_it(monkeypatch):
    import hcvt_mj.scenarios.cycle.control as module

    original = module.plugin_config
    for key, value, words in (("control_dt", "0.0033", "control_dt"),
                              ("gear_ratios", "3.4 x 1.5", "gear_ratios"),
                              ("mass", "-1", "mass"), ("signs", "1 1", "signs")):
        monkeypatch.setattr(module, "plugin_config",
                            lambda *a, key=key, value=value, **k: {**original(*a, **k), key: value})
        with pytest.raises(ValueError, match=words):
            mujoco.MjData(build_cycle_model(DESIGN, "stock"))


def test_unarmed_the_plugin_leaves_the_car_alone():
    """Stepped without the loop's arming (settling, a replay), the plugin writes nothing: the
    engine's command, the clutch and the brakes stay as set."""
    model = build_cycle_model(DESIGN, "stock")
    data = mujoco.MjData(model)
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, cc.INSTANCE)
    a, n = int(model.plugin_stateadr[i]), int(model.plugin_statenum[i])
    engine = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "engine_torque")
    data.ctrl[engine] = 12.5
    friction = model.dof_frictionloss.copy(), model.tendon_frictionloss.copy()
    mujoco.mj_step(model, data, 50)
    assert np.all(data.plugin_state[a:a + n] == 0.0)
    assert data.ctrl[engine] == 12.5
    np.testing.assert_array_equal(model.dof_frictionloss, friction[0])
    np.testing.assert_array_equal(model.tendon_frictionloss, friction[1])


def test_the_plugins_inputs_fit_the_userdata_layout(monkeypatch):
    """The plugin reads cc.USERDATA slots: a model with one fewer is refused, naming the count."""
    monkeypatch.setattr(cc, "USERDATA", cc.USERDATA - 1)
    with pytest.raises(ValueError, match=f"nuserdata >= {cc.USERDATA + 1} "):
        mujoco.MjData(build_cycle_model(DESIGN, "stock"))


def test_on_the_compressible_line_the_clutch_slips_in_at_its_rate_and_the_relief_stays_shut():
    """UDDS 0-200 s, the CVT's efficient strategy on the realistic (compressible, lossy) line: the
    launch from rest and the slip-ins after the shifts (at 169.5 s the capacity stepped from 0
    to 162 N m with the line at 0.97 Pmax and opened the relief valve before the slip-in had its
    rate) raise the clutch's capacity at most SLIP_IN_RATE, and the line stays below Pmax."""
    from hcvt_mj.scenarios.cycle.control import STATES

    r = run_cycle(load_cycle("udds").segment(0.0, 200.0), "cvt", "efficient", "realistic", DESIGN)
    c = r.columns
    launch = np.flatnonzero(c["state"][1:] == STATES.index("launch")) + 1
    rise = c["capacity"][launch] - c["capacity"][launch - 1]
    step = cc.SLIP_IN_RATE * cc.CONTROL_DT
    assert launch.size > 100 and np.max(rise) <= step * (1 + 1e-12)   # round-off of the sum only
    assert np.count_nonzero(rise > 0.999 * step) > 10                 # the rate did limit it
    assert not np.any(c["relief"] != 0.0)
    assert np.max(np.abs(c["P"])) < DESIGN.hydrostat.Pmax


def test_on_the_rigid_line_the_efficient_strategy_keeps_the_line_within_pmax():
    """UDDS 0-200 s, the efficient strategy on the paper config's rigid line (ideal parts). At
    167.5 s, in 1st at 24 km/h, the strategy's falling ratio (alpha -0.7 -> -1 in 0.1 s) pulled
    the flywheel down with J w dratio/dt through the line, on top of the driver's demand: the
    line reached 51.7 MPa (1.29 Pmax). With the engine covering that torque, the clutch's torque
    rising at SLIP_IN_RATE through the lock and the stroke set from the car's speed, the peak is
    34.6 MPa; the bound below is the paper's design rule itself (|P| <= Pmax), no margin."""
    r = run_cycle(load_cycle("udds").segment(0.0, 200.0), "cvt", "efficient", "paper", DESIGN)
    assert np.max(np.abs(r.columns["P"])) <= DESIGN.hydrostat.Pmax


def test_the_efficient_cvt_slips_in_under_braking_and_locks_rather_than_declutching():
    """UDDS 0-60 s, efficient strategy, ideal parts: each shift whose slip-in begins while the
    driver brakes (force <= 0) ends locked in drive (BrakingSlipIn: the closed throttle on its
    fuel cut), not in neutral, where the engine would idle until the driver asks for power (the
    rule before it declutched every one of them)."""
    r = run_cycle(load_cycle("udds").segment(0.0, 60.0), "cvt", "efficient", "paper", DESIGN)
    state, F = r.columns["state"], r.columns["F"]
    launch, drive, shift = (cc.STATES.index(s) for s in ("launch", "drive", "shift"))
    starts = np.flatnonzero((state[:-1] == shift) & (state[1:] == launch) & (F[1:] <= 0.0)) + 1
    assert starts.size >= 2                          # 36.8 s and 52.3 s, slowing for the stops
    for i in starts:
        j = i
        while j < state.size and state[j] == launch:
            j += 1
        assert j < state.size and state[j] == drive, r.columns["t"][i]
