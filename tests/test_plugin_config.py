"""Compile-time validation of hcvt.hydrostat and its loading through the mujoco.plugins entry point.

Every bad config key or actuator layout must raise a Python ValueError naming the key (or actuator)
and the instance, never end the process; two copies of the library must not clash.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import pytest

from hcvt_mj.model import hydrostat as hy
from hcvt_mj.model import plugin
from hcvt_mj import ranger

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "mjcf" / "bench_hydrostat.xml"
REQUIRED = ("Vp", "Vm", "beta", "V0", "Prelief")


def compile_with(config: dict[str, str | None]) -> mujoco.MjModel:
    """Compile the bench with config keys replaced (None: key removed)."""
    spec = mujoco.MjSpec.from_file(str(BENCH))
    cfg = dict(spec.plugins[0].config)
    for key, value in config.items():
        if value is None:
            cfg.pop(key, None)
        else:
            cfg[key] = value
    spec.plugins[0].config = cfg
    return spec.compile()


@pytest.mark.parametrize("key", REQUIRED)
def test_missing_required_key_fails_naming_key_and_instance(key: str) -> None:
    with pytest.raises(ValueError, match=rf"instance 'hydrostat': missing required config key '{key}'"):
        compile_with({key: None})


@pytest.mark.parametrize("key", hy.CONFIG_KEYS)
def test_non_numeric_key_fails_naming_key_and_instance(key: str) -> None:
    with pytest.raises(ValueError, match=rf"instance 'hydrostat': config key '{key}' must be a number"):
        compile_with({key: "1.5e9 Pa"})


@pytest.mark.parametrize("key, value", [
    ("Vp", "0"), ("Vm", "-3e-6"), ("beta", "0"), ("V0", "-1e-5"), ("Prelief", "0"),
    ("beta", "inf"), ("V0", "nan"), ("Cleak", "-1e-12"), ("Cs", "-1"), ("Cv", "-1"),
    ("Cf", "1"), ("Cf", "-0.1"), ("mu", "0"), ("wsmooth", "0"),
])
def test_out_of_range_key_fails_naming_key_and_instance(key: str, value: str) -> None:
    with pytest.raises(ValueError, match=rf"instance 'hydrostat': config key '{key}' = '{value}' is out of range"):
        compile_with({key: value})


# every attribute's bounds (plugin/hydrostat.c, kSpecs): the tester's values that compiled before
# (V0 1e-300 left a non-finite state; Vp, Vm, beta, Prelief, mu 1e300) and one past each end
BOUNDS = {"Vp": ("1e-9", "1e-2"), "Vm": ("1e-9", "1e-2"), "beta": ("1e6", "1e12"),
          "V0": ("1e-9", "10"), "Prelief": ("1e5", "1e16"), "Cleak": ("0", "1e-9"),
          "Cs": ("0", "1e-6"), "Cv": ("0", "1e8"), "Cf": ("0", "1"), "mu": ("1e-5", "10"),
          "wsmooth": ("1e-3", "1e3"), "Ch": ("0", "1e5"), "rho": ("500", "3000")}


@pytest.mark.parametrize("key, value", [
    ("V0", "1e-300"), ("Vp", "1e300"), ("Vm", "1e300"), ("beta", "1e300"), ("Prelief", "1e300"),
    ("mu", "1e300"), ("Cv", "1e300"), ("Cs", "1e300"), ("Ch", "1e300"), ("rho", "1e300"),
    ("Cleak", "1e300"), ("wsmooth", "1e300"), ("Vp", "1e-300"), ("rho", "1"), ("mu", "1e-300"),
])
def test_values_that_cannot_be_right_are_refused_naming_the_key_and_its_range(key, value) -> None:
    lo, hi = BOUNDS[key]
    with pytest.raises(ValueError) as e:
        compile_with({key: value, "mu": "0.03", "rho": "860"} if key not in ("mu", "rho")
                     else {key: value})
    text = str(e.value)
    assert f"config key '{key}' = '{value}' is out of range" in text
    assert f"{float(lo):g}, {float(hi):g})" in text        # the range, as the plugin prints it


@pytest.mark.parametrize("key", sorted(BOUNDS))
def test_each_attribute_compiles_at_its_lower_bound_and_is_refused_at_its_upper(key) -> None:
    lo, hi = BOUNDS[key]
    extra = {"mu": "0.03", "rho": "860"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # V0 = 1 mm^3: the plugin's own timestep warning
        compile_with({**extra, key: lo})
    with pytest.raises(ValueError, match=f"config key '{key}' = '{hi}' is out of range"):
        compile_with({**extra, key: hi})


@pytest.mark.parametrize("key", ["Cs", "Cv"])
def test_viscosity_is_required_by_slip_and_viscous_losses(key: str) -> None:
    with pytest.raises(ValueError, match=r"instance 'hydrostat': config key 'mu' \(Pa s\) is required"):
        compile_with({key: "1e-9"})


def test_unknown_key_is_rejected_by_the_compiler() -> None:
    with pytest.raises(ValueError, match="unrecognized attribute 'plugin:Vpump'"):
        compile_with({"Vpump": "1"})


def test_valid_optional_keys_compile() -> None:
    model = compile_with({"Cleak": "1e-13", "Cs": "1e-9", "Cv": "1e5", "Cf": "0.01", "mu": "0.03",
                          "wsmooth": "5"})
    assert hy.config(model)["wsmooth"] == "5"


# --- actuator layout --------------------------------------------------------------------------------------

def layout_error(edit) -> str:
    spec = mujoco.MjSpec.from_file(str(BENCH))
    edit(spec)
    with pytest.raises(ValueError) as info:
        spec.compile()
    return str(info.value)


def test_one_actuator_only_is_rejected() -> None:
    msg = layout_error(lambda s: s.delete(s.actuator("motor")))
    assert "instance 'hydrostat': needs exactly 2 actuators" in msg and "found 1" in msg


def test_third_actuator_is_rejected() -> None:
    def add_third(spec: mujoco.MjSpec) -> None:
        a = spec.add_actuator(name="third", target="motor_shaft", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.plugin = spec.plugins[0]
        a.plugin.name = "hydrostat"
        a.plugin.active = True
    assert "found 3" in layout_error(add_third)


def test_pump_without_pressure_state_is_rejected() -> None:
    def no_act(spec: mujoco.MjSpec) -> None:
        spec.actuator("pump").actdim = 0
    assert "the pump actuator 'pump' must have actdim=\"1\"" in layout_error(no_act)


def test_motor_with_state_is_rejected() -> None:
    def act(spec: mujoco.MjSpec) -> None:
        spec.actuator("motor").actdim = 1
    assert "the motor actuator 'motor' must have actdim=\"0\"" in layout_error(act)


def test_slide_joint_is_rejected() -> None:
    def slide(spec: mujoco.MjSpec) -> None:
        spec.joint("motor_shaft").type = mujoco.mjtJoint.mjJNT_SLIDE
    assert "the motor actuator 'motor' must act on a hinge joint" in layout_error(slide)


def test_force_limit_is_rejected() -> None:
    def limit(spec: mujoco.MjSpec) -> None:
        spec.actuator("pump").forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        spec.actuator("pump").forcerange = [-10, 10]
    assert "the pump actuator 'pump' must not be force-limited" in layout_error(limit)


def test_pump_and_motor_on_one_joint_is_rejected() -> None:
    def same(spec: mujoco.MjSpec) -> None:
        spec.actuator("motor").target = "pump_shaft"
    assert "act on the same joint" in layout_error(same)


# --- the MjSpec helper -------------------------------------------------------------------------------------

def test_add_hydrostat_builds_the_bench_instance() -> None:
    spec = mujoco.MjSpec()
    for name, y in (("pump_shaft", 0.1), ("motor_shaft", -0.1)):
        body = spec.worldbody.add_body(name=name, pos=[0, y, 0])
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1, 0, 0], armature=1e-3)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0])
    pump, motor = hy.add_hydrostat(spec, "pump_shaft", "motor_shaft", ranger().hydrostat)
    model = spec.compile()
    bench = mujoco.MjModel.from_xml_path(str(BENCH))
    assert {k: float(v) for k, v in hy.config(model).items() if v} == \
        {k: float(v) for k, v in hy.config(bench).items() if v}
    assert hy.actuators(model) == (model.actuator("pump").id, model.actuator("motor").id)
    assert model.actuator_actnum.tolist() == [1, 0]
    assert pump.name == "pump" and motor.name == "motor"


# --- loading ------------------------------------------------------------------------------------------------

def run_python(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def test_fresh_process_in_another_directory_opens_the_bench(tmp_path: Path) -> None:
    result = run_python(
        "import mujoco\n"
        f"m = mujoco.MjModel.from_xml_path({str(BENCH)!r})\n"
        "d = mujoco.MjData(m); d.ctrl[:] = [1, 0, 100, 0]\n"
        "[mujoco.mj_step(m, d) for _ in range(100)]\n"
        "print('P', d.act[0])\n", tmp_path)
    assert result.returncode == 0, result.stderr
    assert float(result.stdout.split()[-1]) > 0  # pressure built up: the plugin ran
    assert "Failed to load mujoco plugin entry point" not in result.stderr


def test_second_copy_of_the_library_is_harmless(tmp_path: Path) -> None:
    copy = tmp_path / "libhcvt_hydrostat_copy.so"
    shutil.copy(plugin.library_path(), copy)
    result = run_python(
        "import ctypes, mujoco\n"
        f"ctypes.CDLL({str(copy)!r})\n"  # a second copy registers nothing: the name is taken
        "import hcvt_mj.model.plugin as p; p.load(); p.load()\n"  # the loader again: same handle
        f"m = mujoco.MjModel.from_xml_path({str(BENCH)!r})\n"
        "d = mujoco.MjData(m); d.ctrl[:] = [1, 0, 100, 0]\n"
        "[mujoco.mj_step(m, d) for _ in range(100)]\n"
        "print('P', d.act[0])\n", tmp_path)
    assert result.returncode == 0, result.stderr
    assert float(result.stdout.split()[-1]) > 0


def test_loader_imports_no_mujoco(tmp_path: Path) -> None:
    result = run_python(
        "import sys, hcvt_mj.model.plugin as p\n"
        "assert 'mujoco' not in sys.modules, 'hcvt_mj.model.plugin imported mujoco'\n"
        "print(p.library_path())\n", tmp_path)
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()).is_file()


def test_loader_is_idempotent() -> None:
    assert plugin.load()._handle == plugin.load()._handle


# --- the controllers' config: hcvt.ramp_control and hcvt.cycle_control --------------------------------------
#
# Every key's bounds as the plugins' kSpecs tables give them (plugin/ramp_control.c,
# plugin/cycle_control.c: lower, whether the lower bound is open, exclusive upper); each case
# below is a value just outside one end, which compiled before these tables (only > 0 or >= 0 was
# asked, or nothing for the lists' numbers), e.g. a mass of 4e5 kg or a tyre of 8 m.

RAMP_BOUNDS = {
    "control_dt": (1e-5, False, 1.0), "gear_ratios": (0.03, False, 80.0),
    "upshifts": (0.0, True, 100.0), "shift_band": (0.0, False, 1.0),
    "P1": (0.005, False, 200.0), "K": (0.005, False, 200.0), "nd": (0.15, False, 80.0),
    "n2": (0.005, False, 200.0), "Vp": (1e-9, False, 1e-2), "Vm": (1e-9, False, 1e-2),
    "wo": (0.5, False, 3200.0), "weo": (3.0, False, 21000.0), "To": (0.0, True, 1e7),
    "Teo": (0.0, True, 3.4e4), "tire_radius": (0.015, False, 8.0),
    "sync_time": (0.0, True, 100.0), "sync_alpha_time": (0.0, True, 100.0),
    "sync_tolerance": (0.0, True, 1.0), "replan_time": (0.0, True, 100.0),
    "sync_timeout": (0.0, True, 100.0), "signs": (-1.0, False, 1.0 + 1e-12)}
CYCLE_BOUNDS = {
    "control_dt": (1e-5, False, 1.0), "mass": (20.0, False, 4e5), "drag": (0.0, False, 100.0),
    "rolling": (0.0, False, 4e6), "tire_radius": (0.015, False, 8.0),
    "gear_ratios": (0.03, False, 80.0), "nd": (0.15, False, 80.0),
    "max_torque": (0.27, False, 3.4e4), "max_power": (220.0, False, 7.5e6),
    "motoring_torque": (0.0, False, 1e5), "idle_speed": (3.0, False, 2100.0),
    "rated_speed": (10.0, False, 21000.0), "preview": (0.0, True, 10.0),
    "driver_ki": (0.0, False, 100.0), "idle_kp": (0.0, False, 2000.0), "idle_ki": (0.0, False, 1e4),
    "launch_speed": (3.0, False, 2100.0), "slip_lock": (0.0, True, 100.0),
    "neutral_margin": (0.0, True, 10.0), "brake_hold": (0.0, False, 1e6),
    "shift_timeout": (0.0, True, 100.0), "shift_slip_in": (0.0, False, 100.0),
    "sync_time": (0.0, True, 100.0), "clutch_launch_max": (0.0, True, 100.0),
    "front_brake_share": (0.0, False, 1.0 + 1e-12), "signs": (-1.0, False, 1.0 + 1e-12),
    "downshift_band": (0.0, False, 1000.0), "P1": (0.005, False, 200.0),
    "cvt_nd": (0.15, False, 80.0), "K": (0.005, False, 200.0), "Vp_over_Vm": (1e-4, False, 1e4),
    "Vm": (1e-9, False, 1e-2), "wo": (0.5, False, 3200.0), "wheel_torque_max": (0.0, True, 1e7),
    "upshifts": (0.0, True, 100.0), "shift_band": (0.0, False, 1.0),
    "ool_speeds": (3.0, False, 21000.0), "ool_power_step": (1.0, False, 7.5e6),
    "ool_rate": (0.0, True, 1e5), "w_floor": (3.0, False, 21000.0), "power_time": (0.0, True, 1000.0),
    "hold_time": (0.0, False, 1000.0), "speed_band": (0.0, False, 1.0),
    "engine_damping": (0.0, False, 2000.0), "Kleak": (0.0, False, 1e-3), "n2": (0.005, False, 200.0),
    "slip_in_rate": (0.0, True, 1e7), "full_load_speeds": (0.0, False, 21000.0),
    "full_load_torques": (0.0, True, 3.4e4), "kickdown_release": (0.0, False, 1.0 + 1e-12),
    "kickdown_delay": (0.0, False, 100.0), "w_overrun": (3.0, False, 21000.0),
    "fuel_speeds": (0.0, False, 21000.0), "fuel_torques": (-1e5, False, 3.4e4),
    "fuel_rates": (0.0, False, 35.0), "fuel_per_joule": (1e-8, False, 2.5e-6),
    "shift_horizon": (0.0, False, 1000.0), "engine_inertia": (1e-3, False, 100.0),
    "optimal_rate": (0.0, True, 1e5), "ool_wheel_speeds": (0.0, False, 1e4)}


def _outside(bounds: dict) -> list[tuple[str, str, str]]:
    """(key, which end, a value just outside it) for every key: the open lower bound itself, a
    closed one less a tenth (or -1e-9 at 0), the exclusive upper bound (a closed 1: 1.01)."""
    cases = []
    for key, (lo, open_lo, hi) in bounds.items():
        below = lo if open_lo else (lo * 0.9 if lo > 0 else lo - 1e-9 if lo == 0 else lo * 1.1)
        above = 1.01 if hi == 1.0 + 1e-12 else hi
        cases += [(key, "lower", repr(below)), (key, "upper", repr(above))]
    return cases


def _ramp_config() -> dict[str, str]:
    from hcvt_mj.scenarios.ramp.drive import RAMP_INSTANCE, build_ramp_model

    seen = {}
    build_ramp_model("paper", DESIGN, edit=lambda spec: seen.update(
        next(p for p in spec.plugins if p.name == RAMP_INSTANCE).config))
    return seen


def _compile_ramp(key: str, value: str) -> None:
    from hcvt_mj.scenarios.ramp.drive import RAMP_INSTANCE, build_ramp_model

    def edit(spec: mujoco.MjSpec) -> None:
        plugin = next(p for p in spec.plugins if p.name == RAMP_INSTANCE)
        plugin.config = {**plugin.config, key: value}
    mujoco.MjData(build_ramp_model("paper", DESIGN, edit=edit))


def _compile_cycle(monkeypatch, key: str, value: str) -> None:
    from hcvt_mj.scenarios.cycle import control as cycle_control
    from hcvt_mj.scenarios.cycle.model import build_cycle_model

    original = cycle_control.plugin_config
    monkeypatch.setattr(cycle_control, "plugin_config",
                        lambda *a, **k: {**original(*a, **k), key: value})
    mujoco.MjData(build_cycle_model(DESIGN, "cvt"))


def _with_first(config: dict[str, str], key: str, value: str) -> str:
    """The key's text with its first number replaced by ``value`` (a list keeps its length)."""
    return " ".join([value, *config[key].split()[1:]])


def _assert_refused_naming_the_range(e: pytest.ExceptionInfo, plugin: str, key: str, value: str,
                                     bounds: tuple[float, bool, float], listed: bool) -> None:
    lo, open_lo, hi = bounds
    text = str(e.value)
    assert f"{plugin} instance" in text, text
    if listed:
        assert f"config key '{key}' has {float(value):g} (number 1) out of range" in text, text
    else:
        assert f"config key '{key}' = '{value}' is out of range" in text, text
    assert f"{'(' if open_lo else '['}{lo:g}, {hi:g})" in text, text     # the range, as printed


DESIGN = ranger()


@pytest.mark.parametrize("key, end, value", _outside(RAMP_BOUNDS))
def test_each_ramp_control_key_is_refused_just_outside_its_range(key, end, value) -> None:
    config = _ramp_config()
    listed = len(config[key].split()) > 1 or key in ("gear_ratios", "upshifts", "signs")
    text = _with_first(config, key, value) if listed else value
    with pytest.raises(ValueError) as e:
        _compile_ramp(key, text)
    _assert_refused_naming_the_range(e, "hcvt.ramp_control", key, value, RAMP_BOUNDS[key], listed)


@pytest.mark.parametrize("key, end, value", _outside(CYCLE_BOUNDS))
def test_each_cycle_control_key_is_refused_just_outside_its_range(monkeypatch, key, end, value) -> None:
    from hcvt_mj.scenarios.cycle.control import plugin_config

    config = plugin_config(DESIGN, "cvt")
    # (ool_wheel_speeds: a list of one number on the engine's own line, the default)
    listed = len(config[key].split()) > 1 or key == "ool_wheel_speeds"
    text = _with_first(config, key, value) if listed else value
    with pytest.raises(ValueError) as e:
        _compile_cycle(monkeypatch, key, text)
    _assert_refused_naming_the_range(e, "hcvt.cycle_control", key, value, CYCLE_BOUNDS[key], listed)


def test_every_key_of_both_controllers_has_its_bounds_here() -> None:
    """A key added to a plugin's config needs its kSpecs entry and its cases above."""
    from hcvt_mj.scenarios.cycle.control import plugin_config

    assert set(_ramp_config()) == set(RAMP_BOUNDS)
    assert set(plugin_config(DESIGN, "cvt")) == set(CYCLE_BOUNDS)


@pytest.mark.parametrize("case", ["not rising", "rows"])
def test_the_operating_lines_wheel_speeds_must_rise_and_give_the_table_its_rows(monkeypatch,
                                                                                case) -> None:
    """The line's table: one row of ool_speeds per wheel speed of ool_wheel_speeds, which rise.
    Each case breaks one of the two: two rows (the engine's line twice) at falling wheel speeds;
    three rising wheel speeds for the one row's 167 speeds (a prime: no row count divides it)."""
    from hcvt_mj.scenarios.cycle import control as cycle_control
    from hcvt_mj.scenarios.cycle.model import build_cycle_model

    original = cycle_control.plugin_config
    row = original(DESIGN, "cvt")["ool_speeds"]
    assert len(row.split()) == 167
    keys = ({"ool_wheel_speeds": "10 0", "ool_speeds": f"{row} {row}"} if case == "not rising"
            else {"ool_wheel_speeds": "0 10 20"})
    monkeypatch.setattr(cycle_control, "plugin_config", lambda *a, **k: {**original(*a, **k), **keys})
    with pytest.raises(ValueError, match="ool_wheel_speeds must rise and ool_speeds have one row"):
        mujoco.MjData(build_cycle_model(DESIGN, "cvt"))


@pytest.mark.parametrize("plugin", ["ramp", "cycle"])
@pytest.mark.parametrize("sign", ["0.5", "-0.999"])
def test_a_joint_sign_other_than_plus_or_minus_one_is_refused(monkeypatch, plugin, sign) -> None:
    with pytest.raises(ValueError, match=rf"config key 'signs' has {sign}: each must be -1 or 1"):
        if plugin == "ramp":
            _compile_ramp("signs", f"1 1 1 {sign} -1")
        else:
            _compile_cycle(monkeypatch, "signs", f"1 1 1 {sign} -1")


@pytest.mark.parametrize("value", ["1e300", "nan", "-inf"])
def test_a_cycle_key_beyond_any_range_is_refused(monkeypatch, value) -> None:
    with pytest.raises(ValueError, match=rf"config key 'mass' = '{value}' is out of range"):
        _compile_cycle(monkeypatch, "mass", value)


def test_the_default_configs_compile_inside_every_range(monkeypatch) -> None:
    """Every vehicle file's own config, both transmissions, both configs: inside the bounds."""
    from hcvt_mj.paper.params import load_design
    from hcvt_mj.scenarios.cycle.model import build_cycle_model
    from hcvt_mj.scenarios.ramp.drive import build_ramp_model

    for path in sorted((ROOT / "hcvt_mj" / "vehicles").glob("*.toml")):
        design = load_design(path)
        for transmission in ("cvt", "stock"):
            for config in ("paper", "realistic"):
                mujoco.MjData(build_cycle_model(design, transmission, config))
        mujoco.MjData(build_ramp_model("realistic", design))


def test_the_cycle_controller_refuses_a_fuel_grid_that_is_not_regular_or_does_not_fit(monkeypatch) -> None:
    """The efficient gear choice's fuel table is indexed by equal steps (FuelRate): a speed axis
    with one point moved, or a rate list one short of speeds x torques, is refused naming it."""
    from hcvt_mj.scenarios.cycle.control import plugin_config

    config = plugin_config(DESIGN, "cvt")
    w = config["fuel_speeds"].split()
    moved = " ".join([w[0], repr(float(w[1]) + 1.0), *w[2:]])
    with pytest.raises(ValueError, match="fuel_speeds and fuel_torques must rise in equal steps"):
        _compile_cycle(monkeypatch, "fuel_speeds", moved)
    monkeypatch.undo()
    short = " ".join(config["fuel_rates"].split()[:-1])
    with pytest.raises(ValueError, match="config key 'fuel_rates' needs at least"):
        _compile_cycle(monkeypatch, "fuel_rates", short)
