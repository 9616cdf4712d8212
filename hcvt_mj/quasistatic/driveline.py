"""The engine's speed and torque that meet a wheel demand: the CVT car's and the stock truck's (numpy only).

Quasi-static: massless drive line, every part at its steady state. Both cars use the loss set of
their config (:func:`hcvt_mj.paper.loss_sets.loss_set`: ``paper`` ideal parts, ``realistic`` the
MuJoCo car's every loss), read from the same data the MuJoCo models are built from.

* CVT (:func:`cvt_points`): the closed form with losses, (L1)-(L7) of :mod:`hcvt_mj.paper.losses`
  (Eqs. 26-33 with the meshes', planetary's and final drive's efficiencies and spin drags and
  Wilson's pump and motor with their leakage), over gears x swash-plate strokes; the ratio set is
  the one the MuJoCo car is built with (``as_built``, from the pitch radii). The line pressure is
  Eq. 8's, P = Th / Vm with Wilson's losses (Eq. 30 for ideal parts): the bound keeps |P| <= Pmax
  while the wheels are driven. When the wheels must be braked, the line carries at most the torque
  of Pmax (Eq. 30: T = Pmax Vm nd / (2 nh nr)) and the brakes the rest.
* Stock truck (:func:`stock_points`): the gearbox and the final drive of
  :mod:`hcvt_mj.model.stock` (Eq. 26 with the CVT's path removed, P1 D = 1), each mesh losing as
  the CVT's do: ``T3 = (2 T / nd) e(2 T w, eta_fd) + c_fd w3``, ``Te = (T3 / Nt) e(T3 w3, eta_gb(Nt)) + c we``
  with ``w3 = nd w``, ``we = Nt w3`` (e() of :mod:`hcvt_mj.paper.losses`: 1/eta where the power
  flows to the wheels, eta where it flows back), the gearbox's efficiency by gear
  (``MeshLosses.gearbox_efficiencies``: the direct 4th passes no mesh) and the spin drag c on each
  mesh's first member (the engine; shaft 3, c_fd: 0 under a coast-down's road load,
  :func:`config_losses`), as the ``hcvt.driveline`` plugin has them.

The torques are those at the gearbox's input (the engine's brake torque with the clutch locked,
before the engine's own inertia) and ``we`` the gearbox input's speed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hcvt_mj.paper.loss_sets import LossSet, charged, loss_set
from hcvt_mj.paper.losses import lossy_shafts_from_wheel
from hcvt_mj.paper.params import Design, Hydrostat, RatioKind, Ratios

Array = NDArray[np.float64]
RATIO_SET: RatioKind = "as_built"      # the MuJoCo car's ratios (from the pitch radii)


@dataclass(frozen=True)
class DrivePoints:
    """Gearbox-input speed ``we`` (rad/s) and torque ``Te`` (N m) that meet each wheel demand, and
    whether the line allows it (``line_ok``: |P| <= Pmax; always true for the stock truck); the CVT's
    line pressure ``P`` (Pa, digest sign: negative while driving; zeros for the stock truck) and the
    wheel torque the drive line carries ``T_line`` (N m, one wheel: the demand, or less when braking)."""

    we: Array
    Te: Array
    P: Array
    line_ok: NDArray[np.bool_]
    T_line: Array


def line_torque_limit(ratios: Ratios, hydrostat: Hydrostat) -> Array:
    """N m, one wheel: the wheel torque at which the ideal line reaches Pmax (Eq. 30 with Eq. 8:
    |P| = 2 nh nr T / (nd Vm))."""
    r, hs = ratios, hydrostat
    return np.asarray(hs.Pmax * hs.Vm * r.nd / (2.0 * r.nh * r.nr), dtype=float)


def cvt_points(design: Design, losses: LossSet, w: ArrayLike, T: ArrayLike, alpha: ArrayLike,
               Nt: ArrayLike, ratios: Ratios | None = None,
               hydrostat: Hydrostat | None = None) -> DrivePoints:
    """The CVT car (module docstring) at wheel speeds ``w`` and demands ``T`` (one wheel), strokes
    ``alpha`` and gears ``Nt``, all broadcast against each other (e.g. w, T of shape (K, 1, 1),
    Nt (1, G, 1), alpha (1, 1, A)). ``ratios`` and ``hydrostat``: in place of ``design``'s (its
    ``as_built`` ratios and its hydrostat); their fields may be arrays that broadcast against the
    others, an axis of designs (e.g. nd of shape (D, 1, 1, 1)) for a screening."""
    r = design.ratios(RATIO_SET) if ratios is None else ratios
    hs = design.hydrostat if hydrostat is None else hydrostat
    w, T = np.asarray(w, float), np.asarray(T, float)
    T_line = np.maximum(T, -line_torque_limit(r, hs))        # braking: the brakes take the rest
    s = lossy_shafts_from_wheel(w, T_line, alpha, Nt, r, hs, losses.units, losses.meshes)
    line_ok = (np.abs(s.P) <= hs.Pmax) | (T_line <= 0.0)
    return DrivePoints(s.shafts.we, s.shafts.Te, s.P, line_ok,
                       np.broadcast_to(T_line, s.shafts.we.shape))


def _e(P_down: Array, eta: ArrayLike) -> Array:
    """e(P, eta) of :mod:`hcvt_mj.paper.losses`: 1/eta where P_down > 0, eta elsewhere."""
    return np.where(P_down > 0.0, 1.0 / np.asarray(eta), eta)


def stock_points(design: Design, losses: LossSet, w: ArrayLike, T: ArrayLike,
                 gear: ArrayLike) -> DrivePoints:
    """The stock truck (module docstring) at wheel speeds ``w``, demands ``T`` (one wheel) in the
    gears of index ``gear`` (0: 1st) of ``design.gear_ratios``; broadcast against each other."""
    m = losses.meshes
    g = np.asarray(gear, dtype=int)
    Nt = np.asarray(design.gear_ratios, float)[g]
    eta_gb = np.asarray(m.gearbox_efficiencies(tuple(design.gear_ratios)), float)[g]
    w, T = np.broadcast_arrays(np.asarray(w, float), np.asarray(T, float), Nt)[:2]
    c = m.drag
    w3 = design.nd * w
    T3 = 2.0 * T / design.nd * _e(2.0 * T * w, m.final_drive) + m.fd_drag * w3
    we = Nt * w3
    Te = T3 / Nt * _e(T3 * w3, eta_gb) + c * we
    return DrivePoints(we, Te, np.zeros_like(we), np.ones(we.shape, bool), np.broadcast_to(T, we.shape))


def config_losses(config: str, design: Design | None = None) -> LossSet:
    """The loss set of a cycle config (``paper``: ideal parts; ``realistic``: every loss), as the
    MuJoCo cycle car takes it (:func:`hcvt_mj.paper.loss_sets.loss_set`), the pump's and motor's
    with the charge pump of a retrofitted ``design`` (:func:`hcvt_mj.paper.loss_sets.charged`).
    Where ``design``'s road load is an EPA coast-down's (``RoadLoad.coastdown``), the final drive's
    spin drag is off (``MeshLosses.final_drive_drag`` 0): the coast-down, run in neutral with the
    final drive turning with the wheels, already measured it, and the MuJoCo car turns it off
    there too (``hcvt_mj.model.driveline.HELD_BY_COASTDOWN``); counting it again made the stock
    truck's HWFET bound (realistic) 0.5 % stricter than its forward drive."""
    chosen = loss_set(config, design=design)
    if design is None:
        return chosen
    return driven_losses(chosen, design)


def driven_losses(chosen: LossSet, design: Design) -> LossSet:
    """The loss set ``chosen`` as ``design``'s car drives with it (:func:`config_losses`): the
    retrofit's charge pump on the pump shaft, the final drive's spin drag off under a
    coast-down's road load."""
    meshes = chosen.meshes
    if design.vehicle.road_load.coastdown:
        meshes = replace(meshes, final_drive_drag=0.0)
    return LossSet(chosen.name, charged(chosen.units, design), meshes)
