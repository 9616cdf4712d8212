"""Write figures of a run as PNG and SVG: the paper's Fig. 7 from the ramp, or a drive cycle's.

Without ``--cycle``: runs the ramp (no recording) and writes ``<out>/fig7_<config>.png`` and
``.svg``: wheel speed, tyre torque, gearbox ratio, swash plate, engine speed and engine torque
against t_hat, each over its closed form (Eqs. 41-44) with its physical unit on the right-hand
axis, and a residual panel.

With ``--cycle CYCLE``: drives it (no recording; ``--duration`` its first seconds) and writes
``<out>/cycle_<cycle>_<drive>_speed`` (the speed over the schedule with the EPA tolerance band,
engine speed, gearbox ratio), ``_bsfc`` (the engine's operating points over the scaled BSFC map,
sized and coloured by the time spent) and ``_energy`` (the engine's work and where it went), each
``.png`` and ``.svg``; ``<drive>`` is ``stock_<config>`` or ``cvt_<strategy>_<config>``.

With ``--sensitivity``: the sensitivity study of the CVT-vs-stock answer
(:mod:`hcvt_mj.sweeps.sensitivity`; ``--workers N`` processes, ``--no-mujoco`` without the MuJoCo
car's drives, ``--duration`` the cycles' first seconds): one line per bound or drive on stderr,
``<out>/sensitivity_<config>.md``, ``.csv``, ``.json`` and the tornado figure
``<out>/sensitivity_<config>_tornado.png`` and ``.svg``, then the answer with its band; exit 0
if every drive is valid, 2 if one diverged, 3 if one finished outside validity (the table says
which; its figure is not counted).

Either way the run's verdict follows the files, and the exit status is ``hcvt ramp``'s or ``hcvt
cycle``'s on the same run (0 valid, 2 diverged, 3 outside the model's validity; 1 bad input,
an output path that cannot be written included, refused before the run).
"""

from __future__ import annotations

from hcvt_mj.run.runguard import ArgumentParser, check_output
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="hcvt figures", description=__doc__.split("\n")[0])
    p.add_argument("--cycle", default=None, metavar="CYCLE",
                   help="a drive cycle's figures instead of Fig. 7: udds, hwfet, us06 or a CSV file")
    p.add_argument("--transmission", choices=("cvt", "stock"), default="cvt",
                   help="with --cycle: the drive line (default cvt)")
    p.add_argument("--strategy", choices=("paper", "efficient"), default="paper",
                   help="with --cycle, CVT only: paper (engine held at weo) or efficient (near least fuel)")
    p.add_argument("--config", choices=("paper", "realistic"), default=None,
                   help="the ramp's (or with --cycle the drive's: realistic with gear-mesh losses) "
                        "configuration (default paper; with --sensitivity realistic)")
    p.add_argument("--out", type=Path, default=Path("logs/figures"), help="folder of the figures")
    p.add_argument("--duration", type=float, default=None,
                   help="s of the ramp (default: all of it, 10 tau = 100 s for the Ranger) or of "
                        "the cycle from its start (default: all of it)")
    p.add_argument("--csv", type=Path, default=None, metavar="FILE",
                   help="also write the run's samples (physical units) to this CSV file")
    p.add_argument("--sensitivity", action="store_true",
                   help="the sensitivity study of the CVT-vs-stock answer: table and tornado figure")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="with --sensitivity: processes at once (default: the CPU count)")
    p.add_argument("--no-mujoco", action="store_true",
                   help="with --sensitivity: bounds and the twin only, no MuJoCo drives")
    args = p.parse_args(argv)
    if args.config is None:
        args.config = "realistic" if args.sensitivity else "paper"
    try:
        if args.sensitivity and args.cycle is not None:
            raise ValueError("--sensitivity and --cycle exclude each other")
        if (args.workers is not None or args.no_mujoco) and not args.sensitivity:
            raise ValueError("--workers and --no-mujoco need --sensitivity")
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers must be at least 1, got {args.workers}")
        if args.sensitivity and args.csv is not None:
            raise ValueError("--csv is not for --sensitivity: the study writes its own CSV in --out")
        check_output(args.out, "the figures", folder=True)
        check_output(args.csv, "the table")
    except ValueError as e:
        print(f"hcvt figures: error: {e}", file=sys.stderr)
        return 1

    from hcvt_mj.io.figures import FiguresUnavailable, _matplotlib

    try:
        _matplotlib()               # before the run: a missing matplotlib is said at once
    except FiguresUnavailable as e:
        print(f"hcvt figures: {e}", file=sys.stderr)
        return 1
    if args.sensitivity:
        return _sensitivity(args)
    made = _cycle(args) if args.cycle is not None else _ramp(args)
    if isinstance(made, int):
        return made
    paths, table, verdict = made
    if args.csv is not None:
        from hcvt_mj.io.table import write_csv

        try:
            paths.append(write_csv(args.csv, table()))
        except OSError as e:
            print(f"hcvt figures: cannot write the table {args.csv}: {e}", file=sys.stderr)
            return 1
    for path in paths:
        print(f"written: {path}")
    print("\n".join(verdict.lines()))
    return verdict.exit_status


def _ramp(args):
    """Fig. 7's files, the ramp's table (a callable) and its verdict, or an exit status."""
    from hcvt_mj.io.fig7 import fig7
    from hcvt_mj.paper.engine import ranger_2_3l
    from hcvt_mj.paper.params import ranger
    from hcvt_mj.scenarios.ramp.drive import ProgressBar, RampDiverged, ramp_verdict, run_ramp, sample_table
    from hcvt_mj.run.runguard import one_line

    design = ranger()
    try:
        result = run_ramp(args.config, design, duration=args.duration, progress=ProgressBar())
    except RampDiverged as e:
        print(f"hcvt figures: error: {one_line(e)}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"hcvt figures: {one_line(e)}", file=sys.stderr)
        return 1
    try:
        paths = fig7(result, design, args.out / f"fig7_{args.config}")
    except OSError as e:
        print(f"hcvt figures: cannot write to {args.out}: {e}", file=sys.stderr)
        return 1
    return paths, lambda: sample_table(result, design), ramp_verdict(result, design, ranger_2_3l())


def _cycle(args):
    """The cycle's three figures, its table (a callable) and its verdict, or an exit status."""
    import math

    from hcvt_mj.io.cycle_figures import cycle_figures, sample_table
    from hcvt_mj.paper.cycles import CycleError, load_cycle
    from hcvt_mj.paper.fuel import FuelModel
    from hcvt_mj.paper.params import default_design
    from hcvt_mj.scenarios.cycle.drive import assess, checked_cycle_model, run_cycle
    from hcvt_mj.scenarios.cycle.control import STATES
    from hcvt_mj.run.loop import Diverged, ProgressBar
    from hcvt_mj.run.runguard import one_line

    design = default_design(args.config)   # the truck hcvt cycle drives in this config
    try:
        full = load_cycle(args.cycle)
        if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
            raise ValueError(f"--duration must be a positive number of seconds, got {args.duration}")
        cycle = full if args.duration is None else full.segment(0.0, args.duration)
        model = checked_cycle_model(design, cycle, args.transmission, args.config)
    except (CycleError, ValueError) as e:
        print(f"hcvt figures: {one_line(e)}", file=sys.stderr)
        return 1
    try:
        r = run_cycle(cycle, args.transmission, args.strategy, args.config, design, model=model,
                      progress=ProgressBar())
    except Diverged as e:
        print(f"hcvt figures: error: {one_line(e)}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"hcvt figures: {one_line(e)}", file=sys.stderr)
        return 1
    drive = f"stock_{args.config}" if args.transmission == "stock" else f"cvt_{args.strategy}_{args.config}"
    try:
        paths = cycle_figures(r, cycle, FuelModel(design.engine), args.out / f"cycle_{full.name}_{drive}")
    except OSError as e:
        print(f"hcvt figures: cannot write to {args.out}: {e}", file=sys.stderr)
        return 1
    return paths, lambda: sample_table(r, STATES), assess(r, design)


def _sensitivity(args) -> int:
    """The sensitivity study's files and answer (module docstring); its exit status."""
    import math

    from hcvt_mj.run.runguard import one_line
    from hcvt_mj.sweeps.sensitivity import (MODELS, answer_line, exit_status, report_progress,
                                         run_study, write_outputs)

    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print(f"hcvt figures: error: --duration must be a positive number of seconds, got "
              f"{args.duration}", file=sys.stderr)
        return 1
    try:
        study = run_study(args.config, workers=args.workers, mujoco=not args.no_mujoco,
                          duration=args.duration, progress=report_progress)
    except ValueError as e:
        print(f"hcvt figures: error: {one_line(e)}", file=sys.stderr)
        return 1
    try:
        paths = write_outputs(study, args.out)
    except OSError as e:
        print(f"hcvt figures: cannot write to {args.out}: {e}", file=sys.stderr)
        return 1
    for path in paths:
        print(f"written: {path}")
    print(f"sensitivity [{args.config}]: {len(study.cases)} cases, wall time {study.wall_time_s:.0f} s")
    for m in MODELS:
        if study.panel(m) is not None:
            print("  " + answer_line(study, m))
    return exit_status(study)
