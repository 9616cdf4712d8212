"""The local back end's placement of its work: workers pinned one to a CPU when they keep every
CPU busy (and run unpinned, rows unchanged, where the OS cannot pin), and the final outputs'
imports beside the runs at the lowest priority, or held back until a core is free."""

from __future__ import annotations

import errno
import os
import sys
import textwrap
import threading

import pytest

import hcvt_mj.sweeps.sweep as sweep_module
from hcvt_mj.sweeps.sweep import LOADER_THREAD, run_sweep
from hcvt_mj.sweeps.backends import LocalBackend, pin_process, worker_cpus
from hcvt_mj.sweeps.sweep_file import load_sweep

# 4 designs of a 5 s ramp (about 0.05 s of work each with the paper config)
FOUR = """
    name = "four"
    [parameters]
    "hydrostat.Pmax_MPa" = { values = [30, 35, 40, 45] }
    [[scenarios]]
    kind = "ramp"
    duration = 5.0
    """

linux_affinity = pytest.mark.skipif(not hasattr(os, "sched_setaffinity"),
                                    reason="no CPU affinity call on this OS")


@pytest.fixture
def four(tmp_path):
    path = tmp_path / "four.toml"
    path.write_text(textwrap.dedent(FOUR))
    return load_sweep(path)


def _affinities():
    """A ``started`` callback that records each run's worker and that worker's CPUs."""
    seen: dict[int, tuple[int, frozenset[int]]] = {}

    def started(run, pid):
        seen[run.index] = (pid, frozenset(os.sched_getaffinity(pid)))
    return seen, started


def test_the_auto_rule_pins_when_the_workers_keep_every_cpu_busy(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {5, 1, 3}, raising=False)
    assert worker_cpus(3) == [1, 3, 5] and worker_cpus(4) == [1, 3, 5]
    assert worker_cpus(2) == []                    # a CPU left for the scheduler to use
    assert worker_cpus(1, pin=True) == [1, 3, 5]
    assert worker_cpus(3, pin=False) == []
    monkeypatch.delattr(os, "sched_getaffinity")
    assert worker_cpus(3) == [] and worker_cpus(3, pin=True) == []


@linux_affinity
def test_pinned_workers_run_each_on_a_cpu_of_their_own(four, tmp_path):
    cpus = sorted(os.sched_getaffinity(0))
    backend = LocalBackend(2, pin=True)
    seen, started = _affinities()
    out = run_sweep(four, backend, tmp_path / "out", started=started)
    assert [r["verdict"] for r in out.rows] == ["valid"] * 4
    expected = [cpus[0], cpus[1 % len(cpus)]]
    assert backend.pinned == expected
    by_worker = {pid: cpu for pid, cpu in seen.values()}
    assert len(by_worker) == 2                     # no worker died: two workers ran the four
    assert sorted(tuple(c) for c in by_worker.values()) == sorted((c,) for c in expected)


@linux_affinity
def test_unpinned_workers_keep_this_processs_cpus(four, tmp_path):
    mine = frozenset(os.sched_getaffinity(0))
    backend = LocalBackend(2, pin=False)
    seen, started = _affinities()
    run_sweep(four, backend, tmp_path / "out", started=started)
    assert backend.pinned == [None, None]
    assert {cpu for _, cpu in seen.values()} == {mine}


@pytest.mark.parametrize("how", ["refused", "missing"])
def test_where_pinning_fails_the_workers_run_unpinned_with_the_same_rows(four, tmp_path,
                                                                          monkeypatch, how):
    reference = run_sweep(four, LocalBackend(2, pin=False), tmp_path / "reference").rows
    if how == "refused":       # a CPU outside the container's set, say
        def refuse(pid, cpus):
            raise OSError(errno.EINVAL, "Invalid argument")
        monkeypatch.setattr(os, "sched_setaffinity", refuse, raising=False)
    else:                      # macOS, Windows
        monkeypatch.delattr(os, "sched_setaffinity", raising=False)
    assert not pin_process(os.getpid(), 0)
    backend = LocalBackend(2, pin=True)
    rows = run_sweep(four, backend, tmp_path / "out").rows
    assert backend.pinned == [None, None]
    drop = ("wall_s", "cpu_s")
    assert ([{k: v for k, v in r.items() if k not in drop} for r in rows]
            == [{k: v for k, v in r.items() if k not in drop} for r in reference])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread nice values: Linux")
@pytest.mark.parametrize("nice, workers, cpus, expected", [
    (False, 2, 2, [False, False, False, False]),   # every core busy until the third row is in
    (False, 1, 2, [True, True, True, True]),       # a core free from the start
    (True, 2, 2, [True, True, True, True]),        # at once, at the lowest priority
    (True, 1, 2, [True, True, True, True]),        # so too with a core free: maybe another's
])
def test_the_outputs_load_beside_the_runs_without_taking_a_workers_core(
        four, tmp_path, monkeypatch, nice, workers, cpus, expected):
    monkeypatch.setattr(sweep_module, "NICE_THREADS", nice)
    monkeypatch.setattr(sweep_module, "usable_cpus", lambda: cpus)
    loaders, loaded = [], []

    class Recorded(sweep_module._OutputLoader):
        def __init__(self, cpus):
            super().__init__(cpus)
            loaders.append(self)

    def recorded(modules):
        loaded.append((threading.current_thread().name, modules,
                       os.getpriority(os.PRIO_PROCESS, threading.get_native_id())))
    monkeypatch.setattr(sweep_module, "_OutputLoader", Recorded)
    monkeypatch.setattr(sweep_module, "_import_quietly", recorded)
    at_hand_over: dict[int, bool] = {}
    own = os.getpriority(os.PRIO_PROCESS, 0)
    out = run_sweep(four, LocalBackend(workers, pin=False), tmp_path / "out",
                    started=lambda run, pid: at_hand_over.setdefault(
                        run.index, loaders[0].thread is not None))
    assert [r["verdict"] for r in out.rows] == ["valid"] * 4
    assert [at_hand_over[i] for i in range(4)] == expected
    # once, in its own thread, at nice 19 where it can
    assert loaded == [(LOADER_THREAD, sweep_module.OUTPUT_MODULES, 19 if nice else own)]
    assert os.getpriority(os.PRIO_PROCESS, 0) == own               # the sweep's own is unchanged


def _listening(pids: list[int]) -> list[tuple[int, str, str]]:
    """(pid, name, address) of every listening TCP socket of the processes ``pids``."""
    import psutil

    out = []
    for pid in pids:
        try:
            proc = psutil.Process(pid)
            out += [(pid, proc.name(), c.laddr.ip) for c in proc.net_connections(kind="tcp")
                    if c.status == psutil.CONN_LISTEN]
        except psutil.Error:        # a worker that ended meanwhile
            pass
    return out


def _loopback(ip: str) -> bool:
    import ipaddress

    addr = ipaddress.ip_address(ip)
    return addr.is_loopback or (addr.version == 6 and addr.ipv4_mapped is not None
                                and addr.ipv4_mapped.is_loopback)


def test_a_local_ray_sweep_listens_on_the_loopback_only(four):
    """Before, the GCS, the raylets, the workers and the driver listened on '::' (every
    interface); the local back end's Ray now listens on 127.0.0.1 alone, with no dashboard."""
    ray = pytest.importorskip("ray", reason="the Ray back end needs ray (the test extra)")
    psutil = pytest.importorskip("psutil", reason="psutil reads the processes' sockets")
    from hcvt_mj.sweeps.backends import RayBackend

    if ray.is_initialized():
        pytest.skip("a Ray instance of another test is running in this process")
    seen: list[tuple[int, str, str]] = []

    def done(row) -> None:
        if not seen:                  # Ray is up, a worker has run: every process is there
            me = psutil.Process()
            seen.extend(_listening([me.pid] + [p.pid for p in me.children(recursive=True)]))

    RayBackend(workers=1).run(four.runs()[:2], done)
    assert not ray.is_initialized()
    names = {name for _, name, _ in seen}
    assert any("gcs_server" in n for n in names) and any("raylet" in n for n in names), seen
    assert all(_loopback(ip) for _, _, ip in seen), [s for s in seen if not _loopback(s[2])]
    assert not any("dashboard" in n for n in names), names
    assert os.environ.get("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER") is None    # left as it was


def test_a_process_running_a_librarys_own_threads_starts_its_workers_from_the_fork_server(
        monkeypatch):
    """A fork copies the forking thread alone: a library's native threads (rerun-sdk's recording
    stream runs six of its own, which threading does not count) may hold a lock the copy then
    waits on or a state it crashes in (a worker forked from a process that had recorded died of
    SIGSEGV before it was ready). With more threads than this module's imports left, the workers
    come from the fork server; with none more, and no other Python thread, they are forks."""
    from hcvt_mj.sweeps import backends

    base = backends.THREADS_AT_IMPORT
    if base is None:
        pytest.skip("the OS does not count this process's threads (no /proc/self/task)")
    monkeypatch.setattr(backends, "native_threads", lambda: base + 6)
    assert backends.worker_context().get_start_method() in ("forkserver", "spawn")
    if threading.active_count() == 1:
        monkeypatch.setattr(backends, "native_threads", lambda: base)
        assert backends.worker_context().get_start_method() == "fork"
