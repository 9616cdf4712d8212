"""The closed form with losses: every shaft, and the CVT's efficiency, with lossy gears and hydrostat.

The paper's closed forms (Eqs. 26-33, :mod:`hcvt_mj.paper.closed_form`) are for ideal parts. Here each
gear mesh passes on eta of the power it receives, whichever way the power flows (the loss is taken
from the member the power flows to), the planet meshes lose in the carrier's frame (the basic,
Willis, efficiency eta0 = eta_sun-planet eta_ring-planet), and the pump and motor follow Wilson's
model with leakage (:mod:`hcvt_mj.paper.wilson`). Digest sign convention: ``T_x`` is the torque shaft
x passes on towards the wheels, ``T_x w_x`` the power it passes on.

From one wheel's speed w and torque T (steady state, massless parts), at stroke alpha and gear Nt:

    (L1) ws = nd w;  Ts = (2T / nd) e(2 T w, eta_fd)                   final drive (Eq. 25)
    (L2) Ts' = Ts + c_fd ws + Nsp c (ws - wa)                           the sun's spin drags
         Tr' = -nr Ts' e(-nr Ts' (wr - wa), eta0),  Ta' = na Ts' - (Tr' + nr Ts')   planetary (Eqs. 17, 20)
         Tr = Tr' + c wr + Nrp c (wr - wa),  Ta = Ta' + c wa - Nsp c (ws - wa) - Nrp c (wr - wa)
    (L3) T1 = nm Ta e(Ta wa, eta_s) + c w1,  Th = nh Tr e(Tr wr, eta_s)    arm and ring gears (Eqs. 21, 23)
    (L4) P from Th = Vm P - Cv mu Vm wh - Cf Vm |P| sgn wh - h_m wh |wh|;        motor (Eq. 8 + Wilson)
         T2 = Vp alpha P + Cv mu Vp w2 + Cf Vp |P| sgn w2 + h_p |alpha| w2 |w2| + c w2   pump (Eq. 8 + Wilson)
         (h = Ch rho V^(5/3) / 2, the hydrodynamic term: ``wilson.Losses.hydrodynamic``)
    (L5) Vm wh = Vp alpha w2 - Kleak P                                  the line's flow (Eqs. 9-11)
    (L6) T3 = n1 T1 e(T1 w1, eta_s) + n2 T2 e(T2 w2, eta_s)            compound gear (Eq. 6)
    (L7) Te = (T3 / Nt) e(T3 w3, eta_gb) + c we,  we = Nt w3            gearbox (Eq. 5)

with e(P, eta) = 1/eta where the power P passed on downstream is positive (it flows towards the
wheels, so upstream must supply more) and eta otherwise. (L2) is the planetary's torque balance
Ta' + Tr' = Ts' with the loss in the carrier's frame (na = 1 + nr; written so that it is Eq. 17 exactly
for the ideal planetary with any ratio set, the as-built one's na and nr differing by 1e-4); the speeds are Eqs. 7, 20, 21, 23 with
(L5): w3 = (nd w - nr nh Kleak P / Vm) / (P1 D), D = 1 - K Nh (:func:`hcvt_mj.paper.leakage.engine_speed`).

The spin (no-load) drag c (``MeshLosses.drag``, N m s/rad per mesh; 0: none) is the
``hcvt.driveline`` plugin's: a viscous torque -c w on each mesh's first member, the speed relative
to the carrier for the planet meshes (the reaction on the carrier). The first members are the
model's (:mod:`hcvt_mj.model.drivetrain`): the engine (gearbox), shaft 1 (r31/r1), the pump shaft
(r32/r2), the arm (rm/rA), the ring (rh/rR), the sun (final drive and the Nsp = 3 sun-planet
meshes) and the ring (the Nrp = 1 ring-planet mesh: one constraint closes the planets' loop on the
ring). Derivation: a massless shaft x with a drag passes on T_x - c w_x of the torque T_x it receives
(the digest's sign convention: T_x w_x is the power passed on, c w_x^2 is lost). So the shaft torques
of (L3), (L4), (L7) and the ring's and the arm's in (L2) are the torques their driving couplings
apply, the drags included. The primed torques are the planet meshes' own (their Willis loss
relates them); the sun's drags add to what it must receive from them (Ts' = Ts + drags). The
relative drags' reactions drive the arm (-Nsp c (ws - wa) - Nrp c (wr - wa) on what the arm needs).
The spin loss is c (we^2 + w1^2 + w2^2 + wa^2 + wr^2 + Nsp (ws - wa)^2 + Nrp (wr - wa)^2) + c_fd ws^2,
c_fd the final drive's own (``MeshLosses.fd_drag``: c, or 0 where a coast-down's road load holds it).

P depends on the speeds only through Wilson's small terms and the directions, so (L1)-(L7) are
iterated to a fixed point (a handful of iterations to round-off). The ``hcvt.driveline`` plugin fades
each mesh's load-dependent loss in over the first 1 rad/s of its output's speed (a loaded mesh at
rest loses nothing); this closed form is for running gears, where that factor, tanh(|w| / 1 rad/s),
is 1 to 1e-8 above 10 rad/s. The CVT's overall efficiency is
2 T w / (Te we) (driving) and the losses add up to Te we - 2 T w.

Sources of the efficiencies: :data:`REALISTIC_MESH_LOSSES`; of Wilson's coefficients:
:data:`hcvt_mj.paper.wilson.REALISTIC_LOSSES`. Pure numpy, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hcvt_mj.paper.closed_form import Shafts, _finite, _positive_nt, speed_ratio_factor
from hcvt_mj.paper.leakage import engine_speed
from hcvt_mj.paper.params import Hydrostat, Ratios
from hcvt_mj.paper.wilson import Losses, dissipation, leakage_coefficient, motor_pressure, pump_torque

Array = NDArray[np.float64]


# The least efficiency a mesh may have, the hcvt.driveline plugin's own limit (kEfficiencyMin in
# plugin/driveline.c, refused there in the compile error): a spur or helical mesh passes 97-99.5 % of
# its power, a loaded planetary with its bearings above 90 %; 0.5 is a worm gear's.
MESH_EFFICIENCY_MIN = 0.5


@dataclass(frozen=True)
class MeshLosses:
    """Efficiency of each kind of gear mesh, dimensionless in (0, 1] (1: the paper's ideal gears).

    ``gearbox``: the stock 5-speed between engine and shaft 3 in its indirect gears (the power
    through two meshes, input to countershaft to output); ``gearbox_direct``: the same gearbox in
    a direct gear (Nt = 1: input and output shaft locked together, no mesh in the power path:
    bearings, churning and seals only). The stock drive line takes each gear's
    (:func:`gearbox_efficiencies`, followed inside ``mj_step`` by ``hcvt.driveline``); the CVT
    car's gearbox and the closed form (L7) take ``gearbox`` in every gear;
    ``spur``: each external spur mesh of the CVT (r31/r1, r32/r2, rm/rA, rh/rR);
    ``sun_planet``, ``ring_planet``: each planet mesh's basic efficiency, in the arm's frame
    (their product is the planetary's basic, Willis, efficiency eta0);
    ``final_drive``: the ring and pinion (nd);
    ``drag``: each mesh's no-load (spin) drag, N m s/rad >= 0, a viscous torque on its first member
    (the ``hcvt.driveline`` plugin's ``drag``; module docstring); 0: none;
    ``final_drive_drag``: the final drive's own, where it differs (None: ``drag``): 0 where the
    road load is a coast-down's, which already holds it (the MuJoCo model turns it off there,
    ``hcvt_mj.model.driveline.HELD_BY_COASTDOWN``; :func:`hcvt_mj.quasistatic.driveline.config_losses`).
    """

    gearbox: float = 1.0
    gearbox_direct: float = 1.0
    spur: float = 1.0
    sun_planet: float = 1.0
    ring_planet: float = 1.0
    final_drive: float = 1.0
    drag: float = 0.0
    final_drive_drag: float | None = None

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            number = not isinstance(value, bool) and isinstance(value, (int, float))
            if name == "final_drive_drag" and value is None:
                continue
            if name in ("drag", "final_drive_drag"):
                if not (number and 0.0 <= value < float("inf")):
                    raise ValueError(f"mesh drag must be a finite number >= 0 N m s/rad, got {value!r}")
            elif not (number and MESH_EFFICIENCY_MIN <= value <= 1.0):
                raise ValueError(f"mesh efficiency {name} must be in [{MESH_EFFICIENCY_MIN}, 1], "
                                 f"got {value!r}")

    @property
    def fd_drag(self) -> float:
        """N m s/rad: the final drive's spin drag (``final_drive_drag``, else ``drag``)."""
        return self.drag if self.final_drive_drag is None else self.final_drive_drag

    def gearbox_efficiencies(self, ratios: tuple[float, ...]) -> tuple[float, ...]:
        """The gearbox's efficiency in each gear of ``ratios`` (Nt): ``gearbox_direct`` in a
        direct gear (Nt = 1 exactly, as the vehicle file gives it), ``gearbox`` in the others."""
        return tuple(self.gearbox_direct if Nt == 1.0 else self.gearbox for Nt in ratios)

    @property
    def willis(self) -> float:
        """eta0 = sun_planet * ring_planet: the planetary's basic efficiency (carrier held)."""
        return self.sun_planet * self.ring_planet


#: N m s/rad, the no-load (spin) drag of one gear mesh as a viscous torque on its first member
#: (``MeshLosses.drag``, ``hcvt.driveline``'s ``drag`` key): AN ESTIMATE, not a source. 1e-3 is
#: 0.26 N m and 68 W at the engine's 2485 rpm; the gearbox, the four spur meshes, the planetary
#: and the final drive spin away 100-300 W at the ramp's speeds (0.2-0.3 kW in 4th gear at
#: 72 km/h). No-load losses are load-independent losses of the gears, bearings and seals, which
#: grow with the oil's viscosity and the parts' immersion depth (Hoehn, Michaelis & Hinterstoisser,
#: "Optimization of gearbox efficiency", Goriva i maziva 48 (4), 441-480, 2009). No churning
#: correlation (e.g. Changenet & Velex, ASME J. Mech. Des. 129, 2007; not checked against the
#: text) can be applied without this machine's oil level and housing. The estimate is on the low
#: side of what the checked reference values imply: a car's manual transmission with splash
#: lubrication 92-97 % overall against 99.0-99.8 % per spur gear stage (Joachim, Boerner & Kurz,
#: Gear Technology, Sept. 2012, Fig. 2). How much the results depend on it: ``python -m
#: validation.losses --drag`` (0, 1 and 2 times it; docs/losses.md).
SPIN_DRAG_ESTIMATE = 1e-3

#: Mesh efficiencies of the realistic configuration (the load-dependent part), TYPICAL VALUES, and
#: each mesh's spin drag (:data:`SPIN_DRAG_ESTIMATE`).
#:
#: * spur 0.985, gearbox 0.98, final drive 0.97: Naunheimer, Bertsche, Ryborz, Novak, *Automotive
#:   Transmissions* (2nd ed., Springer 2011), not checked against the text: 0.98-0.99 for a ground
#:   spur or helical pair, 0.97-0.98 for a manual gearbox in its indirect gears, 0.96-0.97 for a
#:   hypoid ring and pinion. The one source checked, Joachim, Boerner & Kurz, "How to minimize power
#:   losses in transmissions, axles and steering systems" (Gear Technology, Sept. 2012, Fig. 2,
#:   reference values), gives 99.0-99.8 % for a spur gear stage (0.985 is below it: it stands for
#:   the mesh with its bearings) and 90-93 % for a hypoid gear set (as its table reads in the copy
#:   searched; 0.97 is above it). A one-point change of every mesh moves the CVT's efficiency by
#:   about five points (docs/losses.md).
#: * gearbox in its direct gear 0.99: AN ESTIMATE, no source at hand. The direct gear passes no
#:   mesh, so it keeps the indirect gears' bearing, churning and seal share and loses neither
#:   mesh (two spur meshes at 0.99-0.995 each make up most of the 0.98); half the indirect gears'
#:   loss. The stock truck's fuel with 0.99 against 0.98 in 4th: docs/cycles.md.
#: * sun-planet 0.985 (external), ring-planet 0.99 (internal), eta0 = 0.975: the basic (Willis)
#:   efficiency with the carrier held, after Mueller, *Epicyclic Drive Trains: Analysis, Synthesis
#:   and Applications* (Wayne State Univ. Press, 1982) and Pennestri & Freudenstein, "The mechanical
#:   efficiency of epicyclic gear trains", ASME J. Mech. Des. 115 (1993); both not checked against
#:   the text (values and the internal mesh's lower sliding loss).
REALISTIC_MESH_LOSSES = MeshLosses(gearbox=0.98, gearbox_direct=0.99, spur=0.985, sun_planet=0.985,
                                   ring_planet=0.99, final_drive=0.97, drag=SPIN_DRAG_ESTIMATE)

#: the planet meshes of the model, whose drags the closed form counts: a sun-planet mesh per planet
#: and one ring-planet mesh (one constraint closes the planets' loop on the ring; the model's
#: ``hcvt_mj.model.driveline.SUN_MESHES`` and ``RING_MESHES``, tested equal)
SUN_PLANET_MESHES = 3
RING_PLANET_MESHES = 1


@dataclass(frozen=True)
class LossyState:
    """The steady state with losses: every shaft (digest convention, SI), the line pressure ``P``
    (Pa), the powers lost (W) in the gearbox, the four spur meshes, the planetary, the final drive
    (their load-dependent losses), the hydrostat (``hydrostat``: leakage plus Wilson's torques) and
    the meshes' spin drags (``spin``), and the efficiency."""

    shafts: Shafts
    P: Array
    gearbox: Array
    spur: Array
    planetary: Array
    final_drive: Array
    hydrostat: Array
    spin: Array      # the meshes' no-load drags (MeshLosses.drag)

    @property
    def efficiency(self) -> Array:
        """2 T w / (Te we): wheel power over engine power (driving, both > 0)."""
        s = self.shafts
        return 2.0 * s.T * s.w / (s.Te * s.we)

    @property
    def lost(self) -> Array:
        """Sum of the losses, W (= Te we - 2 T w)."""
        return self.gearbox + self.spur + self.planetary + self.final_drive + self.hydrostat + self.spin


def _e(P_down: Array, eta: float) -> Array:
    """e(P, eta) of the module docstring: 1/eta where P_down > 0, eta elsewhere."""
    return np.where(P_down > 0.0, 1.0 / eta, eta)


def lossy_shafts_from_wheel(w: ArrayLike, T: ArrayLike, alpha: ArrayLike, Nt: ArrayLike, ratios: Ratios,
                            hydrostat: Hydrostat, losses: Losses = Losses(),
                            meshes: MeshLosses = MeshLosses(), iterations: int = 8) -> LossyState:
    """(L1)-(L7) of the module docstring from one wheel's speed ``w`` (rad/s) and torque ``T`` (N m),
    stroke ``alpha`` in [-1, 1] and gear ``Nt``; broadcasts. With ideal ``losses`` and ``meshes`` it
    is Eqs. 26-33 (:func:`hcvt_mj.paper.closed_form.shafts_from_wheel`)."""
    w_, T_, a_, Nt_ = np.broadcast_arrays(_finite("w", w), _finite("T", T), _finite("alpha", alpha),
                                          _positive_nt(Nt))
    r, hs = ratios, hydrostat
    D = speed_ratio_factor(a_, r, hs)
    Kleak = leakage_coefficient(hs.Vp, hs.Vm, losses)
    eta_s, eta0, c = meshes.spur, meshes.willis, meshes.drag
    c_fd = meshes.fd_drag                     # the final drive's (on the sun), c unless a coast-down holds it
    Nsp, Nrp = SUN_PLANET_MESHES, RING_PLANET_MESHES
    ws = r.nd * w_
    Ts = 2.0 * T_ / r.nd * _e(2.0 * T_ * w_, meshes.final_drive)                    # (L1)
    P = np.zeros_like(w_)
    for _ in range(iterations):
        w3 = engine_speed(w_, a_, P, 1.0, Kleak, r, hs)                              # (L5), Eq. 26
        w1, w2 = r.n1 * w3, r.n2 * w3                                                 # Eq. 7
        wa = r.nm * w1                                                                # Eq. 21
        wr = (r.na * wa - ws) / r.nr                                                  # Eq. 20
        wh = wr / r.nh                                                                # Eq. 23
        Ts_ = Ts + c_fd * ws + Nsp * c * (ws - wa)                                    # (L2)
        Tr_ = -r.nr * Ts_ * _e(-r.nr * Ts_ * (wr - wa), eta0)
        Tr = Tr_ + c * wr + Nrp * c * (wr - wa)
        Th = r.nh * Tr * _e(Tr * wr, eta_s)                                           # (L3)
        P = np.asarray(motor_pressure(Th, wh, hs.Vm, losses), dtype=float)            # (L4)
    Ta_ = r.na * Ts_ - (Tr_ + r.nr * Ts_)                                             # (L2)
    Ta = Ta_ + c * wa - Nsp * c * (ws - wa) - Nrp * c * (wr - wa)
    T1 = r.nm * Ta * _e(Ta * wa, eta_s) + c * w1                                      # (L3)
    T2 = -pump_torque(P, a_, w2, hs.Vp, losses) + c * w2                              # (L4)
    T3 = r.n1 * T1 * _e(T1 * w1, eta_s) + r.n2 * T2 * _e(T2 * w2, eta_s)              # (L6)
    Te = T3 / Nt_ * _e(T3 * w3, meshes.gearbox) + c * Nt_ * w3                        # (L7)
    we = Nt_ * w3
    shafts = Shafts(w=w_.copy(), T=T_.copy(), we=we, Te=Te, w3=w3, T3=T3, w1=w1, T1=T1, w2=w2,
                    T2=T2, wh=wh, Th=Th, wr=wr, Tr=Tr, wa=wa, Ta=Ta, ws=ws, Ts=Ts, kind=r.kind)
    return LossyState(
        shafts=shafts, P=P,
        gearbox=(Te - c * we) * we - T3 * w3,
        spur=(T3 * w3 - T1 * w1 - T2 * w2) + ((T1 - c * w1) * w1 - Ta * wa) + (Th * wh - Tr * wr),
        planetary=Ta_ * wa + Tr_ * wr - Ts_ * ws,
        final_drive=Ts * ws - 2.0 * T_ * w_,
        hydrostat=np.asarray(dissipation(P, a_, w2, wh, hs.Vp, hs.Vm, losses), dtype=float),
        spin=c * (we**2 + w1**2 + w2**2 + wa**2 + wr**2 + Nsp * (ws - wa)**2
                  + Nrp * (wr - wa)**2) + c_fd * ws**2,
    )


def efficiency_map(alpha: ArrayLike, T: ArrayLike, w: float, Nt: float, ratios: Ratios,
                   hydrostat: Hydrostat, losses: Losses, meshes: MeshLosses) -> Array:
    """The CVT's efficiency 2 T w / (Te we) over the grid ``alpha`` x ``T`` (one wheel's torque, N m)
    at wheel speed ``w`` (rad/s) in gear ``Nt``: shape (len(alpha), len(T))."""
    a, t = np.meshgrid(np.asarray(alpha, float), np.asarray(T, float), indexing="ij")
    return lossy_shafts_from_wheel(w, t, a, Nt, ratios, hydrostat, losses, meshes).efficiency

