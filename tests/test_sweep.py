"""Design sweeps (hcvt_mj.sweeps.sweep): the local and the Ray back end give the same rows, a worker
killed mid-sweep costs one row, an interrupted sweep resumes, the outputs and the CLI."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from hcvt_mj.io.sweep_table import TIMING, pareto_front, summary
from hcvt_mj.sweeps.sweep import main, run_sweep
from hcvt_mj.sweeps.backends import LocalBackend, RayBackend, start_local_ray
from hcvt_mj.sweeps.sweep_file import SweepFileError, load_sweep

# 4 designs, a 10 s ramp (a tenth of Fig. 7's): the paper config runs each in about 0.1 s
SMALL = """
    name = "small"
    [parameters]
    "hydrostat.Pmax_MPa" = { values = [30, 40] }
    "hydrostat.Vp_cm3_per_rev" = { values = [18, 22] }
    [[scenarios]]
    kind = "ramp"
    duration = 10.0
    """


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(textwrap.dedent(SMALL))
    return load_sweep(path)


def _csv_rows(path, drop=TIMING):
    """The result file's rows as text, without the wall-time columns."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: v for k, v in r.items() if k not in drop} for r in rows]


def test_local_and_ray_give_the_same_rows(small, tmp_path):
    ray = pytest.importorskip("ray")
    local = run_sweep(small, LocalBackend(2), tmp_path / "local")
    assert [r["verdict"] for r in local.rows] == ["valid"] * 4
    start_local_ray(2)      # on the loopback, as the back end starts its own
    try:
        remote = run_sweep(small, RayBackend(), tmp_path / "ray")
    finally:
        ray.shutdown()
    assert remote.ran == 4
    a, b = _csv_rows(tmp_path / "local/results.csv"), _csv_rows(tmp_path / "ray/results.csv")
    assert a == b and len(a) == 4
    # the designs differ where they should: Vp moves the saturation, Pmax the pressure ratio
    assert a[0]["saturated_s"] != a[1]["saturated_s"]
    assert a[0]["peak_P_over_Pmax"] != a[2]["peak_P_over_Pmax"]
    assert all(float(r["fuel_g"]) > 0 for r in a)
    pq = pytest.importorskip("pyarrow.parquet")     # rerun-sdk brings pyarrow
    table = pq.read_table(tmp_path / "ray/results.parquet")
    assert table.column("peak_P_MPa").to_pylist() == [float(r["peak_P_MPa"]) for r in b]
    assert table.column("strategy.leakage_correction").type == "bool"


# SIGKILL a process 50 ms after it is first seen running (state R): run as a process of its own,
# since a thread of the sweep's process waited for the GIL while the sweep's nice-19 output
# loader held it, starved by the two busy workers, and killed only after the run had ended
KILLER = """
import os, signal, sys, time
stat = f"/proc/{sys.argv[1]}/stat"
while open(stat).read().rsplit(")", 1)[1].split()[0] != "R":
    time.sleep(0.001)
time.sleep(0.05)
os.kill(int(sys.argv[1]), signal.SIGKILL)
"""


def _kill_inside_its_run(pid: int):
    """Kill ``pid`` inside the run just handed to it (KILLER: a 60 s ramp is about 0.7 s of work;
    a worker waiting for a run sleeps in its poll, state S), not before it took it (a worker that
    dies before it says it began a run costs no run: the run goes to another worker). Its CPU
    time is no guide: a worker alone on its core had the CPU time in /proc/PID/stat updated only
    when it blocked, at its run's end. Returns the killer's process."""
    import subprocess
    import sys

    return subprocess.Popen([sys.executable, "-c", KILLER, str(pid)])


def test_a_worker_killed_mid_sweep_costs_its_row_only(tmp_path):
    # 60 s ramps (about 0.7 s of work each), so that the kill lands well inside the run (the
    # 10 s ramps' 0.11-0.15 s left little room for the killer's start and wait)
    path = tmp_path / "small60.toml"
    path.write_text(textwrap.dedent(SMALL).replace("10.0", "60.0"))
    small = load_sweep(path)
    killed, hunters = [], []

    def started(run, pid):
        if run.index == 1 and not killed:
            killed.append(pid)
            hunters.append(_kill_inside_its_run(pid))

    out = run_sweep(small, LocalBackend(2), tmp_path / "out", started=started)
    hunters[0].wait(30)
    verdicts = [r["verdict"] for r in out.rows]
    assert verdicts == ["valid", "worker died", "valid", "valid"]
    assert f"pid {killed[0]}" in out.rows[1]["reason"] and "SIGKILL" in out.rows[1]["reason"]
    assert out.rows[1]["design"] == 1 and out.rows[1]["hydrostat.Vp_cm3_per_rev"] == 22.0
    # resuming runs the row whose worker died again, and only that one
    again = []
    out2 = run_sweep(small, LocalBackend(1), tmp_path / "out",
                     started=lambda run, pid: again.append(run.index))
    assert again == [1] and [r["verdict"] for r in out2.rows] == ["valid"] * 4


def test_a_worker_that_dies_idle_is_replaced_without_losing_a_run(small, tmp_path):
    import multiprocessing

    killed = []

    def started(run, pid):       # when run 0 is handed out, kill the other worker, still idle
        if killed:
            return
        other = [p for p in multiprocessing.active_children() if p.pid != pid]
        assert len(other) == 1, other          # the pool's second worker
        os.kill(other[0].pid, signal.SIGKILL)
        killed.append(other[0].pid)
        stat = Path(f"/proc/{other[0].pid}/stat")

        def state():
            try:
                return stat.read_text().rsplit(")", 1)[1].split()[0]
            except (FileNotFoundError, ProcessLookupError):    # reaped between two looks
                return None

        while state() not in (None, "Z"):
            time.sleep(0.001)                  # dead (its pipe closed), not yet reaped

    out = run_sweep(small, LocalBackend(2), tmp_path / "out", started=started)
    assert len(killed) == 1
    assert [r["verdict"] for r in out.rows] == ["valid"] * 4, [r["reason"] for r in out.rows]


def _descends_from(pid: int, ancestor: int) -> bool:
    while pid > 1:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            return False
        pid = int(stat.rsplit(")", 1)[1].split()[1])     # the parent (field 4 of stat)
        if pid == ancestor:
            return True
    return False


def test_a_ray_worker_killed_mid_run_costs_its_row_only(small, tmp_path):
    ray = pytest.importorskip("ray")
    # 30 s ramps (about 0.3 s of work each), so that a worker is caught in the middle of one
    path = tmp_path / "small30.toml"
    path.write_text(textwrap.dedent(SMALL).replace("10.0", "30.0"))
    killed: list[int] = []

    def hunt() -> None:       # SIGKILL the first of our Ray's workers seen running a run
        while not killed:
            for entry in Path("/proc").iterdir():
                if not entry.name.isdigit():
                    continue
                try:
                    cmd = (entry / "cmdline").read_bytes()
                except OSError:
                    continue
                if cmd.startswith(b"ray::execute") and _descends_from(int(entry.name), os.getpid()):
                    os.kill(int(entry.name), signal.SIGKILL)
                    killed.append(int(entry.name))
                    return
            time.sleep(0.005)

    start_local_ray(2)      # on the loopback, as the back end starts its own
    try:
        hunter = threading.Thread(target=hunt, daemon=True)
        hunter.start()
        out = run_sweep(load_sweep(path), RayBackend(), tmp_path / "out")
    finally:
        killed.append(0)      # stop the hunter, whatever happened
        ray.shutdown()
    verdicts = [r["verdict"] for r in out.rows]
    assert sorted(verdicts) == ["valid"] * 3 + ["worker died"], verdicts
    assert "Ray worker died" in out.rows[verdicts.index("worker died")]["reason"]


def test_an_interrupted_sweep_resumes_and_skips_the_finished_rows(small, tmp_path):
    full = run_sweep(small, LocalBackend(1), tmp_path / "full")
    path = tmp_path / "part" / "results.csv"
    run_sweep(small, LocalBackend(1), tmp_path / "part")
    lines = path.read_text().splitlines(keepends=True)
    # keep the header, runs 0 and 2, and half a line of run 3 (torn by the interruption)
    path.write_text(lines[0] + lines[1] + lines[3] + lines[4][: len(lines[4]) // 2])
    got = []
    resumed = run_sweep(small, LocalBackend(1), tmp_path / "part",
                        started=lambda run, pid: got.append(run.index))
    assert sorted(got) == [1, 3] and resumed.ran == 2
    assert _csv_rows(path) == _csv_rows(tmp_path / "full/results.csv")
    assert [r["run"] for r in full.rows] == [0, 1, 2, 3]


def _twelve_run_sweep(tmp_path, workers: int, lines: int):
    """``hcvt_mj.sweep`` of 12 runs of a 30 s ramp (about 0.3 s each) with ``workers`` workers, in
    a new process group, once its results.csv has ``lines`` lines (or it ended, or 60 s passed):
    (process, sweep file, output folder)."""
    path = tmp_path / "twelve.toml"
    path.write_text(textwrap.dedent(SMALL).replace("[30, 40]", "[30, 35, 40, 45, 50, 55]")
                    .replace("10.0", "30.0"))
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "hcvt_mj.sweep", str(path), "--workers", str(workers),
                          "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True, start_new_session=True)
    results = out / "results.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and p.poll() is None:
        if results.exists() and len(results.read_text().splitlines()) >= lines:
            break
        time.sleep(0.02)
    return p, path, out

def test_ctrl_c_stops_the_sweep_with_its_rows_kept_and_a_rerun_finishes_it(tmp_path):
    p, path, out = _twelve_run_sweep(tmp_path, workers=1, lines=3)   # two finished rows
    results = out / "results.csv"
    os.killpg(p.pid, signal.SIGINT)           # Ctrl-C reaches the whole process group
    err = p.communicate(timeout=60)[1]
    assert p.returncode == 130, err
    assert "run the same command again to resume" in err
    for _ in range(250):                      # and its worker processes are gone (within 5 s)
        try:
            os.killpg(p.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.02)
    else:
        pytest.fail("worker processes outlived the interrupted sweep")
    kept = len(results.read_text().splitlines()) - 1
    assert 2 <= kept < 12
    again = run_sweep(load_sweep(path), LocalBackend(2), out)
    assert again.ran == 12 - kept and [r["verdict"] for r in again.rows] == ["valid"] * 12


def test_a_folder_of_another_sweep_is_refused_unless_restarted(small, tmp_path):
    run_sweep(small, LocalBackend(1), tmp_path / "out")
    other = tmp_path / "other.toml"
    other.write_text(textwrap.dedent(SMALL).replace("[30, 40]", "[30, 45]"))
    with pytest.raises(SweepFileError, match="another sweep"):
        run_sweep(load_sweep(other), LocalBackend(1), tmp_path / "out")
    out = run_sweep(load_sweep(other), LocalBackend(1), tmp_path / "out", restart=True)
    assert out.ran == 4 and out.rows[2]["hydrostat.Pmax_MPa"] == 45.0


def test_refused_and_flagged_runs_are_recorded_and_the_sweep_goes_on(tmp_path):
    text = textwrap.dedent("""
        [parameters]
        "hydrostat.Vm_cm3_per_rev" = { values = [-1, 2, 20] }
        [[scenarios]]
        kind = "ramp"
        duration = 2.0
        """)
    # Vm = -1: the vehicle file's loader refuses it; 2 cm^3/rev: the plausibility checks (Eq. 36:
    # the motor cannot carry the ramp's peak tyre torque at Pmax); 20: the paper's design
    path = tmp_path / "faults.toml"
    path.write_text(text)
    out = run_sweep(load_sweep(path), LocalBackend(2), tmp_path / "out")
    loader, implausible, ok = out.rows
    assert loader["verdict"] == "refused" and "must be positive" in loader["reason"]
    assert implausible["verdict"] == "refused" and "Eq. 36" in implausible["reason"]
    assert implausible["Vm_cm3_per_rev"] == pytest.approx(2.0)     # built, then refused
    assert implausible["peak_P_MPa"] is None
    assert ok["verdict"] == "valid" and ok["flags"] == "" and ok["peak_P_MPa"] > 0
    text_md = (tmp_path / "out/summary.md").read_text()
    assert "## Runs that are not valid" in text_md and "| 0 | 0 | ramp 2 s | refused |" in text_md
    assert {f.name for f in out.files} >= {"results.csv", "summary.md", "tradeoff.png"}
    # forced, the small motor runs: above Pmax, so outside the model's validity, with its flags
    forced = tmp_path / "forced.toml"
    forced.write_text("force = true\n" + text)
    row = run_sweep(load_sweep(forced), LocalBackend(1), tmp_path / "forced").rows[1]
    assert row["verdict"] == "outside validity" and row["flags"] == "pressure forced"
    assert row["peak_P_over_Pmax"] > 1 and "forced: the motor is too small" in row["reason"]


def test_a_run_that_diverges_gets_a_diverged_row(tmp_path, monkeypatch):
    import hcvt_mj.scenarios.ramp.drive as ramp
    from hcvt_mj.sweeps.sweep_run import execute

    def diverge(*args, **kwargs):
        raise ramp.RampDiverged("simulation diverged within the control period ending at sim "
                                "time t = 1.230 s (t_hat = 0.1230): mjWARN_BADQACC")
    monkeypatch.setattr(ramp, "run_ramp", diverge)
    path = tmp_path / "one.toml"
    path.write_text(textwrap.dedent(SMALL))
    row = execute(load_sweep(path).runs()[0])
    assert row["verdict"] == "diverged" and "t = 1.230 s" in row["reason"]
    assert row["K"] > 0 and row["peak_P_MPa"] is None


def test_the_pareto_front_holds_the_rows_no_other_dominates():
    rows = [{"run": i, "design": i, "scenario": "s", "verdict": v, "x": x, "y": y}
            for i, (v, x, y) in enumerate([
                ("valid", 1.0, 5.0), ("valid", 2.0, 2.0), ("valid", 2.0, 2.0),
                ("valid", 3.0, 2.5), ("valid", 4.0, 1.0), ("diverged", 0.0, 0.0),
                ("valid", 1.5, 6.0)])]
    assert [r["run"] for r in pareto_front(rows, "x", "y")] == [0, 1, 2, 4]
    assert pareto_front(rows[5:6], "x", "y") == []
    text = summary("t", [dict(r, reason="why") for r in rows], ["x"], ["s"],
                   ("peak_P_MPa", "saturated_s"))
    assert "| 5 | 5 | s | diverged | why |" in text


def test_cli(small, tmp_path, capsys):
    assert main([str(small.source), "--dry-run"]) == 0
    assert "design 3: hydrostat.Pmax_MPa = 40, hydrostat.Vp_cm3_per_rev = 22" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text('[parameters]\n"hydrostat.P" = { values = [1] }\n')
    assert main([str(bad)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "no such field" in err
    import multiprocessing      # the workers started while the file was read are stopped
    assert multiprocessing.active_children() == []
    assert main([str(small.source), "--address", "auto"]) == 1
    assert main([str(small.source), "--workers", "0"]) == 1
    assert main([str(small.source), "--workers", "2", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr()
    assert "# Sweep: small" in out.out and "[4/4]" in out.err


def test_cycle_rows_carry_the_cycle_runners_figures_and_verdict(tmp_path):
    from hcvt_mj.paper.cycles import load_cycle
    from hcvt_mj.paper.params import ranger
    from hcvt_mj.scenarios.cycle.drive import assess, run_cycle

    path = tmp_path / "cycles.toml"     # the first 30 s of the UDDS: idle, launch, first hill
    path.write_text(textwrap.dedent("""
        [[scenarios]]
        kind = "cycle"
        cycle = "udds"
        transmission = "stock"
        duration = 30.0
        [[scenarios]]
        kind = "cycle"
        cycle = "udds"
        duration = 30.0
        """))
    rows = run_sweep(load_sweep(path), LocalBackend(2), tmp_path / "out").rows
    assert [r["scenario"] for r in rows] == ["udds stock 30 s", "udds cvt 30 s"]
    # the row of a worker process is the cycle runner's own run in this process
    direct = run_cycle(load_cycle("udds").segment(0.0, 30.0), "stock", "paper", "paper", ranger())
    stock = rows[0]
    assert stock["verdict"] == assess(direct, ranger()).status
    assert stock["mpg_us"] == direct.figures["mpg_us"] and 0 < stock["mpg_us"] < 100
    assert stock["fuel_l_per_100km"] == direct.figures["fuel_l_per_100km"]
    assert stock["fuel_g"] > 0 and stock["peak_P_MPa"] == 0.0      # no hydraulic path
    assert stock["held_we_error"] is None
    assert rows[1]["verdict"] in ("valid", "outside validity") and rows[1]["fuel_g"] > 0


def test_the_driveline_losses_are_a_sweep_setting(tmp_path):
    path = tmp_path / "losses.toml"      # the realistic car with ideal parts, and with its losses
    path.write_text(textwrap.dedent("""
        config = "realistic"
        [parameters]
        "losses" = { values = ["none", "realistic"] }
        [[scenarios]]
        kind = "ramp"
        duration = 2.0
        """))
    ideal, lossy = run_sweep(load_sweep(path), LocalBackend(2), tmp_path / "out").rows
    assert (ideal["losses"], lossy["losses"]) == ("none", "realistic")
    # lossless parts: the hydrostat's energy balance closes to the line's compression energy,
    # well under 1 % of the lossy run's loss (0.25 kJ over these 2 s)
    assert abs(ideal["hydrostat_loss_kJ"]) < 0.01 * lossy["hydrostat_loss_kJ"]
    assert lossy["fuel_g"] > ideal["fuel_g"]


def test_the_driveline_losses_reach_the_cycle_scenarios(tmp_path):
    path = tmp_path / "losses.toml"      # the stock truck of the realistic config, ideal and lossy
    path.write_text(textwrap.dedent("""
        config = "realistic"
        [parameters]
        "losses" = { values = ["none", "realistic"] }
        [[scenarios]]
        kind = "cycle"
        cycle = "udds"
        transmission = "stock"
        duration = 30.0
        [[scenarios]]
        kind = "cycle"
        cycle = "udds"
        duration = 30.0
        """))
    stock_ideal, cvt_ideal, stock_lossy, cvt_lossy = run_sweep(
        load_sweep(path), LocalBackend(2), tmp_path / "out").rows
    assert (stock_ideal["losses"], stock_lossy["losses"]) == ("none", "realistic")
    assert stock_lossy["fuel_g"] > stock_ideal["fuel_g"]
    assert cvt_lossy["verdict"] in ("valid", "outside validity")
    # the realistic CVT car with ideal parts is refused (its line would open the relief valve)
    assert cvt_ideal["verdict"] == "refused" and "--config paper" in cvt_ideal["reason"]


@pytest.fixture
def closed_port():
    """A loopback port bound but not listening (held for the test: nothing else can listen on
    it), so a TCP connect to it is refused at once."""
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    try:
        yield s.getsockname()[1]
    finally:
        s.close()


@pytest.mark.parametrize("form", ["127.0.0.1:{}", "ray://127.0.0.1:{}", "auto"])
def test_a_ray_address_where_nothing_answers_is_one_line_before_ray_starts(
        small, tmp_path, capsys, monkeypatch, closed_port, form):
    address = form.format(closed_port)
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{closed_port}")     # what auto resolves to
    try:
        import ray
    except ImportError:
        pass
    else:       # the refusal comes before ray.init, whose own timeouts last minutes
        monkeypatch.setattr(ray, "init", lambda *a, **k: pytest.fail("ray.init was called"))
    out = tmp_path / "o"
    assert main([str(small.source), "--backend", "ray", "--address", address,
                 "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"error: no Ray cluster answers at ") and str(closed_port) in err
    assert "connection refused" in err and not out.exists()
    with pytest.raises(RuntimeError, match="no Ray cluster answers"):   # the API says it too
        run_sweep(small, RayBackend(address), tmp_path / "api")


@pytest.mark.parametrize("address", ["head", "ray://", "head:port", "head:70000", "http://h:1"])
def test_a_malformed_ray_address_is_refused_in_one_line(small, capsys, address):
    assert main([str(small.source), "--backend", "ray", "--address", address]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "expected HOST:PORT" in err, err


def test_the_swash_plate_loop_crossover_is_a_sweep_setting(tmp_path):
    from hcvt_mj.sweeps.sweep_run import inputs

    text = """
        config = "realistic"
        {setting}
        [parameters]
        {parameter}
        [[scenarios]]
        kind = "ramp"
        duration = 2.0
        [[scenarios]]
        kind = "cycle"
        cycle = "udds"
        duration = 5.0
        """
    path = tmp_path / "plate.toml"
    path.write_text(textwrap.dedent(text.format(
        setting="", parameter='"plate_bandwidth_rad_s" = { values = [5.0, 20.0] }')))
    sweep = load_sweep(path)
    ramps = [r for r in sweep.runs() if r.scenario.kind == "ramp"]
    # no cycle run: its row says the setting is not the cycle's (no such loop); the ramp's row
    # says the crossover the run used
    assert [inputs(r)["plate_bandwidth_rad_s"] for r in sweep.runs()] == [5.0, None, 20.0, None]
    slow, fast = (run_sweep(load_sweep(path), LocalBackend(2), tmp_path / "swept").rows[i]
                  for i in (0, 2))
    default = tmp_path / "default.toml"       # the setting left out: the ramp's own 10 rad/s
    default.write_text(textwrap.dedent(text.format(setting="", parameter="")))
    ten = tmp_path / "ten.toml"
    ten.write_text(textwrap.dedent(text.format(setting="plate_bandwidth_rad_s = 10.0",
                                               parameter="")))
    rows = {p.stem: run_sweep(load_sweep(p), LocalBackend(1), tmp_path / p.stem).rows[0]
            for p in (default, ten)}
    figures = ("peak_P_MPa", "held_we_error", "saturated_s", "hydrostat_loss_kJ", "fuel_g")
    assert [rows["default"][k] for k in figures] == [rows["ten"][k] for k in figures]
    assert rows["default"]["plate_bandwidth_rad_s"] == rows["ten"]["plate_bandwidth_rad_s"] == 10.0
    assert all(r["verdict"] == "valid" for r in (slow, fast, *rows.values()))
    # the setting reaches the loop: a slower one holds the engine speed less tightly
    assert slow["held_we_error"] > rows["ten"]["held_we_error"] > fast["held_we_error"]
    # the paper config's rigid line has no loop unless one is asked for
    paper = tmp_path / "paper.toml"
    paper.write_text(textwrap.dedent(text.format(setting="", parameter="")).replace(
        'config = "realistic"', 'config = "paper"'))
    assert inputs(load_sweep(paper).runs()[0])["plate_bandwidth_rad_s"] == 0.0


def test_workers_stop_when_the_sweeps_process_is_killed(tmp_path):
    """The workers stop after their run when the sweep's process is gone (a forked worker holds
    copies of the pipe ends of the workers forked before it), quietly, not wait forever."""
    p, _, _ = _twelve_run_sweep(tmp_path, workers=2, lines=2)   # the workers are at work
    assert p.poll() is None, "the sweep ended before it could be killed"
    os.kill(p.pid, signal.SIGKILL)            # the sweep's process only, not its workers
    p.wait()
    # each worker ends its run (0.3 s here, a few s on a loaded machine) and stops within 1 s
    # of that (its poll for the sweep's process); 60 s only bounds a hang
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            os.killpg(p.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        os.killpg(p.pid, signal.SIGKILL)
        pytest.fail("worker processes outlived the killed sweep")
    assert "Traceback" not in p.stderr.read()     # the workers share the sweep's stderr
