"""The fuel bound's convergence: ``python -m validation.optimum [--quick]``.

The least-fuel bound (:mod:`hcvt_mj.quasistatic`, ``hcvt cycle optimum``) on UDDS and HWFET for
the CVT and the stock truck in both configs (``--quick``: the first 300 s of UDDS, realistic
config), each with its grids halved in turn: the CVT's stroke grid at half the spacing
(2 n - 1 strokes) and the cost steps at half the length (twice the substeps). Each halving must
move the bound by at most :data:`LIMIT`. Prints the bounds (L/100 km, mpg) and a PASS/FAIL line
per check. The same for the followable schedule the optimal strategy follows (the bound's DP with
the forward car's limits, :func:`schedule_runs`): converged as the bound must be.

And the forward MuJoCo car against its bound (:func:`forward_runs`, a process pool of
:data:`WORKERS`): on UDDS and HWFET, both configs (``--quick``: the first 300 s of UDDS, realistic),
the CVT's ``optimal`` drive (the bound's schedule as feed-forward) within :data:`OPTIMAL_GOAL` of
the bound's fuel and its ``efficient`` drive within :data:`EFFICIENT_GOAL`, the stock truck's
``optimal`` within :data:`OPTIMAL_GOAL` of its own bound, every one of these drives valid (its
verdict); the stock truck's own schedule (the manual driver's upshift speeds) against its bound
is printed beside them, with no goal.

``--studies`` prints, without a limit, the figures docs/optimum.md quotes beside them: the CVT's
bound with a flywheel that gives the drive nothing back when it slows (what the DP's pulsing of
the flywheel is worth) and with a decision every 0.5 s (the schedule resampled, the same cost
steps), on UDDS and HWFET, both configs; and the forward MuJoCo drives of UDDS 0-200 s against
their bounds (forward fuel over the bound's).
"""

from __future__ import annotations

import argparse

from hcvt_mj.io.report import Check
from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.params import default_design, ranger
from hcvt_mj.bound.optimum import Bound, fuel_bound
from validation import print_checks

TITLE = "The fuel bound (dynamic programming): convergence"
ABOUT = ("The least-fuel bound of `hcvt cycle optimum` on UDDS and HWFET, CVT and stock, with the "
         "stroke grid's spacing and the cost steps halved in turn: how far each moves the bound, "
         "and the same for the followable schedule the optimal strategy follows (the bound's DP "
         "with the forward car's lowest lock speed). "
         "Then the forward MuJoCo car against its bound: the optimal strategy (the bound's "
         "schedule as feed-forward) within 1 % of the bound's fuel, the CVT's efficient one "
         "within 3 %, each drive valid.")
LIMIT = 3e-3     # the project's convergence limit for the bound: halving a grid moves it <= 0.3 %
DRIVES = (("cvt", "paper"), ("cvt", "realistic"), ("stock", "paper"), ("stock", "realistic"))
QUICK_DRIVES = (("cvt", "realistic"), ("stock", "realistic"))
# the forward car against its bound: the project's goals (a strategy that follows the bound's
# schedule should reach it but for the shifts' gaps and slip-ins the bound leaves out; the
# causal efficient strategy, which sees nothing ahead, within a few per cent of it)
OPTIMAL_GOAL = 0.01
EFFICIENT_GOAL = 0.03
WORKERS = 2      # the forward drives' process pool
# (transmission, strategy, goal): the forward drives checked against their bound; the stock
# truck's own schedule ("paper": its upshift speeds) printed with no goal (None)
FORWARD = (("cvt", "optimal", OPTIMAL_GOAL), ("cvt", "efficient", EFFICIENT_GOAL),
           ("stock", "optimal", OPTIMAL_GOAL), ("stock", "paper", None))


def runs(quick: bool = False, limits=None) -> dict[tuple[str, str, str], tuple[Bound, Bound | None, Bound]]:
    """(base, stroke grid halved (CVT only), steps halved) per (cycle, transmission, config);
    ``limits``: :func:`hcvt_mj.bound.optimum.fuel_bound`'s ``lock_speed`` and ``shift_cost``
    (the followable schedule, :func:`schedule_runs`), none for the bound."""
    cycles = [load_cycle("udds").segment(0.0, 300.0)] if quick else [load_cycle("udds"),
                                                                       load_cycle("hwfet")]
    out = {}
    for cycle in cycles:
        for transmission, config in QUICK_DRIVES if quick else DRIVES:
            design = default_design(config)          # the config's own truck, as hcvt cycle's
            extra = limits(design) if limits is not None else {}
            base = fuel_bound(cycle, design, transmission, config, **extra)
            alpha = (fuel_bound(cycle, design, transmission, config, n_alpha=2 * base.n_alpha - 1,
                                **extra) if transmission == "cvt" else None)
            steps = fuel_bound(cycle, design, transmission, config, substeps=2 * base.substeps,
                               **extra)
            out[cycle.name, transmission, config] = (base, alpha, steps)
    return out


def schedule_runs(quick: bool = False):
    """:func:`runs` of the followable schedule the optimal strategy follows (the bound's DP with
    :func:`hcvt_mj.scenarios.cycle.optimum.followable_limits`): converged as the bound must be."""
    from hcvt_mj.scenarios.cycle.optimum import followable_limits

    def limits(design):
        lock_speed, shift_cost = followable_limits(design)
        return {"lock_speed": lock_speed, "shift_cost": shift_cost}

    return runs(quick, limits=limits)


def _forward(job: tuple[str, float | None, str, str, str]) -> dict[str, object]:
    """One forward MuJoCo drive (cycle name, end of the segment or None, transmission, strategy,
    config) on the config's own truck: its fuel, verdict and, for the optimal drive, the bound it
    followed (the bound for every drive of the same car and cycle)."""
    from hcvt_mj.scenarios.cycle.drive import assess, run_cycle
    from hcvt_mj.scenarios.cycle.optimum import optimal_feedforward
    from hcvt_mj.scenarios.cycle.model import driven_design

    name, end, transmission, strategy, config = job
    cycle = load_cycle(name) if end is None else load_cycle(name).segment(0.0, end)
    design = default_design(config)
    out: dict[str, object] = {"cycle": cycle.name, "transmission": transmission,
                              "strategy": strategy, "config": config}
    ff = None
    if strategy == "optimal":
        ff, b, _ = optimal_feedforward(cycle, design, transmission, config)
        out["bound_l"] = b.fuel_l
    r = run_cycle(cycle, transmission, strategy, config, design, feedforward=ff)
    v = assess(r, driven_design(design, transmission, config))
    out.update(fuel_l=r.figures["fuel_l"], shifts=r.figures["shifts"], exit_status=v.exit_status,
               verdict=v.status + (f" ({', '.join(f.name for f in v.flags)})" if v.flags else ""),
               wall_time_s=r.wall_time)
    return out


def forward_runs(quick: bool = False, workers: int = WORKERS) -> list[dict[str, object]]:
    """The forward drives of :data:`FORWARD` (module docstring), ``workers`` at once; each row
    with its bound's fuel (``bound_l``, from the optimal drive of the same car and cycle)."""
    import multiprocessing

    from hcvt_mj.run.runguard import worker_signals

    cycles = [("udds", 300.0)] if quick else [("udds", None), ("hwfet", None)]
    configs = ("realistic",) if quick else ("paper", "realistic")
    jobs = [(c, end, tr, st, cfg) for cfg in configs for c, end in cycles for tr, st, _ in FORWARD]
    with multiprocessing.Pool(min(workers, len(jobs)), initializer=worker_signals) as pool:
        rows = pool.map(_forward, jobs)
    bound = {(r["cycle"], r["transmission"], r["config"]): r["bound_l"] for r in rows if "bound_l" in r}
    for r in rows:
        r["bound_l"] = bound[r["cycle"], r["transmission"], r["config"]]
        r["gap"] = r["fuel_l"] / r["bound_l"] - 1.0
    return rows


def forward_checks(rows: list[dict[str, object]]) -> list[Check]:
    """Per forward drive with a goal: its fuel over its bound's within the goal, and its verdict
    valid (exit status 0)."""
    goal = {(tr, st): g for tr, st, g in FORWARD}
    src = "the project's goal for a strategy against the fuel bound"
    out = []
    for r in rows:
        g = goal[r["transmission"], r["strategy"]]
        if g is None:
            continue
        key = f"optimum.forward.{r['cycle'].split('[')[0]}.{r['transmission']}.{r['strategy']}.{r['config']}"
        what = f"{r['cycle']} {r['transmission']} {r['strategy']} {r['config']}"
        out.append(Check(key + ".gap", f"{what}: forward fuel over the bound's - 1 (bound "
                         f"{r['bound_l']:.4f} L, forward {r['fuel_l']:.4f} L)", r["gap"], g, source=src))
        out.append(Check(key + ".verdict", f"{what}: the drive's exit status (0 valid; "
                         f"{r['verdict']})", float(r["exit_status"]), 0.0,
                         source="docs/reliability.md: only valid drives are results"))
    return out


def print_forward(rows: list[dict[str, object]]) -> None:
    """The forward drives against their bounds, one line each (the stock schedule's too)."""
    print(f"{'forward drive':44} {'fuel L':>8} {'bound L':>8} {'over':>8} {'shifts':>6}  verdict")
    for r in rows:
        print(f"{r['cycle'] + ' ' + r['transmission'] + ' ' + r['strategy'] + ' ' + r['config']:44} "
              f"{r['fuel_l']:8.4f} {r['bound_l']:8.4f} {r['gap'] * 100:+7.2f} % {r['shifts']:6d}  "
              f"{r['verdict']}", flush=True)


def grid_checks(r, what: str = "bound", key: str = "") -> list[Check]:
    """One check per drive and halved grid of :func:`runs`' results ``r`` (``what``: the bound
    or the schedule, in the text; ``key``: after the drive in the check's key)."""
    src = f"the project's convergence limit for the {what}"
    out = []
    for (cycle, transmission, config), (base, alpha, steps) in r.items():
        name = cycle.split("[")[0]
        if alpha is not None:
            out.append(Check(f"optimum.{name}.{transmission}.{config}{key}.stroke_grid",
                             f"{cycle} {transmission} {config}: stroke spacing halved "
                             f"({base.n_alpha} -> {alpha.n_alpha}), |relative change of the {what}|",
                             abs(alpha.fuel_kg / base.fuel_kg - 1.0), LIMIT, source=src))
        out.append(Check(f"optimum.{name}.{transmission}.{config}{key}.steps",
                         f"{cycle} {transmission} {config}: cost steps halved ({base.substeps} -> "
                         f"{steps.substeps} per second), |relative change of the {what}|",
                         abs(steps.fuel_kg / base.fuel_kg - 1.0), LIMIT, source=src))
    return out


def checks(quick: bool = False, results=None, forward=None, schedules=None) -> list[Check]:
    """One check per drive and halved grid, of the bound and of the followable schedule
    (:func:`schedule_runs`); the forward drives' checks (:func:`forward_checks`)."""
    out = grid_checks(results or runs(quick))
    out += grid_checks(schedules or schedule_runs(quick), "followable schedule", ".schedule")
    rows = forward if forward is not None else forward_runs(quick)
    print_forward(rows)
    return out + forward_checks(rows)


def studies() -> None:
    """Print the studies of ``--studies`` (module docstring)."""
    import numpy as np

    from hcvt_mj.paper.cycles import Cycle
    from hcvt_mj.scenarios.cycle.drive import run_cycle

    design = ranger()
    print("the CVT's bound: a flywheel that gives nothing back / decisions every 0.5 s, against the bound")
    for name in ("udds", "hwfet"):
        cycle = load_cycle(name)
        t = np.arange(0.0, cycle.duration + 0.25, 0.5)
        half = Cycle(f"{name} at 0.5 s", t, cycle.speed(t), cycle.source)
        for config in ("paper", "realistic"):
            base = fuel_bound(cycle, design, "cvt", config)
            held = fuel_bound(cycle, design, "cvt", config, flywheel_returns=False)
            fast = fuel_bound(half, design, "cvt", config, substeps=base.substeps // 2 or 1)
            print(f"  {name} cvt {config}: {base.mpg_us:.2f} mpg; no return {held.mpg_us:.2f} mpg "
                  f"({(held.fuel_kg / base.fuel_kg - 1) * 100:+.2f} % fuel); 0.5 s decisions "
                  f"{fast.mpg_us:.2f} mpg ({(fast.fuel_kg / base.fuel_kg - 1) * 100:+.2f} % fuel)")
        stock = fuel_bound(cycle, design, "stock", "paper")
        held = fuel_bound(cycle, design, "stock", "paper", flywheel_returns=False)
        print(f"  {name} stock paper: no return {(held.fuel_kg / stock.fuel_kg - 1) * 100:+.2f} % fuel")
    segment = load_cycle("udds").segment(0.0, 200.0)
    print(f"forward MuJoCo drives of {segment.name} against their bounds")
    for transmission, strategy, config in (("stock", "paper", "paper"), ("cvt", "paper", "paper"),
                                           ("cvt", "efficient", "paper"),
                                           ("stock", "paper", "realistic"),
                                           ("cvt", "efficient", "realistic")):
        f = run_cycle(segment, transmission, strategy, config, design).figures
        b = fuel_bound(segment, design, transmission, config)
        label = transmission + (f" {strategy}" if transmission == "cvt" else "")
        print(f"  {label} [{config}]: forward "
              f"{f['fuel_l']:.4f} L, bound {b.fuel_l:.4f} L, forward / bound {f['fuel_l'] / b.fuel_l:.3f}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m validation.optimum", description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="the first 300 s of UDDS, realistic only")
    p.add_argument("--studies", action="store_true",
                   help="also print the studies of docs/optimum.md (no limits; a few minutes)")
    args = p.parse_args(argv)
    if args.studies:
        studies()
    results = runs(args.quick)
    print(f"{'drive':44} {'L/100 km':>9} {'mpg':>6} {'strokes/2':>10} {'steps/2':>9} {'wall s':>7}")
    for (cycle, transmission, config), (base, alpha, steps) in results.items():
        da = f"{(alpha.fuel_kg / base.fuel_kg - 1) * 100:+.3f} %" if alpha is not None else "-"
        print(f"{cycle + ' ' + transmission + ' ' + config:44} {base.l_per_100km:9.3f} "
              f"{base.mpg_us:6.2f} {da:>10} {(steps.fuel_kg / base.fuel_kg - 1) * 100:+.3f} % "
              f"{base.wall_time:7.1f}")
    schedules = schedule_runs(args.quick)
    for (cycle, transmission, config), (base, alpha, steps) in schedules.items():
        da = f"{(alpha.fuel_kg / base.fuel_kg - 1) * 100:+.3f} %" if alpha is not None else "-"
        print(f"{cycle + ' ' + transmission + ' ' + config + ' schedule':44} {base.l_per_100km:9.3f} "
              f"{base.mpg_us:6.2f} {da:>10} {(steps.fuel_kg / base.fuel_kg - 1) * 100:+.3f} % "
              f"{base.wall_time:7.1f}")
    return print_checks(checks(args.quick, results, forward_runs(args.quick), schedules))


if __name__ == "__main__":
    raise SystemExit(main())
