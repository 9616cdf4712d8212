"""The car of the drive cycles, compiled: CVT or stock drive line, with clutch, brakes and engine limits.

``transmission``: ``cvt`` (the paper's power-split CVT) or ``stock`` (the 1997 Ranger's 5-speed
gearbox and drive shaft, :mod:`hcvt_mj.model.stock`). ``config`` (CVT only): ``paper`` (the ideal,
rigid and leak-free hydraulic line of Eqs. 9-11, ideal gears: the same as the stock car's) or
``realistic`` (the ``hcvt.hydrostat`` plugin's compressible, lossy line and the gear meshes'
losses of ``hcvt.driveline``; for the stock car its gearbox's and final drive's mesh losses, the
CVT car's efficiencies but the gearbox's by gear, its direct 4th losing less, and nothing else
changes). Both keep the real inertias of every part (``vehicle_model`` variant
``realistic``): a launch from rest needs the engine's flywheel, which the paper's massless
drivetrain has not. Clutch and brakes: :mod:`hcvt_mj.model.clutch`; the driver's and the
powertrain's controllers, inside ``mj_step``: :mod:`hcvt_mj.scenarios.cycle.control`. The engine-torque actuator is
limited to [-motoring torque, peak torque] of the vehicle's ``[engine]``
(:func:`hcvt_mj.paper.engine.engine_data`); the speed-dependent full load is the controller's.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Literal, Mapping

import mujoco

from hcvt_mj.paper.engine import EngineData, engine_data
from hcvt_mj.paper.loss_sets import charged
from hcvt_mj.paper.params import Design, driven_design

Transmission = Literal["cvt", "stock"]
TRANSMISSIONS: tuple[Transmission, ...] = ("cvt", "stock")
CycleConfig = Literal["paper", "realistic"]
CYCLE_CONFIGS: tuple[CycleConfig, ...] = ("paper", "realistic")
# s, by (transmission, config): 2.5 ms with rigid couplings (the stock car, the CVT's ideal line):
# the ramp's paper timestep and the couplings' validated limit (hcvt_mj.model.stability); the
# stock car's fuel, tractive energy and distance on the first 300 s of UDDS are the same to 4
# digits at 5 ms, the CVT's energy balance leaves 0.3 % there and its efficient strategy's
# swash-plate moves diverge; with the plugin's compressible line 1 ms (its stability limit, as
# the ramp's realistic config)
CYCLE_TIMESTEPS: Mapping[tuple[str, str], float] = MappingProxyType({
    ("stock", "paper"): 2.5e-3, ("stock", "realistic"): 2.5e-3,
    ("cvt", "paper"): 2.5e-3, ("cvt", "realistic"): 1e-3})


def cycle_engine(design: Design) -> EngineData:
    """The rated engine of ``design``'s [engine]; ValueError if it has none."""
    if design.engine is None:
        raise ValueError(f"{design.name}: the vehicle file has no [engine] section (the drive "
                         "cycles need the engine's rated figures and fuel map)")
    return engine_data(design.engine)


def build_cycle_model(design: Design, transmission: Transmission = "cvt",
                      config: CycleConfig = "paper", dt: float | None = None,
                      losses: str | None = None, line: str = "engine") -> mujoco.MjModel:
    """The compiled car on its road for the cycles (module docstring), at timestep ``dt`` (s),
    with the loss set ``losses`` (:func:`hcvt_mj.paper.loss_sets.loss_set`; None: the config's
    own); ``line``: the efficient strategy's operating line, one of
    :data:`hcvt_mj.scenarios.cycle.control.LINES` (``losses``: with the car's own loss set). The realistic CVT car with ideal parts is refused (ValueError): the cycles' controllers
    keep its compliant line below the relief valve only with the machines' losses (their damping
    and the engine's active damping together); without them, on UDDS 0-200 s the relief valve
    opens for 0.67 s and the energy balance misses by 2.7 % of the engine's work (17 % on a 22 s
    launch before the active damping); the paper config is the ideal car."""
    from hcvt_mj.model.clutch import add_clutch_and_brakes
    from hcvt_mj.model.drivetrain import set_timestep
    from hcvt_mj.model.vehicle_model import scene_spec
    from hcvt_mj.paper.loss_sets import loss_set
    from hcvt_mj.scenarios.cycle.control import CONTROL_DT, add_controller, check_line
    from hcvt_mj.run.loop import control_steps

    if transmission not in TRANSMISSIONS:
        raise ValueError(f"unknown transmission {transmission!r}; expected one of {TRANSMISSIONS}")
    if config not in CYCLE_CONFIGS:
        raise ValueError(f"unknown config {config!r}; expected one of {CYCLE_CONFIGS}")
    check_line(line)
    design = driven_design(design, transmission, config)
    engine = cycle_engine(design)
    chosen = loss_set(config, losses, design)
    if transmission == "cvt" and config == "realistic" and not chosen.lossy:
        raise ValueError(f"--losses {chosen.name} with the realistic config: without the "
                         f"machines' losses the cycles' CVT controllers do not keep the compliant "
                         f"hydraulic line below its relief valve; for ideal parts use --config paper")
    if transmission == "stock":
        # realistic: the gearbox's and final drive's mesh losses, the same as the CVT car's
        spec = scene_spec(design, "realistic", transmission="stock",
                          mesh_losses=chosen.meshes if chosen.lossy else None)
    else:       # paper: the rigid ideal line; realistic: the plugin's line
        spec = scene_spec(design, "realistic", hydraulics="rigid" if config == "paper" else None,
                          losses=charged(chosen.units, design), mesh_losses=chosen.meshes)
    dt = CYCLE_TIMESTEPS[transmission, config] if dt is None else dt
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"the timestep must be a positive number of seconds, got {dt!r}")
    control_steps(dt, CONTROL_DT)        # the controllers' period: whole timesteps
    set_timestep(spec, dt)
    add_clutch_and_brakes(spec, design.gear_ratios[0])
    lo, hi = engine.torque_limits()
    act = spec.actuator("engine_torque")
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = [lo, hi]
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = [lo, hi]
    from hcvt_mj.quasistatic.driveline import driven_losses

    add_controller(spec, design, transmission, chosen.units if config == "realistic" else None,
                   driven_losses(chosen, design) if transmission == "cvt" and line == "losses"
                   else None)
    return spec.compile()
