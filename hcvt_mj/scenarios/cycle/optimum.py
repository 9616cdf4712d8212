"""``hcvt cycle optimum``: the least fuel the car can burn on a cycle, by dynamic programming.

Usage::

    hcvt cycle optimum CYCLE [--transmission cvt|stock] [--config paper|realistic] [--vehicle F]
                             [--json F] [--csv F]

CYCLE is ``udds``, ``hwfet``, ``us06`` or a CSV path (:mod:`hcvt_mj.paper.cycles`). The quasi-static
car is :mod:`hcvt_mj.quasistatic` and its dynamic programme :mod:`hcvt_mj.bound` (numpy only, no
MuJoCo); this module is their command line: the bound's fuel (L, L/100 km, mpg), what it leaves
out, and its schedule (gear, stroke, engine speed and torque per step) to CSV. Exit status: 0 done,
1 bad input (one line on stderr), 3 the car cannot follow the schedule anywhere within its limits.
It also gives the ``optimal`` strategy of both forward models (``hcvt cycle --strategy optimal``,
MuJoCo or the twin) its feed-forward: :func:`optimal_feedforward`, and :func:`optimal_first` for
their command lines (the bound computed and reported before the drive).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from hcvt_mj.paper.cycles import Cycle, CycleError, load_cycle
from hcvt_mj.paper.params import Design, DesignFileError, default_design, load_design
from hcvt_mj.bound.optimum import CONFIGS, LEAVES_OUT, MODES, TRANSMISSIONS, Bound, fuel_bound
from hcvt_mj.bound.dp import Infeasible

RPM = 30.0 / math.pi        # rpm per rad/s
JSON_KEYS = ("cycle", "transmission", "config", "fuel_l", "l_per_100km", "mpg_us", "distance_km",
             "duration_s", "shifts", "n_alpha", "substeps", "wall_time_s", "leaves_out")


def summary(b: Bound) -> str:
    """The bound in the units people read, with what it leaves out."""
    d, cvt = b.demand, b.transmission == "cvt"
    seconds = {m: float(np.sum(d.h[b.mode == k])) for k, m in enumerate(MODES)}
    driven = b.mode >= MODES.index("slip")
    grid = (f"{b.n_alpha} strokes x {int(b.gear.max())} gears" if cvt else "the gears")
    lines = [
        f"optimum {b.cycle}: {b.transmission} [{b.config}], the least-fuel bound by dynamic "
        f"programming over {grid}, {b.substeps} substeps per schedule interval",
        f"  distance {b.distance_km:.3f} km in {float(np.sum(d.h)):.0f} s; {b.shifts} gear changes; "
        f"clutch slipping {seconds['slip']:.0f} s, declutched {seconds['neutral']:.0f} s, "
        f"stopped {seconds['stop']:.0f} s",
        f"  fuel {b.fuel_l:.3f} L: {b.l_per_100km:.2f} L/100 km, {b.mpg_us:.1f} mpg (US)",
        f"  engine {b.we[driven].min() * RPM:.0f} .. {b.we[driven].max() * RPM:.0f} rpm, "
        f"torque {b.Te[driven].min():.1f} .. {b.Te[driven].max():.1f} N m" if driven.any() else
        "  the engine never drives",
        "  a bound for the forward car, not a drive: " + "; ".join(LEAVES_OUT),
        f"  wall time {b.wall_time:.1f} s",
    ]
    return "\n".join(lines)


def as_json(b: Bound) -> dict[str, object]:
    """The bound's figures for ``--json`` (:data:`JSON_KEYS`)."""
    return {"cycle": b.cycle, "transmission": b.transmission, "config": b.config,
            "fuel_l": b.fuel_l, "l_per_100km": b.l_per_100km, "mpg_us": b.mpg_us,
            "distance_km": b.distance_km, "duration_s": float(np.sum(b.demand.h)),
            "shifts": b.shifts, "n_alpha": b.n_alpha, "substeps": b.substeps,
            "wall_time_s": b.wall_time, "leaves_out": list(LEAVES_OUT)}


def schedule_table(b: Bound) -> dict[str, np.ndarray]:
    """The bound's schedule, one row per step, in physical units (the unit in each name)."""
    d = b.demand
    return {
        "t [s]": d.t, "step [s]": d.h, "speed [km/h]": d.v * 3.6,
        "rear axle torque [N m]": 2.0 * d.T,
        "gear (0 neutral)": b.gear.astype(float), "swash plate alpha": b.alpha,
        "mode (" + "; ".join(f"{k} {m}" for k, m in enumerate(MODES)) + ")": b.mode.astype(float),
        "engine speed [rpm]": b.we * RPM, "engine torque [N m]": b.Te,
        "engine power [kW]": b.we * b.Te / 1e3, "fuel rate [g/s]": b.rate * 1e3,
        "fuel [g]": np.cumsum(b.rate * d.h) * 1e3,
    }


def main(argv: list[str] | None = None) -> int:
    """The CLI (module docstring); returns the exit status."""
    from hcvt_mj.run.runguard import (ArgumentParser, check_output, one_line, saved, write_json,
                                      write_table)

    argv = sys.argv[1:] if argv is None else list(argv)
    p = ArgumentParser(prog="hcvt cycle optimum", description=__doc__.split("\n")[0])
    p.add_argument("cycle", help="udds, hwfet, us06 or a CSV file (columns cycSecs, cycMps)")
    p.add_argument("--transmission", choices=TRANSMISSIONS, default="cvt")
    p.add_argument("--config", choices=CONFIGS, default="paper",
                   help="paper (ideal parts) or realistic (every loss, as the MuJoCo car's)")
    p.add_argument("--vehicle", type=Path, default=None,
                   help="vehicle TOML (default: the paper's Ranger; realistic: ranger_1997_epa.toml, as hcvt cycle)")
    p.add_argument("--json", type=Path, default=None, help="write the figures as JSON")
    p.add_argument("--csv", type=Path, default=None, metavar="FILE",
                   help="write the schedule (gear, stroke, engine speed and torque per step)")
    args = p.parse_args(argv)
    try:
        design = load_design(args.vehicle) if args.vehicle else default_design(args.config)
        cycle = load_cycle(args.cycle)
        for path, what in ((args.json, "the JSON file"), (args.csv, "the table")):
            if path is not None:
                check_output(path, what)
        if design.engine is None:
            raise ValueError(f"{design.name}: the vehicle file has no [engine] section (the bound "
                             "needs the engine's fuel map)")
    except (DesignFileError, CycleError, ValueError) as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1
    try:
        b = fuel_bound(cycle, design, args.transmission, args.config, progress=_Progress())
    except Infeasible as e:
        print(f"\nerror: {one_line(e)}", file=sys.stderr)
        return 3
    except ValueError as e:
        print(f"\nerror: {one_line(e)}", file=sys.stderr)
        return 1
    print(summary(b))
    if args.json is not None:
        if not saved(lambda: write_json(args.json, as_json(b)), args.json, "the JSON file"):
            return 1
        print(f"  figures: {args.json}")
    if args.csv is not None and not write_table(args.csv, schedule_table(b)):
        return 1
    return 0


class _Progress:
    """Progress on stderr, once the bound has taken more than :data:`AFTER` seconds: the share
    of the cycle done, redrawn in place on a terminal, a line per tenth otherwise."""

    AFTER = 2.0

    def __init__(self, stream=sys.stderr) -> None:
        import time

        self.clock, self.stream = time.perf_counter, stream
        self.start = self.clock()
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.shown = -1

    def __call__(self, t: float, total: float) -> None:
        if self.clock() - self.start < self.AFTER:
            return
        frac = min(1.0, t / total) if total > 0 else 1.0
        step = int(frac * (100 if self.tty else 10))
        if step == self.shown:
            return
        self.shown = step
        text = f"optimum: {frac * 100:3.0f} % of the cycle ({t:.0f} / {total:.0f} s)"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if frac >= 1.0 else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


#: kg of fuel the followable schedule charges each gear change (:func:`optimal_feedforward`): what
#: the forward car's declutched, rev-matched, slipped-in shift costs it beyond the flywheel's
#: energy the bound already pays (docs/optimum.md, "The followable schedule", measured there)
SHIFT_COST_KG = 0.0


def followable_limits(design: Design) -> tuple[float, float]:
    """(the lowest locked engine speed, rad/s; the fuel charged per shift, kg) of the schedule
    the forward car follows: it declutches below the controller's ``NEUTRAL_MARGIN`` x idle, so
    the schedule locks no slower than that with the efficient strategy's ``SPEED_BAND`` above it
    (room for the car's stroke, a little off the schedule), and :data:`SHIFT_COST_KG` a shift."""
    from hcvt_mj.scenarios.cycle import control as cc

    return cc.NEUTRAL_MARGIN * (1.0 + cc.SPEED_BAND) * design.engine.idle_speed, SHIFT_COST_KG


def optimal_feedforward(cycle: Cycle, design: Design, transmission: str, config: str):
    """The ``optimal`` strategy's feed-forward (:mod:`hcvt_mj.bound.feedforward`), the bound
    (:func:`hcvt_mj.bound.optimum.fuel_bound` of ``design``'s car, before
    :func:`hcvt_mj.paper.params.driven_design`: the bound takes the config's retrofit itself; the
    least any drive can burn, the figure every strategy is compared against) and the followable
    schedule the feed-forward comes from (the same DP with :func:`followable_limits`: not a
    bound; its fuel at or above the bound's). Raises :class:`hcvt_mj.bound.dp.Infeasible` where
    the bound finds no way through the cycle."""
    from hcvt_mj.bound.feedforward import of_bound
    from hcvt_mj.scenarios.cycle import control as cc

    b = fuel_bound(cycle, design, transmission, config)
    lock_speed, shift_cost = followable_limits(design)
    f = fuel_bound(cycle, design, transmission, config, lock_speed=lock_speed, shift_cost=shift_cost)
    # a gear's spell between two of another shorter than the efficient strategy's hold (HOLD_TIME)
    # is not asked for (hcvt_mj.bound.feedforward: gear hunting); the engine speed asked moves
    # no faster than OPTIMAL_RATE (its drives stay within Pmax; the stroke's engine speed moves
    # at the same rate, the plugin's OptimalTarget)
    return of_bound(f, design.engine.idle_speed, cc.HOLD_TIME, cc.OPTIMAL_RATE), b, f


def optimal_first(strategy: str, cycle: Cycle, design: Design, transmission: str, config: str):
    """The feed-forward a drive of ``strategy`` needs, for the command lines of both models: (0,
    None) for a strategy other than optimal; for the optimal one its bound, computed before the
    drive, saying so on stdout: (0, the feed-forward), or (status, None) with the one-line error
    on stderr (1 bad input, 3 no way through the cycle within the car's limits)."""
    from hcvt_mj.run.runguard import one_line

    if strategy != "optimal":
        return 0, None
    print(f"optimal: the fuel bound of this car on {cycle.name} first ({transmission} [{config}], "
          "hcvt cycle optimum; a few seconds) ...", flush=True)
    try:
        ff, b, f = optimal_feedforward(cycle, design, transmission, config)
    except Infeasible as e:
        print(f"error: the bound: {one_line(e)}", file=sys.stderr)
        return 3, None
    except ValueError as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1, None
    lock_speed, shift_cost = followable_limits(design)
    charge = f"{shift_cost * 1e3:.2f} g charged a shift" if shift_cost > 0 else "no charge per shift"
    print(f"  bound {b.fuel_l:.3f} L ({b.mpg_us:.1f} mpg), {b.shifts} gear changes, in "
          f"{b.wall_time:.1f} s; the drive follows the schedule the car can follow, "
          f"{f.fuel_l:.3f} L, {f.shifts} gear changes, in {f.wall_time:.1f} s (engine locked "
          f"from {lock_speed * RPM:.0f} rpm, {charge}; docs/optimum.md)", flush=True)
    return 0, ff


if __name__ == "__main__":
    raise SystemExit(main())
