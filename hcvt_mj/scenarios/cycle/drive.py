"""Drive cycles from standstill: the CVT car or the stock truck on an EPA schedule, with fuel.

Usage::

    python -m hcvt_mj.cycle CYCLE [--transmission cvt|stock] [--strategy paper|efficient]
                            [--config paper|realistic] [--vehicle F] [--json F] [--out F.rrd]
                            [--csv F] [--no-record]
    python -m hcvt_mj.cycle compare [--out logs/cycle_comparison.md]

CYCLE is ``udds``, ``hwfet``, ``us06`` or a CSV path (:mod:`hcvt_mj.paper.cycles`). The car
starts at rest in 1st gear, declutched, the engine idling; the driver follows the schedule with
preview, the powertrain launches on the clutch, shifts, brakes and stops
(:mod:`hcvt_mj.scenarios.cycle.control`); a scenario of :func:`hcvt_mj.run.loop.run_loop`. Fuel is
integrated from the simulated engine speed and torque on the scaled map (:mod:`hcvt_mj.paper.fuel`).

Energy, from the MuJoCo data at every control update (100 Hz): the engine's work exactly (its
torque, held over each period, times the engine joint's turn); every constraint row's power
(force times velocity): the couplings (equalities), the brakes (dry friction on the wheels), the
clutch (dry friction on its tendon), the tyres (contacts: slip and contact damping); the road
load's (the ``hcvt.road_load`` plugin's passive force times the chassis velocity); the gear
meshes' (every other passive force times its joint's speed: the ``hcvt.driveline`` plugin's loss
torques); the hydrostat's loss (the plugin's shaft powers in minus out). The balance, fuel aside: engine work =
road-load work + losses + change of kinetic and potential energy of every body; its residual is
reported as a fraction of the engine work.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from hcvt_mj.paper.cycles import Cycle, CycleError, load_cycle, mpg_us, trace_errors
from hcvt_mj.paper.fuel import FuelModel, integrate_fuel
from hcvt_mj.paper.loss_sets import LOSS_SETS, loss_set
from hcvt_mj.paper.params import Design, DesignFileError, default_design, load_design
from hcvt_mj.paper.plausibility import Finding
from hcvt_mj.scenarios.cycle import control as cc
from hcvt_mj.scenarios.cycle.control import LINES, STATES
from hcvt_mj.scenarios.cycle.model import CYCLE_CONFIGS, TRANSMISSIONS, build_cycle_model, driven_design
from hcvt_mj.run.loop import ArmedController, Diverged, ProgressBar, Recorder, run_loop

Array = NDArray[np.float64]
RPM = math.pi / 30.0
COLUMNS = ("t", "v", "v_ref", "x", "w", "we", "w3", "Te", "F", "gear", "Nt", "alpha", "state",
           "locked", "capacity", "brake", "clutch_torque", "T", "P", "q_engine", "p_equality",
           "p_brakes", "p_clutch", "p_tyres", "p_road", "hyd_in", "hyd_out", "wfl", "wfr", "wl",
           "wr", "wh", "relief", "p_passive")
_C = {name: j for j, name in enumerate(COLUMNS)}
# the recording's rates (docs/recording.md): the scalars at the controllers' 100 Hz, every
# sample the run has; the car (CAR_BODIES) at 25 Hz, every fourth control update (film's 24
# frames/s and video's 25 read as smooth motion); the drivetrain's gears and shafts, turning with
# their joints' angles, at 5 Hz: they turn at 3-70 rev/s (200-4000 rpm), which any frame rate
# below twice that shows aliased, so no rate a recording can afford shows their motion; 5 Hz
# shows which parts turn and each one's true angle at its frames, and keeps the UDDS recording
# within 25 MB (a body posed at 25 Hz costs 1.6 MB over UDDS: the CVT's 14 at 10 Hz made it 29.5 MB)
RECORD_HZ = 100.0
POSE_HZ = 25.0
DRIVETRAIN_POSE_HZ = 5.0
CAR_BODIES = ("chassis", "front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel")
# the scalars' Arrow type in the recording: float32 (7 digits: a plot's resolution and then some;
# the CSV, --csv, keeps every digit), half the bytes of float64 per value
RECORD_DTYPE = np.float32
# s: the cycles' controllers at 100 Hz, as the ramp's (hcvt_mj.scenarios.cycle.control). At 50 Hz the
# first 300 s of UDDS leave Eq. 1's tractive energy by 1.1 % for the CVT (the 100 Hz sampled axle
# power), and the efficient strategy's fuel moves by 2.4 % (its gear choices)
CONTROL_DT = cc.CONTROL_DT
STRATEGIES = cc.STRATEGIES


@dataclass(frozen=True)
class CycleResult:
    """One cycle run: its samples (``columns``: :data:`COLUMNS` at every control update, SI) and
    the figures of the summary."""

    cycle: str
    transmission: str
    strategy: str
    config: str
    columns: dict[str, Array]
    fuel_rate: Array          # kg/s at each sample
    figures: dict[str, object] = field(default_factory=dict)
    wall_time: float = 0.0
    sim_time: float = 0.0
    steps: int = 0
    losses: str = "paper"     # the loss set run (hcvt_mj.paper.loss_sets)
    line: str = "engine"      # the efficient strategy's operating line (control.LINES)


def run_cycle(cycle: Cycle, transmission: str = "cvt", strategy: str = "paper",
              config: str = "paper", design: Design | None = None, *,
              model: mujoco.MjModel | None = None, recorder: Recorder | None = None,
              observer=None, progress=None, upshift_mps: tuple[float, ...] | None = None,
              losses: str | None = None, feedforward=None, line: str = "engine") -> CycleResult:
    """Drive ``cycle`` (module docstring) and return every control update's sample and the figures.

    The controllers run inside ``mj_step`` (the model's ``hcvt.cycle_control`` plugin,
    :mod:`hcvt_mj.scenarios.cycle.control`); per control period this loop writes the schedule's next
    speeds into ``data.userdata`` and copies the plugin's sample row. ``observer(t, data)`` is
    called at every sample after the commands are set (diagnostics); ``upshift_mps``: the stock
    truck's upshift speeds (m/s) in place of the vehicle file's (``gearbox.upshift_mph``);
    ``losses``: the loss set of the model built here (:func:`build_cycle_model`; with ``model``
    given, the set it was built with, for the result's record). Strategy ``optimal`` (either
    car): the fuel bound's schedule as feed-forward, ``feedforward``
    (:class:`hcvt_mj.bound.feedforward.Feedforward`; None: :func:`hcvt_mj.scenarios.cycle.optimum.optimal_feedforward`
    computes it here, the bound of the same car, config and cycle). ``line``: the efficient
    strategy's operating line of the model built here (:func:`build_cycle_model`; with ``model``
    given, the line it was built with, for the result's record)."""
    from hcvt_mj.model.clutch import ClutchBrakes
    from hcvt_mj.model.drivetrain import DIGEST_SIGN
    from hcvt_mj.model.couplings import Couplings
    from hcvt_mj.model.shafts import joint_dof
    from hcvt_mj.model.vehicle_model import settle
    from hcvt_mj.run.probe import diagonal_inertia

    design = design or default_design(config)
    if transmission not in TRANSMISSIONS:
        raise ValueError(f"unknown transmission {transmission!r}; expected one of {TRANSMISSIONS}")
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r}; expected one of {STRATEGIES}")
    if config not in CYCLE_CONFIGS:
        raise ValueError(f"unknown config {config!r}; expected one of {CYCLE_CONFIGS}")
    if strategy == "optimal" and feedforward is None:
        from hcvt_mj.scenarios.cycle.optimum import optimal_feedforward

        feedforward = optimal_feedforward(cycle, design, transmission, config)[0]
    design = driven_design(design, transmission, config)
    model = model or build_cycle_model(design, transmission, config, losses=losses, line=line)
    up = cc.stock_upshifts(design, upshift_mps)
    fuel = FuelModel(design.engine)
    data = mujoco.MjData(model)
    cb = ClutchBrakes(model)
    cvt = transmission == "cvt"
    K = int(round(cycle.duration / CONTROL_DT))
    t_grid = np.arange(K + 1) * CONTROL_DT
    v_ref = cycle.speed(t_grid)
    v_ahead = cycle.speed(t_grid + cc.PREVIEW)
    # the plugin's inputs at each update: the schedule now and at the preview, standing still
    inputs = np.column_stack((v_ref, v_ahead, (v_ref == 0.0) & (v_ahead == 0.0)))
    controller = ArmedController(model, data, cc.INSTANCE, inputs, cc.ARMED, cc.ROW,
                                 "build_cycle_model")

    # --- t = 0: at rest on its tyres, 1st gear, declutched, brakes on, the engine at idle ---------
    cb.set_gear(design.gear_ratios[0])
    cb.release(data, 0.0)
    if cvt:     # at rest both strategies put the swash plate at full stroke (Eq. 43 at w = 0)
        Couplings(model).set_alpha(data, 1.0)
    try:
        settle(model, data)
    except RuntimeError as e:
        raise Diverged(f"before the cycle started: {e}") from None
    cb.set_brakes(cc.BRAKE_HOLD)
    engine = joint_dof(model, "engine")
    data.qvel[engine] = DIGEST_SIGN["engine"] * design.engine.idle_speed
    mujoco.mj_forward(model, data)
    ke0, pe0 = _energies(model, data)
    J_wheels = sum(diagonal_inertia(model, data, joint_dof(model, j)) for j in
                   ("front_left_wheel", "front_right_wheel", "left_half_shaft", "right_half_shaft"))
    if diagonal_inertia(model, data, engine) <= 0:
        raise ValueError("the engine has no inertia in this model")
    user = data.userdata
    user[cc.STRATEGY] = float(STRATEGIES.index(strategy))
    user[cc.UPSHIFT:cc.UPSHIFT + len(up)] = up
    row = controller.row
    if feedforward is not None and strategy == "optimal":
        ff_gear, ff_we = feedforward.at(t_grid)
        ff = np.column_stack((np.r_[ff_gear, ff_gear[-1]], np.r_[ff_we, ff_we[-1]])).astype(float)
    else:
        ff = np.zeros((K + 2, 2))
    user[cc.FF_GEAR:cc.FF_WE + 1] = ff[0]

    def update(i: int, k: int, t: float) -> Array:
        controller.feed(i)                       # for the update that ends this period
        user[cc.FF_GEAR:cc.FF_WE + 1] = ff[i + 1]
        if not math.isfinite(row.item(1)):
            raise Diverged(f"simulation diverged before sim time t = {t:.3f} s: non-finite speed")
        return row

    with controller:                             # the first update, t = 0 (plugin/cycle_control.c)
        run = run_loop(model, data, update, samples=K, columns=COLUMNS, control_dt=CONTROL_DT,
                       recorder=recorder, channels=_channels(fuel, design, cvt) if recorder else None,
                       observer=observer, progress=progress)
    cols = {name: run.column(COLUMNS, name) for name in COLUMNS}
    ke1, pe1 = _energies(model, data)
    rate = fuel.rate(cols["we"], cols["Te"])
    r = CycleResult(cycle.name, transmission,
                    strategy if cvt or strategy == "optimal" else "manual", config,
                    cols, rate, wall_time=run.wall_time, sim_time=run.sim_time, steps=run.steps,
                    losses=loss_set(config, losses).name, line=line)
    r.figures.update(figures(r, cycle, design, J_wheels, ke1 - ke0, pe1 - pe0))
    return r


def _energies(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float]:
    """(kinetic, gravitational potential) energy of every body, J, at the present state."""
    from hcvt_mj.model.shafts import kinetic_energy

    work = mujoco.MjData(model)
    mujoco.mj_copyData(work, model, data)
    mujoco.mj_forward(model, work)
    g = -float(model.opt.gravity[2])
    pe = float(np.sum(model.body_mass * work.xipos[:, 2])) * g
    return kinetic_energy(model, work), pe


def figures(r: CycleResult, cycle: Cycle, design: Design, J_wheels: float, dKE: float,
            dPE: float) -> dict[str, object]:
    """The summary's figures (SI inside; the keys say the unit)."""
    c, dt = r.columns, float(r.columns["t"][1] - r.columns["t"][0])
    e = design.engine
    # engine work, exact: the torque held over each period times the engine's turn in it
    E_engine = float(np.sum(c["Te"][:-1] * np.diff(c["q_engine"])))
    # powers measured from the last step before each sample stand for the period before it
    E = {name: -float(np.sum(c[col][1:]) * dt) for name, col in (
        ("couplings", "p_equality"), ("brakes", "p_brakes"), ("clutch", "p_clutch"),
        ("tyres", "p_tyres"), ("road_load", "p_road"), ("gear_meshes", "p_passive"))}
    E["hydrostat"] = float(np.sum(c["hyd_in"][1:] - c["hyd_out"][1:]) * dt)
    losses = {k: E[k] for k in ("couplings", "gear_meshes", "brakes", "clutch", "tyres", "hydrostat")}
    residual = (E_engine - E["road_load"] - sum(losses.values()) - dKE - dPE) / E_engine \
        if E_engine > 0 else math.nan
    # tractive power at the tyres: the rear axle's drive, the brakes, the wheels' spin-up
    Jw = J_wheels / 4.0
    ke_w = 0.5 * Jw * (c["wfl"]**2 + c["wfr"]**2 + c["wl"]**2 + c["wr"]**2)
    P_axle = 2.0 * c["T"] * c["w"]
    P_tyre = P_axle + c["p_brakes"] - np.gradient(ke_w, dt)
    E_trac = float(np.sum(np.maximum(P_tyre, 0.0)) * dt)
    v = c["v"]
    veh = design.vehicle
    rl = veh.road_load   # Eq. 1's, or the coast-down's A + B v + C v^2
    F1 = (veh.mass * np.gradient(v, dt) + rl.F2 * v * np.abs(v) + rl.F1 * v
          + rl.F0 * np.tanh(v / 0.01))                                         # Eq. 1
    E_eq1 = float(np.sum(np.maximum(F1 * v, 0.0)) * dt)
    fuel_kg = float(integrate_fuel(c["t"], r.fuel_rate)[-1])
    fuel_l = fuel_kg / e.fuel_density * 1e3
    dist = float(c["x"][-1])
    l100 = fuel_l / (dist / 1e5) if dist > 0 else math.inf
    err, outside, _ = trace_errors(cycle, c["t"], v)
    shifts = int(np.count_nonzero(np.diff(c["gear"])))
    # the car at its stops: the largest travel during one stop (brakes holding, declutched)
    stopped = np.r_[0, (c["state"] == STATES.index("stop")).astype(int), 0]
    edges = np.diff(stopped)
    drift = max((abs(float(c["x"][b - 1] - c["x"][a])) for a, b in
                 zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))), default=0.0)
    fuelled = c["Te"] > 0
    hist, s_edges, t_edges = np.histogram2d(c["we"][fuelled] / RPM, c["Te"][fuelled],
                                            bins=[np.arange(0, 5001, 500), np.arange(0, 201, 25)])
    return {
        "distance_km": dist / 1e3, "cycle_distance_km": cycle.distance / 1e3,
        "duration_s": float(c["t"][-1]), "fuel_l": fuel_l, "fuel_l_per_100km": l100,
        "mpg_us": mpg_us(l100), "trace_max_error_mps": err, "trace_outside_tolerance_s": outside,
        "E_tractive_pos_kJ": E_trac / 1e3, "E_tractive_eq1_kJ": E_eq1 / 1e3,
        "E_engine_kJ": E_engine / 1e3, "E_road_load_kJ": E["road_load"] / 1e3,
        "E_brake_kJ": E["brakes"] / 1e3,
        "E_losses_kJ": {k: v / 1e3 for k, v in losses.items()},
        "dE_kinetic_kJ": dKE / 1e3, "dE_potential_kJ": dPE / 1e3,
        "energy_balance_residual": residual, "shifts": shifts, "stop_drift_max_m": drift,
        "max_engine_power_kW": float(np.max(c["Te"] * c["we"]) / 1e3),
        "time_at_full_load_s": float(np.count_nonzero(
            c["Te"] >= FuelModel(e).full_load(c["we"]) - 1e-6) * dt),     # the map's full load
        "engine_histogram": {"speed_rpm_edges": s_edges.tolist(), "torque_nm_edges": t_edges.tolist(),
                             "share_of_time": (hist * dt / c["t"][-1]).tolist()},
    }


def summary(r: CycleResult) -> str:
    """The end-of-run summary in physical units."""
    f = r.figures
    L = f["E_losses_kJ"]
    lines = [
        f"cycle {r.cycle}: {r.transmission}" + (f" [{r.strategy}, {r.config}]" if r.transmission == "cvt" or r.strategy == "optimal" else "")
        + (f" with losses {r.losses}" if r.losses != loss_set(r.config).name else "")
        + (f", the operating line with the losses" if r.line != "engine" else ""),
        f"  distance {f['distance_km']:.3f} km (schedule {f['cycle_distance_km']:.3f} km) in "
        f"{f['duration_s']:.0f} s; {f['shifts']} gear changes; largest travel at a stop "
        f"{f['stop_drift_max_m'] * 1e3:.3f} mm",
        f"  trace: largest error {f['trace_max_error_mps'] * 3.6:.2f} km/h, "
        f"{f['trace_outside_tolerance_s']:.1f} s outside the EPA tolerance (2 mph, 1 s)"
        + (f"; engine at full load {f['time_at_full_load_s']:.1f} s (the car cannot follow there)"
           if f["trace_outside_tolerance_s"] > 0 and round(f["time_at_full_load_s"], 1) > 0 else ""),
        f"  fuel {f['fuel_l']:.3f} L: {f['fuel_l_per_100km']:.2f} L/100 km, {f['mpg_us']:.1f} mpg (US)",
        f"  energy: engine {f['E_engine_kJ']:.0f} kJ; tyres, positive tractive {f['E_tractive_pos_kJ']:.0f} kJ "
        f"(Eq. 1 on this trace {f['E_tractive_eq1_kJ']:.0f} kJ); road load {f['E_road_load_kJ']:.0f} kJ; "
        f"brakes {f['E_brake_kJ']:.0f} kJ",
        "  losses: " + ", ".join(f"{k} {v:.1f} kJ" for k, v in L.items()),
        f"  energy balance residual {f['energy_balance_residual'] * 100:.3f} % of the engine work "
        f"(kinetic {f['dE_kinetic_kJ']:+.1f} kJ, potential {f['dE_potential_kJ']:+.2f} kJ)",
        "  engine operating points (% of time, fuelled), torque rows [N m] by speed columns [rpm]:",
    ]
    h = f["engine_histogram"]
    se, te, share = h["speed_rpm_edges"], h["torque_nm_edges"], np.array(h["share_of_time"]) * 100
    lines.append("      N m \\ rpm " + "".join(f"{int(s):>6d}" for s in se[:-1]))
    for j in range(len(te) - 2, -1, -1):
        lines.append(f"    {int(te[j]):>4d}-{int(te[j + 1]):<4d}   " + "".join(
            f"{share[i, j]:6.1f}" if share[i, j] >= 0.05 else "     ." for i in range(len(se) - 1)))
    lines.append(f"  wall time {r.wall_time:.1f} s, real-time factor "
                 f"{r.sim_time / r.wall_time if r.wall_time > 0 else math.inf:.0f}, {r.steps} steps")
    return "\n".join(lines)


JSON_KEYS = ("distance_km", "duration_s", "fuel_l", "fuel_l_per_100km", "mpg_us",
             "trace_max_error_mps", "trace_outside_tolerance_s", "E_tractive_pos_kJ", "E_engine_kJ",
             "E_brake_kJ", "E_losses_kJ", "energy_balance_residual")


def as_json(r: CycleResult) -> dict[str, object]:
    """The run's figures for ``--json``."""
    out: dict[str, object] = {"cycle": r.cycle, "transmission": r.transmission,
                              "strategy": r.strategy, "config": r.config, "losses": r.losses,
                              "line": r.line}
    out.update({k: r.figures[k] for k in JSON_KEYS})
    out.update({k: v for k, v in r.figures.items() if k not in out})
    return out


def drivetrain_rates(model: mujoco.MjModel, pose_hz: float = POSE_HZ) -> dict[str, float]:
    """{body name: Hz} of every body of ``model`` but the car's (:data:`CAR_BODIES`): the
    drivetrain's gears and shafts at :data:`DRIVETRAIN_POSE_HZ` (at most ``pose_hz``)."""
    names = (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, model.nbody))
    return {n: min(DRIVETRAIN_POSE_HZ, pose_hz) for n in names if n and n not in CAR_BODIES}


def _channels(fuel: FuelModel, design: Design, cvt: bool):
    """The recorded series of a block of the table: one array of one column per series of
    :data:`hcvt_mj.io.blueprint.CYCLE_PANELS`, panel by panel in that order (the stock truck's
    without the CVT's own), the instances of the one entity ``CYCLE_SERIES``."""
    from hcvt_mj.io.blueprint import CVT_ONLY, CYCLE_PANELS, CYCLE_SERIES

    cum = [0.0]

    def channels(rows: Array, a: int, b: int) -> dict[str, Array]:
        c = {name: rows[:, _C[name]] for name in ("v", "v_ref", "we", "Te", "Nt", "alpha", "w3", "T",
                                                   "w", "P", "wh", "p_brakes")}
        rate = fuel.rate(c["we"], c["Te"]) * 1e3
        cumulative = cum[0] + np.cumsum(rate) * float(rows[1, 0] - rows[0, 0] if len(rows) > 1 else CONTROL_DT)
        cum[0] = float(cumulative[-1])
        engine_kw = c["Te"] * c["we"] / 1e3
        # the hydraulic path's power: what the motor gives to the ring, P Vm wh (Eq. 8); the
        # mechanical path's: the rest of the engine's
        hyd = -c["P"] * design.hydrostat.Vm * c["wh"] / 1e3 if cvt else 0.0 * rate
        series = {
            "cycle/speed_kmh": (c["v_ref"] * 3.6, c["v"] * 3.6),
            "engine/speed_rpm": (c["we"] / RPM, (c["we"] - c["Nt"] * c["w3"]) / RPM),
            "engine/torque_nm": (c["Te"],),
            "transmission/ratio": (c["Nt"], c["alpha"]),
            "fuel/rate_g_s": (rate,),
            "fuel/cumulative_g": (cumulative,),
            "power/kw": (engine_kw, 2.0 * c["T"] * c["w"] / 1e3, hyd, engine_kw - hyd, -c["p_brakes"] / 1e3),
        }
        return {CYCLE_SERIES: np.column_stack([v for path, _, style in CYCLE_PANELS
                                               for v, (name, *_) in zip(series[path], style)
                                               if cvt or name not in CVT_ONLY])}
    return channels


def assess(r: CycleResult, design: Design, forced: tuple[str, ...] = ()):
    """The run's verdict (:func:`hcvt_mj.run.verdict.assess`), with the EPA trace rule's flag:
    where the car cannot follow the schedule (full load), the verdict says so and by how long."""
    from hcvt_mj.paper.engine import engine_data
    from hcvt_mj.run import verdict as vd

    c, R = r.columns, design.vehicle.tire_radius
    v = c["v"]
    moving = v > 1.0                      # slip is undefined near rest (launch on the clutch)
    slip = np.where(moving, np.maximum(np.abs(c["wl"] * R - v), np.abs(c["wr"] * R - v))
                    / np.where(moving, v, 1.0), np.nan)
    return vd.assess(c["t"], P=c["P"], Pmax=design.hydrostat.Pmax, relief=c["relief"], slip=slip,
                     engine_speed=c["we"], Nt=c["Nt"], engine=engine_data(design.engine),
                     extra=(vd.trace_missed(c["t"], v, c["v_ref"]),), forced=forced)


def design_findings(design: Design, force: bool = False) -> list[Finding]:
    """The design's plausibility (:func:`hcvt_mj.paper.plausibility.check_design`): raises
    DesignImplausible for an impossible finding, or for any unless ``force``; returns the
    findings run with ``force``."""
    from hcvt_mj.paper import plausibility

    return plausibility.refuse(plausibility.check_design(design), force)


def checked_cycle_model(design: Design, cycle: Cycle, transmission: str = "cvt",
                        config: str = "paper", dt: float | None = None,
                        losses: str | None = None, line: str = "engine") -> mujoco.MjModel:
    """:func:`build_cycle_model` (its ``losses``, ``line``) with the checks before the first step: the step count of the
    ``cycle`` at ``dt`` (s, if given, before the build; else at the model's default timestep,
    after it) and the model's timestep limits (:mod:`hcvt_mj.model.stability`); ValueError
    (TimestepError) with a one-line message."""
    from hcvt_mj.model import stability

    if dt is not None:
        stability.check_step_count(cycle.duration, dt)
    model = stability.checked_model(
        lambda: build_cycle_model(design, transmission, config, dt, losses, line), CONTROL_DT)
    stability.check_step_count(cycle.duration, model.opt.timestep)
    return model


def main(argv: list[str] | None = None) -> int:
    """The CLI (module docstring); returns the exit status: 0 valid, 1 bad input, 2 diverged,
    3 outside the model's validity (:mod:`hcvt_mj.run.verdict`: e.g. the car could not follow
    the schedule), 128 + N on signal N (130 Ctrl-C, 143 SIGTERM: the recording is closed)."""
    from hcvt_mj.run.runguard import interrupted_status, signals_as_interrupt

    with signals_as_interrupt():
        try:
            return _main(argv)
        except KeyboardInterrupt:
            status, name = interrupted_status()
            print(f"\ninterrupted by {name}", file=sys.stderr)
            return status


def _main(argv: list[str] | None) -> int:
    from hcvt_mj.run import verdict as vd
    from hcvt_mj.run.runguard import ArgumentParser, check_output, one_line, saved, write_json

    argv = sys.argv[1:] if argv is None else list(argv)
    p = ArgumentParser(prog="hcvt cycle", description=__doc__.split("\n")[0])
    p.add_argument("cycle", help="udds, hwfet, us06 or a CSV file (columns cycSecs, cycMps); "
                                 "or 'compare', 'ftp75', 'label', 'optimum' (hcvt cycle ftp75 --help, ...)")
    p.add_argument("--model", choices=("mujoco", "quasistatic"), default="mujoco",
                   help="mujoco (this drive) or quasistatic (the twin, docs/twin.md)")
    p.add_argument("--transmission", choices=TRANSMISSIONS, default="cvt")
    p.add_argument("--strategy", choices=STRATEGIES, default="paper",
                   help="CVT: paper (engine held at weo, Eq. 43) or efficient (the operating line "
                        "near the least fuel, docs/cycles.md); either car: optimal (the fuel "
                        "bound's gears and engine speeds as feed-forward, the bound computed "
                        "first, docs/optimum.md)")
    p.add_argument("--config", choices=CYCLE_CONFIGS, default="paper",
                   help="paper (ideal gears; the CVT's rigid ideal line) or realistic (gear-mesh "
                        "losses; the CVT's line the plugin's lossy one)")
    p.add_argument("--losses", choices=LOSS_SETS, default=None,
                   help="none or paper: ideal parts; realistic: the pump's, motor's and gear "
                        "meshes' losses (default: the config's, see docs/losses.md)")
    p.add_argument("--vehicle", type=Path, default=None,
                   help="vehicle TOML (default: the paper's Ranger; with --config realistic the "
                        "EPA-style one, ranger_1997_epa.toml)")
    p.add_argument("--line", choices=LINES, default="engine",
                   help="the efficient strategy's operating line: engine (the engine's own, by "
                        "power; the default) or losses (by wheel speed and power, the "
                        "transmission's own losses counted, a table built per design; "
                        "docs/cycles.md)")
    p.add_argument("--dt", type=float, default=None,
                   help="timestep in s (default 0.0025; 0.001 for the cvt realistic config)")
    p.add_argument("--json", type=Path, default=None, help="write the figures and verdict as JSON")
    p.add_argument("--out", type=Path, default=None,
                   help="Rerun recording (default logs/cycle_<cycle>_<transmission>.rrd)")
    p.add_argument("--csv", type=Path, default=None, metavar="FILE",
                   help="also write every sample (physical units) to this CSV file")
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument("--record-hz", type=float, default=RECORD_HZ, metavar="HZ",
                   help=f"the recording's scalars per second of sim time (default {RECORD_HZ:.1f}; "
                        f"at most the control rate, {1 / CONTROL_DT:g})")
    p.add_argument("--pose-hz", type=float, default=POSE_HZ, metavar="HZ",
                   help=f"the recording's 3D frames of the car per second of sim time (default "
                        f"{POSE_HZ:.1f}; at most {1 / CONTROL_DT:g}); the drivetrain's parts at "
                        f"{DRIVETRAIN_POSE_HZ:g} Hz, or this rate if lower")
    p.add_argument("--force", action="store_true", help="run an implausible design anyway")
    args = p.parse_args(argv)
    try:
        design = load_design(args.vehicle) if args.vehicle else default_design(args.config)
        forced = tuple(f.message for f in design_findings(design, args.force))
        for flag, hz in (("--record-hz", args.record_hz), ("--pose-hz", args.pose_hz)):
            if not (math.isfinite(hz) and 0.0 < hz <= 1.0 / CONTROL_DT + 1e-9):
                raise ValueError(f"{flag} must be above 0 and at most the control rate "
                                 f"{1 / CONTROL_DT:g} Hz, got {hz:g}")
        cycle = load_cycle(args.cycle)
        if (args.strategy == "optimal" and args.losses is not None
                and args.losses != loss_set(args.config).name):
            raise ValueError(f"--strategy optimal drives with the config's losses, its bound's "
                             f"({loss_set(args.config).name} for --config {args.config}), not "
                             f"--losses {args.losses}")
        out = args.out or Path(f"logs/cycle_{cycle.name}_{args.transmission}.rrd")
        for path, what in ((None if args.no_record else out, "the recording"),
                           (args.json, "the JSON file"), (args.csv, "the table")):
            if path is not None:
                check_output(path, what)
        cc.check_line(args.line, args.transmission, args.strategy)
        model = checked_cycle_model(design, cycle, args.transmission, args.config, args.dt,
                                    args.losses, args.line)
    except (DesignFileError, CycleError, ValueError) as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1
    from hcvt_mj.scenarios.cycle.optimum import optimal_first

    status, ff = optimal_first(args.strategy, cycle, design, args.transmission, args.config)
    if status:
        return status
    try:
        if args.no_record:
            r = run_cycle(cycle, args.transmission, args.strategy, args.config, design, model=model,
                          progress=ProgressBar(), losses=args.losses, feedforward=ff, line=args.line)
        else:
            from hcvt_mj.io.blueprint import CYCLE_SERIES, cycle_blueprint, cycle_series
            from hcvt_mj.io.recording import RampRecorder
            cvt = args.transmission == "cvt"
            rec = RampRecorder(model, out, blueprint=cycle_blueprint("world/chassis", cvt),
                               styles={CYCLE_SERIES: tuple(style for _, *style in cycle_series(cvt))},
                               shaft_signs={},
                               scalar_dtype=RECORD_DTYPE, scalar_rate_hz=args.record_hz,
                               pose_rate_hz=args.pose_hz, pose_rates=drivetrain_rates(model, args.pose_hz),
                               relative=True,
                               recording_name=f"cycle {cycle.name} {args.transmission}")
            try:
                rec.open()
            except (OSError, RuntimeError) as e:
                print(f"error: cannot write the recording {out}: {one_line(e)}", file=sys.stderr)
                return 1
            try:
                r = run_cycle(cycle, args.transmission, args.strategy, args.config, design,
                              model=model, recorder=rec, progress=ProgressBar(), losses=args.losses,
                              feedforward=ff, line=args.line)
            finally:
                rec.close()
    except Diverged as e:
        print(f"\nerror: {one_line(e)}", file=sys.stderr)
        if args.json is not None and not saved(
                lambda: write_json(args.json, {"verdict": vd.diverged(one_line(e), forced).as_dict()}),
                args.json, "the JSON file"):
            return 1
        return 2
    except OSError as e:
        print(f"\nerror: cannot write the recording {out}: {one_line(e)}", file=sys.stderr)
        return 1
    verdict = assess(r, design, forced)
    print(summary(r))
    print("\n".join(verdict.lines()))
    if not args.no_record:
        print(f"  recording: {out}; look at it with: rerun {out}")
    if args.json is not None:
        if not saved(lambda: write_json(args.json, {**as_json(r), "verdict": verdict.as_dict()}),
                     args.json, "the JSON file"):
            return 1
        print(f"  figures: {args.json}")
    if args.csv is not None:
        from hcvt_mj.io.cycle_figures import sample_table
        from hcvt_mj.run.runguard import write_table
        if not write_table(args.csv, sample_table(r, STATES)):
            return 1
    return verdict.exit_status


if __name__ == "__main__":
    raise SystemExit(main())
