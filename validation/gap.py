"""Where a forward drive burns more than its bound: ``python -m validation.gap [CYCLE] [options]``.

Drives one car on one cycle forward (``--model mujoco``, the default, or ``quasistatic``, the
twin) and computes its bound and the followable schedule the ``optimal`` strategy follows
(``hcvt cycle optimum``, docs/optimum.md); prints the forward drive's fuel against each, split
by the trace's phase (one-second windows: stop, accel, cruise, decel) and by the bound's mode
(stop, neutral, slip, locked), and the forward drive's braking in gear by the engine's torque
and its own fuel by its powertrain state in each phase (:mod:`hcvt_mj.bound.gap`). The parts
add up to the whole difference. ``--figure STEM`` also writes the gap summed over the cycle
(STEM.png, STEM.svg: :mod:`hcvt_mj.io.gap_figure`). docs/optimum.md quotes these figures
("Where the gap is burned").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hcvt_mj.bound.gap import braking, by_mode, by_phase, by_state, state_table, table

STRATEGIES = ("optimal", "efficient", "paper", "manual")
OWN = {"cvt": ("optimal", "efficient", "paper"), "stock": ("optimal", "manual")}


def drive(cycle, transmission: str, strategy: str, config: str, model: str, ff):
    """The forward drive's samples: (t s, fuel rate kg/s, clutch locked, driver slowing, engine
    torque N m, engine speed rad/s, powertrain state, driver pushing) and its fuel (kg)."""
    import numpy as np

    from hcvt_mj.paper.params import default_design

    design = default_design(config)
    if model == "quasistatic":
        from hcvt_mj.scenarios.cycle.twin import DT, run_twin
        from hcvt_mj.twin.forward import DRIVE

        r = run_twin(cycle, [design], transmission, strategy, config, series=True,
                     feedforward=ff if strategy == "optimal" else None)
        s = {k: v[:, 0] for k, v in r.series.items()}
        return (s["t"] - 0.5 * DT, s["rate"], s["state"] == DRIVE, s["T"] < 0.0, s["Te"], s["we"],
                s["state"].astype(int), s["T"] > 0.0, float(r.fuel_kg[0]))
    from hcvt_mj.paper.fuel import integrate_fuel
    from hcvt_mj.scenarios.cycle.control import STATES
    from hcvt_mj.scenarios.cycle.drive import run_cycle

    r = run_cycle(cycle, transmission, strategy, config, design,
                  feedforward=ff if strategy == "optimal" else None)
    c = r.columns
    t = c["t"]
    fuel = float(integrate_fuel(t, r.fuel_rate)[-1])          # the drive's own figure
    return (t, r.fuel_rate, c["state"] == STATES.index("drive"), c["F"] < 0.0, c["Te"], c["we"],
            np.rint(c["state"]).astype(int), c["F"] > 0.0, fuel)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m validation.gap", description=__doc__.split("\n")[0])
    p.add_argument("cycle", nargs="?", default="udds", help="udds (default), hwfet or us06")
    p.add_argument("--transmission", choices=("cvt", "stock"), default="cvt")
    p.add_argument("--strategy", choices=STRATEGIES, default="optimal",
                   help="the forward drive's (manual: the stock truck's own schedule)")
    p.add_argument("--config", choices=("paper", "realistic"), default="paper")
    p.add_argument("--model", choices=("mujoco", "quasistatic"), default="mujoco")
    p.add_argument("--figure", type=Path, default=None, metavar="STEM",
                   help="also write STEM.png and STEM.svg: the gap summed over the cycle")
    args = p.parse_args(argv)
    if args.strategy not in OWN[args.transmission]:
        p.error(f"--strategy {args.strategy} is not the {args.transmission} car's "
                f"(its own: {', '.join(OWN[args.transmission])})")
    strategy = "paper" if args.strategy == "manual" else args.strategy
    from hcvt_mj.paper.cycles import load_cycle
    from hcvt_mj.paper.fuel import FuelModel
    from hcvt_mj.paper.params import default_design
    from hcvt_mj.scenarios.cycle.optimum import optimal_feedforward

    cycle = load_cycle(args.cycle)
    design = default_design(args.config)
    print(f"{cycle.name}, {args.transmission} {args.strategy}, {args.config} config, "
          f"{args.model}: the bound and the followable schedule ...", flush=True)
    ff, bound, schedule = optimal_feedforward(cycle, design, args.transmission, args.config)
    print(f"  bound {bound.fuel_kg * 1e3:.1f} g, followable schedule {schedule.fuel_kg * 1e3:.1f} g; "
          "the forward drive ...", flush=True)
    t, rate, locked, slowing, Te, we, state, pushing, fuel = drive(cycle, args.transmission, strategy, args.config,
                                                   args.model, ff)
    print(f"  forward {fuel * 1e3:.1f} g: {fuel / bound.fuel_kg - 1:+.2%} over the bound, "
          f"{fuel / schedule.fuel_kg - 1:+.2%} over the followable schedule", "", sep="\n")
    lines = []
    for name, ref in (("bound", bound), ("schedule", schedule)):
        lines += table(f"By the trace's phase, against the {name} (fuel, and the engine's positive "
                       "work):", by_phase(cycle, t, rate, ref, Te * we), "forward", name)
        lines += table(f"By the {name}'s mode:", by_mode(t, rate, ref), "forward", name)
    f = FuelModel(design.engine)
    lines += table("The forward drive braking in gear (the clutch locked, the driver slowing), by "
                   "the engine's torque; beside it, idling declutched over the same time:",
                   braking(t, rate, locked, slowing, Te, we, f.motoring_torque,
                           design.engine.fuel_cut_speed, f.idle_rate()), "forward", "idling")
    from hcvt_mj.scenarios.cycle.control import STATES
    lines += state_table("The forward drive's own fuel by its powertrain state in each phase (s, g; "
                         "in brackets the g where the driver asks for a positive force):",
                         by_state(cycle, t, rate, state, STATES, pushing))
    print("\n".join(lines))
    if args.figure is not None:
        from hcvt_mj.io.gap_figure import gap_figure

        paths = gap_figure(args.figure, cycle, t, rate, bound, schedule,
                           f"{cycle.name}: {args.transmission} {args.strategy}, {args.config} "
                           f"config ({args.model}) against its bound")
        print("figure: " + ", ".join(str(x) for x in paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
