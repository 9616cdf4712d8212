"""Where a sweep's runs execute: local worker processes, or a Ray cluster.

Both back ends take the runs and call ``done(row)`` in the calling process as each run ends, in
the order they end. A run always executes in a worker process (never in the caller), through
:func:`hcvt_mj.sweeps.sweep_run.execute`, which builds the run's own MuJoCo model and keeps nothing
between runs; a worker that dies (killed, out of memory, a crash in C) costs only the run it was
doing, which is recorded as ``worker died`` with the cause, and the sweep goes on.

On Linux, local workers that keep every CPU busy are pinned one to a CPU
(``os.sched_setaffinity``; :class:`LocalBackend`): a worker that migrates to the other core
starts again on cold caches, and an unpinned pair shared about one core while another CPU-bound
process ran on the machine (2 workers 1.05-1.10 x one unpinned, 1.26-1.34 x pinned; the figures
in ``docs/sweeps.md``, Speed). Where the OS has no affinity call, or refuses it, the workers run
where the scheduler puts them.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import socket
import sys
import threading
import time
from collections import deque
from multiprocessing.connection import Connection, wait
from typing import Callable, Sequence

from hcvt_mj.io.sweep_table import Row
from hcvt_mj.run.runguard import one_line
from hcvt_mj.sweeps.sweep_file import Run
from hcvt_mj.sweeps.sweep_run import execute, failed_row

Done = Callable[[Row], None]
Started = Callable[[Run, int], None]     # (run, pid of the worker that got it)


# what a local worker needs before its first run: MuJoCo, the plugins, the ramp's runner (the
# cycles' adds a tenth of it, imported by a worker's first cycle run)
PRELOAD = ("hcvt_mj.sweeps.backends", "hcvt_mj.scenarios.ramp.drive")


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one, as on Linux;
    else the machine's count)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def pin_process(pid: int, cpu: int) -> bool:
    """Bind process ``pid`` to CPU ``cpu``. False, and nothing changed, where the OS cannot: no
    ``os.sched_setaffinity`` (macOS, Windows), or the call refused (a CPU outside this container's
    set, a process already gone); the process then runs wherever the scheduler puts it."""
    setaffinity = getattr(os, "sched_setaffinity", None)
    if setaffinity is None:
        return False
    try:
        setaffinity(pid, {cpu})
    except OSError:
        return False
    return True


def worker_cpus(running: int, pin: bool | None = None) -> list[int]:
    """The CPUs that ``running`` local workers are pinned to, worker ``i`` to CPU ``i`` of the
    list (modulo its length); empty: none pinned. ``pin`` None: pinned when they keep every CPU
    this process may use busy (``running`` at least their number); True: always; False: never;
    never where the OS has no affinity mask (:class:`LocalBackend`)."""
    if pin is False or not hasattr(os, "sched_getaffinity"):
        return []
    cpus = sorted(os.sched_getaffinity(0))
    return cpus if pin or running >= len(cpus) else []


def native_threads() -> int | None:
    """This process's threads as the OS counts them, a C extension's own included (Linux's
    /proc/self/task), or None where it cannot say."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return None


# the threads this module's imports leave (numpy's BLAS pool: fork-safe, it re-creates itself
# in the child); more than these when a worker starts were started since, by a library that may
# not survive a fork: rerun-sdk's recording stream runs six threads of its own, and a sweep
# worker forked from a process that had recorded died of SIGSEGV before it was ready
THREADS_AT_IMPORT = native_threads()


def worker_context() -> mp.context.BaseContext:
    """How to start a local worker now, the cheapest safe way:

    * ``fork`` (Linux) while this process runs no thread but its main one and none but those its
      imports left (:data:`THREADS_AT_IMPORT`): :data:`PRELOAD` is imported here (once), and each
      worker is a copy of this process, ready at once (a fork with another thread running could
      copy a lock that thread holds, and the worker hang or crash);
    * else ``forkserver`` (Linux, macOS): a server process imports :data:`PRELOAD` once and
      forks the workers (started by the first call; its imports go on while the caller carries
      on), holding nothing of the caller;
    * else ``spawn``: a fresh interpreter per worker, importing them itself.
    """
    methods = mp.get_all_start_methods()
    now = native_threads()
    quiet = now is None or THREADS_AT_IMPORT is None or now <= THREADS_AT_IMPORT
    if ("fork" in methods and sys.platform.startswith("linux") and threading.active_count() == 1
            and quiet):
        for module in PRELOAD:
            __import__(module)
        return mp.get_context("fork")
    if "forkserver" not in methods:
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    from multiprocessing import forkserver
    ctx.set_forkserver_preload(list(PRELOAD))
    forkserver.ensure_running()
    return ctx


def _serve(conn: Connection, sweep_pid: int) -> None:
    """A local worker: run what arrives until None, or until the sweep is gone: its pipe closed,
    or its process ``sweep_pid`` dead (a forked worker holds copies of the pipe ends of the
    workers forked before it, so one of those does not see its own pipe close while a later one
    lives). Ctrl-C is the sweep's to handle; SIGTERM and SIGHUP kill, whatever the sweep set."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if s is not None:
            signal.signal(s, signal.SIG_DFL)
    for module in PRELOAD:       # imported already in a forked worker; spawned: now
        __import__(module)
    try:
        conn.send("ready")
        while True:
            while not conn.poll(1.0):
                if not _alive(sweep_pid):
                    return
            if (run := conn.recv()) is None:
                return
            conn.send("began")   # the run is in this process's hands: from now on a death costs it
            conn.send(execute(run))
    except (EOFError, OSError):  # the sweep is gone: nobody to tell
        return


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:      # another user's process took the number: ours is gone
        return False
    return True


def _death(process: mp.process.BaseProcess) -> str:
    process.join(1.0)
    code = process.exitcode
    if code is not None and code < 0:
        try:
            how = f"killed by {signal.Signals(-code).name}"
        except ValueError:
            how = f"killed by signal {-code}"
    else:
        how = f"exit status {code}"
    return f"the worker process (pid {process.pid}) died while running it ({how})"


class _Worker:
    def __init__(self, ctx: mp.context.BaseContext) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child, os.getpid()), daemon=True)
        self.process.start()
        child.close()
        self.run: Run | None = None
        self.began = False       # the worker has said it holds self.run

    def wait_ready(self) -> None:
        """Block until the worker has imported MuJoCo and waits for runs."""
        try:
            if self.conn.recv() == "ready":
                return
        except (EOFError, OSError):
            pass
        self.stop()
        raise RuntimeError(f"a worker process could not start ({_death(self.process)})")

    def stop(self) -> None:
        if self.process.is_alive():
            try:
                self.conn.send(None)
            except OSError:
                pass
            self.process.join(2.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


class LocalBackend:
    """``workers`` processes on this machine, each started by :func:`worker_context` (forks of
    this process made before the runs start, while it runs no other thread).

    ``pin``: whether each worker is bound to a CPU of its own (:func:`worker_cpus`,
    :func:`pin_process`; a replacement takes the CPU of the worker it replaces). None (the
    default): pinned when at least as many workers run as this process has CPUs: each CPU then
    keeps its worker and its warm caches, and the worker keeps its core's share when other work
    arrives on the machine (unpinned, the scheduler may put both workers on one core for a
    while); with fewer workers the scheduler places them (pinned, two one-worker sweeps would
    share a core). Where the OS cannot pin, the workers run unpinned."""

    name = "local"

    def __init__(self, workers: int = 1, pin: bool | None = None) -> None:
        if workers < 1:
            raise ValueError(f"--workers must be at least 1, got {workers}")
        self.workers = workers
        self.pin = pin
        self.pinned: list[int | None] = []   # the last run()'s CPU of each worker (None: unpinned)
        self._cpus: list[int] = []           # the CPUs the last run() pins its workers to
        self._ready: list[_Worker] = []      # started by prestart(), not yet given runs
        self.startup = 0.0     # s, the last run()'s start of its workers (until all ready)
        self.prestart_s = 0.0  # s, the last prestart() (this process's imports, the forks)
        # s per run of the last run(): from handing the run over to receiving its row, less the
        # run's own wall_s (pickling, the pipes, waiting to be read), plus done(row)'s time
        self.overheads: list[float] = []

    def prestart(self) -> None:
        """Start the workers now, so that they get ready while the caller goes on (reads the
        sweep file, starts threads of its own); :meth:`run` takes them (and stops those it does
        not need), or starts its own."""
        if len(self._ready) >= self.workers:
            return
        t0 = time.perf_counter()
        while len(self._ready) < self.workers:
            self._ready.append(_Worker(worker_context()))
        self.prestart_s = time.perf_counter() - t0

    def close(self) -> None:
        """Stop the workers :meth:`prestart` started that no :meth:`run` has taken."""
        ready, self._ready = self._ready, []
        for w in ready:
            w.stop()

    def _replace(self, pool: list[_Worker], i: int) -> None:
        """Stop worker ``i`` of ``pool`` (dead, or dying) and put a new one, ready, on its CPU."""
        pool[i].stop()
        pool[i] = _Worker(worker_context())
        pool[i].wait_ready()
        self._place(pool, i)

    def _place(self, pool: list[_Worker], i: int) -> None:
        """Pin worker ``i`` of ``pool`` to its CPU, if the last run() pins."""
        cpu = self._cpus[i % len(self._cpus)] if self._cpus else None
        if cpu is not None and not pin_process(pool[i].process.pid, cpu):
            cpu = None
        self.pinned[i] = cpu

    def run(self, runs: Sequence[Run], done: Done, started: Started | None = None) -> None:
        t0 = time.perf_counter()
        queue = deque(runs)
        self.overheads = []
        sent: dict[int, float] = {}
        n = min(self.workers, len(queue))
        pool, self._ready = self._ready[:n], self._ready[n:]
        self.close()                                        # those not needed
        while len(pool) < n:                                # started in parallel, then waited for
            pool.append(_Worker(worker_context()))
        self._cpus, self.pinned = worker_cpus(n, self.pin), [None] * n
        for i in range(n):
            self._place(pool, i)
        try:
            for w in pool:
                w.wait_ready()
            self.startup = time.perf_counter() - t0
            while True:
                for i, w in enumerate(pool):
                    if w.run is None and queue:
                        run = queue[0]
                        sent[run.index] = time.perf_counter()
                        try:
                            if not w.process.is_alive():   # died while idle (waitpid sees it)
                                raise BrokenPipeError
                            w.conn.send(run)
                        except OSError:       # it died while idle: no run lost, replace it
                            self._replace(pool, i)
                            continue
                        w.run, w.began = queue.popleft(), False
                        if started is not None:
                            started(run, w.process.pid)
                busy = [w for w in pool if w.run is not None]
                if not busy:
                    if queue:           # a replaced worker still waits for its first run
                        continue
                    return
                ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy]))
                for i, w in enumerate(pool):
                    if w.run is None or (w.conn not in ready and w.process.sentinel not in ready):
                        continue
                    row = None
                    try:
                        while row is None and w.conn.poll():
                            message = w.conn.recv()
                            if message == "began":
                                w.began = True
                            else:
                                row = message
                    except (EOFError, OSError):
                        pass
                    if row is None and w.process.is_alive():   # only its "began": still running
                        continue
                    run, w.run = w.run, None
                    if row is None and not w.began:    # died before it took the run: none lost
                        queue.appendleft(run)
                        self._replace(pool, i)
                    elif row is None:                  # died while running it
                        done(failed_row(run, "worker died", _death(w.process)))
                        self._replace(pool, i)
                    else:
                        done(row)
                        self.overheads.append(time.perf_counter() - sent[run.index] - row["wall_s"])
        finally:
            for w in pool:
                if w.run is not None:                  # interrupted: do not wait for it
                    w.process.kill()
                w.stop()


RAY_CLIENT_PORT = 10001     # the Ray client server's default port (ray://HOST without a port)
CONNECT_TIMEOUT = 3.0       # s: a cluster's head answers a TCP connect in milliseconds


def ray_endpoint(address: str) -> tuple[str, int]:
    """The (host, port) that the Ray cluster at ``address`` must answer on: ``HOST:PORT`` (the
    head's GCS, as ``ray start --head`` prints it), ``ray://HOST[:PORT]`` (the Ray client
    server, port 10001 by default) or ``[IPv6]:PORT``. ValueError, one line, for anything else
    (``auto`` is resolved by :meth:`RayBackend.check`)."""
    text = address.strip()
    client = text.startswith("ray://")
    rest = text[len("ray://"):] if client else text
    host, sep, port = rest.rpartition(":")
    if not sep or "]" in port:                      # no port given
        host, port = rest, ""
    host = host.strip("[]")
    if port == "" and client:
        port = str(RAY_CLIENT_PORT)
    if not host or "/" in host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--address {address!r}: expected HOST:PORT (the head node's address "
                         f"from 'ray start --head'), ray://HOST[:PORT] or auto")
    return host, int(port)


LOOPBACK = "127.0.0.1"
# Ray's switch for its single-machine mode (its default on macOS and Windows): every node address
# is the loopback's, so that the GCS, the raylet, its agents, the workers and the driver listen on
# 127.0.0.1 only; on Linux Ray otherwise binds them to every interface ('::')
_RAY_CLUSTER_VAR = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def start_local_ray(cpus: int | None = None) -> None:
    """``ray.init`` of a Ray instance on this machine reachable from this machine only: node
    address 127.0.0.1 (:data:`_RAY_CLUSTER_VAR` off for the processes it starts, and for the
    driver's own address), no dashboard; ``cpus`` CPUs if given. A cluster others may join is
    started with ``ray start --head`` and joined with ``--address``."""
    import ray

    try:
        from ray._private import ray_constants
    except ImportError:                    # another Ray layout: the variable alone
        ray_constants = None
    saved_env = os.environ.get(_RAY_CLUSTER_VAR)
    saved = getattr(ray_constants, "ENABLE_RAY_CLUSTER", None)
    os.environ[_RAY_CLUSTER_VAR] = "0"     # read by the processes ray.init starts
    if saved is not None:
        ray_constants.ENABLE_RAY_CLUSTER = False   # read by the driver (imported before now)
    try:
        ray.init(_node_ip_address=LOOPBACK, include_dashboard=False, log_to_driver=False,
                 logging_level="ERROR", configure_logging=False,
                 **({"num_cpus": cpus} if cpus else {}))
    finally:
        if saved_env is None:
            os.environ.pop(_RAY_CLUSTER_VAR, None)
        else:
            os.environ[_RAY_CLUSTER_VAR] = saved_env
        if saved is not None:
            ray_constants.ENABLE_RAY_CLUSTER = saved


class RayBackend:
    """A Ray cluster at ``address`` (None: a Ray instance on this machine, started and stopped
    here, with ``workers`` CPUs if given, listening on the loopback only: :func:`start_local_ray`).
    If Ray is already initialised in this process, that instance is used as it is. Every node
    needs this package installed, as on the driver."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        self.address, self.workers = address, workers
        if address is not None and address != "auto":
            ray_endpoint(address)        # a malformed address is refused before anything runs

    def check(self) -> None:
        """With an ``address``: that a Ray cluster answers there, within a few seconds, instead
        of waiting out Ray's own connection timeouts (minutes). ``auto`` is RAY_ADDRESS, or the
        cluster last started on this machine with ``ray start`` (found as Ray finds it).
        RuntimeError, one line, if none answers; nothing to check without an address."""
        if self.address is None:
            return
        address = self.address
        if address == "auto":
            address = os.environ.get("RAY_ADDRESS") or ""
            if not address:
                try:
                    from ray._private.services import canonicalize_bootstrap_address
                except ImportError:        # no Ray, or another version: ray.init will say
                    return
                try:
                    address = canonicalize_bootstrap_address("auto") or ""
                except (ConnectionError, ValueError):
                    address = ""
                if not address:
                    raise RuntimeError("--address auto: no Ray cluster is running on this machine "
                                       "and RAY_ADDRESS is not set (start one with 'ray start "
                                       "--head', or give the head's HOST:PORT)")
        host, port = ray_endpoint(address)
        try:
            socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()
        except OSError as e:
            why = (f"no answer within {CONNECT_TIMEOUT:g} s" if isinstance(e, TimeoutError)
                   else (e.strerror or str(e)).lower())
            raise RuntimeError(f"no Ray cluster answers at {address} ({why}): start it ('ray "
                               f"start --head'), or give another --address") from None

    def run(self, runs: Sequence[Run], done: Done, started: Started | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError("the Ray back end needs ray: pip install 'hcvt-mj[ray]'") from None
        own = not ray.is_initialized()
        if own:
            self.check()
            try:
                if self.address is None:
                    start_local_ray(self.workers)
                else:
                    ray.init(address=self.address, include_dashboard=False, log_to_driver=False,
                             logging_level="ERROR", configure_logging=False)
            except Exception as e:      # noqa: BLE001 - Ray raises ConnectionError, ValueError, ...
                where = f"the Ray cluster at {self.address}" if self.address else "a local Ray"
                raise RuntimeError(f"cannot start or join {where}: {one_line(e)}") from None
        try:
            task = ray.remote(num_cpus=1, max_retries=0)(execute)
            # keep a few runs per CPU in flight: an interruption loses little, memory stays flat
            window = max(4, 2 * int(ray.cluster_resources().get("CPU", 1)))
            queue, pending = deque(runs), {}
            while queue or pending:
                while queue and len(pending) < window:
                    run = queue.popleft()
                    pending[task.remote(run)] = run
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    run = pending.pop(ref)
                    try:
                        row = ray.get(ref)
                    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError,
                            ray.exceptions.LocalRayletDiedError) as e:
                        row = failed_row(run, "worker died", f"the Ray worker died while running "
                                         f"it: {one_line(e)}")
                    except ray.exceptions.RayError as e:
                        row = failed_row(run, "failed", f"Ray: {one_line(e)}")
                    done(row)
        finally:
            if own:
                ray.shutdown()
