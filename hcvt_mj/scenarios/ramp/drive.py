"""The main job: drive the Ranger through the paper's speed ramp on its tyres (Fig. 7, Eqs. 38-44).

Usage::

    hcvt ramp [--config paper|realistic] [--vehicle FILE.toml] [--dt S] [--duration S]
              [--out logs/ramp.rrd] [--spawn] [--no-record] [--csv FILE]

(``python -m hcvt_mj.ramp`` is the same.) It prints a summary in km/h, rpm, N m, kW, MPa and s with
the paper's hats beside them; ``--csv`` writes every sample (:func:`sample_table`).

At sim time 0 the car rolls at w_hat = 0.25 in 1st gear with every shaft at its consistent speed
(no start transient); the driver then makes the rear-wheel speed follow Eq. 42 for 10 time
constants (100 s for the Ranger), the gearbox shifts on Eq. 44 (with hysteresis) and the swash
plate follows Eq. 43 from the measured wheel speed (:mod:`hcvt_mj.scenarios.ramp.controllers`). The controllers
run inside ``mj_step`` every 0.01 s (100 Hz), in the ``hcvt.ramp_control`` plugin
(plugin/ramp_control.c); the ramp is one scenario of the scenario-neutral loop
:func:`hcvt_mj.run.loop.run_loop` (its ``update``: the next inputs in, the plugin's sample out),
which steps MuJoCo between updates in one ``mj_step`` call, stores the samples and feeds the
recorder.

Configurations (``--config``): ``paper`` (the paper's assumptions: ideal parts, negligible rotating
inertia, a rigid hydraulic coupling) and ``realistic`` (real inertias, a compressible line through
the ``hcvt.hydrostat`` plugin, its losses). Both use the as-built ratios (from the pitch radii), so
the closed form to compare with is ``ramp_study(design, design.ratios("as_built"), t_hat)``.

On divergence (a non-finite state or any new MuJoCo warning) the run stops with
:class:`RampDiverged`, whose message gives the sim time; the CLI then exits with status 2.
"""

from __future__ import annotations

import argparse
import math
import sys

from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Callable, Literal, Mapping

import mujoco
import numpy as np
from numpy.typing import NDArray

from hcvt_mj.paper.closed_form import pressure, shafts_from_wheel
from hcvt_mj.scenarios.ramp.controllers import (ENGINE_DAMPING, PLATE_BANDWIDTH, driver_gains,  # noqa: F401
                                     plate_crossover, plate_gains, scheduled_gear, swash_plate)
from hcvt_mj.paper.engine import EngineData, engine_data, ranger_2_3l
from hcvt_mj.paper.loss_sets import LOSS_SETS, loss_set
from hcvt_mj.paper.plausibility import Finding
from hcvt_mj.paper.params import Design, DesignFileError, load_design, ranger
from hcvt_mj.paper.ramp_study import RAMP_DURATION, W_HAT_MIN, ramp_study, shift_schedule, speed_ramp
from hcvt_mj.paper.ramp_study import saturated_runs as saturation_intervals   # (t_hat, saturated, alpha)
from hcvt_mj.model.shafts import joint_dof
from hcvt_mj.run.loop import (CONTROL_DT, ArmedController, Diverged, Observer, ProgressBar, Recorder,  # noqa: F401
                              control_steps, run_loop)
from hcvt_mj.run.probe import CarProbe as _Probe, diagonal_inertia  # noqa: F401 (_Probe: tests)
from hcvt_mj.paper.vehicle_dynamics import tyre_torque_hat
from hcvt_mj.run.verdict import Verdict
from hcvt_mj.run.power import COLUMNS as POWER_COLUMNS, PowerProbe, power_entities
from hcvt_mj.run.runguard import (ArgumentParser, check_output, check_spawn, interrupted_status,
                                  one_line, saved, signals_as_interrupt, write_json, write_table)

Config = Literal["paper", "realistic"]
CONFIGS: tuple[Config, ...] = ("paper", "realistic")
# s, default timestep per config. paper: 2.5 ms (4 steps per control update), the ramp's
# cross-check figures (we_hat, T_hat, Te_hat, alpha, saturation, tyre slip, held engine speed)
# equal those at 1 ms to 3 digits at 40 % of the steps; at 10/3 ms the couplings' settled
# velocity residual reaches 1e-4 rad/s, at 5 ms the held engine speed leaves 5e-3 (all from
# ``python -m validation.step_profile --dt-check``); realistic: the drivetrain's 1 ms, which its
# compressible line was tuned for (the line has a stability limit: hydrostat.stable_timestep).
TIMESTEPS: Mapping[Config, float] = MappingProxyType({"paper": 2.5e-3, "realistic": 1e-3})
SETTLE_AFTER_SHIFT = 0.5   # s left out of the cross-check after each shift (the acceptance rule)
# |we_hat - 1| up to which the summary says the engine speed is "held" at weo where alpha is free
# (an estimate: twice the realistic config's 0.97 %, its leaking line's droop; the paper config
# holds it to 4e-4); the same fraction of the schedule's top speed is "reached"
HELD_TOLERANCE = 0.02
RATIO_KIND = "as_built"    # the ratios the model is built with (from the pitch radii)
DRIVER_BANDWIDTH = 2.0     # rad/s, the driver's speed loop (sim.controllers.driver_gains)
SYNC_TIME = 0.05           # s, time constant of the rev-matching during a synchronised shift
SYNC_ALPHA_TIME = 0.1      # s, the swash plate moves to its new angle in this time, declutched
SYNC_TOLERANCE = 0.005     # engage once the engine is within this * weo of the new gear's speed
# s, after a declutched shift the driver's reference runs from the speed the car has at the
# engagement back onto Eq. 42 in this time (a smoothstep), instead of a step of its speed error
REPLAN_TIME = 1.0
SYNC_TIMEOUT = 1.0         # s, engage at the latest this long after declutching
# the controllers run inside mj_step, in the hcvt.ramp_control plugin (plugin/ramp_control.c);
# mjData.userdata holds its inputs, in this order (its kU* enum): the next update's reference,
# feed-forward tyre torque and power into the rotating parts, then the run's settings
RAMP_CONTROL, RAMP_INSTANCE = "hcvt.ramp_control", "ramp_control"
RAMP_INPUTS = ("w_ref", "T_ff", "P_drive", "armed", "preroll", "gear", "alpha", "saturated", "kp",
               "ki", "Te_min", "Te_max", "engine_damping", "synchronise", "leakage", "lossy",
               "plate", "plate_kp", "plate_ki", "J_engine", "Cleak", "Cs", "Cv", "Cf", "mu",
               "wsmooth", "Ch", "rho")

Array = NDArray[np.float64]
# the per-sample columns of RampResult, in the order the loop fills them (each path's power and
# the energy meters, hcvt_mj.run.power.COLUMNS, are in the run's PowerLog beside them)
_COLUMNS = ("t", "w_hat", "Nt", "alpha", "saturated", "we_hat", "T_hat", "Te_hat", "Te_clipped",
            "P", "slip", "relief", "engaged", "hydrostat_in", "hydrostat_out")
PREROLL = 1.0              # s of the same controlled ramp run before t = 0 (see run_ramp)


RampDiverged = Diverged   # the ramp's name for the loop's divergence error


# what run_ramp hands a recorder: (entity path, RampResult column, divisor to the unit), plus
# driver/speed_error_hat (reference minus measured w_hat) and the shafts and poses from qvel, qpos
RECORDED: tuple[tuple[str, str, float], ...] = (
    ("ramp/wheel_speed_hat", "w_hat", 1.0), ("ramp/gear_ratio", "Nt", 1.0),
    ("ramp/alpha", "alpha", 1.0), ("ramp/engine_speed_hat", "we_hat", 1.0),
    ("ramp/tire_torque_hat", "T_hat", 1.0), ("ramp/engine_torque_hat", "Te_hat", 1.0),
    ("hydraulics/pressure_mpa", "P", 1e6), ("ramp/saturated", "saturated", 1.0),
    ("tyres/rear/slip", "slip", 1.0), ("hydraulics/relief_active", "relief", 1.0),
    ("gearbox/engaged", "engaged", 1.0),
)


@dataclass(frozen=True)
class RampResult:
    """One run of the ramp, sampled at every control update (``t`` in s from the ramp start).

    Nondimensional as in Eq. 38 (``*_hat``); ``Nt``, ``alpha`` and ``Te`` are the commands set at
    ``t`` (from the state at ``t``); ``T_hat`` and ``P`` are measured from the forces of the last
    step before ``t``. ``T_hat`` is the mean of the two rear tyres' torques over To; ``P`` the
    line pressure (Pa, signed as in the digest: negative while driving); ``slip`` the larger of
    the two rear tyres' longitudinal slips; ``saturated`` where the swash-plate law was clipped.
    """

    config: str
    design: str
    kind: str
    dt: float
    control_dt: float
    t: Array
    t_hat: Array
    w_hat: Array
    w_hat_ref: Array
    Nt: Array
    alpha: Array
    saturated: NDArray[np.bool_]
    we_hat: Array
    T_hat: Array
    Te_hat: Array
    Te_clipped: NDArray[np.bool_]
    P: Array
    slip: Array
    relief: Array
    engaged: NDArray[np.bool_]   # False while declutched during a synchronised shift
    hydrostat_in: Array     # W, shaft power into the hydrostat (pump and motor, where it is > 0)
    hydrostat_out: Array    # W, shaft power out of it; both 0 with the rigid coupling
    wall_time: float        # s of wall clock for the loop (pre-roll included)
    steps: int              # mj_step steps taken by the loop (pre-roll included)
    sim_time: float         # s simulated by the loop (pre-roll included)
    Pmax: float
    T_hat_inertia: Array    # closed form corrected for the wheels' spin-up (Eq. 39 + J dw/dt)
    Te_hat_inertia: Array   # closed form corrected for every rotating part (+ dE_rot/dt / we)
    # hcvt_mj.run.power.COLUMNS per sample: each path's power (W), the hydrostat's dissipation (W),
    # the energy meters (J), the drivetrain's kinetic and the line's stored energy (J)
    power: Mapping[str, Array] = field(default_factory=dict)

    def energies(self) -> dict[str, float]:
        """The run's energy balance in J (:func:`hcvt_mj.run.power.energies`)."""
        from hcvt_mj.run.power import energies
        return energies(self.power, self.control_dt)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second (pre-roll included)."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    def held(self) -> NDArray[np.bool_]:
        """Mask of the samples where Eq. 43 holds the engine speed: alpha unsaturated at this and
        the previous update (the state at t answers the command of t - control_dt) and the
        gearbox engaged at both."""
        ok = ~self.saturated & self.engaged
        ok[1:] &= ok[:-1]
        return ok

    def outside_shifts(self, after: float = SETTLE_AFTER_SHIFT) -> NDArray[np.bool_]:
        """Mask of the samples outside every shift window: a window runs from the shift's start
        (the new gear commanded) through the declutched time to ``after`` seconds (s) after the
        gearbox engaged again (for the paper's instantaneous shift, after the shift itself)."""
        starts = np.flatnonzero(np.diff(self.Nt)) + 1
        ends = np.flatnonzero(np.diff(self.engaged.astype(int)) > 0) + 1     # engaged again
        keep = np.ones(self.t.size, dtype=bool)
        for k in starts:
            later = ends[ends >= k]
            t_end = self.t[later[0]] if later.size and not self.engaged[k] else self.t[k]
            keep &= ~((self.t >= self.t[k]) & (self.t < t_end + after))
        return keep

    def settled(self, after_shift: float = SETTLE_AFTER_SHIFT) -> NDArray[np.bool_]:
        """Mask of the samples more than ``after_shift`` seconds after the last gear shift."""
        keep = np.ones(self.t.size, dtype=bool)
        for k in np.flatnonzero(np.diff(self.Nt)) + 1:
            keep &= ~((self.t >= self.t[k]) & (self.t < self.t[k] + after_shift))
        return keep


# --- model ------------------------------------------------------------------------------------


def build_ramp_model(config: Config, design: Design, dt: float | None = None,
                     engine: EngineData | None = None,
                     edit: Callable[[mujoco.MjSpec], None] | None = None,
                     losses: str | None = None) -> mujoco.MjModel:
    """The car on its road (``vehicle_model.scene_spec``) for ``config``, compiled.

    ``dt`` (s) is the timestep (default :data:`TIMESTEPS` of the config); the drivetrain's
    couplings get the softness that is dead-beat at it (``drivetrain.set_timestep``). The
    engine-torque actuator is force-limited to the engine's torque range (:mod:`hcvt_mj.paper.engine`).
    ``edit(spec)``, if given, changes the spec last, before it compiles (for model variants).
    ``losses``: one of :data:`LOSS_SETS` (None: the config's own; :mod:`hcvt_mj.paper.loss_sets`).
    """
    from hcvt_mj.model.drivetrain import set_timestep
    from hcvt_mj.model.vehicle_model import scene_spec

    if config not in CONFIGS:
        raise ValueError(f"unknown config {config!r}; expected one of {CONFIGS}")
    chosen = loss_set(config, losses)
    spec = scene_spec(design, variant=config, losses=chosen.units, mesh_losses=chosen.meshes)
    dt = TIMESTEPS[config] if dt is None else dt
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"the timestep must be a positive number of seconds, got {dt!r}")
    control_steps(dt, CONTROL_DT)        # the controllers' period: whole timesteps
    set_timestep(spec, dt)
    lo, hi = (engine or ranger_2_3l()).torque_limits()
    act = spec.actuator("engine_torque")
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = [lo, hi]
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = [lo, hi]     # the engine's own range, motoring (negative) torque included
    add_ramp_controller(spec, design)
    if edit is not None:
        edit(spec)
    return spec.compile()


def add_ramp_controller(spec: mujoco.MjSpec, design: Design) -> None:
    """Add the ``hcvt.ramp_control`` plugin (the last plugin: it reads the others' new state after
    their advance) with this module's settings and ``design``'s data as its config, and its inputs
    (``nuserdata``), to the car's spec."""
    from hcvt_mj.model.drivetrain import DIGEST_SIGN
    from hcvt_mj.scenarios.ramp.controllers import SHIFT_BAND
    from hcvt_mj.paper.ramp_study import UPSHIFTS

    n, hs, r = design.nominal, design.hydrostat, design.ratios(RATIO_KIND)
    cfg = {"control_dt": CONTROL_DT, "gear_ratios": list(design.gear_ratios),
           "upshifts": list(UPSHIFTS), "shift_band": SHIFT_BAND, "P1": r.P1, "K": r.K, "nd": r.nd,
           "n2": r.n2, "Vp": hs.Vp, "Vm": hs.Vm, "wo": n.wo, "weo": n.weo, "To": n.To, "Teo": n.Teo,
           "tire_radius": design.vehicle.tire_radius, "sync_time": SYNC_TIME,
           "sync_alpha_time": SYNC_ALPHA_TIME, "sync_tolerance": SYNC_TOLERANCE,
           "replan_time": REPLAN_TIME, "sync_timeout": SYNC_TIMEOUT,
           "signs": [DIGEST_SIGN[j] for j in ("engine", "left_half_shaft", "right_half_shaft",
                                              "shaft3", "motor_shaft")]}
    spec.nuserdata = max(spec.nuserdata, len(RAMP_INPUTS))
    spec.activate_plugin(RAMP_CONTROL)
    plugin = spec.add_plugin(name=RAMP_INSTANCE, plugin_name=RAMP_CONTROL, active=True)
    plugin.config = {k: " ".join(repr(float(x)) for x in v) if isinstance(v, list) else repr(float(v))
                     for k, v in cfg.items()}


# --- the run ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class RotatingInertia:
    """The model's rotating inertia referred to the road speed v, per gear: E_rot = 1/2 m_rot v^2.

    For the consistent rolling state (``vehicle_model.set_rolling``), every shaft speed is
    v (a_j + b_j / D) with D = 1 - K Nh (Eqs. 26-33), so the reflected mass of the rotating parts is
    exactly m_rot = c0 + c1 / D + c2 / D^2 (kg) in each gear; the three coefficients of each gear
    are measured on the model at alpha = -1, 0, 1. ``wheels`` (kg) is the part of m_rot due to
    the four wheels (front hinges and rear half shafts with their wheels), J_wheels / R^2, which
    does not depend on alpha or the gear.
    """

    gear_ratios: tuple[float, ...]
    coefficients: tuple[tuple[float, float, float], ...]   # (c0, c1, c2) per gear, kg
    wheels: float                                          # kg
    K_Nh_per_alpha: float                                  # K Vp / Vm: D = 1 - this * alpha

    @classmethod
    def measure(cls, model: mujoco.MjModel, design: Design) -> RotatingInertia:
        """Measure the coefficients on ``model`` (changes only the model's coupling anchors, which
        :func:`run_ramp` sets again before it starts)."""
        from hcvt_mj.model.couplings import set_alpha, shift
        from hcvt_mj.model.vehicle_model import DRIVEN_JOINTS, FRONT_WHEELS, effective_mass

        ratios, hs, m = design.ratios(RATIO_KIND), design.hydrostat, design.vehicle.mass
        k = ratios.K * hs.Vp / hs.Vm
        data, work = mujoco.MjData(model), mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        coefs = []
        for Nt in design.gear_ratios:
            shift(model, data, Nt)
            rows, rhs = [], []
            for alpha in (-1.0, 0.0, 1.0):
                set_alpha(model, data, alpha)
                D = 1.0 - k * alpha
                rows.append([1.0, 1.0 / D, 1.0 / D**2])
                rhs.append(effective_mass(model, data, work) - m)
            coefs.append(tuple(float(c) for c in np.linalg.solve(np.array(rows), np.array(rhs))))
        R = design.vehicle.tire_radius
        J = sum(diagonal_inertia(model, data, joint_dof(model, j))
                for j in (*FRONT_WHEELS, *DRIVEN_JOINTS))
        return cls(tuple(design.gear_ratios), tuple(coefs), J / R**2, k)

    def mass(self, alpha: Array | float, Nt: Array | float) -> Array:
        """m_rot (kg) at swash plate ``alpha`` in gear ``Nt`` (one of the design's ratios)."""
        alpha, Nt = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(Nt, float))
        D = 1.0 - self.K_Nh_per_alpha * alpha
        out = np.full(alpha.shape, np.nan)
        for ratio, (c0, c1, c2) in zip(self.gear_ratios, self.coefficients):
            sel = Nt == ratio
            out[sel] = c0 + c1 / D[sel] + c2 / D[sel] ** 2
        if np.isnan(out).any():
            raise ValueError("Nt must be one of the design's gear ratios")
        return out

    def power(self, design: Design, t_hat: Array, Nt: Array, h: float = 1e-3, Kleak: float = 0.0
              ) -> tuple[Array, Array]:
        """(P_rot, P_wheels) in W along the speed ramp of Eq. 42 (continued linearly outside
        [0, 10]) at the times ``t_hat`` in gears ``Nt``: d/dt (1/2 m v^2) of all the rotating
        parts and of the wheels alone, with v = R w (Eq. 3) and alpha from the law of Eq. 43.
        Each derivative is a central difference over +-``h`` seconds with the sample's gear
        held, so a shift adds no impulse. ``Kleak`` > 0 (m^3/(s Pa)): the line leaks, the law
        adds the leakage stroke and the shafts turn at the effective stroke (:mod:`hcvt_mj.paper.leakage`,
        P from Eq. 30)."""
        from hcvt_mj.paper import leakage
        from hcvt_mj.paper.ramp_study import speed_ramp, swash_plate_demand, swash_plate_law

        n, R = design.nominal, design.vehicle.tire_radius
        ratios, hs = design.ratios(RATIO_KIND), design.hydrostat

        def energies(t_hat: Array) -> tuple[Array, Array]:
            inside = np.clip(t_hat, 0.0, RAMP_DURATION)
            w_hat, slope = speed_ramp(inside)
            w_hat = w_hat + (t_hat - inside) * slope   # continued past the ends: central there too
            v = R * n.wo * w_hat
            alpha = swash_plate_law(w_hat, Nt, ratios, hs)
            if Kleak > 0:
                w, T = n.wo * w_hat, n.To * tyre_torque_hat(w_hat, slope, n)
                P = pressure(shafts_from_wheel(w, T, alpha, Nt, ratios, hs), hs)    # Eq. 30
                alpha = leakage.commanded_alpha(swash_plate_demand(w_hat, Nt, ratios, hs), P, Nt,
                                                n.weo, Kleak, ratios, hs)
                we = leakage.engine_speed(w, alpha, P, Nt, Kleak, ratios, hs)
                alpha = leakage.effective_alpha(w, we, Nt, ratios, hs)
            return 0.5 * self.mass(alpha, Nt) * v**2, 0.5 * self.wheels * v**2

        dt_hat = h / n.tau
        e_hi, w_hi = energies(t_hat + dt_hat)
        e_lo, w_lo = energies(t_hat - dt_hat)
        return (e_hi - e_lo) / (2.0 * h), (w_hi - w_lo) / (2.0 * h)


def run_ramp(config: Config = "paper", design: Design | None = None, *,
             model: mujoco.MjModel | None = None, dt: float | None = None,
             duration: float | None = None,
             recorder: Recorder | None = None, observer: Observer | None = None,
             engine: EngineData | None = None,
             bandwidth: float = DRIVER_BANDWIDTH, engine_damping: float = ENGINE_DAMPING,
             synchronised_shifts: bool | None = None, leakage_correction: bool = True,
             plate_bandwidth: float | None = None,
             progress: Callable[[float, float], None] | None = None) -> RampResult:
    """Drive the car through the ramp of Eq. 42 and return every control update's sample.

    The controllers run inside ``mj_step`` every :data:`CONTROL_DT` (the model's
    ``hcvt.ramp_control`` plugin, plugin/ramp_control.c); this function plans the references and
    feed-forwards, arms the plugin with the run's settings and, per period, writes the next
    update's inputs and keeps its sample. ``design`` defaults to the Ranger; ``model`` (from :func:`build_ramp_model`) is built when not
    given; ``duration`` (s) defaults to the whole ramp, 10 tau; ``recorder`` (None: no recording)
    gets the samples (the :data:`RECORDED` columns, the speed error, the qpos and qvel rows) as
    arrays every ``recorder.chunk_seconds`` and the rest when the run ends, however it ends;
    ``observer(t, data)`` (None: none) is called at every sample, after the commands are set and
    before the steps to the next one (for diagnostics that need the MjData); ``bandwidth``
    (rad/s) is the driver's speed loop (:func:`hcvt_mj.scenarios.ramp.controllers.driver_gains`);
    ``progress(t, duration)`` is called about once per simulated second. Raises
    :class:`RampDiverged` on a non-finite state or a MuJoCo warning. With the plugin's losses
    (realistic config) the swash plate makes up the line's leakage at the measured pressure
    (``hydrostat.leakage_alpha``; ``leakage_correction=False``: Eq. 43 alone) and the driver's
    feed-forward adds the power the hydrostat dissipates (``hydrostat.dissipation``). On the
    compliant line the swash plate is in closed loop on the engine speed
    (an integral loop, :func:`hcvt_mj.scenarios.ramp.controllers.plate_gains`, crossover ``plate_bandwidth`` rad/s; None:
    :data:`hcvt_mj.scenarios.ramp.controllers.PLATE_BANDWIDTH` with the plugin, off with the rigid line; 0: off).
    """
    from hcvt_mj.model.couplings import Couplings
    from hcvt_mj.model.hydrostat import Losses, leakage_coefficient, model_losses
    from hcvt_mj.model.vehicle_model import set_rolling, settle

    design = design or ranger()
    engine = engine or ranger_2_3l()
    if config not in CONFIGS:
        raise ValueError(f"unknown config {config!r}; expected one of {CONFIGS}")
    model = model or build_ramp_model(config, design, dt, engine)
    control_steps(model.opt.timestep, CONTROL_DT)   # a ValueError before any set-up
    n, hs, ratios, R = design.nominal, design.hydrostat, design.ratios(RATIO_KIND), \
        design.vehicle.tire_radius
    total = RAMP_DURATION * n.tau if duration is None else duration
    if not 0 < total <= RAMP_DURATION * n.tau:
        raise ValueError(f"duration must be in (0, {RAMP_DURATION * n.tau}] s, got {duration!r}")
    K = int(round(total / CONTROL_DT))
    K0 = int(round(PREROLL / CONTROL_DT))
    study = ramp_study(design, ratios, np.arange(K + 1) * CONTROL_DT / n.tau)
    # the reference from k = -K0 (the pre-roll: Eq. 42 continued back below w_hat = 0.25) to K
    t_pre = np.arange(-K0, 0) * CONTROL_DT / n.tau
    slope = float(speed_ramp(0.0)[1])
    w_hat_pre = W_HAT_MIN + slope * t_pre
    ref_t_hat = np.concatenate((t_pre, study.t_hat))
    ref_w_hat = np.concatenate((w_hat_pre, study.w_hat))
    ref_T_hat = np.concatenate((tyre_torque_hat(w_hat_pre, slope, n), study.T_hat))  # Eq. 39
    ref_Nt = np.concatenate((shift_schedule(w_hat_pre, design), study.Nt))         # Eq. 44
    w_ref = n.wo * ref_w_hat                      # Eq. 42, rad/s
    inertia = RotatingInertia.measure(model, design)
    plugin = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, "hydrostat") >= 0
    losses = model_losses(model, "hydrostat") if plugin else Losses()
    lossy = losses != Losses()
    P_rot, P_wheels = inertia.power(design, ref_t_hat, ref_Nt, Kleak=leakage_coefficient(
        hs.Vp, hs.Vm, losses) if leakage_correction else 0.0)
    T_ff = n.To * ref_T_hat                       # N m per tyre, translating mass m
    T_ff_wheels = T_ff + P_wheels / (2.0 * np.maximum(w_ref, 1e-9))   # + the wheels' spin-up
    P_drive = P_rot - P_wheels                    # W into the drivetrain's rotating parts

    data = mujoco.MjData(model)
    # the controllers' inputs: each update's reference, feed-forward and rotating parts' power,
    # from k = -K0
    controller = ArmedController(model, data, RAMP_INSTANCE,
                                 np.column_stack((w_ref, T_ff_wheels, P_drive)),
                                 RAMP_INPUTS.index("armed"), len(_COLUMNS), "build_ramp_model")
    probe = _Probe(model)
    couplings = Couplings(model)     # shift / set_alpha with the ids looked up once
    lo, hi = engine.torque_limits()

    # --- t = -PREROLL: settled on its tyres, rolling, every shaft at its consistent speed ------
    gear = scheduled_gear(float(ref_w_hat[0]))
    Nt = design.gear_ratios[gear]
    alpha, saturated = swash_plate(float(ref_w_hat[0]), Nt, ratios, hs)
    couplings.shift(data, Nt)
    couplings.set_alpha(data, alpha)
    for eq in (couplings.gearbox, couplings.hydraulic):   # clear anchors an earlier run left
        if eq >= 0:
            couplings.zero_residual(data, eq)
    try:
        settle(model, data)
    except RuntimeError as e:   # diverged (names the timestep) or did not come to rest
        raise RampDiverged(f"before the ramp started: {e}") from None
    couplings.shift(data, Nt)
    couplings.set_alpha(data, alpha)
    if not probe.rigid:   # the line starts at its steady pressure, P = Th / Vm (Eqs. 8, 30)
        data.act[probe.pressure_adr] = float(pressure(shafts_from_wheel(
            w_ref[0], T_ff_wheels[0], alpha, Nt, ratios, hs), hs))
    set_rolling(model, data, R * w_ref[0])
    data.time = -K0 * CONTROL_DT
    J_rot = float(inertia.mass(alpha, Nt)[()]) * R**2
    gains = driver_gains(design, bandwidth=bandwidth, rotating_inertia=J_rot)
    # the swash plate in closed loop on the compliant line (the rigid one holds we_hat by Eq. 43)
    bw = plate_crossover(probe.rigid, plate_bandwidth)
    plate = plate_gains(ratios, hs, bw) if bw > 0 else None
    synchronise = not probe.rigid if synchronised_shifts is None else synchronised_shifts
    if not lo < hi:
        raise ValueError(f"need Te_min < Te_max, got {lo!r}, {hi!r}")
    settings = {
        "preroll": K0, "gear": gear, "alpha": alpha, "saturated": saturated, "kp": gains.kp,
        "ki": gains.ki, "Te_min": lo, "Te_max": hi, "engine_damping": engine_damping,
        "synchronise": synchronise, "leakage": lossy and leakage_correction, "lossy": lossy,
        "plate": plate is not None, "plate_kp": plate.kp if plate else 0.0,
        "plate_ki": plate.ki if plate else 0.0,
        "J_engine": diagonal_inertia(model, data, probe.engine_dof),
        **{name: getattr(losses, name) for name in ("Cleak", "Cs", "Cv", "Cf", "mu", "wsmooth",
                                                    "Ch", "rho")}}
    for name, value in settings.items():
        data.userdata[RAMP_INPUTS.index(name)] = float(value)
    row = controller.row

    # each path's power and the energy meters (run/power.py): gathered at every sample, computed
    # a block at a time
    power_log = PowerProbe(model).log(K + 1)

    def update(i: int, k: int, t: float) -> Array | None:
        """The sample of the controllers' update at ``t`` (inside mj_step); the next inputs."""
        controller.feed(i)
        if not math.isfinite(row.item(1)):
            raise RampDiverged(f"simulation diverged within the control period ending at sim "
                               f"time t = {t:.3f} s (t_hat = {t / n.tau:.4f}): non-finite wheel speed")
        if k < 0:
            return None
        power_log.take(data, k)
        return row

    def channels(rows: Array, a: int, b: int) -> dict[str, Array]:
        """The recorded columns (:data:`RECORDED`) and the speed error of table rows a..b."""
        values = {path: rows[:, _COLUMNS.index(col)] / d for path, col, d in RECORDED}
        values["driver/speed_error_hat"] = ref_w_hat[K0 + a:K0 + b] - rows[:, _COLUMNS.index("w_hat")]
        values.update(power_entities(power_log.columns(a, b)))
        return values

    with controller:                  # the first update, t = -PREROLL (plugin/ramp_control.c)
        run = run_loop(model, data, update, samples=K, columns=_COLUMNS, control_dt=CONTROL_DT,
                       preroll=K0, recorder=recorder, channels=channels, observer=observer,
                       progress=progress, describe=lambda t: f" (t_hat = {t / n.tau:.4f})")
    table = run.table
    c = {name: np.ascontiguousarray(table[:, j]) for j, name in enumerate(_COLUMNS)}
    c.update(zip(POWER_COLUMNS, np.ascontiguousarray(power_log.columns(0, K + 1).T)))
    return RampResult(
        config=config, design=design.name, kind=ratios.kind, dt=model.opt.timestep,
        control_dt=CONTROL_DT, t=c["t"], t_hat=c["t"] / n.tau, w_hat=c["w_hat"],
        w_hat_ref=study.w_hat, Nt=c["Nt"], alpha=c["alpha"], saturated=c["saturated"] > 0.5,
        we_hat=c["we_hat"], T_hat=c["T_hat"], Te_hat=c["Te_hat"],
        Te_clipped=c["Te_clipped"] > 0.5, P=c["P"], slip=c["slip"], relief=c["relief"],
        engaged=c["engaged"] > 0.5, hydrostat_in=c["hydrostat_in"], hydrostat_out=c["hydrostat_out"],
        wall_time=run.wall_time, steps=run.steps, sim_time=run.sim_time, Pmax=hs.Pmax,
        T_hat_inertia=T_ff_wheels[K0:] / n.To,
        Te_hat_inertia=study.Te_hat + P_rot[K0:] / (n.weo * study.we_hat) / n.Teo,
        power=MappingProxyType({name: c[name] for name in POWER_COLUMNS}),
    )


# --- reporting --------------------------------------------------------------------------------


def summary(r: RampResult, design: Design | None = None) -> str:
    """The end-of-run summary as text: physical units (km/h, rpm, N m, kW, MPa, s), the paper's
    hats (Eq. 38) beside them. ``design``: the run's (default the Ranger; a ValueError if the
    run's design has another name)."""
    from hcvt_mj.paper.units import RampScales

    design = design or ranger()
    if design.name != r.design:
        raise ValueError(f"summary of a run of {r.design!r} needs that design, got {design.name!r}")
    u = RampScales.of(design)
    sat = saturation_intervals(r.t_hat, r.saturated, r.alpha)
    power = u.engine_power(r.we_hat, r.Te_hat)
    gears = [design.gear_ratios.index(g) + 1 for g in (r.Nt[0], r.Nt[-1])]
    lines = [
        f"ramp [{r.config}] {r.design}, ratios {r.kind}; timestep {r.dt:g} s, control every "
        f"{r.control_dt:g} s; {r.t.size} samples over {r.t[-1]:.1f} s (t_hat 0 .. {r.t_hat[-1]:.2f})",
        f"  road speed {r.w_hat.min() * u.speed:.1f} .. {r.w_hat.max() * u.speed:.1f} km/h "
        f"(w_hat {r.w_hat.min():.3f} .. {r.w_hat.max():.3f}"
        + (f"; the schedule's {r.w_hat_ref.max() * u.speed:.1f} km/h, w_hat {r.w_hat_ref.max():.3f}"
           if r.w_hat.max() < r.w_hat_ref.max() * (1 - HELD_TOLERANCE) else "")
        + f"); gear {gears[0]} .. {gears[1]}, "
        f"{np.count_nonzero(np.diff(r.Nt))} shifts"
        + (f", declutched {np.count_nonzero(~r.engaged) * r.control_dt:.2f} s in all"
           if not r.engaged.all() else ""),
        held_line(r, u.engine),
        "  alpha saturated: " + ("; ".join(f"{a:+.0f} for {t0 * u.t:.1f} .. {t1 * u.t:.1f} s "
                                           f"(t_hat {t0:.3f} .. {t1:.3f})"
                                           for t0, t1, a in sat) or "never"),
        f"  tyre torque {r.T_hat.min() * u.torque:.1f} .. {r.T_hat.max() * u.torque:.1f} N m per rear "
        f"tyre (T_hat {r.T_hat.min():.4f} .. {r.T_hat.max():.4f})",
        f"  engine torque {r.Te_hat.min() * u.engine_torque:.1f} .. {r.Te_hat.max() * u.engine_torque:.1f}"
        f" N m (Te_hat {r.Te_hat.min():.4f} .. {r.Te_hat.max():.4f}); peak engine power "
        f"{power.max():.1f} kW" + (" (engine torque limit reached)" if r.Te_clipped.any() else ""),
        f"  line pressure {r.P.min() / 1e6:.2f} .. {r.P.max() / 1e6:.2f} MPa; max |P| / Pmax = "
        f"{np.abs(r.P).max() / r.Pmax:.3f} (Pmax {r.Pmax / 1e6:.0f} MPa)"
        + (" (relief valve opened)" if np.any(r.relief) else ""),
        f"  largest rear-tyre slip {np.nanmax(r.slip) * 100:.3f} %",
    ]
    e_in, e_out = (float(x.sum()) * r.control_dt for x in (r.hydrostat_in, r.hydrostat_out))
    if e_in > 0:   # the plugin's line (rectangle rule on the control samples)
        lines.append(f"  hydrostat: {e_in / 1e3:.1f} kJ in, {e_out / 1e3:.1f} kJ out, "
                     f"{(e_in - e_out) / 1e3:.1f} kJ lost; efficiency {e_out / e_in:.3f}")
    lines += energy_lines(r)
    lines += [
        f"  wall time {r.wall_time:.2f} s, real-time factor {r.real_time_factor:.1f}, "
        f"{r.steps} steps",
    ]
    return "\n".join(lines)


def held_line(r: RampResult, rpm_per_we_hat: float) -> str:
    """The summary's line on the engine speed: "held at" weo only where Eq. 43 held it (alpha
    free and the gearbox engaged: :meth:`RampResult.held`) to :data:`HELD_TOLERANCE`, with the
    share of the run it did; else what it did instead."""
    free = r.held()
    e = rpm_per_we_hat
    peak = f"peak {r.we_hat.max() * e:.0f} rpm (we_hat {r.we_hat.max():.4f})"
    if not free.any():
        return (f"  engine speed not held at {e:.0f} rpm: alpha saturated or the gearbox "
                f"declutched throughout; {r.we_hat.min() * e:.0f} .. {r.we_hat.max() * e:.0f} rpm "
                f"(we_hat {r.we_hat.min():.4f} .. {r.we_hat.max():.4f})")
    dev = float(np.abs(r.we_hat[free] - 1).max())
    share = f"{np.count_nonzero(free) / free.size * 100:.0f} % of the run"
    if dev > HELD_TOLERANCE:
        return (f"  engine speed not held at {e:.0f} rpm: where alpha is free ({share}) it is off "
                f"by up to {dev * e:.0f} rpm (|we_hat - 1| {dev:.3e}, above {HELD_TOLERANCE:g}); "
                + peak)
    return (f"  engine speed held at {e:.0f} rpm where alpha is free ({share}): largest deviation "
            f"{dev * e:.1f} rpm (|we_hat - 1| {dev:.3e}); " + peak)


def energy_lines(r: RampResult) -> list[str]:
    """The summary's lines on where the energy went (:meth:`RampResult.energies`), kJ."""
    if not r.power:
        return []
    e = {k: v / 1e3 for k, v in r.energies().items()}
    if not e["engine"]:
        return []
    # the recirculating fraction where the plate holds the engine speed and the wheels take power
    # (not through a shift, where the wheel power passes through zero)
    wheels = np.asarray(r.power["wheels"])
    keep = r.held() & (wheels > 0.1 * wheels.max())
    recirc = np.maximum(0.0, -np.minimum(r.power["shaft1"], r.power["pump"]))[keep] / wheels[keep]
    return [
        f"  energy: engine {e['engine']:.1f} kJ -> wheels {e['wheels']:.1f} kJ; lost in the hydrostat "
        f"{e['hydrostat'] - e['line']:.1f}, gear meshes {e['meshes']:.1f}, couplings {e['couplings']:.2f} kJ;"
        f" rotating parts {e['kinetic']:+.2f} kJ; balance residual {e['residual'] / e['engine']:.1e} of "
        f"the engine's",
        f"  recirculated {e['recirculated']:.1f} kJ through the hydraulic path (at most "
        f"{(recirc.max() if recirc.size else 0.0) * 100:.1f} % of the wheel power where alpha holds "
        f"the engine speed)",
    ]


def sample_table(r: RampResult, design: Design | None = None) -> dict[str, Array]:
    """The run's samples as named columns, physical units first and the hats beside (the unit in
    each name): what ``hcvt ramp --csv`` writes."""
    from hcvt_mj.paper.units import RampScales

    u = RampScales.of(design or ranger())
    return {
        "t [s]": r.t, "t_hat": r.t_hat,
        "road speed [km/h]": r.w_hat * u.speed, "w_hat": r.w_hat, "w_hat reference": r.w_hat_ref,
        "gearbox ratio Nt": r.Nt, "swash plate alpha": r.alpha, "alpha saturated": r.saturated,
        "engine speed [rpm]": r.we_hat * u.engine, "we_hat": r.we_hat,
        "tyre torque [N m]": r.T_hat * u.torque, "T_hat": r.T_hat,
        "engine torque [N m]": r.Te_hat * u.engine_torque, "Te_hat": r.Te_hat,
        "engine torque limited": r.Te_clipped,
        "engine power [kW]": u.engine_power(r.we_hat, r.Te_hat),
        "line pressure [MPa]": r.P * 1e-6, "rear tyre slip": r.slip, "relief valve": r.relief,
        "gearbox engaged": r.engaged,
        "hydrostat power in [kW]": r.hydrostat_in * 1e-3, "hydrostat power out [kW]": r.hydrostat_out * 1e-3,
    }


def main(argv: list[str] | None = None) -> int:
    """The CLI (module docstring); returns the exit status: 0 valid, 1 bad input, 2 diverged,
    3 outside the model's validity (:mod:`hcvt_mj.run.verdict`), 128 + N on signal N."""
    p = ArgumentParser(prog="hcvt ramp", description=__doc__.split("\n")[0])
    p.add_argument("--config", choices=CONFIGS, default="paper",
                   help="paper: ideal, massless, rigid line (default); realistic: inertias, "
                        "compressible line, losses")
    p.add_argument("--vehicle", type=Path, default=None,
                   help="vehicle TOML in the format of hcvt_mj/vehicles/ranger_1997.toml")
    p.add_argument("--dt", type=float, default=None, help="timestep in s (default: 0.0025 paper, 0.001 realistic)")
    p.add_argument("--duration", type=float, default=None,
                   help="s of the ramp to run (default: all of it, 10 tau = 100 s for the Ranger)")
    p.add_argument("--road-friction", type=float, default=None, metavar="MU",
                   help="tyre-road friction coefficient (default 1.0, dry asphalt; wet 0.5-0.7, "
                        "snow 0.2-0.3, ice about 0.1)")
    p.add_argument("--out", type=Path, default=Path("logs/ramp.rrd"), help="Rerun recording")
    p.add_argument("--spawn", action="store_true", help="stream to a live Rerun viewer too")
    p.add_argument("--no-record", action="store_true", help="write no recording")
    p.add_argument("--json", type=Path, default=None, metavar="F",
                   help="also write the verdict, its flags and the run's figures to F")
    p.add_argument("--force", action="store_true",
                   help="run an implausible design anyway (the verdict says so; exit status 3)")
    p.add_argument("--csv", type=Path, default=None, metavar="FILE",
                   help="also write every sample (physical units and hats) to this CSV file")
    p.add_argument("--losses", choices=LOSS_SETS, default=None,
                   help="none or paper: ideal parts; realistic: the pump's, motor's and gear meshes' "
                        "losses (default: the config's, see docs/losses.md)")
    args = p.parse_args(argv)
    with signals_as_interrupt():
        try:
            return _run_cli(args)
        except KeyboardInterrupt:
            status, name = interrupted_status()
            recorded = not args.no_record and args.out.is_file()
            print(f"\ninterrupted by {name}" + (f"; the recording {args.out} holds the run up to "
                                                "then" if recorded else ""), file=sys.stderr)
            return status


def design_findings(design: Design, force: bool = False) -> list[Finding]:
    """The design's plausibility (:func:`hcvt_mj.paper.plausibility.check_design`), Eq. 36 against
    the whole ramp's peak tyre torque included: raises DesignImplausible for an impossible
    finding, or for any unless ``force``; returns the findings run with ``force``."""
    from hcvt_mj.paper import plausibility

    forced = plausibility.refuse(plausibility.check_design(design), force)
    peak = float(ramp_study(design, design.ratios(RATIO_KIND),
                            np.linspace(0.0, RAMP_DURATION, 1001)).T_hat.max()) * design.nominal.To
    eq36 = [f for f in plausibility.check_design(design, peak_tyre_torque_needed=peak)
            if f not in forced]
    return forced + plausibility.refuse(eq36, force)


def checked_ramp_model(config: Config, design: Design, *, dt: float | None = None,
                       duration: float | None = None, engine: EngineData | None = None,
                       edit: Callable[[mujoco.MjSpec], None] | None = None, force: bool = False,
                       losses: str | None = None) -> tuple[mujoco.MjModel, list[Finding]]:
    """:func:`build_ramp_model` with the checks of every ramp runner before the first step: the
    step count, the model's timestep limits (:mod:`hcvt_mj.model.stability`), the fluid line's
    plausibility (refused unless ``force``), a whole number of steps per control period and
    ``duration`` (s) within the ramp; ``losses`` as for :func:`build_ramp_model`. Returns the model and the line findings run with ``force``;
    raises ValueError (TimestepError, DesignImplausible) with a one-line message."""
    from hcvt_mj.model import stability
    from hcvt_mj.paper import plausibility

    dt = TIMESTEPS[config] if dt is None else dt
    full = RAMP_DURATION * design.nominal.tau
    # the duration first: a negative one would hide an absurd timestep from the step count
    # (--duration -1 --dt 1e-300 reached the couplings' 1 / dt^2)
    if duration is not None and not 0 < duration <= full:
        raise ValueError(f"--duration must be in (0, {full:g}] s, got {duration:g}")
    stability.check_step_count((full if duration is None else duration) + PREROLL, dt)
    model = stability.checked_model(
        lambda: build_ramp_model(config, design, dt, engine, edit=edit, losses=losses), CONTROL_DT)
    forced: list[Finding] = []
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PLUGIN, "hydrostat") >= 0:
        from hcvt_mj.model.hydrostat import config_values
        c = config_values(model)
        forced = plausibility.refuse(plausibility.check_line(c["beta"], c["V0"]), force)
    control_steps(model.opt.timestep)
    return model, forced


def ramp_verdict(result: RampResult, design: Design, engine: EngineData,
                 forced: tuple[str, ...] = ()) -> Verdict:
    """The verdict on a finished ramp (:func:`hcvt_mj.run.verdict.assess` on its samples), the
    EPA trace rule on the rear wheels' road speed against Eq. 42's schedule included
    (:func:`hcvt_mj.run.verdict.trace_missed`)."""
    from hcvt_mj.run import verdict as vd

    to_mps = design.nominal.wo * design.vehicle.tire_radius        # m/s per w_hat (Eq. 3)
    trace = vd.trace_missed(result.t, result.w_hat * to_mps, result.w_hat_ref * to_mps)
    return vd.assess(result.t, P=result.P, Pmax=result.Pmax, relief=result.relief,
                     slip=result.slip, engine_speed=result.we_hat * design.nominal.weo,
                     Nt=result.Nt, engine=engine, extra=(trace,), forced=forced)


def _run_cli(args: argparse.Namespace) -> int:
    from hcvt_mj.paper import plausibility
    from hcvt_mj.run import verdict as vd

    try:
        design = load_design(args.vehicle) if args.vehicle else ranger()
        engine = engine_data(design.engine) if design.engine is not None else ranger_2_3l()
        forced = design_findings(design, args.force)
        for path, what in ((None if args.no_record else args.out, "the recording"),
                           (args.json, "the JSON file"), (args.csv, "the table")):
            if path is not None:
                check_output(path, what)
        if args.spawn and not args.no_record:
            check_spawn()
        edit = None
        if args.road_friction is not None:
            mu = args.road_friction
            forced += plausibility.refuse(plausibility.check_road_friction(mu), args.force)

            def edit(spec: mujoco.MjSpec) -> None:   # the tyre-road pairs carry the friction
                for pair in spec.pairs:
                    pair.friction[:2] = [mu, mu]
        model, line = checked_ramp_model(args.config, design, dt=args.dt, duration=args.duration,
                                         engine=engine, edit=edit, force=args.force,
                                         losses=args.losses)
        forced += line
    except (DesignFileError, ValueError, OverflowError) as e:
        print(f"error: {one_line(e)}", file=sys.stderr)
        return 1
    forced_text = tuple(f.message for f in forced)
    progress = ProgressBar()
    try:
        if args.no_record:
            result = run_ramp(args.config, design, model=model, duration=args.duration,
                              engine=engine, progress=progress)
        else:
            from hcvt_mj.io.ramp_series import analytic_ramp, physical_series
            from hcvt_mj.io.recording import RampRecorder
            recorder = RampRecorder(model, args.out, spawn=args.spawn,
                                    analytic=analytic_ramp(design, design.ratios(RATIO_KIND)),
                                    derived=physical_series(design),
                                    recording_name=f"ramp [{args.config}] {design.name}")
            try:
                recorder.open()
            except (OSError, RuntimeError) as e:   # rerun reports a full disk as a RuntimeError
                print(f"error: cannot write the recording {args.out}: {one_line(e)}", file=sys.stderr)
                return 1
            try:
                result = run_ramp(args.config, design, model=model, duration=args.duration,
                                  engine=engine, recorder=recorder, progress=progress)
            finally:   # however the run ends, the recording gets its footer
                recorder.close()
    except RampDiverged as e:
        print(f"\nerror: {one_line(e)}", file=sys.stderr)
        return _write_json(args, {"verdict": vd.diverged(one_line(e), forced_text).as_dict()}) or 2
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as e:   # a design the run cannot use
        print(f"\nerror: the run failed: {one_line(e)}", file=sys.stderr)
        return 1
    except OSError as e:                       # the recording's file or folder cannot be written
        print(f"\nerror: cannot write the recording {args.out}: {one_line(e)}", file=sys.stderr)
        return 1
    verdict = ramp_verdict(result, design, engine, forced_text)
    print(summary(result, design))
    print("\n".join(verdict.lines()))
    if not args.no_record:
        print(f"  recording: {args.out}" + (" (and a live viewer)" if args.spawn else "")
              + f"; look at it with: rerun {args.out}")
    if args.csv is not None and not write_table(args.csv, sample_table(result, design)):
        return 1
    return _write_json(args, {"verdict": verdict.as_dict(), "run": _figures(result)}) \
        or verdict.exit_status


def _figures(r: RampResult) -> dict[str, object]:
    """The run's headline figures for ``--json`` (SI, and the paper's hats where named so)."""
    free = r.held()
    e_in, e_out = (float(x.sum()) * r.control_dt for x in (r.hydrostat_in, r.hydrostat_out))
    return {"config": r.config, "design": r.design, "ratios": r.kind, "timestep_s": r.dt,
            "control_dt_s": r.control_dt, "samples": int(r.t.size), "duration_s": float(r.t[-1]),
            "max_abs_we_hat_error_held": float(np.abs(r.we_hat[free] - 1).max()) if free.any()
            else None,
            "peak_we_hat": float(r.we_hat.max()), "shifts": int(np.count_nonzero(np.diff(r.Nt))),
            "pressure_min_MPa": float(r.P.min()) / 1e6, "pressure_max_MPa": float(r.P.max()) / 1e6,
            "max_abs_P_over_Pmax": float(np.abs(r.P).max() / r.Pmax),
            "relief_opened": bool(np.any(r.relief)),
            "max_tyre_slip": float(np.nanmax(r.slip)) if np.isfinite(r.slip).any() else None,
            "hydrostat_efficiency": e_out / e_in if e_in > 0 else None,
            "energies_kJ": {k: v / 1e3 for k, v in r.energies().items()} if r.power else {},
            "wall_time_s": r.wall_time, "real_time_factor": r.real_time_factor, "steps": r.steps}


def _write_json(args: argparse.Namespace, obj: dict[str, object]) -> int:
    """Write ``--json`` if asked; 0, or 1 (after a one-line error) if it cannot be written."""
    if args.json is None or saved(lambda: write_json(args.json, obj), args.json, "the JSON file"):
        return 0
    return 1


if __name__ == "__main__":
    raise SystemExit(main())
