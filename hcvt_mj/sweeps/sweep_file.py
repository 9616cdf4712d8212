"""A design sweep's file (TOML) and its expansion into runs: designs x scenarios.

A sweep file names the base vehicle, the parameters with their ranges, how they are sampled
(a full grid, or a Latin hypercube with a seed), the scenarios, the model configuration and the
control strategy, and which of the design rules of Eqs. 34-37 keep the derived quantities
consistent. ``docs/sweeps.md`` describes the format; ``validation/sweep_example.toml`` is one.

A parameter is a field of the vehicle file in its unit (``hydrostat.Pmax_MPa``,
``gearbox.ratios[4]``, ``pitch_radii_mm.r32``), a strategy setting (``strategy.shifts``) or
``config``. Each design overrides those fields in the base vehicle's TOML tables, applies the
chosen rules to the tables, and goes through the same checked loader as any vehicle file
(:func:`hcvt_mj.paper.params.design_from_toml`), so a sweep cannot build a design that the
loader would refuse.

Everything here is numpy only and deterministic: the same file (and seed) expands to the same
runs, whichever back end then runs them.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hcvt_mj.paper import design_rules
from hcvt_mj.paper.files import read_text
from hcvt_mj.paper.params import (CM3_PER_REV, RANGER_TOML, Design, DesignFileError,
                                  design_from_toml, read_vehicle_file, resolve_base)


class SweepFileError(ValueError):
    """A sweep file is unreadable, or names an unknown field or a bad range."""


CONFIG_NAMES = ("paper", "realistic")
LOSS_NAMES = ("config", "none", "paper", "realistic")   # --losses of ramp and cycle; config: the config's
PLATE = "plate_bandwidth_rad_s"       # the ramp's swash-plate loop crossover (run_ramp's plate_bandwidth)
MODEL_SETTINGS = ("config", "losses", PLATE)            # swept like parameters, not vehicle fields
SCENARIO_KINDS = ("ramp", "cycle")
# strategy setting -> (default, check of a value: None if fine, else what it must be); the first
# four are the ramp's controllers (hcvt_mj.scenarios.ramp.drive.run_ramp), cvt the drive cycles'
STRATEGY: dict[str, tuple[Any, Any]] = {
    "shifts": ("auto", lambda v: None if v in ("auto", "instant", "synchronised")
               else "one of auto, instant, synchronised"),
    "driver_bandwidth_rad_s": (2.0, lambda v: None if _number(v) and v > 0 else "a positive number"),
    "engine_damping_N_m_s_per_rad": (10.0, lambda v: None if _number(v) and v >= 0
                                     else "a number >= 0"),
    "leakage_correction": (True, lambda v: None if isinstance(v, bool) else "true or false"),
    # the drive cycles' CVT strategy: paper (engine held at weo, Eq. 43) or efficient (near least fuel)
    "cvt": ("paper", lambda v: None if v in ("paper", "efficient") else "paper or efficient"),
}


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _plate(v: Any) -> str | None:
    """None if ``v`` is a crossover the swash-plate loop takes, else what it must be."""
    return None if _number(v) and v > 0 else "a positive number of rad/s"


# --- the design rules (Eqs. 34-37), applied to the TOML tables in file units ---------------------

def _ratios(raw: dict[str, Any]):
    return design_from_toml(raw, "design").ratios("as_built")


def _eq34_stock_ratio(raw: dict[str, Any], base: Design) -> None:
    """P1 = n1 nm na = 1 (Eq. 34): r1 = r31 nm na, the stock drive at Nh = 0."""
    r = raw["pitch_radii_mm"]
    ratios = _ratios(raw)
    r["r1"] = r["r31"] * ratios.nm * ratios.na


def _eq35_adjustment(raw: dict[str, Any], base: Design) -> None:
    """n2 nh nr = 1/4 (Eq. 35): r2 = 4 r32 nh nr, the +-25 % adjustment with Vp = Vm."""
    r = raw["pitch_radii_mm"]
    ratios = _ratios(raw)
    r["r2"] = 4.0 * r["r32"] * ratios.nh * ratios.nr


def _eq37_centre_distances(raw: dict[str, Any], base: Design) -> None:
    """Cm = r1 + r31 = rA + rm and Ch = r2 + r32 = rR + rh (Eq. 37): the planetary side's pairs
    fix the centre distances (shaft 3 on the planetary's axis, the pump's shaft on the motor's), and
    the spur gears r1 and r2 are sized to them for the (swept) compound gear r31, r32."""
    r, c = raw["pitch_radii_mm"], raw["centre_distances_mm"]
    c["Cm"], c["Ch"] = r["rA"] + r["rm"], r["rR"] + r["rh"]
    r["r1"], r["r2"] = c["Cm"] - r["r31"], c["Ch"] - r["r32"]


def _eq36_motor_displacement(raw: dict[str, Any], base: Design) -> None:
    """Vm = 2 Tmax nh nr / (Pmax nd) (Eq. 36), with Tmax the base vehicle's design torque
    (Eq. 36 inverted on its Vm and Pmax): the line reaches Pmax at the same tyre torque."""
    hs = base.hydrostat
    Tmax = design_rules.peak_tyre_torque(hs.Vm, hs.Pmax, base.ratios("as_built"))
    design = design_from_toml(raw, "design")
    Vm = design_rules.motor_displacement(Tmax, design.hydrostat.Pmax, design.ratios("as_built"))
    raw["hydrostat"]["Vm_cm3_per_rev"] = float(Vm) / CM3_PER_REV


def _eq35_equal_displacements(raw: dict[str, Any], base: Design) -> None:
    """Vp = Vm, the premise of Eq. 35's +-25 % range."""
    raw["hydrostat"]["Vp_cm3_per_rev"] = raw["hydrostat"]["Vm_cm3_per_rev"]


# name -> (function, the fields it sets); applied in this order whatever the file's order
RULES: dict[str, tuple[Any, tuple[str, ...]]] = {
    "eq34_stock_ratio": (_eq34_stock_ratio, ("pitch_radii_mm.r1",)),
    "eq35_adjustment": (_eq35_adjustment, ("pitch_radii_mm.r2",)),
    "eq37_centre_distances": (_eq37_centre_distances,
                              ("centre_distances_mm.Cm", "centre_distances_mm.Ch", "pitch_radii_mm.r1",
                               "pitch_radii_mm.r2")),
    "eq36_motor_displacement": (_eq36_motor_displacement, ("hydrostat.Vm_cm3_per_rev",)),
    "eq35_equal_displacements": (_eq35_equal_displacements, ("hydrostat.Vp_cm3_per_rev",)),
}


# --- the file -------------------------------------------------------------------------------------

_FIELD = re.compile(r"^([A-Za-z_]\w*)\.([A-Za-z_]\w*)(?:\[(\d+)\])?$")


@dataclass(frozen=True)
class Parameter:
    """One swept quantity: ``name`` as in the file, and either its ``values`` (a list, a grid's
    points) or, for a Latin hypercube, the interval ``low`` .. ``high``."""

    name: str
    values: tuple[Any, ...] = ()
    low: float = math.nan
    high: float = math.nan

    def sample(self, u: float) -> Any:
        """The value at ``u`` in [0, 1) of a Latin hypercube's stratum."""
        if self.values:
            return self.values[min(int(u * len(self.values)), len(self.values) - 1)]
        return self.low + u * (self.high - self.low)


@dataclass(frozen=True)
class Scenario:
    """One scenario every design runs: ``kind`` ("ramp"), its ``label`` in the table, and its
    options (``duration``, s, for the ramp; default the whole ramp, 10 tau)."""

    kind: str
    label: str
    options: tuple[tuple[str, Any], ...] = ()
    seconds: float = field(default=0.0, compare=False)   # s of simulation a run of it takes

    def option(self, name: str, default: Any = None) -> Any:
        return dict(self.options).get(name, default)


@dataclass(frozen=True)
class Run:
    """One run: design ``design`` of the sweep in scenario ``scenario`` (``index`` is its row).

    ``inputs`` are the swept values (name -> value, the file's units); the base vehicle's tables
    travel with the run so that a worker on another machine needs nothing but the package.
    """

    index: int
    design: int
    scenario: Scenario
    inputs: tuple[tuple[str, Any], ...]
    config: str
    strategy: tuple[tuple[str, Any], ...]
    rules: tuple[str, ...]
    base: dict[str, Any] = field(repr=False, compare=False, hash=False)
    base_source: str = ""
    force: bool = False              # run implausible designs anyway (the verdict says so)
    dt: float | None = None          # s, the timestep (None: the config's default)
    losses: str = "config"           # the driveline losses (hcvt ramp/cycle --losses)
    plate_bandwidth: float | None = None   # rad/s, the ramp's swash-plate loop (None: its default)


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep file (see the module docstring)."""

    name: str
    source: Path
    vehicle: Path
    config: str
    strategy: tuple[tuple[str, Any], ...]
    rules: tuple[str, ...]
    method: str                      # "grid" or "lhs"
    samples: int                     # designs of a Latin hypercube (grid: the product of sizes)
    seed: int
    parameters: tuple[Parameter, ...]
    scenarios: tuple[Scenario, ...]
    objectives: tuple[str, str]      # the trade-off's two columns, both minimised
    force: bool                      # run implausible designs anyway (hcvt ramp --force)
    dt: float | None                 # s, the timestep (None: the config's default)
    losses: str                      # the driveline losses: config, none, paper, realistic
    plate_bandwidth: float | None    # rad/s, the ramp's swash-plate loop (None: run_ramp's default)
    base: dict[str, Any] = field(repr=False, compare=False, hash=False)

    def designs(self) -> list[dict[str, Any]]:
        """The swept values of every design, in order (grid: the last parameter varies fastest)."""
        names = [p.name for p in self.parameters]
        if not self.parameters:
            return [{}]
        if self.method == "grid":
            return [dict(zip(names, combo))
                    for combo in itertools.product(*(p.values for p in self.parameters))]
        rng = np.random.default_rng(self.seed)
        n = self.samples
        # one stratum per sample in each dimension, the strata shuffled independently
        u = (np.array([rng.permutation(n) for _ in self.parameters]).T
             + rng.random((n, len(self.parameters)))) / n
        return [{p.name: _plain(p.sample(float(x))) for p, x in zip(self.parameters, row)}
                for row in u]

    def runs(self) -> list[Run]:
        """Every run, designs x scenarios (a design's scenarios next to each other)."""
        out = []
        for d, values in enumerate(self.designs()):
            config = values.get("config", self.config)
            losses = values.get("losses", self.losses)
            plate = values.get(PLATE, self.plate_bandwidth)
            strategy = dict(self.strategy)
            strategy.update({k.split(".", 1)[1]: v for k, v in values.items()
                             if k.startswith("strategy.")})
            for s in self.scenarios:
                out.append(Run(len(out), d, s, tuple(values.items()), config,
                               tuple(strategy.items()), self.rules, self.base, str(self.vehicle),
                               self.force, self.dt, losses,
                               None if plate is None else float(plate)))
        return out

    def fingerprint(self) -> str:
        """A hash of everything that decides the rows (not the file's name or comments)."""
        runs = [(r.index, r.design, r.scenario.kind, r.scenario.label, r.scenario.options,
                 r.inputs, r.config, r.strategy, r.rules, r.force, r.dt, r.losses)
                # a setting at its default leaves the hash as it was before the setting existed
                + (() if r.plate_bandwidth is None else (r.plate_bandwidth,))
                for r in self.runs()]
        blob = json.dumps([self.base, runs], sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def override(raw: dict[str, Any], name: str, value: Any) -> None:
    """Set the vehicle-file field ``name`` ("section.field" or "section.field[i]") in ``raw``."""
    m = _FIELD.match(name)
    if m is None:
        raise SweepFileError(f"parameter {name!r}: expected 'section.field' or "
                             f"'section.field[index]' of the vehicle file")
    section, key, index = m.group(1), m.group(2), m.group(3)
    table = raw.get(section)
    if not isinstance(table, dict) or key not in table:
        known = ", ".join(f"{s}.{k}" for s, t in raw.items() if isinstance(t, dict) for k in t)
        raise SweepFileError(f"parameter {name!r}: the vehicle file has no such field "
                             f"(known: {known})")
    if index is None:
        if isinstance(table[key], list):
            raise SweepFileError(f"parameter {name!r} is a list: name one entry, "
                                 f"e.g. '{name}[0]'")
        table[key] = value
        return
    seq = table[key]
    if not isinstance(seq, list) or int(index) >= len(seq):
        raise SweepFileError(f"parameter {name!r}: the vehicle file's '{section}.{key}' has "
                             f"no entry {index}")
    seq[int(index)] = value


def design_tables(run: Run) -> dict[str, Any]:
    """The run's vehicle TOML tables: the base's with the swept fields and the design rules."""
    raw = copy.deepcopy(run.base)
    for name, value in run.inputs:
        if name not in MODEL_SETTINGS and not name.startswith("strategy."):
            override(raw, name, value)
    base = design_from_toml(run.base, run.base_source)
    for rule in RULES:                    # the rules' own order (module docstring of RULES)
        if rule in run.rules:
            RULES[rule][0](raw, base)
    return raw


def build_design(run: Run) -> Design:
    """The run's Design through the checked loader (DesignFileError for a refused one)."""
    return design_from_toml(design_tables(run), f"{run.base_source} (sweep design {run.design})")


def derived(design: Design) -> dict[str, float]:
    """The derived quantities a row reports: P1, K (Eq. 26), the hydrostat, and the tyre torque
    at which the line reaches Pmax (Eq. 36 inverted), in the file's units."""
    r, hs = design.ratios("as_built"), design.hydrostat
    return {"P1": r.P1, "K": r.K, "nd": design.nd, "Vp_cm3_per_rev": hs.Vp / CM3_PER_REV,
            "Vm_cm3_per_rev": hs.Vm / CM3_PER_REV, "Pmax_MPa": hs.Pmax / 1e6,
            "Tmax_N_m": float(design_rules.peak_tyre_torque(hs.Vm, hs.Pmax, r))}


DERIVED = ("P1", "K", "nd", "Vp_cm3_per_rev", "Vm_cm3_per_rev", "Pmax_MPa", "Tmax_N_m")


# --- the sweep's size ------------------------------------------------------------------------------

MAX_RUNS = 1000           # runs a sweep may have unless --max-runs raises it (about 1 h on 2 cores)
MAX_HOURS = 24.0          # h, the estimated wall time a sweep may take unless --max-runs is given
# The per-run figure of the estimate: a run simulates ESTIMATE_RTF seconds per second of wall
# time, after ESTIMATE_BUILD_S of model build. The slowest kind of run measured: the realistic
# config's drive cycles of validation/sweep_fuel.toml (1 ms timestep, the efficient strategy),
# 18 runs of 1067 s of UDDS or HWFET on average in about 7 minutes on 2 cores, a real-time
# factor of about 23; the ramp with the paper config runs at 58.7 (docs/performance.md). 20 and
# 1 s keep the estimate an upper figure on a quiet host.
ESTIMATE_RTF = 20.0
ESTIMATE_BUILD_S = 1.0
MAX_SWEEP_FILE_BYTES = 1 << 20    # a sweep file is a few kB; 1 MiB of TOML is no sweep file


def estimated_seconds(sweep: Sweep, workers: int) -> float:
    """The sweep's wall time (s) on ``workers`` workers, from the per-run figure above: every
    design runs every scenario, the runs shared out evenly."""
    per_design = sum(s.seconds / ESTIMATE_RTF + ESTIMATE_BUILD_S for s in sweep.scenarios)
    return sweep.samples * per_design / max(1, workers)


def duration_text(seconds: float) -> str:
    """``seconds`` as people read a run's length: s, min, h or days."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 172_800:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86_400:.1f} days"


def check_size(sweep: Sweep, workers: int, max_runs: int | None) -> str:
    """The line that states the sweep's size and estimated time; SweepFileError (one line) if its
    ``dt`` takes a scenario past the step cap, or it has more runs than ``max_runs`` (None: :data:`MAX_RUNS`, and then an estimate above
    :data:`MAX_HOURS` is refused too)."""
    if sweep.dt is not None:           # a timestep too fine for a scenario: refused, not run
        from hcvt_mj.model.stability import check_step_count
        for sc in sweep.scenarios:
            try:
                check_step_count(sc.seconds, sweep.dt)
            except ValueError as e:
                raise SweepFileError(f"dt: {sc.label}: {e}") from None
    runs = sweep.samples * len(sweep.scenarios)
    wall = estimated_seconds(sweep, workers)
    limit = MAX_RUNS if max_runs is None else max_runs
    line = (f"{runs} runs ({sweep.samples} designs x {len(sweep.scenarios)} scenarios), about "
            f"{duration_text(wall)} on {workers} worker{'s' if workers != 1 else ''} (estimated at "
            f"{ESTIMATE_RTF:g} x real time per run)")
    if runs > limit:
        raise SweepFileError(f"{line}: more than {limit} runs; give --max-runs {runs} to run them")
    if max_runs is None and wall > MAX_HOURS * 3600:
        raise SweepFileError(f"{line}: more than {MAX_HOURS:g} h; give --max-runs {runs} to run "
                             "them anyway")
    return line


# --- loading ----------------------------------------------------------------------------------------

_TOP = {"name", "vehicle", "config", "losses", PLATE, "dt", "force", "design_rules", "strategy",
        "sampling", "parameters", "scenarios", "report"}


def _parameter(name: str, spec: Any, method: str, base: dict[str, Any],
               max_runs: int = MAX_RUNS) -> Parameter:
    where = f"parameter {name!r}"
    if not isinstance(spec, dict):
        raise SweepFileError(f"{where}: expected a table such as {{ values = [...] }} or "
                             f"{{ min = .., max = .., n = .. }}")
    unknown = sorted(set(spec) - {"values", "min", "max", "n"})
    if unknown:
        raise SweepFileError(f"{where}: unknown key {unknown[0]!r} (known: values, min, max, n)")
    if name == "config":
        check = lambda v: None if v in CONFIG_NAMES else f"one of {', '.join(CONFIG_NAMES)}"
    elif name == "losses":
        check = lambda v: None if v in LOSS_NAMES else f"one of {', '.join(LOSS_NAMES)}"
    elif name == PLATE:
        check = _plate
    elif name.startswith("strategy."):
        key = name.split(".", 1)[1]
        if key not in STRATEGY:
            raise SweepFileError(f"{where}: no such strategy setting (known: {', '.join(STRATEGY)})")
        check = STRATEGY[key][1]
    else:
        override(copy.deepcopy(base), name, 0.0)     # the field exists
        check = lambda v: None if _number(v) else "a number"
    if "values" in spec:
        if set(spec) != {"values"}:
            raise SweepFileError(f"{where}: give either values or min, max (and n for a grid)")
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise SweepFileError(f"{where}: values must be a non-empty list")
        for v in values:
            if (why := check(v)) is not None:
                raise SweepFileError(f"{where}: value {v!r} must be {why}")
        return Parameter(name, tuple(float(v) if _number(v) else v for v in values))
    lo, hi = spec.get("min"), spec.get("max")
    if not (_number(lo) and _number(hi) and lo < hi):
        raise SweepFileError(f"{where}: min and max must be numbers with min < max")
    for v in (lo, hi):
        if (why := check(v)) is not None:
            raise SweepFileError(f"{where}: {'min' if v == lo else 'max'} {v!r} must be {why}")
    if method == "lhs":
        if "n" in spec:
            raise SweepFileError(f"{where}: n is for a grid; a Latin hypercube takes "
                                 f"[sampling] samples")
        return Parameter(name, low=float(lo), high=float(hi))
    n = spec.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise SweepFileError(f"{where}: a grid needs n >= 2 points from min to max")
    if n > max_runs:       # before np.linspace allocates n points
        raise SweepFileError(f"{where}: n = {n} points make more than {max_runs} runs; give "
                             f"--max-runs {n} to run them")
    return Parameter(name, tuple(float(x) for x in np.linspace(lo, hi, n)))


def _scenario(i: int, spec: Any, base_design: Design, folder: Path) -> Scenario:
    """A [[scenarios]] entry: the ramp (``duration``), or a drive cycle (``cycle``: udds, hwfet,
    us06 or a CSV path relative to the sweep file; ``transmission``: cvt or stock; ``duration``:
    its first seconds only)."""
    where = f"scenarios[{i}]"
    if not isinstance(spec, dict) or spec.get("kind") not in SCENARIO_KINDS:
        raise SweepFileError(f"{where}: kind must be one of {', '.join(SCENARIO_KINDS)}")
    kind = spec["kind"]
    options = {k: v for k, v in spec.items() if k not in ("kind", "label")}
    known = {"ramp": ("duration",), "cycle": ("cycle", "transmission", "duration")}[kind]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise SweepFileError(f"{where}: unknown key {unknown[0]!r} (a {kind} takes "
                             f"{', '.join(known)})")
    if kind == "ramp":
        from hcvt_mj.paper.ramp_study import RAMP_DURATION
        full = RAMP_DURATION * base_design.tau
        name = "ramp"
    else:
        from hcvt_mj.paper.cycles import NAMED, CycleError, load_cycle
        from hcvt_mj.scenarios.cycle.model import TRANSMISSIONS
        which = options.get("cycle")
        if not isinstance(which, str):
            raise SweepFileError(f"{where}: cycle must be one of {', '.join(NAMED)} or a CSV path")
        if which not in NAMED:
            which = options["cycle"] = str((folder / which).resolve())
        try:
            cycle = load_cycle(which)
        except CycleError as e:
            raise SweepFileError(f"{where}: {e}") from None
        transmission = options.setdefault("transmission", "cvt")
        if transmission not in TRANSMISSIONS:
            raise SweepFileError(f"{where}: transmission must be one of {', '.join(TRANSMISSIONS)}")
        full = cycle.duration
        name = f"{cycle.name} {transmission}"
    d = options.get("duration", full)
    if not (_number(d) and 0 < d <= full):
        raise SweepFileError(f"{where}: duration must be in (0, {full:g}] s, got {d!r}")
    if kind == "cycle" and "duration" in options:     # the part a run drives: a cycle itself
        try:
            cycle.segment(0.0, d)
        except CycleError as e:
            raise SweepFileError(f"{where}: duration {d:g} s: {e}") from None
    label = spec.get("label", name if "duration" not in options else f"{name} {d:g} s")
    if not isinstance(label, str):
        raise SweepFileError(f"{where}: label must be a string")
    return Scenario(kind, label, tuple(sorted(options.items())), float(d))


def load_sweep(path: str | Path, max_runs: int | None = None) -> Sweep:
    """Read and check a sweep file; SweepFileError (one line, naming the file) if it is wrong.
    A grid's or a hypercube's designs beyond ``max_runs`` (None: :data:`MAX_RUNS`) are refused
    before they are expanded (:func:`check_size` then judges designs x scenarios)."""
    import tomllib
    path = Path(path)
    limit = MAX_RUNS if max_runs is None else max_runs
    text = read_text(path, what="sweep file", limit=MAX_SWEEP_FILE_BYTES, error=SweepFileError)
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SweepFileError(f"{path}: not valid TOML: {e}") from None
    try:
        return _sweep(path, raw, limit)
    except (SweepFileError, DesignFileError) as e:
        raise SweepFileError(f"{path}: {e}") from None


def _sweep(path: Path, raw: dict[str, Any], max_runs: int = MAX_RUNS) -> Sweep:
    unknown = sorted(set(raw) - _TOP)
    if unknown:
        raise SweepFileError(f"unknown field {unknown[0]!r} (known: {', '.join(sorted(_TOP))})")
    vehicle = raw.get("vehicle", "ranger")
    if not isinstance(vehicle, str):
        raise SweepFileError("vehicle must be 'ranger' or the path of a vehicle TOML file")
    vpath = RANGER_TOML if vehicle == "ranger" else (path.parent / vehicle)
    # a file based on another is swept as the whole vehicle (its own sections over its base's)
    base = resolve_base(read_vehicle_file(vpath), vpath)
    base_design = design_from_toml(base, vpath)

    config = raw.get("config", "paper")
    if config not in CONFIG_NAMES:
        raise SweepFileError(f"config must be one of {', '.join(CONFIG_NAMES)}, got {config!r}")
    losses = raw.get("losses", "config")
    if losses not in LOSS_NAMES:
        raise SweepFileError(f"losses must be one of {', '.join(LOSS_NAMES)}, got {losses!r}")
    plate = raw.get(PLATE)
    if plate is not None and (why := _plate(plate)) is not None:
        raise SweepFileError(f"{PLATE} must be {why}, got {plate!r}")
    strategy = {k: d for k, (d, _) in STRATEGY.items()}
    given = raw.get("strategy", {})
    if not isinstance(given, dict):
        raise SweepFileError("[strategy] must be a table")
    for k, v in given.items():
        if k not in STRATEGY:
            raise SweepFileError(f"unknown strategy setting {k!r} (known: {', '.join(STRATEGY)})")
        if (why := STRATEGY[k][1](v)) is not None:
            raise SweepFileError(f"strategy.{k} must be {why}, got {v!r}")
        strategy[k] = v

    sampling = raw.get("sampling", {})
    if not isinstance(sampling, dict):
        raise SweepFileError("[sampling] must be a table")
    bad = sorted(set(sampling) - {"method", "samples", "seed"})
    if bad:
        raise SweepFileError(f"unknown field 'sampling.{bad[0]}' (known: method, samples, seed)")
    method = sampling.get("method", "grid")
    if method not in ("grid", "lhs"):
        raise SweepFileError(f"sampling.method must be grid or lhs, got {method!r}")
    samples, seed = sampling.get("samples", 0), sampling.get("seed", 0)
    if method == "lhs":
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise SweepFileError("a Latin hypercube needs sampling.samples >= 1")
        if samples > max_runs:     # before the hypercube's arrays are drawn
            raise SweepFileError(f"sampling.samples = {samples} designs make more than "
                                 f"{max_runs} runs; give --max-runs {samples} to run them")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepFileError("sampling.seed must be a whole number >= 0")
    elif "samples" in sampling or "seed" in sampling:
        raise SweepFileError("sampling.samples and sampling.seed are for method = 'lhs'")

    params = raw.get("parameters", {})
    if not isinstance(params, dict):
        raise SweepFileError("[parameters] must be a table")
    parameters = tuple(_parameter(k, v, method, base, max_runs) for k, v in params.items())
    if method == "grid":           # before the grid is expanded: its size from the sizes
        size = math.prod(len(p.values) for p in parameters)
        if size > max_runs:
            raise SweepFileError(f"a grid of {' x '.join(str(len(p.values)) for p in parameters)}"
                                 f" = {size} designs makes more than {max_runs} runs; give "
                                 f"--max-runs {size} to run them")

    rules = raw.get("design_rules", [])
    if not isinstance(rules, list) or any(r not in RULES for r in rules):
        raise SweepFileError(f"design_rules must be a list of {', '.join(RULES)}")
    set_by: dict[str, str] = {}
    for r in rules:
        for f in RULES[r][1]:
            if f in params:
                raise SweepFileError(f"design rule {r} sets {f}, which is also a swept parameter")
            if f in set_by and set_by[f] != r:     # two rules for one field: over-determined
                raise SweepFileError(f"design rules {set_by[f]} and {r} both set {f}: choose one")
            set_by[f] = r

    scen = raw.get("scenarios", [{"kind": "ramp"}])
    if not isinstance(scen, list) or not scen:
        raise SweepFileError("[[scenarios]]: give at least one")
    scenarios = tuple(_scenario(i, s, base_design, path.parent) for i, s in enumerate(scen))
    if len({s.label for s in scenarios}) != len(scenarios):
        raise SweepFileError("two scenarios have the same label: give each a label")

    report = raw.get("report", {})
    objectives = report.get("objectives", ["peak_P_MPa", "saturated_s"]) \
        if isinstance(report, dict) else None
    from hcvt_mj.io.sweep_table import METRICS
    if (not isinstance(objectives, list) or len(objectives) != 2
            or any(o not in METRICS for o in objectives)):
        raise SweepFileError(f"report.objectives must be two of {', '.join(METRICS)}")

    name = raw.get("name", path.stem)
    if not isinstance(name, str):
        raise SweepFileError("name must be a string")
    force = raw.get("force", False)
    if not isinstance(force, bool):
        raise SweepFileError("force must be true or false")
    dt = raw.get("dt")
    if dt is not None and not (_number(dt) and dt > 0):
        raise SweepFileError(f"dt must be a positive number of seconds, got {dt!r}")
    n_designs = math.prod(len(p.values) for p in parameters) if method == "grid" else samples
    return Sweep(name=name, source=path, vehicle=vpath, config=config,
                 strategy=tuple(strategy.items()), rules=tuple(r for r in RULES if r in rules),
                 method=method, samples=n_designs, seed=seed, parameters=parameters,
                 scenarios=scenarios, objectives=(objectives[0], objectives[1]), force=force,
                 dt=None if dt is None else float(dt), losses=losses,
                 plate_bandwidth=None if plate is None else float(plate), base=base)
