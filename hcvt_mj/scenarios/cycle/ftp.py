"""``hcvt cycle ftp75`` and ``hcvt cycle label``: FTP-75 with its bags and cold start, and the
fuel-economy label figures, on the MuJoCo car.

Usage::

    hcvt cycle ftp75 [--transmission cvt|stock] [--strategy paper|efficient]
                     [--config paper|realistic] [--losses ...] [--vehicle F] [--json F] [--jobs 2]
    hcvt cycle label [the same options]

FTP-75 (:mod:`hcvt_mj.paper.ftp`) is driven as 40 CFR 86.135-12 runs it: the cold-start drive
(the UDDS from standstill, bags 1 and 2, 0-1372 s) and, after the 10-minute soak, the hot-start
drive (its first 505 s again from standstill, bag 3), each a :func:`hcvt_mj.scenarios.cycle.drive.run_cycle`
from rest with the engine idling. The soak is not simulated: the car stands with its engine off,
and the simulated engine has no thermal state to cool, so the hot-start drive starts from the
same state as the cold one. The cold start is bag 1's sourced fuel penalty (the vehicle file's
``[engine] cold_bag1_fuel_increase_pct``). Each bag's distance and fuel are cut from its drive's
samples at the bag's times; the city figure is 40 CFR 86.144's weighting. ``label`` adds the
HWFET drive (from standstill, as ``hcvt cycle hwfet``) and prints the unadjusted city and
highway figures, the pre-2008 label, the 2008-and-later derived 5-cycle label and the label of
the vehicle file's ``model_year``. The drives run in ``--jobs`` processes (default 2).

Exit status: 0 every drive valid, 1 bad input (one line), 2 a drive diverged, 3 a drive
finished outside the model's validity (the verdict names the drive and its flags).
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from hcvt_mj.paper import ftp
from hcvt_mj.paper.cycles import Cycle, load_cycle, mpg_us

MI = 1609.344                        # m per mile (exact)
BAG_DRIVE = {"bag1": "cold", "bag2": "cold", "bag3": "hot"}


def bag_cuts(drive: dict[str, object], times: dict[str, tuple[float, float]], t: object,
             x: object, fuel_l: object) -> dict[str, dict[str, float]]:
    """Each bag of ``times`` ((start, end) s) that lies on this drive: its distance (m), fuel (L)
    and duration (s), cut from the samples at times ``t`` (s, uniform), travel ``x`` (m) and
    cumulative fuel ``fuel_l`` (L)."""
    import numpy as np

    t, x, fuel_l = (np.asarray(a, float) for a in (t, x, fuel_l))
    dt = float(t[1] - t[0])
    out = {}
    for bag, (t0, t1) in times.items():
        if BAG_DRIVE[bag] != drive["name"]:
            continue
        a, b = int(round(t0 / dt)), int(round(t1 / dt))
        if not (0 <= a < b < t.size):
            raise ValueError(f"{bag}: {t0:g}-{t1:g} s is not on the {drive['name']} drive "
                             f"(0-{t[-1]:g} s)")
        out[bag] = {"distance_m": float(x[b] - x[a]), "fuel_l": float(fuel_l[b] - fuel_l[a]),
                    "duration_s": float(t[b] - t[a])}
    return out


def drive(job: dict[str, object]) -> dict[str, object]:
    """One drive of a job (``name``, ``cycle``, ``transmission``, ``strategy``, ``config``,
    ``losses``, ``design``, ``dt``, ``forced``, ``bags``: the bag times): its figures, verdict and
    bag cuts. Raises ValueError for a bad input, Diverged when the run diverges."""
    from hcvt_mj.paper.fuel import integrate_fuel
    from hcvt_mj.scenarios.cycle.drive import as_json, assess, checked_cycle_model, run_cycle
    from hcvt_mj.run.loop import Diverged

    design, cycle = job["design"], job["cycle"]
    model = checked_cycle_model(design, cycle, job["transmission"], job["config"], job["dt"],
                                job["losses"])
    try:
        r = run_cycle(cycle, job["transmission"], job["strategy"], job["config"], design,
                      model=model, losses=job["losses"])
    except Diverged as e:
        raise Diverged(f"the {job['name']} drive ({cycle.name}): {e}") from None
    v = assess(r, design, job["forced"])
    c = r.columns
    fuel_l = integrate_fuel(c["t"], r.fuel_rate) / design.engine.fuel_density * 1e3
    figures = as_json(r)
    figures.pop("engine_histogram", None)
    return {"name": job["name"], "cycle": cycle.name, "figures": figures,
            "bags": bag_cuts(job, job["bags"], c["t"], c["x"], fuel_l),
            "verdict": v.as_dict(), "verdict_lines": v.lines(), "exit_status": v.exit_status,
            "wall_time_s": r.wall_time, "sim_time_s": r.sim_time}


def jobs_for(design, transmission: str, strategy: str, config: str, losses: str | None,
             dt: float | None, forced: tuple[str, ...], schedules: ftp.Ftp75,
             hwfet: Cycle | None = None) -> list[dict[str, object]]:
    """The drives of FTP-75 (cold start, hot start) and, with ``hwfet``, the highway drive; the
    longest first, so that two processes finish together."""
    common = {"transmission": transmission, "strategy": strategy, "config": config,
              "losses": losses, "design": design, "dt": dt, "forced": forced,
              "bags": schedules.bag_times()}
    out = [{**common, "name": "cold", "cycle": schedules.cold},
           {**common, "name": "hot", "cycle": schedules.hot}]
    if hwfet is not None:
        out.insert(1, {**common, "name": "hwfet", "cycle": hwfet, "bags": {}})
    return out


def _worker_signals() -> None:
    """In a drive's worker process: Ctrl-C is the parent's to handle (it ends the workers), and
    SIGTERM and SIGHUP end the worker at once, without a traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)


def run_jobs(jobs: list[dict[str, object]], processes: int = 2) -> tuple[dict[str, dict], float]:
    """Each job's :func:`drive`, ``processes`` at a time (1: here, one after the other);
    (results by name, wall time s)."""
    t0 = time.perf_counter()
    if processes <= 1 or len(jobs) == 1:
        results = [drive(j) for j in jobs]
    else:
        pool = ProcessPoolExecutor(max_workers=min(processes, len(jobs)),
                                   initializer=_worker_signals)
        try:
            results = list(pool.map(drive, jobs))
        except BaseException:    # an error, Ctrl-C or SIGTERM: the other drives stop too
            for p in list((getattr(pool, "_processes", None) or {}).values()):
                p.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
    return {r["name"]: r for r in results}, time.perf_counter() - t0


def ftp75_figures(results: dict[str, dict], increase: float) -> dict[str, object]:
    """FTP-75's figures of the drives' results: each bag (distance, fuel, L/100 km, mpg; bag 1
    with the cold start's ``increase``, a fraction), the weighted city figure, and the warm
    cold-start drive's own (the UDDS from standstill, no cold start) beside it."""
    bags = {**results["cold"]["bags"], **results["hot"]["bags"]}
    warm1 = bags["bag1"]["fuel_l"]
    bags["bag1"] = {**bags["bag1"], "fuel_l_warm": warm1,
                    "fuel_l": ftp.cold_bag1_fuel(warm1, increase)}
    for b in ftp.BAGS:
        d = bags[b]
        d["phase"] = ftp.BAG_NAMES[b]
        d["distance_km"], d["distance_mi"] = d["distance_m"] / 1e3, d["distance_m"] / MI
        d["fuel_l_per_100km"] = d["fuel_l"] / (d["distance_m"] / 1e5)
        d["mpg_us"] = mpg_us(d["fuel_l_per_100km"])
    l100 = ftp.ftp_weighted_l_per_100km({b: bags[b]["distance_m"] for b in ftp.BAGS},
                                        {b: bags[b]["fuel_l"] for b in ftp.BAGS})
    warm = (warm1 + bags["bag2"]["fuel_l"]) / ((bags["bag1"]["distance_m"]
                                                + bags["bag2"]["distance_m"]) / 1e5)
    return {"ftp75_mpg_us": mpg_us(l100), "ftp75_l_per_100km": l100,
            "ftp75_distance_km": sum(bags[b]["distance_m"] for b in ftp.BAGS) / 1e3,
            "bags": bags, "cold_start": {"bag1_fuel_increase": increase,
                                         "model": "the vehicle file's sourced bag-1 fuel penalty "
                                                  "([engine] cold_bag1_fuel_increase_pct)"},
            "warm_udds_mpg_us": mpg_us(warm), "warm_udds_l_per_100km": warm}


def overall(results: dict[str, dict]) -> tuple[int, str]:
    """(exit status, verdict) of every drive: the worst status; the drives with flags named."""
    worst = max(r["exit_status"] for r in results.values())
    bad = [f"{n}: {r['verdict']['verdict']} ({', '.join(f['name'] for f in r['verdict']['flags'])})"
           for n, r in results.items() if r["exit_status"]]
    return worst, "valid" if not bad else "outside validity: " + "; ".join(bad)


def ftp75_summary(title: str, f: dict[str, object]) -> list[str]:
    """The FTP-75 lines of the summary."""
    lines = [title]
    for b in ftp.BAGS:
        d = f["bags"][b]
        extra = (f" (warm engine {d['fuel_l_warm']:.3f} L, cold start "
                 f"+{f['cold_start']['bag1_fuel_increase'] * 100:.0f} %)" if b == "bag1" else "")
        lines.append(f"  {b} {d['phase']:<14s} {d['duration_s']:5.0f} s  {d['distance_km']:6.3f} km "
                     f"({d['distance_mi']:.3f} mi)  fuel {d['fuel_l']:.3f} L{extra}  "
                     f"{d['fuel_l_per_100km']:.2f} L/100 km  {d['mpg_us']:.1f} mpg")
    lines.append(f"  FTP-75 weighted (0.43 cold / 0.57 hot, 40 CFR 86.144): "
                 f"{f['ftp75_l_per_100km']:.2f} L/100 km, {f['ftp75_mpg_us']:.1f} mpg (US); the "
                 f"warm UDDS of the same drive {f['warm_udds_mpg_us']:.1f} mpg")
    return lines


def _parser(prog: str, doc: str):
    from hcvt_mj.paper.loss_sets import LOSS_SETS
    from hcvt_mj.scenarios.cycle.model import CYCLE_CONFIGS, TRANSMISSIONS
    from hcvt_mj.scenarios.cycle.control import STRATEGIES
    from hcvt_mj.run.runguard import ArgumentParser

    p = ArgumentParser(prog=prog, description=doc)
    p.add_argument("--transmission", choices=TRANSMISSIONS, default="cvt")
    p.add_argument("--strategy", choices=STRATEGIES, default="paper",
                   help="CVT: paper (engine held at weo, Eq. 43) or efficient (the operating line "
                        "near the least fuel); either car: optimal (the fuel bound's schedule, "
                        "docs/optimum.md)")
    p.add_argument("--config", choices=CYCLE_CONFIGS, default="paper",
                   help="paper (ideal parts) or realistic (every loss), as hcvt cycle")
    p.add_argument("--losses", choices=LOSS_SETS, default=None,
                   help="the loss set (default: the config's), as hcvt cycle")
    p.add_argument("--vehicle", type=Path, default=None, help="vehicle TOML (default: the Ranger)")
    p.add_argument("--dt", type=float, default=None, help="timestep in s (default: as hcvt cycle)")
    p.add_argument("--json", type=Path, default=None, help="write the figures and verdicts as JSON")
    p.add_argument("--jobs", type=int, default=2, help="drives run at once (processes; default 2)")
    p.add_argument("--force", action="store_true", help="run an implausible design anyway")
    return p


def _setup(args, needs_year: bool):
    """(design, forced findings, FTP-75 schedules) of the arguments; ValueError (one line)."""
    from hcvt_mj.paper.params import default_design, load_design
    from hcvt_mj.scenarios.cycle.drive import checked_cycle_model, design_findings
    from hcvt_mj.scenarios.cycle.model import cycle_engine
    from hcvt_mj.run.runguard import check_output

    if args.jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {args.jobs}")
    design = load_design(args.vehicle) if args.vehicle else default_design(args.config)
    forced = tuple(f.message for f in design_findings(design, args.force))
    where = args.vehicle or "the vehicle file"
    cycle_engine(design)                      # has the cycles' [engine]
    if design.engine.cold_bag1_fuel_increase is None:
        raise ValueError(f"{where}: FTP-75 needs the cold start's 'engine.cold_bag1_fuel_increase_pct' "
                         "(the Ranger's file has it, with its source)")
    if needs_year and design.model_year is None:
        raise ValueError(f"{where}: the label needs the vehicle's 'model_year'")
    if args.json is not None:
        check_output(args.json, "the JSON file")
    schedules = ftp.ftp75_schedules(load_cycle("udds"))
    # the model's checks (loss set, timestep) here, before any drive starts
    checked_cycle_model(design, schedules.cold, args.transmission, args.config, args.dt, args.losses)
    return design, forced, schedules


def _run(args, prog: str, hwfet: bool):
    """The drives of the parsed ``args``: (0, results, design, wall time s), or after a printed
    one-line error (1 bad input or 2 diverged, None, design or None, 0)."""
    from hcvt_mj.paper.cycles import CycleError
    from hcvt_mj.paper.params import DesignFileError
    from hcvt_mj.run.loop import Diverged
    from hcvt_mj.run.runguard import one_line

    design = forced = None
    try:
        design, forced, schedules = _setup(args, hwfet)
        jobs = jobs_for(design, args.transmission, args.strategy, args.config, args.losses,
                        args.dt, forced, schedules, load_cycle("hwfet") if hwfet else None)
        print(f"{prog}: {len(jobs)} drives ({', '.join(j['cycle'].name for j in jobs)}) in "
              f"{min(args.jobs, len(jobs))} process(es) ...", flush=True)
        results, wall = run_jobs(jobs, args.jobs)
    except (DesignFileError, CycleError, ValueError) as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1, None, design, 0.0
    except Diverged as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        if args.json is not None:
            from hcvt_mj.run import verdict as vd
            from hcvt_mj.run.runguard import write_json
            write_json(args.json, {"verdict": vd.diverged(one_line(e), forced).as_dict()})
        return 2, None, design, 0.0
    return 0, results, design, wall


def _header(args, design) -> str:
    what = args.transmission + (f" [{args.strategy}, {args.config}]" if args.transmission == "cvt"
                                else f" [{args.config}]")
    return f"{design.name}: {what}"


def _finish(args, out: dict[str, object], results: dict[str, dict], wall: float) -> int:
    from hcvt_mj.run.runguard import saved, write_json

    status, text = overall(results)
    for n, r in results.items():
        print(f"  {n} drive ({r['cycle']}): " + r["verdict_lines"][0].strip()
              + "".join("; " + ln.strip() for ln in r["verdict_lines"][1:]))
    print(f"  verdict: {text}")
    print(f"  wall time {wall:.1f} s for {len(results)} drives")
    worst = max(results.values(), key=lambda r: r["exit_status"])["verdict"]
    verdict = {"verdict": worst["verdict"], "exit_status": status, "summary": text,
               "flags": [{**f, "drive": n} for n, r in results.items() for f in r["verdict"]["flags"]],
               "forced": worst["forced"], "diverged": None, "limits": worst["limits"]}
    out.update({"verdict": verdict, "exit_status": status, "wall_time_s": wall,
                "drives": {n: {"cycle": r["cycle"], "verdict": r["verdict"], **r["figures"]}
                           for n, r in results.items()}})
    if args.json is not None:
        if not saved(lambda: write_json(args.json, out), args.json, "the JSON file"):
            return 1
        print(f"  figures: {args.json}")
    return status


def _guarded(run, argv: list[str] | None) -> int:
    """``run(argv)`` with SIGTERM and SIGHUP as Ctrl-C: an interrupted run returns 128 + N."""
    from hcvt_mj.run.runguard import interrupted_status, signals_as_interrupt

    with signals_as_interrupt():
        try:
            return run(sys.argv[1:] if argv is None else list(argv))
        except KeyboardInterrupt:
            status, name = interrupted_status()
            print(f"\ninterrupted by {name}", file=sys.stderr)
            return status


def main_ftp75(argv: list[str] | None = None) -> int:
    """``hcvt cycle ftp75`` (module docstring); returns the exit status."""
    return _guarded(_ftp75, argv)


def main_label(argv: list[str] | None = None) -> int:
    """``hcvt cycle label`` (module docstring); returns the exit status."""
    return _guarded(_label, argv)


def _ftp75(argv: list[str]) -> int:
    args = _parser("hcvt cycle ftp75", "FTP-75 with its bags and cold start").parse_args(argv)
    status, results, design, wall = _run(args, "hcvt cycle ftp75", hwfet=False)
    if results is None:
        return status
    f = ftp75_figures(results, design.engine.cold_bag1_fuel_increase)
    print("\n".join(ftp75_summary(f"FTP-75, {_header(args, design)}", f)))
    out = {"transmission": args.transmission, "strategy": args.strategy, "config": args.config,
           "vehicle": design.name, **f}
    return _finish(args, out, results, wall)


def label_figures(f: dict[str, object], hwfet_mpg: float, model_year: int) -> dict[str, object]:
    """The label figures of FTP-75's figures ``f`` and the HWFET figure (mpg): unadjusted, both
    labels, and the label of ``model_year`` (``city_label_mpg``, ``highway_label_mpg``)."""
    city = f["ftp75_mpg_us"]
    pre = ftp.pre2008_label(city, hwfet_mpg)
    derived = ftp.derived_5cycle_label(city, hwfet_mpg, max(model_year, ftp.DERIVED_5CYCLE_FROM))
    own = ftp.label_for(model_year, city, hwfet_mpg)
    return {"ftp75_mpg_us": city, "hwfet_mpg_us": hwfet_mpg,
            "unadjusted_combined_mpg_us": ftp.combined_mpg(city, hwfet_mpg),
            "model_year": model_year, "label_rule": own.rule,
            "city_label_mpg": own.city, "highway_label_mpg": own.highway,
            "combined_label_mpg": own.combined,
            "labels": {"pre2008": pre.as_dict(), "derived_5cycle": derived.as_dict()}}


def _label(argv: list[str]) -> int:
    args = _parser("hcvt cycle label", "the fuel-economy label figures: FTP-75 and HWFET"
                   ).parse_args(argv)
    status, results, design, wall = _run(args, "hcvt cycle label", hwfet=True)
    if results is None:
        return status
    f = ftp75_figures(results, design.engine.cold_bag1_fuel_increase)
    hw = results["hwfet"]["figures"]["mpg_us"]
    lab = label_figures(f, hw, design.model_year)
    print("\n".join(ftp75_summary(f"label, {_header(args, design)}, model year {design.model_year}", f)))
    print(f"  HWFET from standstill: {results['hwfet']['figures']['fuel_l_per_100km']:.2f} L/100 km, "
          f"{hw:.1f} mpg (US)")
    print(f"  unadjusted: city {lab['ftp75_mpg_us']:.1f}, highway {hw:.1f}, combined "
          f"{lab['unadjusted_combined_mpg_us']:.1f} mpg")
    for key in ("pre2008", "derived_5cycle"):
        d = lab["labels"][key]
        print(f"  {d['rule']}: city {d['city_mpg']:.1f} ({d['city_label_mpg']}), highway "
              f"{d['highway_mpg']:.1f} ({d['highway_label_mpg']}), combined {d['combined_mpg']:.1f} "
              f"({d['combined_label_mpg']}) mpg")
    print(f"  label of model year {design.model_year}: city {lab['city_label_mpg']:.1f}, highway "
          f"{lab['highway_label_mpg']:.1f} mpg ({lab['label_rule']})")
    if args.vehicle is None:
        from hcvt_mj.scenarios.cycle.compare import LABEL_MPG
        print(f"  the 1997 Ranger 2.3 L manual's real label: city {LABEL_MPG['udds']:.0f}, highway "
              f"{LABEL_MPG['hwfet']:.0f} mpg (fueleconomy.gov)")
    out = {"transmission": args.transmission, "strategy": args.strategy, "config": args.config,
           "vehicle": design.name, **f, **lab}
    return _finish(args, out, results, wall)
