"""The twin's speed: ``python -m validation.bench_twin [--designs 1000] [--workers 2] [--line losses]``.

Drives ``--designs`` CVT designs (a grid over the split's r32 with r2 = Ch - r32 (Eq. 37), the
final drive nd, the pump's and motor's displacements and Pmax around the Ranger's) over UDDS and
HWFET on the quasi-static twin (efficient strategy, realistic config, the sweep's; ``--line
losses``: on the operating line with the transmission's own losses, each design's own table), in
``--workers`` processes, and one MuJoCo UDDS drive of the same car in the same run, one after the
other; prints both wall times, their ratio, and the twin's time per design and cycle beside
NREL FASTSim 3's 21 ms for one UDDS (1-D, one transmission efficiency). On a shared machine the
figures are noisy: compare the ratio of one run.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

FASTSIM_UDDS_S = 0.021      # s, FASTSim 3 on UDDS (the figure the project was given)


def grid(n: int) -> np.ndarray:
    """``n`` designs' (r32 m, nd, displacement factor, Pmax factor): a grid cut to ``n``."""
    side = int(np.ceil(n ** 0.25))
    g = np.array(np.meshgrid(np.linspace(0.026, 0.033, side), np.linspace(3.2, 3.9, side),
                             np.linspace(0.8, 1.25, side), np.linspace(0.8, 1.2, side)))
    return g.reshape(4, -1).T[:n]


def designs(rows: np.ndarray):
    from hcvt_mj.paper.params import ranger

    d = ranger()
    return [dc.replace(d, name=f"g{i}", nd=float(nd),
                       radii=dc.replace(d.radii, r32=float(r32), r2=d.centres.Ch - float(r32)),
                       hydrostat=dc.replace(d.hydrostat, Vp=d.hydrostat.Vp * s, Vm=d.hydrostat.Vm * s,
                                            Pmax=d.hydrostat.Pmax * p))
            for i, (r32, nd, s, p) in enumerate(rows)]


def _work(task):
    cycle_name, rows, dt, line = task
    from hcvt_mj.paper.cycles import load_cycle
    from hcvt_mj.scenarios.cycle.twin import run_twin

    t0 = time.perf_counter()
    r = run_twin(load_cycle(cycle_name), designs(rows), "cvt", "efficient", "realistic", dt=dt,
                 line=line)
    return cycle_name, r.l_per_100km, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m validation.bench_twin", description=__doc__.split("\n")[0])
    p.add_argument("--designs", type=int, default=1000)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo drive")
    p.add_argument("--dt", type=float, default=None,
                   help="the twin's step, s (default: hcvt_mj.scenarios.cycle.twin.DT)")
    from hcvt_mj.scenarios.cycle.control import LINES

    p.add_argument("--line", choices=LINES, default=LINES[0],
                   help="the efficient strategy's operating line (losses: each design's own "
                        "table, built in the workers; docs/cycles.md)")
    args = p.parse_args(argv)
    if args.designs < 1 or args.workers < 1:
        p.error("--designs and --workers must be at least 1")
    mj = None
    if not args.no_mujoco:
        from hcvt_mj.paper.cycles import load_cycle
        from hcvt_mj.paper.params import ranger
        from hcvt_mj.scenarios.cycle.drive import run_cycle

        t0 = time.perf_counter()
        run_cycle(load_cycle("udds"), "cvt", "efficient", "realistic", ranger(), line=args.line)
        mj = time.perf_counter() - t0
        print(f"MuJoCo: one UDDS drive (CVT efficient, realistic) {mj:.1f} s wall", flush=True)
    rows = grid(args.designs)
    parts = np.array_split(np.arange(len(rows)), args.workers)
    from hcvt_mj.scenarios.cycle.twin import DT
    dt = DT if args.dt is None else args.dt
    tasks = [(c, rows[ix], dt, args.line) for c in ("udds", "hwfet") for ix in parts if ix.size]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool:
        done = list(pool.map(_work, tasks))
    wall = time.perf_counter() - t0
    busy = sum(x[2] for x in done)
    n = len(rows)
    fuel = {c: np.concatenate([x[1] for x in done if x[0] == c]) for c in ("udds", "hwfet")}
    print(f"twin (step {dt:g} s, the {args.line} line): {n} designs x (UDDS + HWFET) on {args.workers} workers {wall:.1f} s wall "
          f"({busy:.1f} s in the workers)")
    print(f"  per design and cycle: {wall / (2 * n) * 1e3:.2f} ms wall, {busy / (2 * n) * 1e3:.2f} ms "
          f"of one worker (FASTSim 3: {FASTSIM_UDDS_S * 1e3:.0f} ms for UDDS)")
    print(f"  fuel: UDDS {fuel['udds'].min():.2f}-{fuel['udds'].max():.2f}, HWFET "
          f"{fuel['hwfet'].min():.2f}-{fuel['hwfet'].max():.2f} L/100 km")
    if mj is not None:
        print(f"  twin batch / one MuJoCo UDDS drive: {wall / mj:.3f} "
              + ("(target < 1: met)" if wall < mj else "(target < 1: MISSED)"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
