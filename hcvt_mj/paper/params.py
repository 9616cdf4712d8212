"""The paper's data, typed, immutable and in SI units.

Every number of the 1997 Ford Ranger and its CVT (Manring, Al-Ghrairi and Vermillion 2013,
Appendix) lives once, in ``hcvt_mj/vehicles/ranger_1997.toml``; :func:`ranger` loads it, and
:func:`load_design` loads any other vehicle written in the same format. The TOML carries units in
its field names (mm, cm^3/rev, rpm, MPa); everything here is SI: m, kg, s, rad, N m, Pa, m^3/rad.

Three sets of speed ratios are available (:meth:`Design.ratios`):

* ``"as_built"``: derived from the pitch radii (Eqs. 6, 7, 17, 21, 23), P1 = 0.997, K = 0.249;
* ``"paper_table"``: the paper's rounded table (na 3.00, nh 0.20, nm 0.50, nr 2.00, n1 0.67, n2 0.62);
* ``"idealised"``: the design intent of Eqs. 34-35, P1 = 1 and K = n2 nh nr / P1 = 1/4 exactly.

Every result that depends on the ratios carries the name of the set it used (``Ratios.kind``).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

from hcvt_mj.paper.files import read_text

RatioKind = Literal["as_built", "paper_table", "idealised"]
RATIO_KINDS: tuple[RatioKind, ...] = ("as_built", "paper_table", "idealised")

RPM = 2.0 * math.pi / 60.0          # rad/s per rpm
MM = 1e-3                           # m per mm
CM3_PER_REV = 1e-6 / (2.0 * math.pi)  # m^3/rad per cm^3/rev
MPA = 1e6                           # Pa per MPa

MAX_FILE_BYTES = 1 << 20            # a vehicle file is a few kB; anything past 1 MiB is not one
RANGER_TOML = Path(__file__).resolve().parents[1] / "vehicles" / "ranger_1997.toml"


class DesignFileError(ValueError):
    """A vehicle file is missing a field, has an unknown one, or holds a bad value."""


@dataclass(frozen=True)
class RoadLoad:
    """The road load F(v) = F0 + F1 v + F2 v^2 of forward motion (N, v in m/s), SI.

    Either Eq. 1's (F0 = Cr m g, F1 = 0, F2 = rho Cd A / 2; ``coastdown`` False) or an EPA
    coast-down's target coefficients A, B, C (40 CFR 1066.805(c); ``coastdown`` True), which come
    from a coast in neutral and so already hold the tyres' rolling, the bearings' and brakes' drag
    and the spin loss of what turns with the wheels (docs/cycles.md, "Road load and test weight").
    """

    F0: float        # N, the constant term (A; Cr m g)
    F1: float        # N s/m, the linear term (B; 0 in Eq. 1)
    F2: float        # N s^2/m^2, the quadratic term (C; rho Cd A / 2)
    coastdown: bool  # True: an EPA coast-down's coefficients; False: Eq. 1's Cd A and Cr


@dataclass(frozen=True)
class Vehicle:
    """Vehicle data of Eq. 1 (SI).

    ``mass`` is the mass the car is simulated with (Eq. 1's m): the paper's 1347 kg, or, for a
    vehicle with a coast-down road load ([road_load]), its EPA test weight (ETW, :func:`etw_lb`),
    with ``curb_mass`` the curb mass it is derived from. With a coast-down road load the fields of
    Eq. 1's form (Cd, A, Cr) are None: ``road_load`` is the one road load either way.
    """

    mass: float                       # m, kg: the simulated (test) mass
    tire_radius: float                # R, m
    frontal_area: float | None        # A, m^2 (None: a coast-down road load)
    drag_coefficient: float | None    # Cd, - (None: a coast-down road load)
    rolling_resistance: float | None  # Cr, - (None: a coast-down road load)
    air_density: float | None         # rho, kg/m^3 (None: a coast-down road load)
    gravity: float                    # g, m/s^2
    curb_mass: float | None = None    # kg, the curb mass (None: mass is the paper's own)
    coastdown: RoadLoad | None = None  # the EPA coast-down's road load, if the file gives one

    @property
    def road_load(self) -> RoadLoad:
        """F0, F1, F2 of the road load (SI): the coast-down's, or Eq. 1's from Cd A and Cr m g."""
        if self.coastdown is not None:
            return self.coastdown
        return RoadLoad(F0=self.rolling_resistance * self.mass * self.gravity, F1=0.0,
                        F2=0.5 * self.air_density * self.drag_coefficient * self.frontal_area,
                        coastdown=False)


@dataclass(frozen=True)
class Retrofit:
    """The CVT as built into the truck (optional [retrofit], SI; sources in the TOML comments).

    ``added_mass``: the mass the retrofit adds to the stock truck (pump, motor, gears, housing,
    oil, less the stock gearbox it replaces); ``charge_pump_displacement`` and
    ``charge_pressure``: the closed circuit's charge pump, driven with the main pump, whose torque
    Vc pc / (2 pi eta_c) (per rev; here Vc in m^3/rad: Vc pc / eta_c) loads the pump shaft.
    """

    added_mass: float                 # kg
    charge_pump_displacement: float   # m^3/rad
    charge_pressure: float            # Pa, above the reservoir
    charge_pump_efficiency: float     # -, overall, in (0, 1]

    @property
    def charge_pump_torque(self) -> float:
        """The charge pump's torque on the pump shaft, N m: Vc pc / eta_c (Vc in m^3/rad)."""
        return self.charge_pump_displacement * self.charge_pressure / self.charge_pump_efficiency


@dataclass(frozen=True)
class PitchRadii:
    """Pitch radii of every gear (m); names as in the paper's Figs. 3, 4 and 6."""

    rA: float   # gear on the planetary arm, meshing rm
    ra: float   # arm radius (planet centres)
    rh: float   # hydraulic-motor gear, meshing rR
    rm: float   # gear on mechanical shaft 1, meshing rA
    rp: float   # planet
    rR: float   # ring, outside teeth
    rr: float   # ring, inside teeth
    rs: float   # sun
    r1: float   # gear on shaft 1, meshing r31
    r2: float   # gear on pump shaft 2, meshing r32
    r31: float  # compound gear on shaft 3, mechanical side
    r32: float  # compound gear on shaft 3, hydraulic side


@dataclass(frozen=True)
class CentreDistances:
    """Centre distances of the two parallel paths (m), Eq. 37."""

    Cm: float  # mechanical path: shaft 3 to shaft 1, shaft 1 to the planetary axis
    Ch: float  # hydraulic path: shaft 3 to pump shaft 2, motor shaft to the planetary axis


@dataclass(frozen=True)
class Hydrostat:
    """Pump and motor of the hydraulic path (Eqs. 8-11)."""

    Vp: float    # pump displacement at full stroke (alpha = 1), m^3/rad
    Vm: float    # motor displacement, m^3/rad
    Pmax: float  # maximum (relief) pressure, Pa


@dataclass(frozen=True)
class Ratios:
    """Speed ratios of the drivetrain (Eqs. 6, 7, 17, 21, 23, 25), dimensionless.

    ``kind`` names the set: "as_built", "paper_table" or "idealised".
    """

    kind: str
    n1: float  # r31/r1, shaft 3 to mechanical shaft 1 (Eq. 7)
    n2: float  # r32/r2, shaft 3 to pump shaft 2 (Eq. 7)
    nm: float  # rm/rA, shaft 1 to the planetary arm (Eq. 21)
    nh: float  # rh/rR, motor to the planetary ring (Eq. 23)
    na: float  # 2 ra/rs, arm ratio of the planetary (Eq. 17)
    nr: float  # rr/rs, ring ratio of the planetary (Eq. 17)
    nd: float  # differential (Eq. 25)

    # cached (the controllers read them at every update); the fields are frozen
    @cached_property
    def P1(self) -> float:
        """P1 = n1 nm na: the mechanical-path ratio from shaft 3 to the sun (Eq. 26)."""
        return self.n1 * self.nm * self.na

    @cached_property
    def K(self) -> float:
        """K = n2 nh nr / P1: the weight of the hydraulic path in D = 1 - K Nh (Eq. 26)."""
        return self.n2 * self.nh * self.nr / self.P1


@dataclass(frozen=True)
class Nominal:
    """Nominal values of the nondimensional study (Eqs. 38-40), SI.

    To is the steady torque of one tyre at the nominal wheel speed wo (Eq. 1 with dw/dt = 0);
    Teo = 2 To / nd and weo = nd wo are the engine values at Nt = 1, P1 D = 1 (Eq. 41).
    A_hat = m R^2 wo / (2 To tau) and B_hat = rho Cd A R^3 wo^2 / (4 To) (Eq. 40).
    """

    wo: float     # rad/s
    tau: float    # s
    To: float     # N m, one wheel
    Teo: float    # N m
    weo: float    # rad/s
    A_hat: float  # -
    B_hat: float  # -
    L_hat: float = 0.0  # -, a coast-down's linear term B R^2 wo / (2 To); 0 for Eq. 1's road load


@dataclass(frozen=True)
class Chassis:
    """Body geometry and mass split of the vehicle, for its MuJoCo model (optional [chassis], SI).

    Not in the paper: the sources are in the TOML file's comments. The body's inertia is that of a
    uniform box of body_length x body_width x body_height (an estimate).
    """

    wheelbase: float              # m, front to rear axle
    track: float                  # m, between the tyre centre planes (front = rear)
    cg_height: float              # m, centre of mass of the whole car above the road
    front_weight_fraction: float  # -, static load on the front axle / weight, in (0, 1)
    tyre_width: float             # m
    wheel_mass: float             # kg, one wheel with its tyre
    wheel_inertia: float          # kg m^2, one wheel with its tyre, about its axle
    body_length: float            # m
    body_width: float             # m
    body_height: float            # m


@dataclass(frozen=True)
class EngineSpec:
    """The engine and its fuel map (optional [engine], SI; sources in the TOML file's comments).

    Fuel model of :mod:`hcvt_mj.paper.fuel`: the BSFC map ``bsfc_map`` (a file of
    ``hcvt_mj/data/engine/``) scaled to this engine's peak torque and rated-power speed.
    """

    name: str
    displacement: float        # m^3
    max_power: float           # W, rated
    max_power_speed: float     # rad/s
    max_torque: float          # N m, rated peak
    max_torque_speed: float    # rad/s
    motoring_mep: float        # Pa, total motoring mean effective pressure (closed throttle)
    idle_speed: float          # rad/s, the idle controller's target
    fuel_cut_speed: float      # rad/s, overrun fuel cut above this speed
    bsfc_map: str              # stem of the map's CSV under hcvt_mj/data/engine/
    fuel_density: float        # kg/m^3
    fuel_lhv: float            # J/kg, lower heating value
    inertia: float             # kg m^2, the rotating engine (flywheel, crank, clutch) about its axis
    # optional: the cold start's extra fuel in FTP-75's bag 1, a fraction (hcvt_mj.paper.ftp)
    cold_bag1_fuel_increase: float | None = None
    # optional: the light-load rule's indicated-efficiency bound, a fraction (None: the fuel
    # model's estimate, hcvt_mj.paper.fuel.INDICATED_EFFICIENCY_MAX); a study sets it
    indicated_efficiency_max: float | None = None


@dataclass(frozen=True)
class Design:
    """A vehicle with its hydraulic CVT: everything the closed forms and the MJCF need (SI)."""

    name: str
    vehicle: Vehicle
    gear_ratios: tuple[float, ...]   # Nt of each gearbox gear, 1st first
    nd: float                        # differential ratio
    radii: PitchRadii
    centres: CentreDistances
    hydrostat: Hydrostat
    wo: float                        # nominal wheel speed, rad/s
    tau: float                       # characteristic time, s
    paper_table: Ratios | None = None
    chassis: Chassis | None = None   # optional [chassis]: only the MuJoCo vehicle model needs it
    engine: EngineSpec | None = None  # optional [engine]: the drive cycles' fuel model needs it
    upshift_speeds: tuple[float, ...] | None = None  # m/s, the stock truck's 1-2, 2-3, ... upshifts
    retrofit: Retrofit | None = None  # optional [retrofit]: the CVT's added mass and charge pump
    retrofitted: bool = False         # the retrofit's mass is on the car (:meth:`as_retrofitted`)
    model_year: int | None = None    # optional: which label rule applies (hcvt_mj.paper.ftp)
    # optional: the realistic config's loss set (a hcvt_mj.paper.loss_sets.LossSet) in place of
    # the package's own, for a study of the losses (hcvt_mj.paper.loss_sets.loss_set); None: its own
    losses: Any = None

    def ratios(self, kind: RatioKind = "as_built") -> Ratios:
        """The speed ratios of set ``kind`` (see the module docstring)."""
        if kind == "as_built":
            r = self.radii
            return Ratios("as_built", n1=r.r31 / r.r1, n2=r.r32 / r.r2, nm=r.rm / r.rA,
                          nh=r.rh / r.rR, na=2.0 * r.ra / r.rs, nr=r.rr / r.rs, nd=self.nd)
        if kind == "paper_table":
            if self.paper_table is None:
                raise ValueError(f"{self.name}: the vehicle file has no [paper_ratio_table]")
            return self.paper_table
        if kind == "idealised":
            return idealised_ratios(self.ratios("paper_table") if self.paper_table
                                    else self.ratios("as_built"))
        raise ValueError(f"unknown ratio set {kind!r}; expected one of {RATIO_KINDS}")

    @property
    def nominal(self) -> Nominal:
        """The nominal values of Eqs. 38-40, computed from the vehicle data.

        To = R F(R wo) / 2 and B_hat = F2 R^3 wo^2 / (2 To) (= rho Cd A R^3 wo^2 / (4 To) for
        Eq. 1's road load); a coast-down's linear term B v adds L_hat = F1 R^2 wo / (2 To) to Eq.
        39 (:mod:`hcvt_mj.paper.vehicle_dynamics`), 0 for Eq. 1's."""
        v = self.vehicle
        rl = v.road_load
        u = v.tire_radius * self.wo
        To = 0.5 * (rl.F0 + rl.F1 * u + rl.F2 * u**2) * v.tire_radius
        return Nominal(
            wo=self.wo, tau=self.tau, To=To, Teo=2.0 * To / self.nd, weo=self.nd * self.wo,
            A_hat=v.mass * v.tire_radius**2 * self.wo / (2.0 * To * self.tau),
            B_hat=rl.F2 * v.tire_radius**3 * self.wo**2 / (2.0 * To),
            L_hat=rl.F1 * v.tire_radius**2 * self.wo / (2.0 * To),
        )

    def as_retrofitted(self) -> "Design":
        """This design with the retrofit's added mass on the car (the [retrofit] section; the
        design itself without one): the realistic CVT truck's mass. The mass is added to the
        test weight as it is, not re-rounded to an ETW class, so that its effect is continuous."""
        if self.retrofit is None or self.retrofitted:
            return self
        return dataclasses.replace(self, retrofitted=True, vehicle=dataclasses.replace(
            self.vehicle, mass=self.vehicle.mass + self.retrofit.added_mass))


def idealised_ratios(base: Ratios) -> Ratios:
    """The design intent of Eqs. 34-35: P1 = 1 and n2 nh nr = 1/4 exactly.

    The planetary (na = 1 + nr), nm and nh are kept from ``base`` with na rounded to a whole
    number and na = 1 + nr; n1 and n2 are then solved from P1 = 1 and K = 1/4.
    """
    na = float(round(base.na))
    nr = na - 1.0
    nm, nh = round(base.nm, 2), round(base.nh, 2)
    if nr <= 0.0 or nm <= 0.0 or nh <= 0.0:
        raise ValueError(f"no idealised ratio set for na = {base.na:.4g}, nm = {base.nm:.4g}, "
                         f"nh = {base.nh:.4g}: rounded, na - 1, nm and nh must stay positive")
    n1 = 1.0 / (nm * na)
    n2 = 0.25 / (nh * nr)
    return Ratios("idealised", n1=n1, n2=n2, nm=nm, nh=nh, na=na, nr=nr, nd=base.nd)


# --- loading -------------------------------------------------------------------------------

# TOML section -> {field in the file: (field of the dataclass, factor to SI)}
_SCHEMA: dict[str, dict[str, tuple[str, float]]] = {
    "differential": {"nd": ("nd", 1.0)},
    "pitch_radii_mm": {f.name: (f.name, MM) for f in dataclasses.fields(PitchRadii)},
    "centre_distances_mm": {"Cm": ("Cm", MM), "Ch": ("Ch", MM)},
    "hydrostat": {"Vp_cm3_per_rev": ("Vp", CM3_PER_REV), "Vm_cm3_per_rev": ("Vm", CM3_PER_REV),
                  "Pmax_MPa": ("Pmax", MPA)},
    "nominal": {"wo_rpm": ("wo", RPM), "tau_s": ("tau", 1.0)},
}
_TABLE_FIELDS = ("na", "nh", "nm", "nr", "n1", "n2")
_CHASSIS_FIELDS: dict[str, str] = {  # [chassis] field in the file -> field of Chassis (all SI)
    "wheelbase_m": "wheelbase", "track_m": "track", "cg_height_m": "cg_height",
    "front_weight_fraction": "front_weight_fraction", "tyre_width_m": "tyre_width",
    "wheel_mass_kg": "wheel_mass", "wheel_inertia_kg_m2": "wheel_inertia",
    "body_length_m": "body_length", "body_width_m": "body_width", "body_height_m": "body_height",
}
# [engine] numbers: field in the file -> (field of EngineSpec, factor to SI)
HP = 745.69987158227022             # W per mechanical horsepower (550 ft lbf/s)
LBF_FT = 1.3558179483314004         # N m per lbf ft (0.3048 m x 4.4482216152605 N)
_ENGINE_FIELDS: dict[str, tuple[str, float]] = {
    "displacement_l": ("displacement", 1e-3), "max_power_hp": ("max_power", HP),
    "max_power_rpm": ("max_power_speed", RPM), "max_torque_lbf_ft": ("max_torque", LBF_FT),
    "max_torque_rpm": ("max_torque_speed", RPM), "motoring_mep_bar": ("motoring_mep", 1e5),
    "idle_rpm": ("idle_speed", RPM), "fuel_cut_rpm": ("fuel_cut_speed", RPM),
    "fuel_density_kg_l": ("fuel_density", 1e3), "fuel_lhv_mj_kg": ("fuel_lhv", 1e6),
    "inertia_kg_m2": ("inertia", 1.0),
}
ENGINE_MAP_DIR = Path(__file__).resolve().parents[1] / "data" / "engine"
_TOP_LEVEL = {"name", "based_on", "model_year", "gearbox", "paper_ratio_table", "chassis", "engine",
              "road_load", "retrofit", "vehicle", *_SCHEMA}

# [vehicle]: always these (file field -> Vehicle field, all SI already) ...
_VEHICLE_FIELDS = {"mass_kg": "mass", "tire_radius_m": "tire_radius", "gravity_m_s2": "gravity"}
# ... and Eq. 1's road load, unless the file gives a coast-down's in [road_load]
_EQ1_FIELDS = {"frontal_area_m2": "frontal_area", "drag_coefficient": "drag_coefficient",
               "rolling_resistance": "rolling_resistance", "air_density_kg_m3": "air_density"}

LB = 0.45359237                     # kg per lb (avoirdupois pound, exact)
LBF = 4.4482216152605               # N per lbf (exact: 1 lb x 9.80665 m/s^2)
MPH = 0.44704                       # m/s per mph (exact)
# [road_load]: the coast-down's A, B, C in one of two unit sets -> factor to N, N s/m, N s^2/m^2
_ROAD_LOAD_UNITS: dict[str, tuple[tuple[str, float], ...]] = {
    "lbf": (("A_lbf", LBF), ("B_lbf_per_mph", LBF / MPH), ("C_lbf_per_mph2", LBF / MPH**2)),
    "SI": (("A_N", 1.0), ("B_N_s_per_m", 1.0), ("C_N_s2_per_m2", 1.0)),
}
_ROAD_LOAD_OTHER = ("test_weight_lb",)

#: 40 CFR 86.1803-01: loaded vehicle weight = curb weight + 300 lb, the test weight basis of light
#: duty vehicles and trucks (40 CFR 1066.805(b)).
LOADED_VEHICLE_ALLOWANCE_LB = 300.0
#: 40 CFR 1066.805, Table 1 (the same as 86.129-94's): (largest loaded vehicle weight of the class,
#: lb, inclusive; its equivalent test weight, lb). 125 lb classes to 3875 lb, 250 lb to 5250, 500 lb
#: from 5500 to 14000 lb.
ETW_TABLE_LB: tuple[tuple[int, int], ...] = (
    (1062, 1000), (1187, 1125), (1312, 1250), (1437, 1375), (1562, 1500), (1687, 1625),
    (1812, 1750), (1937, 1875), (2062, 2000), (2187, 2125), (2312, 2250), (2437, 2375),
    (2562, 2500), (2687, 2625), (2812, 2750), (2937, 2875), (3062, 3000), (3187, 3125),
    (3312, 3250), (3437, 3375), (3562, 3500), (3687, 3625), (3812, 3750), (3937, 3875),
    (4125, 4000), (4375, 4250), (4625, 4500), (4875, 4750), (5125, 5000), (5375, 5250),
    (5750, 5500), (6250, 6000), (6750, 6500), (7250, 7000), (7750, 7500), (8250, 8000),
    (8750, 8500), (9250, 9000), (9750, 9500), (10250, 10000), (10750, 10500), (11250, 11000),
    (11750, 11500), (12250, 12000), (12750, 12500), (13250, 13000), (13750, 13500), (14000, 14000),
)


def etw_lb(curb_lb: float) -> int:
    """The equivalent test weight (lb) of a vehicle of curb weight ``curb_lb`` (lb): its loaded
    vehicle weight, curb + 300 lb (40 CFR 86.1803-01) rounded to the pound, looked up in the
    classes of 40 CFR 1066.805 Table 1. ValueError beyond the table (14000 lb)."""
    if not (math.isfinite(curb_lb) and curb_lb > 0):
        raise ValueError(f"the curb weight must be a positive number of lb, got {curb_lb!r}")
    lvw = math.floor(curb_lb + LOADED_VEHICLE_ALLOWANCE_LB + 0.5)   # to the pound, half up
    for upper, etw in ETW_TABLE_LB:
        if lvw <= upper:
            return etw
    raise ValueError(f"a loaded vehicle weight of {lvw} lb is beyond 40 CFR 1066.805's table "
                     f"(up to {ETW_TABLE_LB[-1][0]} lb)")


# [retrofit]: field in the file -> (field of Retrofit, factor to SI); each >= 0 (the efficiency > 0)
_RETROFIT_FIELDS: dict[str, tuple[str, float]] = {
    "added_mass_kg": ("added_mass", 1.0),
    "charge_pump_cm3_per_rev": ("charge_pump_displacement", CM3_PER_REV),
    "charge_pressure_MPa": ("charge_pressure", MPA),
    "charge_pump_efficiency": ("charge_pump_efficiency", 1.0),
}


def _positive(path: Path, where: str, value: Any) -> float:
    """``value`` as a finite, positive float, or a DesignFileError naming the file and field."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DesignFileError(f"{path}: field '{where}' must be a number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:   # an integer beyond the float range, e.g. 10**400
        raise DesignFileError(f"{path}: field '{where}' must be finite, got an integer of "
                              f"{len(str(abs(value)))} digits") from None
    if not math.isfinite(value):
        raise DesignFileError(f"{path}: field '{where}' must be finite, got {value!r}")
    if value <= 0:
        raise DesignFileError(f"{path}: field '{where}' must be positive, got {value!r}")
    return value


def _section(path: Path, raw: dict[str, Any], name: str, fields: tuple[str, ...]) -> dict[str, float]:
    """The numbers of section ``name``, each checked; unknown or missing fields are errors."""
    table = raw.get(name)
    if table is None:
        raise DesignFileError(f"{path}: missing section [{name}]")
    if not isinstance(table, dict):
        raise DesignFileError(f"{path}: field '{name}' must be a section [{name}], got {table!r}")
    unknown = sorted(set(table) - set(fields))
    if unknown:
        raise DesignFileError(f"{path}: unknown field '{name}.{unknown[0]}' "
                              f"(known: {', '.join(fields)})")
    missing = [f for f in fields if f not in table]
    if missing:
        raise DesignFileError(f"{path}: missing field '{name}.{missing[0]}'")
    return {f: _positive(path, f"{name}.{f}", table[f]) for f in fields}


def load_design(path: str | Path) -> Design:
    """Load a vehicle and its CVT from a TOML file in the format of ``ranger_1997.toml``.

    Raises DesignFileError, naming the file and the field, for a missing, unknown,
    non-numeric, non-finite, zero or negative field; nothing is returned half-loaded.
    A file with ``based_on = "other.toml"`` (a file beside it) takes every section it does not
    give from that file, whole: a section it gives replaces the other file's.
    """
    return design_from_toml(read_vehicle_file(path), path)


def resolve_base(raw: dict[str, Any], path: str | Path, depth: int = 0) -> dict[str, Any]:
    """``raw`` with the sections of its ``based_on`` file (recursively, at most 4 deep) under it:
    the whole vehicle's tables, as a sweep edits them."""
    path = Path(path)
    base = raw.get("based_on")
    if base is None:
        return raw
    if not isinstance(base, str) or not base or Path(base).name != base:
        raise DesignFileError(f"{path}: field 'based_on' must name a vehicle file in the same "
                              f"directory, got {base!r}")
    if depth >= 4:
        raise DesignFileError(f"{path}: 'based_on' nests more than 4 files deep")
    below = resolve_base(read_vehicle_file(path.parent / base), path.parent / base, depth + 1)
    merged = {k: v for k, v in below.items() if k not in ("name", "based_on")}
    merged.update({k: v for k, v in raw.items() if k != "based_on"})
    return merged


def read_vehicle_file(path: str | Path) -> dict[str, Any]:
    """The raw TOML tables of a vehicle file (file units, unchecked), or a DesignFileError."""
    text = read_text(path, what="vehicle file", limit=MAX_FILE_BYTES, error=DesignFileError)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise DesignFileError(f"{path}: not valid TOML: {e}") from None


def design_from_toml(raw: dict[str, Any], path: str | Path) -> Design:
    """The Design of the TOML tables ``raw`` (as :func:`read_vehicle_file` returns them, possibly
    edited), checked field by field like :func:`load_design`; ``path`` names the source in errors
    and gives the default name."""
    path = Path(path)
    unknown = sorted(set(raw) - _TOP_LEVEL)
    if unknown:
        raise DesignFileError(f"{path}: unknown field '{unknown[0]}'")
    raw = resolve_base(raw, path)
    unknown = sorted(set(raw) - _TOP_LEVEL)     # the based_on file's own
    if unknown:
        raise DesignFileError(f"{path}: unknown field '{unknown[0]}' (from its based_on file)")
    name = raw.get("name", path.stem)
    if not isinstance(name, str):
        raise DesignFileError(f"{path}: field 'name' must be a string, got {name!r}")

    si: dict[str, dict[str, float]] = {}
    for section, fields in _SCHEMA.items():
        values = _section(path, raw, section, tuple(fields))
        si[section] = {attr: values[key] * factor for key, (attr, factor) in fields.items()}

    vehicle = _vehicle(path, raw)
    gearbox, upshifts = _section_list(path, raw)
    table = None
    if "paper_ratio_table" in raw:
        t = _section(path, raw, "paper_ratio_table", _TABLE_FIELDS)
        table = Ratios("paper_table", nd=si["differential"]["nd"], **t)
    chassis = None
    if "chassis" in raw:
        c = _section(path, raw, "chassis", tuple(_CHASSIS_FIELDS))
        if c["front_weight_fraction"] >= 1.0:
            raise DesignFileError(f"{path}: field 'chassis.front_weight_fraction' must be below 1, "
                                  f"got {c['front_weight_fraction']!r}")
        chassis = Chassis(**{attr: c[key] for key, attr in _CHASSIS_FIELDS.items()})
    engine = _engine(path, raw) if "engine" in raw else None
    retrofit = _retrofit(path, raw) if "retrofit" in raw else None
    model_year = _model_year(path, raw["model_year"]) if "model_year" in raw else None
    return Design(
        name=name, vehicle=vehicle, gear_ratios=gearbox,
        nd=si["differential"]["nd"], radii=PitchRadii(**si["pitch_radii_mm"]),
        centres=CentreDistances(**si["centre_distances_mm"]),
        hydrostat=Hydrostat(**si["hydrostat"]), wo=si["nominal"]["wo"],
        tau=si["nominal"]["tau"], paper_table=table, chassis=chassis, engine=engine,
        upshift_speeds=upshifts, retrofit=retrofit, model_year=model_year,
    )


MODEL_YEARS = (1985, 2100)   # the labels' rules start in 1985 (hcvt_mj.paper.ftp); 2100: a typo
COLD_INCREASE_PCT = 200.0   # % more fuel in bag 1, at most; SAE 2001-01-0221: 40-80 % at -6.7 C


def _model_year(path: Path, value: Any) -> int:
    """``model_year``: a whole number in :data:`MODEL_YEARS`, or a DesignFileError."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise DesignFileError(f"{path}: field 'model_year' must be a whole number, got {value!r}")
    lo, hi = MODEL_YEARS
    if not lo <= value <= hi:
        raise DesignFileError(f"{path}: field 'model_year' must be between {lo} and {hi}, got {value!r}")
    return value


def _table(path: Path, raw: dict[str, Any], name: str) -> dict[str, Any]:
    table = raw.get(name)
    if table is None:
        raise DesignFileError(f"{path}: missing section [{name}]")
    if not isinstance(table, dict):
        raise DesignFileError(f"{path}: field '{name}' must be a section [{name}], got {table!r}")
    return table


def _non_negative(path: Path, where: str, value: Any) -> float:
    """``value`` as a finite float >= 0, or a DesignFileError naming the file and field."""
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value == 0:
        return 0.0
    if isinstance(value, (int, float)) and not isinstance(value, bool) and value < 0:
        raise DesignFileError(f"{path}: field '{where}' must not be negative, got {value!r}")
    return _positive(path, where, value)


def _vehicle(path: Path, raw: dict[str, Any]) -> Vehicle:
    """[vehicle] with either Eq. 1's road load (Cd, A, Cr, rho) or a [road_load] section (an EPA
    coast-down's A, B, C and the test weight), never both."""
    table = _table(path, raw, "vehicle")
    coast = "road_load" in raw
    allowed = tuple(_VEHICLE_FIELDS) + (() if coast else tuple(_EQ1_FIELDS))
    if coast:
        both = sorted(set(table) & set(_EQ1_FIELDS))
        if both:
            raise DesignFileError(f"{path}: the road load is given both ways: 'vehicle.{both[0]}' "
                                  "(Eq. 1's Cd, A, Cr, rho) and [road_load] (a coast-down's A, B, "
                                  "C); give one")
    v = _section(path, {"vehicle": table}, "vehicle", allowed)
    fields = {attr: v[key] for key, attr in {**_VEHICLE_FIELDS, **_EQ1_FIELDS}.items() if key in v}
    if not coast:
        return Vehicle(**fields)
    rl = _table(path, raw, "road_load")
    known = [k for _, keys in _ROAD_LOAD_UNITS.items() for k, _ in keys] + list(_ROAD_LOAD_OTHER)
    unknown = sorted(set(rl) - set(known))
    if unknown:
        raise DesignFileError(f"{path}: unknown field 'road_load.{unknown[0]}' "
                              f"(known: {', '.join(known)})")
    sets = [u for u, keys in _ROAD_LOAD_UNITS.items() if any(k in rl for k, _ in keys)]
    if len(sets) != 1:
        raise DesignFileError(f"{path}: [road_load] needs its A, B, C in one unit set: "
                              "A_lbf, B_lbf_per_mph, C_lbf_per_mph2 or A_N, B_N_s_per_m, "
                              f"C_N_s2_per_m2{'' if not sets else ', not both'}")
    coefs = []
    for key, factor in _ROAD_LOAD_UNITS[sets[0]]:
        if key not in rl:
            raise DesignFileError(f"{path}: missing field 'road_load.{key}'")
        coefs.append(_non_negative(path, f"road_load.{key}", rl[key]) * factor)
    curb = fields["mass"]
    if "test_weight_lb" in rl:
        test = _positive(path, "road_load.test_weight_lb", rl["test_weight_lb"]) * LB
        if test < curb:
            raise DesignFileError(f"{path}: field 'road_load.test_weight_lb' ({test / LB:g} lb = "
                                  f"{test:.1f} kg) is below the curb mass vehicle.mass_kg "
                                  f"({curb:g} kg)")
    else:
        try:
            test = etw_lb(curb / LB) * LB
        except ValueError as e:
            raise DesignFileError(f"{path}: field 'vehicle.mass_kg': {e}") from None
    fields.update(mass=test, curb_mass=curb, frontal_area=None, drag_coefficient=None,
                  rolling_resistance=None, air_density=None,
                  coastdown=RoadLoad(*coefs, coastdown=True))
    return Vehicle(**fields)


def _retrofit(path: Path, raw: dict[str, Any]) -> Retrofit:
    """[retrofit]: the CVT's added mass and its charge pump, each >= 0, the efficiency in (0, 1]."""
    table = _table(path, raw, "retrofit")
    unknown = sorted(set(table) - set(_RETROFIT_FIELDS))
    if unknown:
        raise DesignFileError(f"{path}: unknown field 'retrofit.{unknown[0]}' "
                              f"(known: {', '.join(_RETROFIT_FIELDS)})")
    out = {}
    for key, (attr, factor) in _RETROFIT_FIELDS.items():
        if key not in table:
            raise DesignFileError(f"{path}: missing field 'retrofit.{key}'")
        check = _positive if key == "charge_pump_efficiency" else _non_negative
        out[attr] = check(path, f"retrofit.{key}", table[key]) * factor
    if out["charge_pump_efficiency"] > 1.0:
        raise DesignFileError(f"{path}: field 'retrofit.charge_pump_efficiency' must be at most 1, "
                              f"got {table['charge_pump_efficiency']!r}")
    return Retrofit(**out)


def _engine(path: Path, raw: dict[str, Any]) -> EngineSpec:
    """The [engine] section: its numbers (:data:`_ENGINE_FIELDS`, each positive and finite), a
    ``name`` and a ``bsfc_map`` that names a map of ``hcvt_mj/data/engine/``; the idle speed
    below the fuel-cut speed, below the peak-torque speed, below the rated-power speed."""
    table = raw["engine"]
    if not isinstance(table, dict):
        raise DesignFileError(f"{path}: field 'engine' must be a section [engine], got {table!r}")
    strings = {"name", "bsfc_map"}
    for key in sorted(strings):
        if key not in table:
            raise DesignFileError(f"{path}: missing field 'engine.{key}'")
        if not isinstance(table[key], str) or not table[key]:
            raise DesignFileError(f"{path}: field 'engine.{key}' must be a non-empty string, "
                                  f"got {table.get(key)!r}")
    cold = "cold_bag1_fuel_increase_pct"
    numbers = {k: v for k, v in table.items() if k not in strings and k != cold}
    values = _section(path, {"engine": numbers}, "engine", tuple(_ENGINE_FIELDS))
    si = {attr: values[key] * factor for key, (attr, factor) in _ENGINE_FIELDS.items()}
    maps = sorted(p.stem for p in ENGINE_MAP_DIR.glob("*.csv"))
    if table["bsfc_map"] not in maps:
        raise DesignFileError(f"{path}: field 'engine.bsfc_map' must be one of {', '.join(maps)}, "
                              f"got {table['bsfc_map']!r}")
    order = ("idle_rpm", "fuel_cut_rpm", "max_torque_rpm", "max_power_rpm")
    for lo, hi in zip(order, order[1:]):
        if not values[lo] < values[hi]:
            raise DesignFileError(f"{path}: field 'engine.{lo}' ({values[lo]:g}) must be below "
                                  f"'engine.{hi}' ({values[hi]:g})")
    increase = None
    if cold in table:
        x, hi = _positive(path, f"engine.{cold}", table[cold]), COLD_INCREASE_PCT
        if x > hi:
            raise DesignFileError(f"{path}: field 'engine.{cold}' must be at most {hi:g} %, got {x!r}")
        increase = x / 100.0
    return EngineSpec(name=table["name"], bsfc_map=table["bsfc_map"],
                      cold_bag1_fuel_increase=increase, **si)


def _section_list(path: Path, raw: dict[str, Any]
                  ) -> tuple[tuple[float, ...], tuple[float, ...] | None]:
    """The gearbox ratios Nt (a non-empty list of positive numbers) and the stock truck's upshift
    speeds (optional ``upshift_mph``, one per gear change, positive and rising; m/s, or None)."""
    table = _table(path, raw, "gearbox")
    unknown = sorted(set(table) - {"ratios", "upshift_mph"})
    if unknown:
        raise DesignFileError(f"{path}: unknown field 'gearbox.{unknown[0]}' (known: ratios, "
                              "upshift_mph)")
    ratios = table.get("ratios")
    if not isinstance(ratios, list) or not ratios:
        raise DesignFileError(f"{path}: field 'gearbox.ratios' must be a non-empty list of numbers")
    Nt = tuple(_positive(path, f"gearbox.ratios[{i}]", x) for i, x in enumerate(ratios))
    if "upshift_mph" not in table:
        return Nt, None
    up = table["upshift_mph"]
    if not isinstance(up, list) or len(up) != len(Nt) - 1:
        raise DesignFileError(f"{path}: field 'gearbox.upshift_mph' must be a list of "
                              f"{len(Nt) - 1} speeds (one per gear change), got {up!r}")
    mph = [_positive(path, f"gearbox.upshift_mph[{i}]", x) for i, x in enumerate(up)]
    if any(b <= a for a, b in zip(mph, mph[1:])):
        raise DesignFileError(f"{path}: field 'gearbox.upshift_mph' must rise, got {up!r}")
    return Nt, tuple(x * MPH for x in mph)


def ranger() -> Design:
    """The paper's 1997 Ford Ranger with its CVT (Appendix), loaded from the package data."""
    return load_design(RANGER_TOML)


VEHICLE_DIR = RANGER_TOML.parent
RANGER_EPA_TOML = VEHICLE_DIR / "ranger_1997_epa.toml"
RANGER_2005_TOML = VEHICLE_DIR / "ranger_2005.toml"


def ranger_epa() -> Design:
    """The 1997 Ranger with an EPA-style road load (coast-down coefficients, test weight) and the
    retrofit as built: the realistic config's truck (``ranger_1997_epa.toml``)."""
    return load_design(RANGER_EPA_TOML)


def default_design(config: str = "paper") -> Design:
    """The truck a config runs when no vehicle file is given: the paper's (:func:`ranger`) for
    ``paper``, the EPA-style one (:func:`ranger_epa`) for ``realistic``."""
    return ranger_epa() if config == "realistic" else ranger()


def driven_design(design: Design, transmission: str, config: str) -> Design:
    """The design as the cycles drive it, on the MuJoCo car and in the quasi-static one alike:
    the realistic CVT truck carries its retrofit's added mass ([retrofit],
    :meth:`Design.as_retrofitted`); the stock truck and the paper config do not."""
    return design.as_retrofitted() if transmission == "cvt" and config == "realistic" else design
