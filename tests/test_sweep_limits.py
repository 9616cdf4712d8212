"""A sweep's size is judged before it starts: its runs (and, by default, its estimated time)
against --max-runs, its workers against the CPUs, and its errors never show the content of a
file it points at (hcvt_mj.sweeps.sweep_file.check_size, hcvt_mj.sweeps.sweep.workers_for).

The tester's cases run ``hcvt sweep`` in a child under 4 GB of address space and a timeout."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from hcvt_mj.sweeps import sweep_file
from hcvt_mj.sweeps.sweep import workers_for
from hcvt_mj.sweeps.sweep_file import SweepFileError, check_size, load_sweep
from limited_cli import hcvt, one_error_line


def _sweep(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


GRID_1000_X_1000 = """
    [parameters]
    "hydrostat.Pmax_MPa" = { min = 30, max = 45, n = 1000 }
    "differential.nd" = { min = 3, max = 4, n = 1000 }
    """
THREE = """
    [parameters]
    "hydrostat.Pmax_MPa" = { values = [30, 35, 40] }
    """
SECRET = "hunter2:x:0:0:hunter2:/home/hunter2:/bin/sh"   # the first line of a passwd file


def test_a_1000_by_1000_grid_is_refused_up_front_with_the_fix(tmp_path):
    """Before, it started a 6.6-day run and gave its estimate only after the first run."""
    r = hcvt("sweep", str(_sweep(tmp_path, GRID_1000_X_1000)), cwd=tmp_path)
    assert r.returncode == 1
    line = one_error_line(r.stderr)
    assert "1000 x 1000 = 1000000 designs" in line and "--max-runs 1000000" in line
    assert not (tmp_path / "logs").exists()            # nothing ran, nothing written


def test_a_grid_of_a_trillion_points_is_refused_before_it_is_expanded(tmp_path):
    text = '[parameters]\n"hydrostat.Pmax_MPa" = { min = 30, max = 45, n = 1000000000000 }\n'
    r = hcvt("sweep", str(_sweep(tmp_path, text)), "--dry-run", cwd=tmp_path)
    assert r.returncode == 1 and "n = 1000000000000 points" in one_error_line(r.stderr)


def test_a_hypercube_of_a_billion_samples_is_refused_before_it_is_drawn(tmp_path):
    text = """
        [sampling]
        method = "lhs"
        samples = 1000000000
        [parameters]
        "hydrostat.Pmax_MPa" = { min = 30, max = 45 }
        """
    r = hcvt("sweep", str(_sweep(tmp_path, text)), "--dry-run", cwd=tmp_path)
    assert r.returncode == 1 and "samples = 1000000000 designs" in one_error_line(r.stderr)


def test_workers_above_the_cpus_are_capped_and_the_output_says_so(tmp_path):
    """Before, --workers 1000 forked 998 processes on 2 cores."""
    from hcvt_mj.sweeps.backends import usable_cpus

    r = hcvt("sweep", str(_sweep(tmp_path, THREE)), "--workers", "1000", "--dry-run", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    cpus = usable_cpus()
    assert f"--workers 1000 is more than the {cpus} CPUs this process may use: running {cpus} " \
           "workers" in r.stderr
    assert f"on {cpus} worker" in r.stderr


def test_workers_for_caps_at_the_cpus_and_refuses_below_one():
    assert workers_for(None, 2) == (2, "")
    assert workers_for(1, 2) == (1, "")
    n, note = workers_for(1000, 2)
    assert n == 2 and "--workers 1000" in note
    with pytest.raises(ValueError, match="at least 1, got 0"):
        workers_for(0, 2)


@pytest.mark.parametrize("where", ["cycle", "vehicle"])
def test_an_error_never_shows_the_content_of_a_file_the_sweep_points_at(tmp_path, where):
    secret = tmp_path / "passwd"
    secret.write_text(f"{SECRET}\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n")
    text = (f'[[scenarios]]\nkind = "cycle"\ncycle = "passwd"\n' if where == "cycle"
            else 'vehicle = "passwd"\n')
    r = hcvt("sweep", str(_sweep(tmp_path, text)), "--dry-run", cwd=tmp_path)
    assert r.returncode == 1
    line = one_error_line(r.stderr)
    assert "hunter2" not in line and "daemon" not in line and "passwd" in line


def test_a_sweep_file_beyond_1_mib_a_device_or_a_fifo_is_refused(tmp_path):
    import os

    from hcvt_mj.paper.params import DesignFileError, read_vehicle_file

    with pytest.raises(SweepFileError, match="not a regular file"):
        load_sweep("/dev/zero")
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)          # open() would wait for a writer forever
    with pytest.raises(SweepFileError, match="not a regular file"):
        load_sweep(fifo)
    with pytest.raises(DesignFileError, match="not a regular file"):
        read_vehicle_file(fifo)
    with pytest.raises(DesignFileError, match="not a regular file"):
        read_vehicle_file(tmp_path)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(SweepFileError, match="larger than 1 MiB"):
        load_sweep(big)


def test_max_runs_raises_the_cap_and_the_estimate_is_stated(tmp_path):
    sweep = load_sweep(_sweep(tmp_path, THREE))
    line = check_size(sweep, 2, None)
    # 3 ramps of 100 s at 20 x real time and 1 s of build each, on 2 workers: 9 s
    assert line.startswith("3 runs (3 designs x 1 scenarios), about 9 s on 2 workers")
    with pytest.raises(SweepFileError, match="more than 2 runs; give --max-runs 3"):
        check_size(sweep, 2, 2)
    assert check_size(sweep, 2, 3) == line


def test_an_estimate_beyond_a_day_is_refused_unless_max_runs_is_given(tmp_path, monkeypatch):
    sweep = load_sweep(_sweep(tmp_path, THREE))
    monkeypatch.setattr(sweep_file, "ESTIMATE_RTF", 1e-3)   # each ramp 1e5 s: 42 h on 2 workers
    with pytest.raises(SweepFileError, match="more than 24 h; give --max-runs 3"):
        check_size(sweep, 2, None)
    assert "about 41.7 h on 2 workers" in check_size(sweep, 2, 3)   # 3 x 1e5 s / 2 + 1.5 s


def test_max_runs_below_one_is_refused(tmp_path):
    r = hcvt("sweep", str(_sweep(tmp_path, THREE)), "--max-runs", "0", "--dry-run", cwd=tmp_path)
    assert r.returncode == 1 and "--max-runs must be at least 1, got 0" in one_error_line(r.stderr)


def test_a_timestep_past_the_step_cap_is_refused_before_the_runs(tmp_path):
    sweep = load_sweep(_sweep(tmp_path, "dt = 1e-9\n" + textwrap.dedent(THREE)))
    with pytest.raises(SweepFileError, match=r"dt: ramp: timestep 1e-09 s would take 1e\+11 steps"):
        check_size(sweep, 2, None)


def test_a_vehicle_file_beyond_1_mib_is_refused_after_a_bounded_read(tmp_path):
    from hcvt_mj.paper.params import DesignFileError, read_vehicle_file

    big = tmp_path / "big.toml"
    with big.open("w") as f:
        f.write("# a comment\n")
        f.truncate(2 << 20)          # sparse: 2 MiB of zeros, no disk
    with pytest.raises(DesignFileError, match="larger than 1 MiB"):
        read_vehicle_file(big)


def test_a_cycle_scenario_shorter_than_a_second_is_refused_at_load(tmp_path):
    text = '[[scenarios]]\nkind = "cycle"\ncycle = "udds"\nduration = 0.5\n'
    with pytest.raises(SweepFileError, match=r"scenarios\[0\]: duration 0.5 s: udds: no segment"):
        load_sweep(_sweep(tmp_path, text))
