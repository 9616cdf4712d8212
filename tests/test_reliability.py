"""Refusing what cannot be right: timestep limits, implausible designs, verdicts, signals.

The named cases run ``hcvt ramp`` as a subprocess and assert its exit status and its one-line
message (0 valid, 1 bad input, 2 diverged, 3 outside the model's validity, 143 SIGTERM)."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hcvt_mj.paper.engine import ranger_2_3l
from hcvt_mj.paper.params import RPM, ranger
from hcvt_mj.paper.plausibility import (DesignImplausible, check_design, check_line,
                                        check_road_friction, refuse)
from hcvt_mj.run import verdict as vd
from hcvt_mj.scenarios.ramp.drive import main
from test_design_file import _ranger_raw, _write

pytest_plugins = ["pytester"]      # test_a_child_process_is_ended_when_its_test_fails
REPO = Path(__file__).resolve().parents[1]
DESIGN = ranger()
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


def hcvt(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``python -m hcvt_mj ramp ARGS`` in ``cwd`` (subprocess.run kills it on timeout or error)."""
    return subprocess.run([sys.executable, "-m", "hcvt_mj", "ramp", *args], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=timeout)


def one_error_line(stderr: str) -> str:
    """The stderr of a refused run: exactly one non-empty line, starting 'error: '."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    return lines[0]


def vehicle(tmp_path: Path, **changes: object) -> Path:
    """The Ranger's file with ``section__field=value`` changes."""
    raw = _ranger_raw()
    for key, value in changes.items():
        section, field = key.split("__")
        raw[section][field] = value
    return _write(tmp_path / "car.toml", raw)


# --- the named cases, through the CLI -----------------------------------------------------------

def test_realistic_at_5_ms_is_refused_with_the_tightest_limit_and_the_fix(tmp_path):
    r = hcvt("--config", "realistic", "--dt", "0.005", "--no-record", cwd=tmp_path)
    assert r.returncode == 1
    line = one_error_line(r.stderr)
    # the tightest: the motor's loss torques as a damper, 2 J / c, c dominated by the slope of
    # Wilson's Coulomb term at the relief pressure, Cf Vm Prelief / wsmooth = 0.0537 * 3.18e-6 m^3/rad
    # * 40 MPa / 10 rad/s = 0.683 N m s/rad (0.717 with the viscous and hydrodynamic slopes), on the
    # motor shaft's 1.04e-3 kg m^2: 2.90 ms, below the line's 2 / w_h = 3.07 ms; and a timestep that
    # meets every limit and divides the 10 ms control period
    assert "stable limit 0.002899 s" in line and "motor losses" in line and "--dt 0.0025" in line


def test_a_vehicle_with_pmax_of_0_01_mpa_is_refused_and_forced_runs_outside_validity(tmp_path):
    car = vehicle(tmp_path, hydrostat__Pmax_MPa=0.01)
    r = hcvt("--vehicle", str(car), "--no-record", cwd=tmp_path)
    assert r.returncode == 1
    line = one_error_line(r.stderr)
    assert "hydrostat.Pmax_MPa = 0.01 MPa is outside 5 .. 60 MPa" in line and "--force" in line
    r = hcvt("--vehicle", str(car), "--no-record", "--force", "--duration", "5",
             "--json", "v.json", cwd=tmp_path)
    assert r.returncode == 3, r.stderr
    assert "FORCED: hydrostat.Pmax_MPa" in r.stdout and "FLAG pressure" in r.stdout
    got = json.loads((tmp_path / "v.json").read_text())["verdict"]
    assert got["verdict"] == "outside validity" and got["exit_status"] == 3
    assert [f["name"] for f in got["flags"]] == ["pressure"]
    assert got["flags"][0]["value"] > 100 * got["flags"][0]["limit"]   # 8.7 MPa against 0.01


def test_a_road_of_friction_0_1_ends_outside_validity_with_slip_and_hunting(tmp_path):
    r = hcvt("--road-friction", "0.1", "--no-record", "--json", "v.json", cwd=tmp_path)
    assert r.returncode == 3, r.stderr
    flags = {f["name"]: f for f in json.loads((tmp_path / "v.json").read_text())["verdict"]["flags"]}
    assert {"tyre_slip", "gear_hunting"} <= set(flags)
    assert flags["tyre_slip"]["value"] > flags["tyre_slip"]["limit"]
    assert "FLAG tyre_slip" in r.stdout and "verdict: outside validity" in r.stdout


def test_the_default_ramp_is_valid_and_says_so(tmp_path):
    r = hcvt("--no-record", "--json", "v.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "v.json").read_text())
    assert doc["verdict"]["verdict"] == "valid" and doc["verdict"]["flags"] == []
    assert doc["run"]["shifts"] == 4 and doc["run"]["max_abs_P_over_Pmax"] < 1
    assert "verdict: valid" in r.stdout
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def _realistic_ramp_until(progress: str, rrd, spawn) -> subprocess.Popen:
    """``hcvt ramp --config realistic`` recording to ``rrd``, once its progress line (one per
    tenth of the run off a terminal) starting with ``progress`` has come."""
    proc = spawn([sys.executable, "-m", "hcvt_mj", "ramp", "--config", "realistic", "--out",
                  str(rrd)], cwd=rrd.parent, env=ENV, stdout=subprocess.PIPE,
                 stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:
        if line.startswith(progress):
            break
    return proc

def test_sigterm_mid_run_ends_the_run_like_ctrl_c_with_a_readable_recording(tmp_path, spawn):
    from rerun.chunk import RrdReader

    rrd = tmp_path / "ramp.rrd"
    proc = _realistic_ramp_until(" 20 %", rrd, spawn)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    lines = [line for line in err.splitlines() if line.strip() and "%" not in line]
    assert lines == [f"interrupted by SIGTERM; the recording {rrd} holds the run up to then"]
    assert len(RrdReader(rrd).store()) > 0     # the footer is written: the file opens
    from test_recording import _scalars
    t, _ = _scalars(rrd)["ramp/alpha"]
    # the signal came after 20 s of the ramp; everything computed up to it is in the file
    assert t[-1] >= 20.0 - 0.01



def _complete_frames(rrd: Path, copy: Path) -> Path:
    """``rrd``, or where the kill cut Rerun's writer in the middle of a frame (the reader then
    refuses the whole file: "Message payload (start S, length L) exceeds file size"), a copy cut
    before that frame's 16-byte header (kind and length, u64 each): the frames written whole."""
    from test_recording import _scalars

    try:
        _scalars(rrd)
        return rrd
    except RuntimeError as e:
        cut = re.search(r"payload \(start (\d+), length \d+\) exceeds file size", str(e))
        if cut is None:
            raise
    copy.write_bytes(rrd.read_bytes()[:int(cut.group(1)) - 16])
    return copy


def test_sigkill_mid_run_loses_at_most_one_recorder_block(tmp_path, spawn):
    # a killed run cannot close its file: what it sent before is on disk, at least every
    # MAX_CHUNK_SECONDS of sim time (the file has no footer, so it is read as a stream)
    from hcvt_mj.io.recording import MAX_CHUNK_SECONDS
    from hcvt_mj.run.loop import CONTROL_DT
    from test_recording import _scalars

    rrd = tmp_path / "ramp.rrd"
    proc = _realistic_ramp_until(" 40 %", rrd, spawn)
    proc.kill()
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    t, _ = _scalars(_complete_frames(rrd, tmp_path / "complete.rrd"))["ramp/alpha"]
    # 40 s of the ramp were done when the line came; the last block sent holds the samples up to
    # at most one block (and one control update) before that
    assert t[-1] >= 40.0 - MAX_CHUNK_SECONDS - CONTROL_DT

def test_spawn_without_a_display_fails_at_once(tmp_path):
    env = {k: v for k, v in ENV.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run([sys.executable, "-m", "hcvt_mj", "ramp", "--spawn"], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert "--spawn needs a display" in one_error_line(r.stderr)
    assert not (tmp_path / "logs").exists()    # refused before anything was written


# --- every bad input: status 1 and one line, never a traceback (in process: faster) --------------

BAD_FILES = {
    "one gear": ({"gearbox__ratios": [1.0], "gearbox__upshift_mph": []},
                 "1 gear ratios but 4 upshift speeds"),
    "one gear, four upshifts": ({"gearbox__ratios": [1.0]},
                                "'gearbox.upshift_mph' must be a list of 0 speeds"),
    "tau 1 ms": ({"nominal__tau_s": 1e-3}, "nominal.tau_s = 0.001 s makes the ramp accelerate"),
    "rh 1e-30": ({"pitch_radii_mm__rh": 1e-30}, "pitch_radii_mm.rh = 1e-30 mm is outside"),
    "mass 10**400": ({"vehicle__mass_kg": 10**400}, "integer of 401 digits"),
    "ascending gears": ({"gearbox__ratios": [0.79, 1.0, 1.5, 2.2, 3.72]}, "must descend"),
    "rs 1000 mm": ({"pitch_radii_mm__rs": 1000.0}, "the planetary cannot mesh"),
    "nd 1e-6": ({"differential__nd": 1e-6}, "differential.nd = 1e-06 is outside"),
    "Cm off": ({"centre_distances_mm__Cm": 60.0}, "Eq. 37 fails"),
    "mass 1e30": ({"vehicle__mass_kg": 1e30}, "vehicle.mass_kg = 1e+30 kg is outside"),
}


@pytest.mark.parametrize("name", BAD_FILES)
def test_a_bad_vehicle_file_is_one_line_and_status_1(name, tmp_path, capsys):
    changes, text = BAD_FILES[name]
    assert main(["--vehicle", str(vehicle(tmp_path, **changes)), "--no-record",
                 "--duration", "1"]) == 1
    assert text in one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize("args, text", [
    (["--dt", "1e-300"], "timestep 1e-300 s would take 1.01e+302 steps"),
    (["--dt", "1e-7"], "would take 1.01e+09 steps"),          # 1e9 steps: refused, not started
    (["--dt", "0.0015"], "must be a whole number of timesteps"),   # 10 ms / 1.5 ms
    (["--dt", "0.005"], "validated limit 0.0025 s of the drivetrain's couplings"),
    (["--vehicle", "/dev/zero"], "not a regular file"),        # refused before it is read
    (["--out", "/dev/full"], "cannot write the recording /dev/full"),
    (["--road-friction", "-1"], "the road friction must be a positive number"),
    (["--road-friction", "5"], "road friction = 5 is outside"),
    (["--duration", "1000"], "duration must be in"),
    # a negative duration is refused before the step count, which it would otherwise defeat
    # (hypothesis found --duration -1 --dt 1e-300 reaching the couplings' 1 / dt^2)
    (["--duration", "-1", "--dt", "1e-300"], "duration must be in"),
])
def test_a_bad_command_line_is_one_line_and_status_1(args, text, tmp_path, capsys):
    if args[0] == "--out" and not Path("/dev/full").exists():
        pytest.skip("no /dev/full on this system")
    assert main(args + ([] if args[0] == "--out" else ["--no-record"])) == 1
    assert text in one_error_line(capsys.readouterr().err)


def test_a_directory_as_the_recording_or_json_is_refused(tmp_path, capsys):
    assert main(["--out", str(tmp_path)]) == 1
    assert "is a directory" in one_error_line(capsys.readouterr().err)
    assert main(["--no-record", "--json", str(tmp_path)]) == 1
    assert "is a directory" in one_error_line(capsys.readouterr().err)


def test_a_run_that_diverges_anyway_exits_2_with_a_diverged_verdict(monkeypatch, tmp_path, capsys):
    import hcvt_mj.scenarios.ramp.drive as ramp

    def diverge(*args, **kwargs):
        raise ramp.RampDiverged("simulation diverged within the control period ending at sim "
                                "time t = 1.000 s: mjWARN_BADQACC")
    monkeypatch.setattr(ramp, "run_ramp", diverge)
    assert main(["--no-record", "--json", str(tmp_path / "v.json")]) == 2
    assert "sim time t = 1.000 s" in one_error_line(capsys.readouterr().err)
    got = json.loads((tmp_path / "v.json").read_text())["verdict"]
    assert got["verdict"] == "diverged" and got["exit_status"] == 2


def test_the_library_run_at_an_unstable_timestep_diverges_rather_than_passing():
    # run_ramp itself does not refuse (validation scripts probe beyond the limits): the realistic
    # car at 10 ms, 3x the line's limit, blows up while settling and says so
    import warnings

    from hcvt_mj.scenarios.ramp.drive import RampDiverged, build_ramp_model, run_ramp

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # the plugin's start-up warning and MuJoCo's NaN
        model = build_ramp_model("realistic", DESIGN, 0.01)
        with pytest.raises(RampDiverged, match="at timestep 0.01 s"):
            run_ramp("realistic", DESIGN, model=model, duration=1.0)


# --- the stability module ----------------------------------------------------------------------

def test_the_lines_limit_moves_with_the_bulk_modulus_and_refuses_1e11_at_1_ms():
    from hcvt_mj.model.hydrostat import Line
    from hcvt_mj.model.stability import TimestepError, check_timestep
    from hcvt_mj.scenarios.ramp.drive import build_ramp_model

    def with_beta(beta):
        def edit(spec):
            [plugin] = [p for p in spec.plugins if p.name == "hydrostat"]
            plugin.config = {**plugin.config, "beta": repr(beta)}
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return build_ramp_model("realistic", DESIGN, 1e-3, edit=edit)

    check_timestep(with_beta(Line().beta), 0.01)          # the default oil at 1 ms: fine
    with pytest.raises(TimestepError, match=r"stable limit 0\.000376 s .* use --dt 0\.00037037 "):
        # w_h grows as sqrt(beta): 1e11 / 1.5e9 = 66.7, 3.070 ms / sqrt(66.7) = 0.376 ms; the fix
        # is the largest divisor of the 10 ms control period below it, 10 ms / 27
        check_timestep(with_beta(1e11), 0.01)
    assert check_line(1e11, Line().V0)[0].field == "beta (bulk modulus)"
    assert check_line(Line().beta, Line().V0) == []


def test_a_stiff_line_is_judged_at_the_timestep_asked_for_not_at_mujocos_default(tmp_path):
    from hcvt_mj.model.stability import TimestepError
    from hcvt_mj.paper.params import load_design
    from hcvt_mj.scenarios.ramp.drive import checked_ramp_model

    # a 200 cm^3/rev motor: w_h = 5418 rad/s, limit 2 / w_h = 0.369 ms; its loss torques, ten times
    # the standard motor's slope on the same shaft inertia, are tighter still (0.250 ms). The car
    # builder compiles the spec once for its masses before the runner sets the timestep; that
    # compile must not be judged at MuJoCo's default 2 ms (it was, refusing every timestep)
    big = load_design(vehicle(tmp_path, hydrostat__Vm_cm3_per_rev=200.0))
    model, _ = checked_ramp_model("realistic", big, dt=2e-4, duration=1.0, force=True)
    assert model.opt.timestep == 2e-4
    with pytest.raises(TimestepError, match=r"stable limit 0\.0002497 s of the motor losses"):
        checked_ramp_model("realistic", big, dt=1e-3, duration=1.0, force=True)


def test_the_plugins_own_stability_warning_is_an_error():
    from hcvt_mj.model.stability import TimestepError, plugin_instability_is_an_error
    from test_hydrostat_plugin import bench    # the plugin's test bench, compiled

    with pytest.raises(TimestepError, match="exceeds the stability limit"):
        with plugin_instability_is_an_error():
            bench(timestep=0.01)


# --- plausibility --------------------------------------------------------------------------------

def test_the_ranger_is_plausible_in_every_bound():
    assert check_design(DESIGN, peak_tyre_torque_needed=123.3) == []


def test_impossible_findings_cannot_be_forced_and_implausible_ones_can():
    ascending = dataclasses.replace(DESIGN, gear_ratios=tuple(reversed(DESIGN.gear_ratios)))
    with pytest.raises(DesignImplausible, match="impossible design: gearbox.ratios"):
        refuse(check_design(ascending), force=True)
    bluff = dataclasses.replace(DESIGN, vehicle=dataclasses.replace(DESIGN.vehicle,
                                                                    drag_coefficient=3.0))
    with pytest.raises(DesignImplausible, match="--force"):
        refuse(check_design(bluff), force=False)
    assert [f.field for f in refuse(check_design(bluff), force=True)] == ["vehicle.drag_coefficient"]


def test_eq36_flags_a_motor_too_small_for_the_runs_peak_torque():
    # the Ranger's motor carries Vm Pmax nd / (2 nh nr) per tyre (Eq. 36): ask for 1 % more
    from hcvt_mj.paper.design_rules import peak_tyre_torque

    T = float(peak_tyre_torque(DESIGN.hydrostat.Vm, DESIGN.hydrostat.Pmax, DESIGN.ratios()))
    assert check_design(DESIGN, peak_tyre_torque_needed=0.99 * T) == []
    [f] = check_design(DESIGN, peak_tyre_torque_needed=1.01 * T)
    assert f.field == "hydrostat.Vm_cm3_per_rev" and f.forceable


def test_the_planetary_within_rounding_passes_and_a_tenth_of_a_mm_off_fails():
    r = DESIGN.radii
    fine = dataclasses.replace(DESIGN, radii=dataclasses.replace(r, ra=r.ra + 0.02e-3))
    off = dataclasses.replace(DESIGN, radii=dataclasses.replace(r, ra=r.ra + 0.1e-3))
    assert check_design(fine) == []
    assert [f.field for f in check_design(off)][0] == "pitch_radii_mm.ra"


def test_road_friction_bounds():
    assert check_road_friction(1.0) == [] and check_road_friction(0.1) == []
    assert not check_road_friction(float("nan"))[0].forceable
    assert check_road_friction(3.0)[0].forceable


# --- verdict ---------------------------------------------------------------------------------------

def _assess(**over):
    t = np.arange(0.0, 60.0, 0.01)
    base = dict(P=np.full(t.size, -5e6), Pmax=40e6, relief=np.zeros(t.size),
                slip=np.full(t.size, 1e-4), engine_speed=np.full(t.size, 2500 * RPM),
                Nt=np.where(t < 30, 3.72, 2.2), engine=ranger_2_3l())
    base.update(over)
    return vd.assess(t, **base)


def test_a_clean_run_is_valid_with_exit_0():
    v = _assess()
    assert v.status == vd.VALID and v.exit_status == 0 and v.flags == ()


@pytest.mark.parametrize("change, name", [
    (dict(relief=np.r_[np.zeros(100), np.ones(5900)]), "relief"),
    (dict(P=np.full(6000, -41e6)), "pressure"),
    (dict(slip=np.r_[np.full(5999, np.nan), 0.06]), "tyre_slip"),
    (dict(engine_speed=np.full(6000, 6100 * RPM)), "engine_overspeed"),
    (dict(engine_speed=np.full(6000, 400 * RPM)), "engine_stall"),
    (dict(Nt=np.where(np.arange(6000) // 200 % 2, 3.72, 2.2)), "gear_hunting"),  # every 2 s
])
def test_each_flag_is_raised_beyond_its_limit_with_exit_3(change, name):
    v = _assess(**change)
    assert [f.name for f in v.flags] == [name] and v.exit_status == 3


def test_values_at_the_limits_raise_no_flag():
    # at the limit, not beyond: slip 5 %, the plugin's clamp |P| = Pmax exactly, 6000 rpm, 20/min
    v = _assess(slip=np.full(6000, 0.05), P=np.full(6000, 40e6), engine_speed=np.full(6000, 6000 * RPM),
                Nt=np.where(np.arange(6000) // 300 % 2, 3.72, 2.2))
    assert v.flags == ()


def test_a_forced_design_is_outside_validity_even_without_flags():
    v = _assess(forced=("vehicle.mass_kg = 1e+05 kg is outside 200 .. 40000 kg",))
    assert v.status == vd.OUTSIDE and any(line.startswith("  FORCED:") for line in v.lines())


def test_trace_missed_follows_the_epa_two_second_rule():
    t = np.arange(0.0, 30.0, 0.1)
    ref = np.full(t.size, 10.0)
    short = ref + np.where((t >= 10) & (t < 11.5), 2.0, 0.0)     # 2 m/s > 2 mph for 1.5 s
    long = ref + np.where((t >= 10) & (t < 13.0), 2.0, 0.0)      # ... for 3 s
    assert vd.trace_missed(t, short, ref) is None
    flag = vd.trace_missed(t, long, ref)
    assert flag is not None and flag.value == pytest.approx(3.0, abs=0.11)   # one sample
    assert _assess(extra=(flag,)).exit_status == 3


def test_shifts_per_minute_counts_the_busiest_minute():
    t = np.arange(0.0, 300.0, 0.1)
    Nt = np.full(t.size, 3.72)
    Nt[(t > 100) & (t < 130)] = np.where(np.arange(np.count_nonzero((t > 100) & (t < 130))) // 10 % 2,
                                         2.2, 3.72)            # a shift a second for 30 s
    assert vd.shifts_per_minute(t, Nt) == pytest.approx(30, abs=1)


# --- signals, files and test hygiene ---------------------------------------------------------------

def test_the_recorder_gets_a_block_at_least_every_5_s_of_sim_time():
    # a recorder asking for 25 s chunks still gets one every 5 s (what a killed run may lose)
    from hcvt_mj.io.recording import MAX_CHUNK_SECONDS
    from hcvt_mj.scenarios.ramp.drive import run_ramp

    class Blocks:
        chunk_seconds = 25.0
        spans: list[float] = []

        def columns(self, t, values, *, qpos=None, qvel=None):
            self.spans.append(float(t[-1] - t[0]))

    rec = Blocks()
    run_ramp("paper", DESIGN, duration=12.0, recorder=rec)
    # samples every 10 ms: a block of 5 s holds 500 samples spanning 4.99 s
    assert len(rec.spans) == 3 and max(rec.spans) <= MAX_CHUNK_SECONDS


def test_the_rerun_recorder_refuses_chunks_longer_than_5_s(tmp_path):
    from hcvt_mj.io.recording import RampRecorder

    with pytest.raises(ValueError, match="at most 5 s"):
        RampRecorder(None, tmp_path / "x.rrd", chunk_seconds=25.0)


@pytest.mark.parametrize("log", [None, "mj.log"])
def test_no_mujoco_log_file_lands_in_the_working_directory(tmp_path, log):
    # a model that warns (a timestep beyond the plugin's limit, then a NaN): MuJoCo's default
    # handler would append both to ./MUJOCO_LOG.TXT; with HCVT_MUJOCO_LOG it writes there instead
    code = ("import warnings, mujoco; warnings.simplefilter('ignore')\n"
            "from test_hydrostat_plugin import bench\n"
            "m = bench(timestep=0.01); d = mujoco.MjData(m); d.qvel[:] = float('nan')\n"
            "mujoco.mj_step(m, d)\n")
    env = {**ENV, "PYTHONPATH": f"{REPO}{os.pathsep}{REPO / 'tests'}"}
    env.pop("HCVT_MUJOCO_LOG", None)
    if log:
        env["HCVT_MUJOCO_LOG"] = str(tmp_path / "elsewhere" / log)
        (tmp_path / "elsewhere").mkdir()
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True, timeout=60,
                   capture_output=True)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    if log:
        assert "stability limit" in (tmp_path / "elsewhere" / log).read_text()



def test_a_child_process_is_ended_when_its_test_fails(pytester):
    # an inner test starts a child that would run for a minute, then fails; after the inner
    # run the child must be gone (the spawn fixture of tests/conftest.py)
    pytester.makeconftest((REPO / "tests" / "conftest.py").read_text())
    pidfile = pytester.path / "pid"
    pytester.makepyfile(test_inner=f"""
        import sys
        def test_fails(spawn):
            p = spawn([sys.executable, "-c", "import time; time.sleep(60)"])
            open({str(pidfile)!r}, "w").write(str(p.pid))
            assert False
    """)
    result = pytester.runpytest_subprocess("-p", "no:randomly", timeout=60)
    result.assert_outcomes(failed=1)
    pid = int(pidfile.read_text())
    with pytest.raises(ProcessLookupError):   # reaped: no such process (not even a zombie)
        os.kill(pid, 0)



def test_sigterm_ends_a_drive_cycle_like_ctrl_c(tmp_path, spawn):
    proc = spawn([sys.executable, "-m", "hcvt_mj", "cycle", "udds", "--no-record"], cwd=tmp_path,
                 env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:            # the progress lines (one per tenth off a terminal)
        if line.startswith(" 10 %"):
            break
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert [line for line in err.splitlines() if line.strip() and "%" not in line] == [
        "interrupted by SIGTERM"]


def test_a_cycle_usage_error_is_one_line_and_status_1(tmp_path):
    r = subprocess.run([sys.executable, "-m", "hcvt_mj", "cycle", "udds", "--dt", "x"],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert "invalid float value: 'x'" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_loss_torques_too_stiff_for_the_timestep_are_refused_before_they_reset_the_run():
    # found by the property tests: Wilson's viscous drag Cv mu V = 1e7 x 0.26 x 3.18e-6 = 8.3
    # N m s/rad on the bench's ~1e-3 kg m^2 shafts is explicit damping of rate 8300/s, unstable
    # at 1 ms (MuJoCo resets the state); Cv = 1e5 with the ISO VG 46 viscosity 0.026 Pa s is
    # 1000 x below it (the property tests found it with mu = 26 Pa s, which the plugin now
    # refuses: no hydraulic oil is that thick)
    import mujoco

    from hcvt_mj.model.stability import TimestepError, check_timestep
    from test_plugin_config import compile_with

    with pytest.raises(TimestepError, match=r"beyond the stable limit .* of the (pump|motor) losses"):
        check_timestep(compile_with({"Cv": "1e7", "mu": "0.26"}), 1e-3)
    model = compile_with({"Cv": "1e5", "mu": "0.026"})
    check_timestep(model, 1e-3)
    data = mujoco.MjData(model)
    data.ctrl[model.actuator("pump").id] = 1.0
    mujoco.mj_step(model, data, 1000)
    assert data.time == pytest.approx(1.0) and data.warning.number.sum() == 0
