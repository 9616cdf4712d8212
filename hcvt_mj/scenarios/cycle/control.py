"""The drive cycles' controllers: the driver, the ratio strategies and the powertrain's feet and hands.

They run inside ``mj_step``, in the ``hcvt.cycle_control`` plugin (``plugin/cycle_control.c``),
once per control period :data:`CONTROL_DT`; this module holds their settings (the numbers live
here once and reach the plugin as its config, :func:`add_controller`) and the plugin's inputs
(:data:`USERDATA`). SI units (rad/s, N m, N, m/s).

* The driver: the tractive force it asks for, F = F_road(v) + m_eff a + m ki I, with the
  acceleration a = (v_ref(t + T_p) - v) / T_p toward the schedule's speed ``T_p`` seconds ahead
  (preview, :data:`PREVIEW`) and the integral I of the present speed error (frozen at a stop).
* Ratio strategies (which gear, which swash plate, which engine speed): the stock truck's
  (the manual driver's upshift speeds, the vehicle file's ``gearbox.upshift_mph``, a downshift
  :data:`DOWNSHIFT_BAND_MPH` below, and a kick-down where the gear's full load cannot give the
  demand, :data:`KICKDOWN_RELEASE`; we = nd Nt w, Eq. 26 without the CVT's path); the CVT's
  ``paper`` (Eq. 44 gears with the ramp's hysteresis, Eq. 43 swash plate: the engine held at weo
  wherever alpha can) and ``efficient`` (gear and alpha that put the engine at the speed where the
  power the driver asks for costs least fuel on the map: the optimal operating line,
  :func:`operating_line`, or with the line ``losses`` (:data:`LINES`) the one that counts the
  transmission's own losses, :func:`operating_table`; within alpha's range, and above the fuel cut
  where it asks for none, :func:`overrun_speed`; its gear choice's settings below).
* The powertrain: the state machine of clutch, brakes, idle controller and shifts:
  ``stop`` (brakes hold the car, declutched, engine idling), ``launch`` (clutch slipping at the
  torque the driver asks for; from standstill the engine held at a launch speed, :data:`LAUNCH_RPM`
  with the demand and at least the speed whose full load gives it; rolling after a shift at the
  gearbox side's speed, so that the clutch locks as soon as the engine matches it,
  :data:`SLIP_LOCK`), ``drive`` (clutch locked, the
  engine's torque is the driver's demand through the overall ratio, closed throttle and the
  brakes for the rest when slowing: brake blending; in the CVT plus the flywheel's torque of the
  ratio's change, J w dratio/dt, so that the line carries the driver's demand and not the
  flywheel's as well, and the CVT's stroke is set from the car's speed v / R, not from the driven
  wheels', which ring on their tyres), ``shift`` (declutched, the engine
  rev-matched to the new gear, then slipped in on the clutch), ``neutral`` (rolling declutched at
  low speed).
"""

from __future__ import annotations

import functools
import math

from hcvt_mj.model.clutch import FRONT_BRAKE_SHARE
from hcvt_mj.paper.params import Design
from hcvt_mj.paper.ramp_study import UPSHIFTS
from hcvt_mj.quasistatic.driveline import line_torque_limit

PREVIEW = 0.6              # s, the driver looks this far ahead on the schedule
DRIVER_KI = 0.5            # 1/s^2, integral of the speed error per unit mass
# the manual driver's upshift speeds: the vehicle file's [gearbox] upshift_mph (Design.upshift_speeds)
DOWNSHIFT_BAND_MPH = 3.0   # a downshift waits until this far below the upshift speed
# The stock driver's kick-down: where the engine torque the driver's demand asks in the present
# gear is more than that gear's full load at its speed, one gear down (unless the engine would
# pass its rated-power speed there); an upshift waits while the gear above could not give the
# demand within this share of its full load (unless the gear it holds passes the rated speed). AN ESTIMATE, no source (a manual driver's habit,
# not a regulation's): 0.85 leaves a 15 % band between the gear that cannot and the one that
# can, against the driver's integral term's swing. Without it the realistic (EPA-style) truck
# on the map's own full load missed HWFET's trace for 49.9 s and UDDS's for 11.6 s in 5th.
KICKDOWN_RELEASE = 0.85
# s: the kick-down waits until the demand has been above the gear's full load this long (the
# pedal floored and the car not answering; AN ESTIMATE). Without it the demand's rise after each
# declutched upshift (the car loses speed in the gap) kicked the gear straight back down: HWFET
# 132 shifts, 31 a minute at 70 km/h between 3rd and 4th
KICKDOWN_DELAY = 1.5
MPH = 0.44704
IDLE_KP, IDLE_KI = 2.0, 10.0        # N m per rad/s, N m per rad: the idle speed loop
# engine speed held while the clutch slips from standstill: light, full demand (an estimate). Not
# after a shift: with it the efficient strategy's slip-ins rode the clutch for up to 20 s at
# 37-48 km/h (the gearbox side at 1100 rpm, the engine held at 1200+): UDDS 108 slip-ins, 117.6 s,
# 110.7 kJ in the clutch (the stock truck's 12.6 kJ); there the engine follows the gearbox side
LAUNCH_RPM = (1200.0, 2000.0)
RPM = math.pi / 30.0
# rad/s: lock the clutch once the slip speed is below this. Locking snaps the engine onto the
# gearbox's speed within a step: at 8 rad/s that impulse (J 8 rad/s = 1.6 N m s) spiked the CVT's
# line to 1.6 Pmax; the friction itself sticks at creep speeds (< 1 rad/s below 80 N m)
SLIP_LOCK = 1.5
NEUTRAL_MARGIN = 1.15      # declutch once the locked engine would turn slower than this x idle
BRAKE_HOLD = 2000.0        # N m over the four wheels at a stop (the flat road needs none)
SHIFT_TIMEOUT = 1.5        # s: engage slipping if not rev-matched by then
SHIFT_SLIP_IN = 0.2        # s: ... or from then on if within 25 % of the new gear's speed
SYNC_TIME = 0.1            # s, time constant of the rev-matching
CLUTCH_LAUNCH_MAX = 1.5    # x peak engine torque: the slipping clutch's largest capacity
# N m/s: on the CVT's compressible line the slipping clutch's capacity rises at most this fast (a
# slip-in of 162 N m takes 0.27 s). AN ESTIMATE, no source: with the capacity stepped from 0 to
# the driver's demand at the slip-in after a shift, the line (already near P_MARGIN Pmax) opened
# its relief valve on UDDS (0.39 s paper, 1.76 s efficient); with this rate and the engine's
# active damping (ENGINE_DAMPING) it opens on none of UDDS, HWFET and US06, the fuel within 0.7 %
# of the stepped slip-in's. On the rigid line too (the paper config), and through the lock: in
# drive the engine's torque rises at most this fast from the capacity it locked at. There the
# step at the lock rang the drive line's torsional mode (flywheel against the car on its tyres,
# about 80 ms) to twice its size: on UDDS the line reached 1.17 Pmax at 1270.7 s. The stock truck
# keeps the step.
SLIP_IN_RATE = 600.0
P_MARGIN = 0.95            # the CVT's torque cap at this x Pmax: room for the wheels' spin-up and
                           # the speed loop's ripple (at 1.0 the UDDS peak reached 1.011 Pmax)


# The efficient strategy's gear choice: a hysteresis band on the engine speed and a hold against
# hunting.
# A gear gives the engine the target speed where its alpha can, else the nearest it can (alpha
# held at -1 or +1): we_g (Eq. 26, D = 1 - k alpha in [1 - k, 1 + k]).
#
# * keep the present gear while we_g is within SPEED_BAND b of the target,
#   we_target / (1 + b) <= we_g <= (1 + b) we_target;
# * a shift back against the last one (A B A, hunting) waits until HOLD_TIME after that shift,
#   while we_g stays between 0.9 x W_FLOOR and the rated-power speed, however far from the target;
#   a shift on in the same direction (the stroke run out as the car keeps speeding up or slowing
#   down) or the first after a launch goes at once. A reach (a shift back at once where we_g is
#   more than 15 % off the target) burned more on MuJoCo's realistic car (UDDS 1.0745 against
#   1.0728 L, HWFET 1.3453 against 1.3392 L; the paper config's UDDS the same to 0.01 %), and
#   before the power filter's rise was taken at once it let a 2nd -> 1st follow each launch's
#   1st -> 2nd within 0.6 s (the line at 1.04 Pmax, paper config);
# * else shift into the gear whose alpha holds the target nearest its middle (the least |alpha|):
#   from there the target can move by the most before the next shift (a factor 1 / (1 - k) = 1.33
#   up or 1 + k = 1.25 down from the middle), and the hydrostat carries the least flow (Eqs.
#   9-11); where no gear can hold it, one gear towards it;
# * and that shift only where it pays for itself: the fuel it saves over SHIFT_HORIZON more than
#   its cost, unless the present gear cannot carry the demand (SHIFT_HORIZON below).
#
# The target follows the power the driver asks for (a rise at once, a fall low-passed over
# POWER_TIME, so shifts follow the trend), moving at most OOL_RATE per second so the flywheel's
# inertia does not eat the power. This flat map's least-fuel line jumps with the power (1100 rpm at 4 kW, 2140 rpm at 10 kW, 1790 rpm
# at 15 kW, on the map's own full load), so on the city cycle the target swings across a gear's edge every few seconds. The
# first rule (shift as soon as alpha cannot hold the target, into the nearest gear that can, at
# least 3 s in a gear) shifted 161 times on UDDS, each shift declutched for 0.2 s or more, with the
# flywheel's rev-matching and the clutch's slip-in. Within 5 % of the optimal line's speed the
# scaled map's fuel rate at the same power is at most 2.2 % above the line's from 4 to 15 kW (2.17 %
# at 6 kW; 3.1 % at 20 kW; tests/test_cycle_strategy.py), the price of not
# shifting. So a target that wanders by less than b around a gear's edge never shifts, one that
# leaves the band shifts once into the middle gear, and no shift back comes within HOLD_TIME of
# the last one. The earlier rule held every
# gear HOLD_TIME whatever the target, its clock restarted at each look out of the band: after a
# launch the car kept 1st to 2834 rpm (paper config, UDDS 408 s) where the line asked about 2000,
# and slowing down it kept a gear whose stroke had run out until the engine fell below the
# neutral margin and declutched (idling, where a lower gear keeps it on its fuel cut).
# rad/s per s. A slower target follows the line's jumps with the power with fewer shifts and
# burned less on UDDS (with the 0.1 s filter, `hcvt cycle udds --strategy efficient [--config
# realistic]`: 150 0.8082 / 1.0696 L, 75 0.8056 / 1.0628, 40 0.8055 / 1.0585, paper / realistic
# config, all valid), but below 150 the car's positive tyre work falls short of Eq. 1's on its own
# trace by more than the 1 % the energy accounting allows (UDDS 0-130 s, paper config: -0.50 % at
# 150, -0.76 % at 100, -0.93 % at 75, -1.03 % at 40; tests/test_cycle.py), which is not
# understood; so 150 stays until it is (300: the paper drive outside validity)
OOL_RATE = 150.0
# rad/s per s: the optimal CVT's engine speed (the feed-forward's ramp and the stroke's speed,
# OptimalTarget) moves at most this fast. The bound changes its speed once a second and spreads
# the flywheel's energy over it; followed faster the car's flywheel took more than the bound
# charged, slower it leaves the bound's second-to-second swings (its pulsing) that the car pays
# more for than it gets (`hcvt cycle udds|hwfet --strategy optimal [--config realistic]`, over
# the bound: at 150 UDDS +5.52 / +4.02 %, HWFET +1.34 / +0.62 %; at 60 +5.06 / +3.55 %, +1.09 /
# +0.56 %; at 40 +5.14 / +3.59 %, +0.97 / +0.51 %, paper / realistic config, every drive valid;
# the twin at 25: HWFET +0.90 / +0.56 %, UDDS +5.09 / +4.45 %, worse)
OPTIMAL_RATE = 40.0
W_FLOOR = 1100.0 * RPM     # rad/s, the lowest target speed
# s, low-pass of a falling power the driver asks for; a rising one is taken at once. With the
# rise low-passed too, the target lagged each launch's demand: the gear went up into 2nd at 1100
# rpm on its full load, then the target climbed at OOL_RATE and the flywheel's torque fell to the
# line (MuJoCo UDDS, paper config: 1.03-1.07 Pmax after six launches, outside validity); taken
# at once, the UDDS peak is 0.87 Pmax (paper config) and 0.90 Pmax (realistic), and the twin's
# time short of the demand on UDDS fell from 21 to 8 s (paper) and 58 to 19 s (realistic), for
# 0.4 % more fuel on the twin (paper config). The fall's low-pass was 1 s; over 0.1 s (ten
# control periods) the target leaves a fallen power's speed sooner, and the MuJoCo car burned
# less on every drive (`hcvt cycle CYCLE --strategy efficient [--config realistic]`): UDDS 0.8130
# -> 0.8082 L (paper config), 1.0728 -> 1.0696 L (realistic), HWFET 0.9160 -> 0.9154 L and
# 1.3392 -> 1.3361 L, all valid (0.5 s: UDDS 0.8103 / 1.0712 L; 2 s: 0.8163 / 1.0775 L); the
# UDDS gear changes rose from 149 / 156 to 152 / 172
POWER_TIME = 0.1
HOLD_TIME = 3.0            # s, a shift back waits this long after the last shift (no hunting)
SPEED_BAND = 0.05          # the engine within 5 % of the target speed: no shift
# The shift's cost in the gear choice (plugin ShiftPays, ShiftCost, FuelRate; the twin's
# _Strategy.shift_pays). A shift out of the band goes only where the fuel it saves over
# SHIFT_HORIZON, the rate at the present gear's speed we_now less the rate at the new gear's
# we_new for the power the driver asks for (the closed throttle's motoring torque where he asks
# for none), is more than its cost; unless the present gear cannot carry the demand (its full
# load at we_now, or the line's cap, wheel_torque_max, at the wheel speed) or its engine is below
# NEUTRAL_MARGIN x idle or above the rated speed: then it shifts as without the cost. The cost,
# AN ESTIMATE (the plugin's shift: kShift, then the slip-in of LaunchSpeed rolling):
# * the declutched gap: SHIFT_SLIP_IN s at the fuel model's no-load rate at we_now (the upper
#   side: an upshift's gap on the closed throttle burns nothing above the fuel cut, and under a
#   Willans line the demand the gap defers costs the same later);
# * the flywheel's rev-match, J |we_new^2 - we_now^2| / 2 (J the engine's inertia), lost to the
#   engine's friction or bought with fuel;
# * the slip-in's clutch work: the slip the gap leaves (the rev-match's exponential over
#   SYNC_TIME, or its torque's limit, the motoring torque down and the full load up, after
#   SHIFT_SLIP_IN s) taken off the flywheel, J slip^2 / 2, plus the demand's torque T = P /
#   we_new through the clutch while its capacity rises to it at SLIP_IN_RATE and the slip falls
#   to none, T slip (T / SLIP_IN_RATE) / 2;
# the works at the fuel per joule of the engine's marginal efficiency (fuel_per_joule: the fuel
# model's light-load rule, its least from idle to the rated speed: 0.254 on the Ranger's map, at
# the rated speed; 0.38, the indicated bound's, below 4200 rpm, so the upper side of the cost;
# with 0.38 the UDDS figures below were 0.8311 L at 3 s and 0.8083 L at 20 s, paper config).
# Sources: the plugin's own shift (its timing and torques), the fuel model (hcvt_mj.paper.fuel),
# the flywheel's kinetic energy; no measured shift fuel of a real powertrain. About 0.07-0.17 g
# a shift on UDDS's speeds, against 0.3-0.6 g saved over 20 s at light load.
# The horizon: at HOLD_TIME (3 s) the rule refused the upshifts of an accelerating car in a low
# gear (the rev-match grows with the speed gap as fast as the saving, J w against T_f H): UDDS
# 0.9136 L (paper config, 87 gear changes) against 0.8082 L without the cost, the engine up to
# 4500 rpm; 6 s 0.8092 L. From 8 s on it is neutral, MuJoCo (`hcvt cycle CYCLE --strategy
# efficient [--config realistic]`, L, paper / realistic config; without the cost UDDS 0.8082 /
# 1.0696, HWFET 0.9154 / 1.3361, gear changes 152 / 172 and 10 / 16): 8 s UDDS 0.8085 / 1.0700,
# 10 s 0.8084 / 1.0714 (HWFET 0.9154 / 1.3375), 12 s 0.8082 / 1.0706 (HWFET 0.9154 / 1.3362),
# 15 s 0.8081 / 1.0706, 20 s 0.8083 / 1.0702 (146 / 165 gear changes; HWFET 0.9154 / 1.3362,
# 10 / 16), all valid: within 0.2 % of the drives without it, none nearer the bound. 20 s is
# about twice UDDS's mean time between gear changes (9 s), the saving's likely life. Without
# the rev-match in the cost the 3 s horizon too was neutral (UDDS 0.8087 / 1.0720 L): the
# shifts' own cost is not where UDDS's gap to its bound lies. (The other horizons' figures came
# from the same command with this setting changed before the run, the one without the rev-match
# from a build of the plugin without it: not from a command in the repository.)
SHIFT_HORIZON = 20.0      # s, the shift's fuel saving counted over this long
# the fuel rate's table for the shift's cost (fuel_grid): speeds x torques, regular; about 50 rpm
# and 3.5 N m apart for the Ranger. Bilinear on it the rate is within 0.8 % of the model's at 99 %
# of the points below the full load (2.4 % at most, at the map's lowest torque column's kink)
FUEL_GRID = (82, 61)
OOL_POWER_STEP = 500.0     # W, the optimal line's table: one speed per this much power
# rpm above the engine's fuel-cut speed (the vehicle file's fuel_cut_rpm): the efficient target
# where the driver asks for no power (coasting, braking). At W_FLOOR (1100 rpm, below the cut) the
# closed throttle burned the idle's fuel per revolution while the car slowed: on UDDS (paper
# config, the twin) 5.4 % of the fuel in 187 s; with the target at the cut + 100 rpm the twin's
# UDDS fuel fell 2.6 % (+200 rpm: 2.7 %; at 1700 rpm it rose, the shifts to reach it). The margin
# is room for the engine's speed ripple about the target (an estimate)
OVERRUN_MARGIN_RPM = 100.0

STATES = ("stop", "launch", "drive", "shift", "neutral")
# "optimal" (either car): the fuel bound's schedule (hcvt_mj.bound.optimum) as feed-forward,
# its gear and engine speed per step (hcvt_mj.bound.feedforward); the driver closes the
# speed loop, the powertrain's state machine is the others' (plugin/cycle_control.c, OptimalGear,
# OptimalAlpha)
STRATEGIES = ("paper", "efficient", "optimal")
CONTROL_DT = 0.01          # s: the controllers at 100 Hz, as the ramp's (docs/cycles.md)
PLUGIN_NAME, INSTANCE = "hcvt.cycle_control", "cycle_control"
MAX_GEARS = 8              # the plugin's tables (kMaxGears)
# mjData.userdata, the plugin's inputs (plugin/cycle_control.c): the schedule at the next update,
# run or dormant, the strategy, the stock truck's upshift wheel speeds; the optimal strategy's
# feed-forward at the next update (gear, 0-based or -1 for none; engine speed, rad/s)
V_REF, V_AHEAD, STOPPING, ARMED, STRATEGY, UPSHIFT = range(6)
FF_GEAR = UPSHIFT + MAX_GEARS - 1
FF_WE = FF_GEAR + 1
USERDATA = FF_WE + 1
ROW = 34                   # the sample row's length at the start of plugin_state


def stock_upshifts(design: Design, upshift_mps: tuple[float, ...] | None = None) -> tuple[float, ...]:
    """The stock truck's upshift wheel speeds (rad/s): the vehicle file's (``gearbox.upshift_mph``,
    :attr:`~hcvt_mj.paper.params.Design.upshift_speeds`), or ``upshift_mps`` (m/s); ValueError
    unless one per gear change, or if the file gives none."""
    if upshift_mps is None and design.upshift_speeds is None:
        raise ValueError(f"{design.name}: the vehicle file gives no stock upshift speeds "
                         "(gearbox.upshift_mph)")
    up = tuple(design.upshift_speeds if upshift_mps is None else upshift_mps)
    if len(up) != len(design.gear_ratios) - 1:
        raise ValueError(f"the stock schedule needs {len(design.gear_ratios) - 1} upshift speeds "
                         f"for {len(design.gear_ratios)} gears, got {len(up)}")
    if not all(math.isfinite(x) and x > 0 for x in up) or list(up) != sorted(up):
        raise ValueError(f"the upshift speeds must be positive and rising, got {up}")
    return tuple(s / design.vehicle.tire_radius for s in up)


# The efficient strategy's operating line: at each power the LOWEST engine speed whose fuel rate
# is within OOL_FUEL_SHARE of the least (the map's flat valley: the least-fuel speed itself jumps
# with the power, 1340 rpm at 4.5 kW, 2200 at 10.5 kW, 1800 at 12.5 kW, and each jump costs a
# shift or the flywheel's energy) and whose torque is at most OOL_RESERVE of the full load there
# (room for the driver's next demand while the target slews at OOL_RATE; where no speed within the
# share has it, the least-fuel speed). AN ESTIMATE, no source: on the twin's UDDS, with the power
# filter's rise still low-passed (POWER_TIME below), the line of least fuel itself burned 5.9 %
# (paper config) and 4.7 % (realistic) above the bound, this one 4.5 % and 3.7 % (HWFET 1.2 / 0.8 %
# against 0.6 / 0.3 %); a share of 2 % missed the driver's demand longer (realistic UDDS 72 s
# against 56 s), a reserve of 0.8 too (realistic HWFET 98 s, none 203 s, against 88 s at 0.7).
# On MuJoCo, with the filter below: UDDS 8.0 -> 6.9 % (paper) and 7.6 -> 6.6 % (realistic)
OOL_FUEL_SHARE = 0.01
OOL_RESERVE = 0.7
OOL_GRID = 200            # speeds from W_FLOOR to the rated-power speed, as lowest_bsfc_point's
# the efficient strategy's operating lines: the engine's own (by power, :func:`operating_line`, the
# default) and the one that counts the transmission's own losses (by wheel speed and power,
# :func:`operating_table`, below)
LINES = ("engine", "losses")


@functools.lru_cache(maxsize=8)
def operating_line(engine) -> tuple[float, ...]:
    """The efficient strategy's target engine speeds (rad/s) for the powers OOL_POWER_STEP,
    2 OOL_POWER_STEP, ... up to the rated power of ``engine`` (a design's frozen [engine]): on
    :data:`OOL_GRID` speeds from :data:`W_FLOOR` to the rated-power speed, the lowest whose fuel
    rate on the scaled map is within :data:`OOL_FUEL_SHARE` of the least and whose torque is
    within :data:`OOL_RESERVE` of the full load (else the least-fuel speed; the rated-power speed
    where none gives the power). Kept per engine: every CVT cycle model's build asks for it."""
    import numpy as np

    from hcvt_mj.paper.fuel import FuelModel

    fuel = FuelModel(engine)
    w = np.linspace(W_FLOOR, engine.max_power_speed, OOL_GRID)
    full = fuel.full_load(w)
    out = []
    for k in range(1, int(engine.max_power / OOL_POWER_STEP) + 1):
        T = OOL_POWER_STEP * k / w
        if not np.any(T <= full):
            out.append(float(engine.max_power_speed))
            continue
        rate = np.where(T <= full, fuel.rate(w, T), np.inf)
        good = np.flatnonzero((rate <= (1.0 + OOL_FUEL_SHARE) * rate.min()) & (T <= OOL_RESERVE * full))
        out.append(float(w[good[0]] if good.size else w[int(np.argmin(rate))]))
    return tuple(out)


# The operating line with the transmission's own losses (:func:`wheel_line`, :func:`operating_table`),
# the efficient strategy's LINES "losses" (``hcvt cycle ... --line losses``); the default, "engine",
# is the engine's own line above (:func:`operating_line`), one row for every wheel speed, since the
# losses' line measured no better (below) and costs the twin a table per design.
# By wheel power first: for each wheel speed of a grid and each wheel power (OOL_POWER_STEP
# apart), the engine speed whose ENGINE fuel rate for that wheel power is least over the design's
# gears x OOL_STROKES strokes, through the quasi-static drive line with the config's losses
# (hcvt_mj.paper.losses, (L1)-(L7), as the twin and the bound have them), by the rules above: the
# lowest speed within OOL_FUEL_SHARE of the least whose engine torque is within OOL_RESERVE of the
# full load (else the least-fuel one), the line within P_MARGIN Pmax, the engine between W_FLOOR
# and the rated-power speed and within its full load. The speed is the stroke's kinematic one
# (Eq. 26: the strategy's alpha for it is that stroke; the leaking line turns the engine a little
# off it). Where no gear and stroke carries the power (at rest, at a low wheel speed below W_FLOOR
# in 1st at full stroke, beyond the cap or the full load), the engine's own line at that power
# (:func:`operating_line`). With ideal parts (the paper config) the engine's power is the wheel
# power and the line is the engine's own on the speeds the strokes reach, within Pmax.
# Then by the driver's power as the plugin has it: the driver's F v is not the tyres' power but
# the engine's at Eq. 26's speed (the plugin's engine torque is the driver's wheel torque F R over
# the overall ratio, and the driver's integral makes up the losses: on HWFET's cruise, realistic
# config, F v 16.7 kW, the engine 16.8 kW, the tyres 14.4 kW), so the plugin's table at the
# driver's power p is the line's speed at the least wheel power whose request (the chosen
# stroke's engine torque times its speed) reaches p. Looked up by the wheel power, the same line
# counted the losses twice: MuJoCo HWFET realistic 1.353 L against 1.3361 (+1.3 %), the engine
# 100-130 rpm above the engine's line's at 18-27 kW for the same losses. The twin's power is its
# wheel power (its engine gives the losses on top), which it looks up in the same table.
# Measured (`hcvt cycle CYCLE --strategy efficient [--config realistic] [--line losses]`, 21
# strokes), against the engine's own line: UDDS 0.80829 -> 0.80852 L (paper config, 146 -> 144
# gear changes), 1.07024 -> 1.07016 L (realistic, 165 -> 160); HWFET 0.91545 -> 0.91565 L,
# 1.33624 -> 1.33691 L (realistic, +0.05 %), every drive valid; the twin (`--model quasistatic`)
# UDDS realistic 1.06783 -> 1.07018 L, HWFET 1.33379 -> 1.33203 L. (An earlier build of the same
# line, before the shift's cost and the overrun: UDDS realistic 1.0696 -> 1.0678 L, -0.17 %; its
# grids below were chosen then, on those drives.)
# The losses barely move the fuel: at 5-20 m/s and 2-20 kW the line's speeds are -15 to +23 % off
# the ideal parts' line (one entry in five by more than 5 %), but the map's valley is flat and
# the drive line's losses move little with the stroke (on HWFET realistic the meshes' and the
# hydrostat's losses 1155.7 / 503.1 kJ -> 1155.3 / 501.7 kJ).
OOL_WHEEL_TOP = 40.0      # m/s: the table's top wheel speed (US06 reaches 35.9 m/s)
# m/s between the table's wheel speeds, interpolated linearly between them (a nearest entry would
# step the target at each midpoint as the car speeds up, and the steps cost shifts): the losses
# move the best speed slowly with the wheel speed (the spin drags with its square, the
# hydrostat's share with the stroke the wheel speed asks). Every 5 m/s: UDDS / HWFET realistic
# 1.0684 / 1.3377 L against 1.0678 / 1.3368 L at 2.5 m/s
OOL_WHEEL_STEP = 2.5
# strokes over alpha in [-1, 1] for each gear: 0.1 apart, 2.5-4 % of the engine speed (Eq. 26,
# k = 0.25). MuJoCo realistic, UDDS / HWFET: 21 strokes 1.0678 / 1.3368 L, 31 1.0701 / 1.3363 L,
# 41 1.0700 / 1.3361 L (the engine's line: 1.0696 / 1.3361 L): no finer grid is better on both,
# and each table costs the twin's batches one build per design (about 0.07 s at 21 strokes, 0.18 s
# at 41)
OOL_STROKES = 21
LINE_ITERATIONS = 4       # the leaking line's fixed point, as the twin's (hcvt_mj.twin.forward)


def line_wheel_speeds(tire_radius: float):
    """rad/s: the table's wheel speeds, 0, OOL_WHEEL_STEP, ... OOL_WHEEL_TOP (m/s) / tyre radius."""
    import numpy as np

    n = int(round(OOL_WHEEL_TOP / OOL_WHEEL_STEP))
    return np.arange(n + 1) * (OOL_WHEEL_STEP / tire_radius)


@functools.lru_cache(maxsize=8)         # (operating_table keeps its result per design)
def wheel_line(engine, gear_ratios: tuple[float, ...], tire_radius: float, ratios, hydrostat,
               losses=None):
    """The line by wheel power: (speeds, requests), each of shape (wheel speeds, powers). At the
    wheel speeds :func:`line_wheel_speeds` and the wheel powers OOL_POWER_STEP, 2 OOL_POWER_STEP,
    ... up to ``engine``'s rated power, the rule of the comment above over the gears
    ``gear_ratios`` x :data:`OOL_STROKES` strokes of the design's ``ratios`` (as built) and
    ``hydrostat`` through (L1)-(L7) with the loss set ``losses``
    (:class:`hcvt_mj.paper.loss_sets.LossSet`, as :func:`hcvt_mj.quasistatic.driveline.config_losses`
    gives it; None: ideal parts): the chosen stroke's kinematic speed (rad/s) and the driver's
    power that asks for it (W: the engine's torque there times that speed, the plugin's F v;
    the wheel power itself where the entry is the engine's own line). Kept per design and loss
    set (read-only arrays)."""
    import numpy as np

    from hcvt_mj.paper.fuel import FuelModel
    from hcvt_mj.paper.losses import MeshLosses, lossy_shafts_from_wheel
    from hcvt_mj.paper.wilson import Losses, leakage_coefficient

    units, meshes = (Losses(), MeshLosses()) if losses is None else (losses.units, losses.meshes)
    fuel = FuelModel(engine)
    W = line_wheel_speeds(tire_radius)
    n_p = int(engine.max_power / OOL_POWER_STEP)
    Pw = OOL_POWER_STEP * np.arange(1, n_p + 1)
    Nt = np.asarray(gear_ratios, float)
    A = np.linspace(-1.0, 1.0, OOL_STROKES)
    r, hs = ratios, hydrostat
    lo, hi = W_FLOOR, engine.max_power_speed
    # Eq. 26: the kinematic engine speed of each (wheel speed, gear, stroke)
    D = 1.0 - r.K * (hs.Vp / hs.Vm) * A[None, None, :]
    kin = W[:, None, None] * r.nd * Nt[None, :, None] / (r.P1 * D)
    # the candidates whose engine can turn between the floor and the rated speed: the leaking
    # line turns it off Eq. 26 by Nt nr nh Kleak |P| / (Vm P1 D) (hcvt_mj.paper.leakage), at most
    # that at P_MARGIN Pmax (1 % more: the fixed point's pressure against the speeds'; at 2.5 m/s
    # and 5 kW the slip turns the engine at the floor's 1100 rpm where Eq. 26 gives 1011 rpm)
    slip = (1.01 * Nt[None, :, None] * r.nr * r.nh * leakage_coefficient(hs.Vp, hs.Vm, units)
            * P_MARGIN * hs.Pmax / (hs.Vm * r.P1 * D))
    ii, gg, aa = np.nonzero((W[:, None, None] > 0) & (kin + slip >= lo) & (kin - slip <= hi))
    speeds = np.broadcast_to(np.asarray(operating_line(engine), float)[:n_p], (W.size, n_p)).copy()
    requests = np.broadcast_to(Pw, (W.size, n_p)).copy()
    if ii.size:
        # the points that may pass (the rest surely fail, left out of the closed form: the engine
        # gives at least the wheel power, so the wheel power within the full-load power at the
        # fastest the slip can turn it; the line's pressure within the margin, the ideal line's
        # Eq. 30 pressure within 1 / 0.8 of it: the losses between the wheels and the motor are
        # a few %)
        w = np.broadcast_to(W[ii][:, None], (ii.size, n_p))
        P = np.broadcast_to(Pw[None, :], w.shape)
        up = (kin + slip)[ii, gg, aa][:, None]
        T = P / (2.0 * w)
        maybe = (P <= up * fuel.full_load(up)) & (T <= P_MARGIN * line_torque_limit(r, hs) / 0.8)
        m = np.nonzero(maybe)
        s = lossy_shafts_from_wheel(w[m], T[m], A[aa][m[0]], Nt[gg][m[0]], r, hs, units, meshes,
                                    iterations=LINE_ITERATIONS)
        we, Te = s.shafts.we, s.shafts.Te
        full = fuel.full_load(we)
        good = (we >= lo) & (we <= hi) & (Te <= full) & (np.abs(s.P) <= P_MARGIN * hs.Pmax)
        ok = np.zeros(w.shape, bool)
        ok[m] = good
        rate = np.full(w.shape, np.inf)
        rate[m] = np.where(good, fuel.rate(np.clip(we, lo, hi), np.where(good, Te, 0.0)), np.inf)
        reserve = np.zeros(w.shape, bool)
        reserve[m] = Te <= OOL_RESERVE * full
        torque = np.full(w.shape, np.inf)
        torque[m] = Te
        speed = np.broadcast_to(kin[ii, gg, aa][:, None], rate.shape)
        start = np.flatnonzero(np.r_[True, ii[1:] != ii[:-1]])       # each wheel speed's rows
        count = np.diff(np.r_[start, ii.size])
        least = np.minimum.reduceat(rate, start, axis=0)             # (wheel speeds, powers)
        band = (rate <= (1.0 + OOL_FUEL_SHARE) * np.repeat(least, count, axis=0)) & reserve & ok
        lowest = np.minimum.reduceat(np.where(band, speed, np.inf), start, axis=0)
        cheapest = ok & (rate == np.repeat(least, count, axis=0))
        best = np.minimum.reduceat(np.where(cheapest, speed, np.inf), start, axis=0)
        use_band = np.isfinite(lowest)
        pick = np.where(use_band, lowest, best)
        chosen = np.where(np.repeat(use_band, count, axis=0), band, cheapest) & (
            speed == np.repeat(pick, count, axis=0))
        Te_pick = np.minimum.reduceat(np.where(chosen, torque, np.inf), start, axis=0)
        rows = ii[start]
        found = np.isfinite(pick)
        speeds[rows] = np.where(found, pick, speeds[rows])
        requests[rows] = np.where(found, Te_pick * pick, requests[rows])
    speeds.setflags(write=False)
    requests.setflags(write=False)
    return speeds, requests


@functools.lru_cache(maxsize=2048)
def operating_table(engine, gear_ratios: tuple[float, ...], tire_radius: float, ratios, hydrostat,
                    losses=None):
    """The efficient strategy's target engine speeds (rad/s), shape (wheel speeds, powers): at the
    wheel speeds :func:`line_wheel_speeds` and the driver's powers (the plugin's F v: the
    engine's at the ideal ratio) OOL_POWER_STEP, 2 OOL_POWER_STEP, ..., the speed :func:`wheel_line`
    chose for the least wheel power whose request reaches that power (the requests' running
    largest, bisect left: as the plugin looks the power up). Arguments: :func:`wheel_line`'s.
    Kept per design and loss set (a read-only array): every CVT cycle model's build and every
    design of the twin's batches asks for it."""
    import numpy as np

    speeds, requests = wheel_line(engine, gear_ratios, tire_radius, ratios, hydrostat, losses)
    n_p = speeds.shape[1]
    Pw = OOL_POWER_STEP * np.arange(1, n_p + 1)
    reach = np.maximum.accumulate(requests, axis=1)
    out = np.empty_like(speeds)
    for i in range(speeds.shape[0]):
        # (1e-9: with ideal parts a request is its wheel power to round-off, taken as reached)
        j = np.minimum(np.searchsorted(reach[i], Pw * (1.0 - 1e-9), side="left"), n_p - 1)
        out[i] = speeds[i, j]
    out.setflags(write=False)
    return out


def design_table(design: Design, losses=None):
    """:func:`operating_table` of ``design`` (its engine, gearbox, tyre, as-built ratios and
    hydrostat) with the loss set ``losses``."""
    return operating_table(design.engine, tuple(design.gear_ratios), design.vehicle.tire_radius,
                           design.ratios("as_built"), design.hydrostat, losses)


def check_line(line: str, transmission: str | None = None, strategy: str | None = None) -> None:
    """ValueError (one line) unless ``line`` is one of :data:`LINES` and, given the drive's
    ``transmission`` and ``strategy``, a line other than the default is asked of the CVT's
    efficient strategy, the one that has it."""
    if line not in LINES:
        raise ValueError(f"unknown operating line {line!r}; expected one of {LINES}")
    if line != LINES[0] and strategy is not None and (transmission != "cvt" or strategy != "efficient"):
        raise ValueError(f"--line {line} is the CVT's efficient strategy's; this drive is the "
                         f"{transmission} car's {strategy} strategy")


def overrun_speed(engine) -> float:
    """rad/s: the efficient strategy's target where the driver asks for no power, the engine's
    fuel-cut speed plus :data:`OVERRUN_MARGIN_RPM`."""
    return engine.fuel_cut_speed + OVERRUN_MARGIN_RPM * RPM


@functools.lru_cache(maxsize=8)
def fuel_grid(engine) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """The efficient gear choice's fuel rates of ``engine`` (a design's frozen [engine]): the fuel
    model's own rate (:meth:`hcvt_mj.paper.fuel.FuelModel.rate`, its one source) on
    :data:`FUEL_GRID` regular speeds from idle to the rated-power speed and torques from minus the
    motoring torque to the peak torque: (speeds rad/s, torques N m, rates kg/s speed-major), the
    plugin's bilinear table. Kept per engine."""
    import numpy as np

    from hcvt_mj.paper.fuel import FuelModel

    fuel = FuelModel(engine)
    w = np.linspace(engine.idle_speed, engine.max_power_speed, FUEL_GRID[0])
    T = np.linspace(-fuel.motoring_torque, engine.max_torque, FUEL_GRID[1])
    rate = fuel.rate(w[:, None], T[None, :])
    return (tuple(float(x) for x in w), tuple(float(x) for x in T),
            tuple(float(x) for x in rate.ravel()))


def fuel_per_joule(engine) -> float:
    """kg/J: the fuel of a joule of work at ``engine``'s marginal efficiency (the fuel model's
    light-load rule, :meth:`hcvt_mj.paper.fuel.FuelModel.marginal_efficiency`), its least from
    idle to the rated-power speed: the shift cost's flywheel and clutch work."""
    import numpy as np

    from hcvt_mj.paper.fuel import FuelModel

    w = np.asarray(fuel_grid(engine)[0])                  # the fuel table's speeds
    eta = float(np.min(FuelModel(engine).marginal_efficiency(w)))
    return 1.0 / (eta * engine.fuel_lhv)


@functools.lru_cache(maxsize=8)
def _full_load(engine) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The full-load table (speeds rad/s, torques N m) of ``engine``'s scaled map, kept per engine."""
    from hcvt_mj.paper.fuel import FuelModel

    w, T = FuelModel(engine).full_load_table
    return tuple(float(x) for x in w), tuple(float(x) for x in T)


def _text(x) -> str:
    """Config text: the shortest repr that reads back exactly; lists space-separated."""
    if isinstance(x, (list, tuple)):
        return " ".join(repr(float(v)) for v in x)
    return repr(float(x))


def plugin_config(design: Design, transmission: str, losses=None, line_losses=None) -> dict[str, str]:
    """The ``hcvt.cycle_control`` plugin's config for ``design``'s car with the ``transmission``
    (``cvt`` or ``stock``): this module's settings and the design's data, SI; ``losses``: the
    pump's and motor's (:class:`hcvt_mj.paper.wilson.Losses`) on the compressible line, for the
    leakage stroke of the active damping's kinematic speed (None: none); ``line_losses``: the
    efficient strategy's line with the transmission's own losses (:func:`operating_table`), the
    car's loss set (a :class:`hcvt_mj.paper.loss_sets.LossSet` as
    :func:`hcvt_mj.quasistatic.driveline.driven_losses` gives it; None: the engine's own line,
    :func:`operating_line`, one row for every wheel speed)."""
    from hcvt_mj.model.drivetrain import DIGEST_SIGN
    from hcvt_mj.paper.wilson import leakage_coefficient
    from hcvt_mj.scenarios.ramp.controllers import ENGINE_DAMPING, SHIFT_BAND

    e, veh = design.engine, design.vehicle
    if e is None:
        raise ValueError(f"{design.name}: no [engine] section")
    if len(design.gear_ratios) > MAX_GEARS:
        raise ValueError(f"the cycles' controller takes at most {MAX_GEARS} gears")
    full_w, full_T = _full_load(e)
    cfg = {
        "control_dt": CONTROL_DT, "mass": veh.mass,
        # the driver's feed-forward of the road load: its quadratic and constant terms; a
        # coast-down's linear B v (under 3 % of it at 50 mph for the Rangers) is left to the
        # driver's integral term
        "drag": veh.road_load.F2, "rolling": veh.road_load.F0, "tire_radius": veh.tire_radius,
        "gear_ratios": list(design.gear_ratios), "nd": design.nd, "max_torque": e.max_torque,
        "max_power": e.max_power, "motoring_torque": e.motoring_mep * e.displacement / (4.0 * math.pi),
        "idle_speed": e.idle_speed, "rated_speed": e.max_power_speed, "preview": PREVIEW,
        "driver_ki": DRIVER_KI, "idle_kp": IDLE_KP, "idle_ki": IDLE_KI,
        "launch_speed": [LAUNCH_RPM[0] * RPM, LAUNCH_RPM[1] * RPM], "slip_lock": SLIP_LOCK,
        "neutral_margin": NEUTRAL_MARGIN, "brake_hold": BRAKE_HOLD, "shift_timeout": SHIFT_TIMEOUT,
        "shift_slip_in": SHIFT_SLIP_IN, "sync_time": SYNC_TIME, "clutch_launch_max": CLUTCH_LAUNCH_MAX,
        "front_brake_share": FRONT_BRAKE_SHARE,
        "signs": [DIGEST_SIGN[j] for j in ("engine", "left_half_shaft", "right_half_shaft", "shaft3",
                                           "motor_shaft")],
        "downshift_band": DOWNSHIFT_BAND_MPH * MPH / veh.tire_radius,
        "kickdown_release": KICKDOWN_RELEASE, "kickdown_delay": KICKDOWN_DELAY,
        # the engine's full load: the scaled map's own column (hcvt_mj.paper.fuel), as a table
        "full_load_speeds": list(full_w), "full_load_torques": list(full_T),
        # either car's overrun (the efficient CVT's target at no power, the optimal strategy's
        # where it asks no gear either): above the fuel cut
        "w_overrun": overrun_speed(e),
        # the efficient CVT's band around its target; with the neutral margin, either car's
        # optimal schedule's lowest locked speed (hcvt_mj.scenarios.cycle.optimum.followable_limits)
        "speed_band": SPEED_BAND,
    }
    if transmission == "cvt":
        r, hs = design.ratios("as_built"), design.hydrostat
        fuel_w, fuel_T, fuel_r = fuel_grid(e)
        cfg.update({
            "P1": r.P1, "cvt_nd": r.nd, "K": r.K, "Vp_over_Vm": hs.Vp / hs.Vm, "Vm": hs.Vm,
            "wo": design.nominal.wo,
            # the line carries the tyre torque at P = 2 nh nr T / (nd Vm) whatever alpha (Eq. 30):
            # the driver's torque is capped where that reaches P_MARGIN Pmax (both driven wheels)
            "wheel_torque_max": 2.0 * P_MARGIN * float(line_torque_limit(r, hs)),
            "upshifts": list(UPSHIFTS), "shift_band": SHIFT_BAND,
            # the operating line over wheel speed x the driver's power, one row per wheel speed
            "ool_wheel_speeds": [0.0] if line_losses is None else list(line_wheel_speeds(veh.tire_radius)),
            "ool_speeds": (list(operating_line(e)) if line_losses is None
                           else list(design_table(design, line_losses).ravel())),
            "ool_power_step": OOL_POWER_STEP,
            "ool_rate": OOL_RATE, "optimal_rate": OPTIMAL_RATE, "w_floor": W_FLOOR,
            "power_time": POWER_TIME,
            "hold_time": HOLD_TIME, "engine_damping": ENGINE_DAMPING,
            "Kleak": leakage_coefficient(hs.Vp, hs.Vm, losses) if losses is not None else 0.0,
            "n2": r.n2, "slip_in_rate": SLIP_IN_RATE,
            # the shift's cost in the efficient gear choice: the fuel model sampled, the
            # marginal fuel per joule, the horizon, the flywheel
            "fuel_speeds": list(fuel_w), "fuel_torques": list(fuel_T), "fuel_rates": list(fuel_r),
            "fuel_per_joule": fuel_per_joule(e), "shift_horizon": SHIFT_HORIZON,
            "engine_inertia": e.inertia})
    return {k: _text(v) for k, v in cfg.items()}


def add_controller(spec, design: Design, transmission: str, losses=None, line_losses=None) -> None:
    """Add the ``hcvt.cycle_control`` plugin (the last plugin: it reads the others' new state
    after their advance) and its inputs (``nuserdata``) to the car's spec; ``losses``,
    ``line_losses``: as :func:`plugin_config`'s."""
    spec.nuserdata = max(spec.nuserdata, USERDATA)
    spec.activate_plugin(PLUGIN_NAME)
    plugin = spec.add_plugin(name=INSTANCE, plugin_name=PLUGIN_NAME, active=True)
    plugin.config = plugin_config(design, transmission, losses, line_losses)
