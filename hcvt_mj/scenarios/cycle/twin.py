"""The quasi-static twin's drive of a cycle (:mod:`hcvt_mj.twin.forward`) with the MuJoCo
car's controller settings, and ``hcvt cycle CYCLE --model quasistatic``: the same summary lines and
``--json`` keys as the MuJoCo drive (:mod:`hcvt_mj.scenarios.cycle.drive`) where the twin has them.

The settings come from :mod:`hcvt_mj.scenarios.cycle.control` (their one source), so that the twin and
the ``hcvt.cycle_control`` plugin decide with the same numbers.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path


from hcvt_mj.paper.cycles import mpg_us
from hcvt_mj.paper.params import Design, driven_design
from hcvt_mj.twin.forward import LOSS_PARTS, Controls, DesignSet, TwinRun, drive
from hcvt_mj.scenarios.cycle import control as cc

RPM = math.pi / 30.0
DT = 0.1        # s, the twin's control step (docs/twin.md: 0.05 s moves the fuel by < 0.1 %)


def line_tables(ds: DesignSet, losses):
    """Each design's operating line with the transmission's own losses (designs, wheel speeds,
    powers): the plugin's table (:func:`hcvt_mj.scenarios.cycle.control.operating_table`, kept
    per design) of its ratios, displacements and Pmax with the loss set ``losses``."""
    import numpy as np

    from hcvt_mj.paper.params import Hydrostat, Ratios
    from hcvt_mj.quasistatic.driveline import RATIO_SET

    b, r, h = ds.base, ds.ratios, ds.hydrostat
    fields = ("n1", "n2", "nm", "nh", "na", "nr", "nd")
    return np.stack([cc.operating_table(
        b.engine, tuple(b.gear_ratios), b.vehicle.tire_radius,
        Ratios(RATIO_SET, **{f: float(np.asarray(getattr(r, f))[i]) for f in fields}),
        Hydrostat(float(h.Vp[i]), float(h.Vm[i]), float(h.Pmax[i])), losses)
        for i in range(len(ds))])


def controls(design: Design, upshift_mps: tuple[float, ...] | None = None,
             line_losses=None) -> Controls:
    """The controller's settings of :mod:`hcvt_mj.scenarios.cycle.control` for ``design``'s car;
    ``line_losses``: the loss set of the efficient strategy's line with the transmission's own
    losses, each design's own table in a batch (:func:`line_tables`; None: the engine's own
    line, one for every design, as the plugin's default)."""
    import functools

    from hcvt_mj.paper.ramp_study import UPSHIFTS
    from hcvt_mj.scenarios.ramp.controllers import SHIFT_BAND

    e = design.engine
    if e is None:
        raise ValueError(f"{design.name}: the vehicle file has no [engine] section")
    full_w, full_T = cc._full_load(e)          # the tables the plugin's config gets
    fuel_w, fuel_T, fuel_r = cc.fuel_grid(e)
    return Controls(
        preview=cc.PREVIEW, driver_ki=cc.DRIVER_KI, control_dt=cc.CONTROL_DT,
        launch_speed=(cc.LAUNCH_RPM[0] * cc.RPM, cc.LAUNCH_RPM[1] * cc.RPM),
        slip_lock=cc.SLIP_LOCK, neutral_margin=cc.NEUTRAL_MARGIN,
        clutch_launch_max=cc.CLUTCH_LAUNCH_MAX,
        full_load_speeds=full_w, full_load_torques=full_T,
        stock_upshifts=cc.stock_upshifts(design, upshift_mps),
        downshift_band=cc.DOWNSHIFT_BAND_MPH * cc.MPH / design.vehicle.tire_radius,
        cvt_upshifts=tuple(UPSHIFTS), shift_band=SHIFT_BAND,
        ool_speeds=(cc.operating_line(e) if line_losses is None else
                    tuple(float(x) for x in cc.design_table(design, line_losses).ravel())),
        ool_wheel_speeds=((0.0,) if line_losses is None else
                          tuple(float(x) for x in cc.line_wheel_speeds(design.vehicle.tire_radius))),
        ool_table=None if line_losses is None else functools.partial(line_tables, losses=line_losses),
        ool_power_step=cc.OOL_POWER_STEP, ool_rate=cc.OOL_RATE,
        w_floor=cc.W_FLOOR, power_time=cc.POWER_TIME, hold_time=cc.HOLD_TIME,
        speed_band=cc.SPEED_BAND, p_margin=cc.P_MARGIN, idle_kp=cc.IDLE_KP, idle_ki=cc.IDLE_KI,
        kickdown_release=cc.KICKDOWN_RELEASE, kickdown_delay=cc.KICKDOWN_DELAY,
        w_overrun=cc.overrun_speed(e), shift_slip_in=cc.SHIFT_SLIP_IN,
        shift_timeout=cc.SHIFT_TIMEOUT, sync_time=cc.SYNC_TIME, slip_in_rate=cc.SLIP_IN_RATE,
        fuel_speeds=fuel_w, fuel_torques=fuel_T, fuel_rates=fuel_r,
        fuel_per_joule=cc.fuel_per_joule(e), shift_horizon=cc.SHIFT_HORIZON,
        optimal_rate=cc.OPTIMAL_RATE)


def run_twin(cycle, designs, transmission: str = "cvt", strategy: str = "paper",
             config: str = "paper", *, dt: float = DT, series: bool = False,
             feedforward=None, line: str = "engine") -> TwinRun:
    """:func:`hcvt_mj.twin.forward.drive` with :func:`controls` of the first design; a list
    of designs is driven as the MuJoCo cycles drive them (the realistic CVT with its retrofit:
    :func:`hcvt_mj.paper.params.driven_design`). Strategy ``optimal``: one design, its bound's
    ``feedforward`` (None: computed here, :func:`hcvt_mj.scenarios.cycle.optimum.optimal_feedforward`).
    ``line``: the efficient strategy's operating line (:data:`hcvt_mj.scenarios.cycle.control.LINES`;
    ``losses``: each design's own table with the config's losses, as the MuJoCo car's)."""
    cc.check_line(line)
    if strategy == "optimal" and feedforward is None:
        from hcvt_mj.scenarios.cycle.optimum import optimal_feedforward
        if isinstance(designs, DesignSet) or len(designs) != 1:
            raise ValueError("the optimal strategy drives one design (its bound's)")
        feedforward = optimal_feedforward(cycle, designs[0], transmission, config)[0]
    ds = designs if isinstance(designs, DesignSet) else DesignSet.of(
        [driven_design(d, transmission, config) for d in designs])
    line_losses = None
    if line == "losses" and transmission == "cvt":
        from hcvt_mj.quasistatic.driveline import config_losses

        line_losses = config_losses(config, ds.base)
    return drive(cycle, ds, transmission, strategy, config,
                 controls=controls(ds.base, line_losses=line_losses), dt=dt, series=series,
                 feedforward=feedforward)


def figures(r: TwinRun, cycle, i: int = 0) -> dict[str, object]:
    """The MuJoCo drive's figures (:func:`hcvt_mj.scenarios.cycle.drive.figures`) that the twin has, for
    design ``i``; the keys say the unit. The twin's wheels follow the driver's trace, so it has
    no trace error of its own: ``trace_missed_s`` is the time its demand was not met."""
    fuel_l = float(r.fuel_l[i])
    l100 = fuel_l / (float(r.distance_m[i]) / 1e5)
    E, L = r.energy_J, r.losses_J
    return {
        "distance_km": float(r.distance_m[i]) / 1e3, "cycle_distance_km": cycle.distance / 1e3,
        "duration_s": r.duration_s, "fuel_l": fuel_l, "fuel_l_per_100km": l100,
        "mpg_us": mpg_us(l100), "trace_missed_s": float(r.missed_s[i]),
        "time_at_full_load_s": float(r.full_load_s[i]),
        "E_tractive_pos_kJ": float(E["tractive_pos"][i]) / 1e3,
        "E_engine_kJ": float(E["engine"][i]) / 1e3, "E_road_load_kJ": float(E["road_load"][i]) / 1e3,
        "E_brake_kJ": float(E["brakes"][i]) / 1e3,
        "E_losses_kJ": {k: float(L[k][i]) / 1e3 for k in LOSS_PARTS},
        "shifts": int(r.shifts[i]), "max_engine_power_kW": float(r.peak_power[i]) / 1e3,
        "peak_P_MPa": float(r.peak_P[i]) / 1e6, "max_engine_speed_rpm": float(r.peak_we[i]) / RPM,
    }


JSON_KEYS = ("distance_km", "duration_s", "fuel_l", "fuel_l_per_100km", "mpg_us",
             "E_tractive_pos_kJ", "E_engine_kJ", "E_brake_kJ", "E_losses_kJ")


def summary(r: TwinRun, f: dict[str, object]) -> str:
    """The MuJoCo drive's summary lines (:func:`hcvt_mj.scenarios.cycle.drive.summary`) that the twin has."""
    L = f["E_losses_kJ"]
    head = f"cycle {r.cycle}: {r.transmission}" + (
        f" [{r.strategy}, {r.config}]" if r.transmission == "cvt" or r.strategy == "optimal"
        else "") + " (quasi-static twin)"
    return "\n".join([
        head,
        f"  distance {f['distance_km']:.3f} km (schedule {f['cycle_distance_km']:.3f} km) in "
        f"{f['duration_s']:.0f} s; {f['shifts']} gear changes",
        f"  trace: the driver's; demand not met {f['trace_missed_s']:.1f} s (engine at full load "
        f"{f['time_at_full_load_s']:.1f} s)",
        f"  fuel {f['fuel_l']:.3f} L: {f['fuel_l_per_100km']:.2f} L/100 km, {f['mpg_us']:.1f} mpg (US)",
        f"  energy: engine {f['E_engine_kJ']:.0f} kJ; tyres, positive tractive "
        f"{f['E_tractive_pos_kJ']:.0f} kJ; road load {f['E_road_load_kJ']:.0f} kJ; brakes "
        f"{f['E_brake_kJ']:.0f} kJ",
        "  losses: " + ", ".join(f"{k} {v:.1f} kJ" for k, v in L.items()),
        f"  wall time {r.wall_time:.2f} s",
    ])


def band(r: TwinRun, cycle):
    """The EPA's speed band about ``cycle``'s schedule at the twin's steps
    (:func:`hcvt_mj.run.verdict.trace_band`): one for every design of the run."""
    from hcvt_mj.run import verdict as vd

    return vd.trace_band(r.t_s, cycle.speed(r.t_s))


def verdict(r: TwinRun, design: Design, i: int = 0, forced: tuple[str, ...] = (), cycle=None,
            trace_band=None):
    """The run's verdict with the MuJoCo drive's flags the twin can raise (hcvt_mj.run.verdict):
    |P| above Pmax, the engine over speed, and the trace missed: the EPA's rule of the MuJoCo
    drive (:func:`hcvt_mj.run.verdict.trace_missed`) on the design's own speed, which lags the
    driver's trace where its demand is not met, against ``cycle``'s schedule (or a ready
    ``trace_band`` of it, :func:`band`)."""
    from hcvt_mj.run import verdict as vd

    flags = []
    Pmax = float(design.hydrostat.Pmax)
    if r.peak_P[i] > Pmax * (1.0 + 1e-9):
        flags.append(vd.Flag("pressure", f"|P| reached {r.peak_P[i] / 1e6:.4g} MPa, above Pmax = "
                             f"{Pmax / 1e6:.4g} MPa", float(r.peak_P[i]) / 1e6, Pmax / 1e6, "MPa"))
    top = vd.OVERSPEED_MARGIN * design.engine.max_power_speed
    if r.peak_we[i] > top:
        flags.append(vd.Flag("engine_overspeed", f"the engine reached {r.peak_we[i] / RPM:.0f} rpm, "
                             f"above {top / RPM:.0f} rpm", float(r.peak_we[i]) / RPM, top / RPM, "rpm"))
    if trace_band is None and cycle is not None:
        trace_band = band(r, cycle)
    if trace_band is None:
        raise ValueError("the twin's verdict needs the cycle (its schedule) or its band")
    if (f := vd.trace_missed_in(r.t_s, r.speed[:, i], trace_band)) is not None:
        flags.append(f)
    return vd.Verdict(vd.OUTSIDE if flags else vd.VALID, tuple(flags), forced)


def main(argv: list[str] | None = None) -> int:
    """``hcvt cycle CYCLE --model quasistatic [--transmission] [--strategy] [--config]
    [--vehicle F] [--line engine|losses] [--json F] [--no-record]``: the twin's drive (it writes no recording or table:
    the MuJoCo drive's --out, --csv, --dt, --losses are refused as unknown); exit 0 valid, 1 bad
    input, 3 outside validity."""
    from hcvt_mj.paper.cycles import CycleError, load_cycle
    from hcvt_mj.paper.params import DesignFileError, default_design, load_design
    from hcvt_mj.run.runguard import ArgumentParser, check_output, one_line, saved, write_json

    p = ArgumentParser(prog="hcvt cycle", description="one drive of the quasi-static twin")
    p.add_argument("cycle")
    p.add_argument("--model", choices=("quasistatic",), default="quasistatic")
    p.add_argument("--transmission", choices=("cvt", "stock"), default="cvt")
    p.add_argument("--strategy", choices=("paper", "efficient", "optimal"), default="paper")
    p.add_argument("--config", choices=("paper", "realistic"), default="paper")
    p.add_argument("--vehicle", type=Path, default=None)
    p.add_argument("--line", choices=cc.LINES, default="engine",
                   help="the efficient strategy's operating line (as the MuJoCo drive's --line)")
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--no-record", action="store_true", help="accepted: the twin records nothing")
    args = p.parse_args(argv)
    try:
        design = load_design(args.vehicle) if args.vehicle else default_design(args.config)
        cycle = load_cycle(args.cycle)
        cc.check_line(args.line, args.transmission, args.strategy)
        if args.json is not None:
            check_output(args.json, "the JSON file")
    except (DesignFileError, CycleError, ValueError) as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1
    from hcvt_mj.scenarios.cycle.optimum import optimal_first
    status, ff = optimal_first(args.strategy, cycle, design, args.transmission, args.config)
    if status:
        return status
    try:
        r = run_twin(cycle, [design], args.transmission, args.strategy, args.config, feedforward=ff,
                     line=args.line)
    except ValueError as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1
    f = figures(r, cycle)
    v = verdict(r, design, cycle=cycle)
    print(summary(r, f))
    print("\n".join(v.lines()))
    if args.json is not None:
        out = {"cycle": r.cycle, "transmission": r.transmission, "strategy": r.strategy,
               "config": r.config, "model": "quasistatic", "line": args.line, **f,
               "verdict": v.as_dict()}
        if not saved(lambda: write_json(args.json, out), args.json, "the JSON file"):
            return 1
        print(f"  figures: {args.json}")
    return v.exit_status
