"""Where the twin's US06 fuel leaves the MuJoCo car's: ``python -m validation.twin_us06 [--drive
NAME] [--cache DIR]``.

For each drive (``--drive``, any of :data:`DRIVES`; default the stock truck in the paper config
and the CVT's efficient strategy in the realistic one, docs/twin.md), both models drive US06
(the MuJoCo car: :func:`hcvt_mj.scenarios.cycle.drive.run_cycle`; the twin:
:func:`hcvt_mj.scenarios.cycle.twin.run_twin` with its series) and their fuel rates are integrated on
the twin's 0.1-s steps. Each step is put in one class, the first that holds, by what the two
models do in it:

* ``mujoco behind``: the MuJoCo car more than 2 km/h below its schedule while the schedule
  accelerates (it cannot follow; full load or the CVT's torque cap);
* ``twin behind``: the same of the twin's car;
* ``catching up``: within :data:`CATCH_UP_S` after a stretch of either car behind (its driver's
  preview error and integral ask for more than the schedule until it is back on the trace);
* ``gear differs``: the two are in different gears;
* ``clutch / shift``: either is not in its locked drive state (a launch, a shift's declutched gap
  and slip-in, neutral);
* ``same gear, locked``: both locked in the same gear (what is left: the engine's operating point
  on the same wheel demand, the compressible line's swing about the steady state, the catch-up
  after a stretch behind);

and the fuel each model burns in each class is printed (g) with its difference, so that the
total difference splits into the parts. ``--cache DIR`` keeps each MuJoCo drive's columns
(``.npz``) so that a second run reads them instead of driving again.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.params import default_design

DRIVES = {"stock_paper": ("stock", "paper", "paper"),
          "stock_realistic": ("stock", "paper", "realistic"),
          "cvt_paper_paper": ("cvt", "paper", "paper"),
          "cvt_paper_realistic": ("cvt", "paper", "realistic"),
          "efficient_paper": ("cvt", "efficient", "paper"),
          "efficient_realistic": ("cvt", "efficient", "realistic")}
BEHIND_KMH = 2.0        # km/h below the schedule: about the EPA band's half width (2 mph, 3.2 km/h)
CATCH_UP_S = 10.0       # s: the driver's integral (DRIVER_KI) settles in a few preview times (0.6 s)
CLASSES = ("mujoco behind", "twin behind", "catching up", "gear differs", "clutch / shift",
           "same gear, locked")
MJ_DRIVE = 2            # hcvt_mj.scenarios.cycle.control.STATES.index("drive")


def mujoco_columns(cycle, transmission, strategy, config, cache: Path | None):
    """The MuJoCo drive's t, v, v_ref, gear, state and fuel rate (kg/s), from ``cache`` if there."""
    f = None if cache is None else cache / f"us06_{transmission}_{strategy}_{config}.npz"
    if f is not None and f.exists():
        return dict(np.load(f))
    from hcvt_mj.scenarios.cycle.drive import run_cycle

    r = run_cycle(cycle, transmission, strategy, config, default_design(config))
    out = {k: np.asarray(r.columns[k]) for k in ("t", "v", "v_ref", "gear", "state", "Te", "we",
                                                 "P", "alpha", "relief", "F")}
    out["rate"] = np.asarray(r.fuel_rate)
    if f is not None:
        f.parent.mkdir(parents=True, exist_ok=True)
        np.savez(f, **out)
    return out


def split(name: str, cache: Path | None = None) -> dict[str, tuple[float, float]]:
    """{class: (MuJoCo g, twin g)} of one drive (module docstring)."""
    from hcvt_mj.twin.forward import DRIVE
    from hcvt_mj.scenarios.cycle.twin import run_twin

    transmission, strategy, config = DRIVES[name]
    cycle = load_cycle("us06")
    mj = mujoco_columns(cycle, transmission, strategy, config, cache)
    tw = run_twin(cycle, [default_design(config)], transmission, strategy, config, series=True)
    s = tw.series
    t = s["t"][:, 0]
    h = np.gradient(t)                                      # the twin's steps (midpoints at t)
    # the MuJoCo car's fuel over each twin step: its cumulative fuel at the steps' ends
    from hcvt_mj.paper.fuel import integrate_fuel

    cum = integrate_fuel(mj["t"], mj["rate"])
    edges = np.concatenate(([t[0] - 0.5 * h[0]], t + 0.5 * h))
    mj_g = np.diff(np.interp(edges, mj["t"], cum)) * 1e3
    tw_g = s["rate"][:, 0] * h * 1e3
    near = np.searchsorted(mj["t"], t).clip(0, len(mj["t"]) - 1)
    v_sched = cycle.speed(t)
    accel = np.gradient(v_sched, t) > 0.0
    mj_behind = accel & (v_sched - mj["v"][near] > BEHIND_KMH / 3.6)
    tw_behind = accel & (v_sched - s["v"][:, 0] > BEHIND_KMH / 3.6)
    gear_diff = mj["gear"][near].round() != s["gear"][:, 0]
    unlocked = (mj["state"][near].round() != MJ_DRIVE) | (s["state"][:, 0] != DRIVE)
    behind_t = np.where(mj_behind | tw_behind, t, -np.inf)
    since = t - np.maximum.accumulate(behind_t)             # s since either car was behind
    catching = since <= CATCH_UP_S
    cls = np.select([mj_behind, tw_behind, catching, gear_diff, unlocked],
                    [0, 1, 2, 3, 4], default=5)
    # the engine's work (kJ) of both in each step: MuJoCo's at its samples, integrated likewise
    cumw = np.concatenate(([0.0], np.cumsum(0.5 * np.diff(mj["t"]) * (
        (mj["Te"] * mj["we"])[1:] + (mj["Te"] * mj["we"])[:-1]))))
    mj_w = np.diff(np.interp(edges, mj["t"], cumw)) / 1e3
    tw_w = s["Te"][:, 0] * s["we"][:, 0] * h / 1e3
    rpm = 30.0 / np.pi
    mj_we, tw_we = np.interp(t, mj["t"], mj["we"]) * rpm, s["we"][:, 0] * rpm
    return {c: (float(mj_g[cls == i].sum()), float(tw_g[cls == i].sum()),
                float(mj_w[cls == i].sum()), float(tw_w[cls == i].sum()),
                float(mj_we[cls == i].mean()) if (cls == i).any() else 0.0,
                float(tw_we[cls == i].mean()) if (cls == i).any() else 0.0)
            for i, c in enumerate(CLASSES)} | {
        "seconds": tuple(float(h[cls == i].sum()) for i in range(len(CLASSES)))}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m validation.twin_us06", description=__doc__.split("\n")[0])
    p.add_argument("--drive", choices=sorted(DRIVES), action="append", default=None,
                   help="the drive(s) to split (default stock_paper and efficient_realistic)")
    p.add_argument("--cache", type=Path, default=None, help="keep the MuJoCo drives' columns here")
    args = p.parse_args(argv)
    for name in args.drive or ["stock_paper", "efficient_realistic"]:
        r = split(name, args.cache)
        secs = r.pop("seconds")
        mj_tot, tw_tot = sum(v[0] for v in r.values()), sum(v[1] for v in r.values())
        # (the fuel, g, MuJoCo / twin; the engine's work, kJ; its mean speed, rpm)
        print(f"US06 {name}: MuJoCo {mj_tot:.1f} g, twin {tw_tot:.1f} g "
              f"({(tw_tot / mj_tot - 1) * 100:+.2f} %)")
        for (c, (a, b, wa, wb, na, nb)), sec in zip(r.items(), secs):
            print(f"  {c:18s} {sec:6.1f} s: MuJoCo {a:7.1f} g, twin {b:7.1f} g, twin - MuJoCo "
                  f"{b - a:+6.1f} g ({(b - a) / mj_tot * 100:+.2f} % of MuJoCo's total); engine "
                  f"work {wa:6.0f} / {wb:6.0f} kJ, mean engine speed {na:5.0f} / {nb:5.0f} rpm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
