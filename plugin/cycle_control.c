// hcvt.cycle_control: the drive cycles' driver and powertrain controller and their sample probe,
// inside mj_step (the controllers of hcvt_mj/scenarios/cycle/control.py, whose module docstring and
// constants are this plugin's specification and its config).
//
// Every control period (config "control_dt", a whole number of timesteps) the plugin reads the
// car's state at the period's start and sets the commands for the period:
//   driver      F = F_road(v) + m_eff (v_ahead - v) / T_p + m ki I,   I = integral of (v_ref - v)
//               (Eq. 1's road load; m_eff: the car's mass, its wheels' inertia and, clutch locked,
//               the engine's flywheel through the overall ratio);
//   strategy    gear and swash plate alpha: the stock truck's upshift speeds (gear by wheel speed,
//               downshift a band below, a kick-down past the gear's full load); the CVT's "paper" strategy (Eq. 44 gears, Eq. 43 alpha:
//               the engine held at wo's speed); its "efficient" one (the engine at the speed of
//               least fuel for the power asked for: the optimal operating line, tabulated in
//               "ool_speeds" (one row, or one per wheel speed of "ool_wheel_speeds": the line
//               with the transmission's own losses), with a speed band, a hold against hunting and a shift only where
//               the fuel it saves over "shift_horizon" is more than its cost, on the fuel
//               model's rates sampled in "fuel_rates"); either car's
//               "optimal" one (the fuel bound's gear and engine speed, written per period into
//               userdata, as feed-forward: OptimalGear, OptimalAlpha);
//   powertrain  the state machine stop / launch / drive / shift / neutral: clutch capacity or
//               lock, brakes (blended with the closed throttle), the idle-speed PI controller,
//               rev-matched declutched shifts slipped in with the engine at the gearbox side's
//               speed, fuel cut on overrun (closed throttle: the engine's torque is its motoring
//               torque's floor); the engine's torque within its full load, the scaled fuel map's
//               own column ("full_load_speeds", "full_load_torques"). On the CVT's compressible line the
//               slipping clutch's capacity rises at most "slip_in_rate" N m/s, and in drive the
//               engine torque damps the flywheel's swing on the line, -"engine_damping" (we -
//               the kinematic speed of Eq. 26 at alpha less the leakage stroke Kleak P / (Vp w2),
//               w2 = n2 we / Nt), as the ramp's driver does. In the CVT (both lines) the clutch's
//               capacity rises at that rate, the engine's torque too after the lock, and in drive
//               the engine adds the flywheel's torque of the ratio's change, J w dratio/dt (else
//               the line carries it: 1.46 Pmax on UDDS); the stroke is set from the car's speed
//               v / R.
// The commands go where a Python loop would put them (hcvt_mj.model.clutch, .couplings): the
// engine actuator's ctrl, the clutch tendon's frictionloss and its shaft3 coefficient (-Nt), the
// gearbox equality (locked clutch: on, re-anchored at the present positions), the four wheels'
// frictionloss (brakes) and the swash plate (the hydrostat's pump ctrl, or the rigid line's
// equality re-anchored at the new slope). THIS PLUGIN THEREFORE WRITES THE MODEL (frictionloss,
// wrap_prm, eq_data) between steps, as such a loop would: a model carrying it serves one mjData
// at a time.
//
// Timing. The update runs in the advance callback, after MuJoCo has integrated the step that ends
// the period (and after the other plugins' advance: the hydrostat's pressure is the new one), so
// that the next step's constraints see the new commands; the first update (t = 0) runs in the
// compute callback (passive stage; it adds no force) of the first mj_forward after the loop arms
// the plugin. The sample row of each update (the state at the period's start and the forces of
// the last step) is left in plugin_state for the loop to copy.
//
// Inputs, in mjData.userdata (the loop writes them before each period):
//   [0] v_ref (m/s) and [1] v_ahead (m/s, the schedule "preview" s later) at the next update;
//   [2] 1 if the schedule is at rest now and at the preview (stand still), else 0;
//   [3] 1: run (armed), 0: dormant (set-up, settling: the plugin does nothing);
//   [4] strategy: 0 paper, 1 efficient (the CVT's), 2 optimal (either car);  [5 .. 5 + ngear - 2]
//       the stock truck's upshift wheel speeds (rad/s), read when armed;
//   [12] and [13], the optimal strategy's feed-forward at the next update (the fuel bound's
//       schedule, hcvt_mj.bound.feedforward): the gear (0-based; negative: none asked, keep
//       the present one) and the engine speed (rad/s) the CVT's alpha is to hold.
// The car (hcvt_mj.scenarios.cycle.model): joints engine, shaft3, front_left_wheel, front_right_wheel,
// left_half_shaft, right_half_shaft, chassis (free), motor_shaft (CVT); tendon clutch; equalities
// gearbox, differential and, for the rigid line, hydraulic; actuator engine_torque; the
// hydrostat's actuators pump and motor and its instance hydrostat (compressible line).
//
// plugin_state: the sample row (kRow numbers, the columns of hcvt_mj.scenarios.cycle.drive.COLUMNS), then the
// controllers' state. Config keys: see kAttributes (SI units; lists space-separated). A missing,
// non-numeric or out-of-range key, or a car without the named elements, makes mj_makeData fail
// (a ValueError in Python) naming it.

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mjplugin.h>
#include <mujoco/mujoco.h>

#include "car.h"
#include "config.h"

static const char kPluginName[] = "hcvt.cycle_control";

enum { kMaxGears = 8, kMaxOol = 32768, kMaxOolWheel = 64, kMaxFull = 64, kMaxFuelAxis = 256, kMaxFuel = 8192,
       kRow = 34 };
enum { kStop, kLaunch, kDrive, kShift, kNeutral };              // hcvt_mj.scenarios.cycle.control.STATES
enum { kInVref, kInVahead, kInStopping, kInArmed, kInStrategy, kInUpshift };
enum { kInFfGear = kInUpshift + kMaxGears - 1, kInFfWe, kInputs };     // the optimal feed-forward
// plugin_state after the row
enum { kSArmed = kRow, kSStep, kSState, kSTstate, kSGear, kSAlpha, kSIdleI, kSDriverI, kSGearSet,
       kSAlphaSet, kSLocked, kSCapacity, kSBrake, kSTarget, kSPower, kSInGear, kSX0, kSJe, kSMbase,
       kSStrategy, kSRolling, kSUp, kSFfGear = kSUp + kMaxGears, kSFfWe,
       kSTeCeiling, kSOver, kSLastDir, kSOverrun, kNState };
// row columns (hcvt_mj.scenarios.cycle.drive.COLUMNS)
enum { cT, cV, cVref, cX, cW, cWe, cW3, cTe, cF, cGear, cNt, cAlpha, cState, cLocked, cCapacity,
       cBrake, cClutch, cTw, cP, cQe, cPeq, cPfdof, cPften, cPcon, cProad, cHydIn, cHydOut, cWfl,
       cWfr, cWl, cWr, cWh, cRelief, cPpassive };

enum {
  aControlDt, aMass, aDrag, aRolling, aRadius, aGears, aNd, aMaxTorque, aMaxPower, aMotoring,
  aIdle, aRated, aPreview, aDriverKi, aIdleKp, aIdleKi, aLaunch, aSlipLock, aNeutral, aBrakeHold,
  aShiftTimeout, aShiftSlipIn, aSyncTime, aClutchMax, aFrontShare, aSigns, aDownBand,
  aP1, aCvtNd, aK, aVpVm, aVm, aWo, aWheelTorqueMax, aUpshifts, aShiftBand, aOolSpeeds,
  aOolStep, aOolRate, aWFloor, aPowerTime, aHoldTime, aSpeedBand, aDamping, aKleak, aN2,
  aSlipInRate, aFullSpeeds, aFullTorques, aKickRelease, aKickDelay, aWOverrun, aFuelSpeeds,
  aFuelTorques, aFuelRates, aFuelPerJoule, aShiftHorizon, aEngineInertia, aOptimalRate, aOolWheel,
  kNumAttr
};
static const char* kAttributes[kNumAttr] = {
  "control_dt", "mass", "drag", "rolling", "tire_radius", "gear_ratios", "nd", "max_torque",
  "max_power", "motoring_torque", "idle_speed", "rated_speed", "preview", "driver_ki", "idle_kp",
  "idle_ki", "launch_speed", "slip_lock", "neutral_margin", "brake_hold", "shift_timeout",
  "shift_slip_in", "sync_time", "clutch_launch_max", "front_brake_share", "signs",
  "downshift_band", "P1", "cvt_nd", "K", "Vp_over_Vm", "Vm", "wo", "wheel_torque_max",
  "upshifts", "shift_band", "ool_speeds", "ool_power_step", "ool_rate", "w_floor", "power_time",
  "hold_time", "speed_band", "engine_damping", "Kleak", "n2", "slip_in_rate", "full_load_speeds",
  "full_load_torques", "kickdown_release", "kickdown_delay", "w_overrun", "fuel_speeds",
  "fuel_torques", "fuel_rates", "fuel_per_joule", "shift_horizon", "engine_inertia",
  "optimal_rate", "ool_wheel_speeds"};
// What each key must be: unit, required, fallback, lower bound, open (>) or closed (>=), upper
// bound (exclusive); a list's spec bounds each of its numbers. Every key needs its entry here
// (a key without one is refused: "has no range"). Where a bound comes from the vehicle file's
// plausible range (hcvt_mj/paper/plausibility.py) it is that range widened ten times each way
// (car.h, whose HCVT_SPEC_* are the bounds hcvt.ramp_control shares). The upper bounds are
// exclusive, so a closed [0, 1] ends at 1 + 1e-12.
static const HcvtKeySpec kSpecs[kNumAttr] = {
  // the controllers run every 0.01 s; a period of 1 s or more could not follow a 0.3-1 s shift
  [aControlDt] = HCVT_SPEC_CONTROL_DT,
  // the vehicle file's 200-40,000 kg
  [aMass] = {"kg", 1, 0.0, 20.0, 0, 4e5},
  // F2 = rho Cd A / 2: 13.5 N/(m/s)^2 at the file's largest rho, Cd and A; the Rangers' 0.5-0.6
  [aDrag] = {"N/(m/s)^2", 1, 0.0, 0.0, 0, 100.0},
  // F0 = Cr m g: 4e5 N at the file's largest Cr (0.1) and ten times its largest mass
  [aRolling] = {"N", 1, 0.0, 0.0, 0, 4e6},
  // the vehicle file's 0.15-0.8 m
  [aRadius] = HCVT_SPEC_TIRE_RADIUS,
  // the vehicle file's gear ratios 0.3-8
  [aGears] = HCVT_SPEC_GEAR_RATIO,
  // the vehicle file's final drive 1.5-8
  [aNd] = HCVT_SPEC_FINAL_DRIVE,
  // the engine's peak torque, 2-2500 lbf ft in the vehicle file (2.7-3390 N m)
  [aMaxTorque] = {"N m", 1, 0.0, 0.27, 0, 3.4e4},
  // the engine's rated power, 3-1000 hp in the vehicle file (2.2-746 kW)
  [aMaxPower] = {"W", 1, 0.0, 220.0, 0, 7.5e6},
  // the motoring torque, MEP V / (4 pi): 8e4 N m at ten times the file's largest motoring MEP
  // (5 bar) and displacement (20 L)
  [aMotoring] = {"N m", 1, 0.0, 0.0, 0, 1e5},
  // idle, 300-2000 rpm in the vehicle file (31-209 rad/s)
  [aIdle] = {"rad/s", 1, 0.0, 3.0, 0, 2100.0},
  // the rated-power speed, 1000-20,000 rpm in the vehicle file (105-2094 rad/s)
  [aRated] = {"rad/s", 1, 0.0, 10.0, 0, 21000.0},
  // the driver's preview, 0.6 s; 10 s ahead it would drive a different part of the schedule
  [aPreview] = {"s", 1, 0.0, 0.0, 1, 10.0},
  // the driver's integral gain per unit mass, 0.5 1/s^2: 100 would ring at the control rate
  [aDriverKi] = {"1/s^2", 1, 0.0, 0.0, 0, 100.0},
  // the idle controller's gains, 2 N m s/rad and 10 N m/rad: 1000 times them at most (an
  // estimate of where the 100 Hz loop rings on any flywheel of the file's 0.01-10 kg m^2)
  [aIdleKp] = {"N m s/rad", 1, 0.0, 0.0, 0, 2000.0},
  [aIdleKi] = {"N m/rad", 1, 0.0, 0.0, 0, 1e4},
  // the launch's engine speeds (low and high demand), 1200 and 2000 rpm: idle's range
  [aLaunch] = {"rad/s", 1, 0.0, 3.0, 0, 2100.0},
  // the clutch locks below this slip, 1.5 rad/s; 100 rad/s (955 rpm) would lock a slipping launch
  [aSlipLock] = {"rad/s", 1, 0.0, 0.0, 1, 100.0},
  // declutch below this share of idle, 1.15: 10 would declutch at 7500 rpm
  [aNeutral] = {"-", 1, 0.0, 0.0, 1, 10.0},
  // the brake torque that holds the car at rest, 2000 N m per wheel; 1e6 N m holds 40 t on 1 g
  [aBrakeHold] = {"N m", 1, 0.0, 0.0, 0, 1e6},
  // shift times, 1.5 s, 0.2 s, 0.1 s: a shift takes 0.5-1 s, 100 s is no shift
  [aShiftTimeout] = HCVT_SPEC_SHIFT_TIME,
  [aShiftSlipIn] = {"s", 1, 0.0, 0.0, 0, 100.0},
  [aSyncTime] = HCVT_SPEC_SHIFT_TIME,
  // the launch's clutch capacity as a share of the peak torque, 1.5; 100 is a locked clutch
  [aClutchMax] = {"-", 1, 0.0, 0.0, 1, 100.0},
  // the front axle's share of the brakes: a share
  [aFrontShare] = {"-", 1, 0.0, 0.0, 0, 1.0 + 1e-12},
  // the joints' signs (the digest's convention): -1 or +1 each, checked exactly below
  [aSigns] = HCVT_SPEC_SIGN,
  // the stock downshift band, 2 mph on the wheel (4.4 rad/s); 1000 rad/s is every speed
  [aDownBand] = {"rad/s", 1, 0.0, 0.0, 0, 1000.0},
  // the planetary's ratios (P1 0.997, nd 3.55, K 0.249, n2 0.62): the paper's ratio table's
  // 0.05-20 ten times each way
  [aP1] = HCVT_SPEC_RATIO,
  [aCvtNd] = HCVT_SPEC_FINAL_DRIVE,
  [aK] = HCVT_SPEC_RATIO,
  [aN2] = HCVT_SPEC_RATIO,
  // Vp / Vm of the file's 1-1000 cm^3/rev each, ten times each way
  [aVpVm] = {"-", 1, 0.0, 1e-4, 0, 1e4},
  // the hydrostat plugin's bounds on Vm (plugin/hydrostat.c)
  [aVm] = HCVT_SPEC_DISPLACEMENT,
  // Eq. 38's wheel speed scale: the vehicle file's 50-3000 rpm
  [aWo] = HCVT_SPEC_WO,
  // the driver's cap on the tyre torque (the line at its margin of Pmax); 1e7 N m is 100 times a
  // 40 t truck's wheels at 1 g on 0.8 m
  [aWheelTorqueMax] = {"N m", 1, 0.0, 0.0, 1, 1e7},
  // Eq. 44's upshift speeds and band, in w_hat: 0.4-1.0 and 0.01; 100 times wo is no speed
  [aUpshifts] = HCVT_SPEC_UPSHIFT,
  [aShiftBand] = HCVT_SPEC_SHIFT_BAND,
  // the operating line's speeds (per wheel speed, one per power step): the rated speed's range
  [aOolSpeeds] = HCVT_SPEC_ENGINE_SPEED,
  // its table's wheel speeds, rising from 0: 40 m/s on a 0.15 m tyre is 267 rad/s
  [aOolWheel] = {"rad/s", 1, 0.0, 0.0, 0, 1e4},
  // its table's power step, 500 W: from 1 W to the largest rated power
  [aOolStep] = {"W", 1, 0.0, 1.0, 0, 7.5e6},
  // the target speed's slew, 150 rad/s^2: 1e5 is a step at the control rate
  [aOolRate] = {"rad/s^2", 1, 0.0, 0.0, 1, 1e5},
  // the operating line's floor, 1100 rpm: the rated speed's range
  [aWFloor] = HCVT_SPEC_ENGINE_SPEED,
  // the power demand's filter and the hold against a shift back, 1 s and 3 s; 1000 s is a cycle
  [aPowerTime] = {"s", 1, 0.0, 0.0, 1, 1000.0},
  [aHoldTime] = {"s", 1, 0.0, 0.0, 0, 1000.0},
  // the engine's speed band about its target, 5 %: a share
  [aSpeedBand] = {"-", 1, 0.0, 0.0, 0, 1.0},
  // the active damping on the compliant line, 10 N m s/rad: the idle gain's bound
  [aDamping] = {"N m s/rad", 1, 0.0, 0.0, 0, 2000.0},
  // the line's leakage coefficient: the hydrostat plugin's Cleak bound and the slip's, 1e-9 and
  // 1e-6 (Vp + Vm) / mu at the largest displacements and the least viscosity
  [aKleak] = {"m^3/(s Pa)", 1, 0.0, 0.0, 0, 1e-3},
  // the clutch capacity's slew on the compliant line, 600 N m/s; 1e7 is a step
  [aSlipInRate] = {"N m/s", 1, 0.0, 0.0, 1, 1e7},
  // the full load's table: speeds the rated speed's range (from 0), torques the peak torque's
  [aFullSpeeds] = {"rad/s", 1, 0.0, 0.0, 0, 21000.0},
  [aFullTorques] = {"N m", 1, 0.0, 0.0, 1, 3.4e4},
  // the stock driver's kick-down: the release, a share of the gear's full load (0.85), and the
  // delay, 1.5 s; 100 s would never kick down within a cycle's accelerations
  [aKickRelease] = {"-", 1, 0.0, 0.0, 0, 1.0 + 1e-12},
  [aKickDelay] = {"s", 1, 0.0, 0.0, 0, 100.0},
  // the efficient strategy's target with no power asked (the fuel cut's speed + 100 rpm): the
  // rated speed's range
  [aWOverrun] = HCVT_SPEC_ENGINE_SPEED,
  // the engine's fuel rate sampled on a regular grid (hcvt_mj.paper.fuel.FuelModel.rate): speeds
  // the rated speed's range (from 0); torques from minus the motoring torque's bound to the peak
  // torque's; rates from 0 to the largest rated power's at 5 % efficiency (7.5e6 W / (0.05 x
  // 42.6 MJ/kg) = 3.5 kg/s), ten times it
  [aFuelSpeeds] = {"rad/s", 1, 0.0, 0.0, 0, 21000.0},
  [aFuelTorques] = {"N m", 1, 0.0, -1e5, 0, 3.4e4},
  [aFuelRates] = {"kg/s", 1, 0.0, 0.0, 0, 35.0},
  // kg of fuel per joule of work at the engine's marginal efficiency, 1 / (0.38 x 42.6 MJ/kg) =
  // 6.2e-8: from an efficiency of 1 with 10 MJ/kg to one of 0.01 with 40 MJ/kg (2.5e-6)
  [aFuelPerJoule] = {"kg/J", 1, 0.0, 1e-8, 0, 2.5e-6},
  // the efficient gear choice's horizon for a shift's saving, 3 s; 1000 s is a cycle
  [aShiftHorizon] = {"s", 1, 0.0, 0.0, 0, 1000.0},
  // the engine's flywheel (the vehicle file's 0.01-10 kg m^2, ten times each way)
  [aEngineInertia] = {"kg m^2", 1, 0.0, 1e-3, 0, 100.0},
  // the optimal CVT's engine speed's rate, as ool_rate
  [aOptimalRate] = {"rad/s^2", 1, 0.0, 0.0, 1, 1e5},
};

typedef struct {
  // the car's elements
  int engine_dof, engine_qpos, shaft3_dof, fl_dof, fr_dof, left_dof, right_dof, motor_dof;
  int chassis_dof, chassis_qpos, engine_act, pump_act, motor_act, pressure_adr, relief_adr;
  int clutch, ratio_adr, gearbox, differential, hydraulic;
  int brake_dof[4];
  int cvt, nstep;
  mjtNum s_engine, s_left, s_right, s_shaft3, s_motor;
  // parameters (config)
  mjtNum dt, mass, drag, rolling, R, nd, T_max, P_max, T_mot, w_idle, w_rated, preview, driver_ki;
  mjtNum idle_kp, idle_ki, launch[2], slip_lock, neutral_margin, brake_hold, shift_timeout;
  mjtNum shift_slip_in, sync_time, clutch_max, front_share, down_band, kick_release, kick_delay;
  int ngear, nfull;
  mjtNum gear[kMaxGears];
  mjtNum full_w[kMaxFull], full_T[kMaxFull];   // the full-load curve: speeds (rising), torques
  // CVT
  mjtNum P1, cvt_nd, K, vp_vm, Vm, wo, k, T_wheels_max, shift_band, ool_step, ool_rate, w_floor;
  mjtNum optimal_rate;           // the optimal CVT's engine speed's rate (rad/s^2)
  mjtNum power_time, hold_time, speed_band, damping, Kleak, n2, slip_in_rate, w_overrun;
  mjtNum fuel_per_joule, shift_horizon, J_engine;
  int nup, nool, nwheel, npow, nfuel_w, nfuel_T;
  // the operating line: ool[i npow + j] the speed at wheel speed ool_w[i] and power ool_step (j + 1)
  mjtNum up_hat[kMaxGears], ool[kMaxOol], ool_w[kMaxOolWheel];
  // the fuel rate's grid: regular speeds and torques, rates speed-major (rate[i nfuel_T + j])
  mjtNum fuel_w[kMaxFuelAxis], fuel_T[kMaxFuelAxis], fuel_rate[kMaxFuel];
} Cycle;

// a command for the next period
typedef struct {
  mjtNum Te, capacity, brake, alpha;
  int lock, gear;
} Command;


// ---------------------------------------------------------------------------------------------
// configuration

// a key without its kSpecs entry: refused, so that no key goes unchecked
static int Unspecified(const mjModel* m, int instance, int key) {
  if (kSpecs[key].unit) return 0;
  mju_warning("%s instance '%s': config key '%s' has no range in kSpecs", kPluginName,
              HcvtInstanceName(m, instance), kAttributes[key]);
  return 1;
}

static int Scalar(const mjModel* m, int instance, int key, mjtNum* out) {
  if (Unspecified(m, instance, key)) return -1;
  return HcvtReadKey(m, instance, kPluginName, kAttributes[key], kSpecs + key, out);
}

static int List(const mjModel* m, int instance, int key, int min, int max, mjtNum* out) {
  if (Unspecified(m, instance, key)) return -1;
  return HcvtReadNumbersIn(m, instance, kPluginName, kAttributes[key], min, max, kSpecs + key, out);
}

// a grid axis that rises in equal steps (to 1e-9 of a step: the config's decimal round-off)
static int RegularAxis(const mjtNum* x, int n) {
  mjtNum step = (x[n - 1] - x[0]) / (n - 1);
  if (!(step > 0)) return 0;
  for (int i = 0; i < n; i++) {
    if (fabs(x[i] - (x[0] + i * step)) > 1e-9 * step) return 0;
  }
  return 1;
}

static Cycle* Create(const mjModel* m, int instance) {
  Cycle* c = (Cycle*)calloc(1, sizeof(Cycle));
  if (!c) {
    mju_warning("%s: out of memory", kPluginName);
    return NULL;
  }
  int bad = 0;
  bad |= Scalar(m, instance, aControlDt, &c->dt);
  bad |= Scalar(m, instance, aMass, &c->mass);
  bad |= Scalar(m, instance, aDrag, &c->drag);
  bad |= Scalar(m, instance, aRolling, &c->rolling);
  bad |= Scalar(m, instance, aRadius, &c->R);
  bad |= Scalar(m, instance, aNd, &c->nd);
  bad |= Scalar(m, instance, aMaxTorque, &c->T_max);
  bad |= Scalar(m, instance, aMaxPower, &c->P_max);
  bad |= Scalar(m, instance, aMotoring, &c->T_mot);
  bad |= Scalar(m, instance, aIdle, &c->w_idle);
  bad |= Scalar(m, instance, aRated, &c->w_rated);
  bad |= Scalar(m, instance, aPreview, &c->preview);
  bad |= Scalar(m, instance, aDriverKi, &c->driver_ki);
  bad |= Scalar(m, instance, aIdleKp, &c->idle_kp);
  bad |= Scalar(m, instance, aIdleKi, &c->idle_ki);
  bad |= Scalar(m, instance, aSlipLock, &c->slip_lock);
  bad |= Scalar(m, instance, aNeutral, &c->neutral_margin);
  bad |= Scalar(m, instance, aBrakeHold, &c->brake_hold);
  bad |= Scalar(m, instance, aShiftTimeout, &c->shift_timeout);
  bad |= Scalar(m, instance, aShiftSlipIn, &c->shift_slip_in);
  bad |= Scalar(m, instance, aSyncTime, &c->sync_time);
  bad |= Scalar(m, instance, aClutchMax, &c->clutch_max);
  bad |= Scalar(m, instance, aFrontShare, &c->front_share);
  bad |= Scalar(m, instance, aDownBand, &c->down_band);
  bad |= Scalar(m, instance, aKickRelease, &c->kick_release);
  bad |= Scalar(m, instance, aKickDelay, &c->kick_delay);
  if (bad) {
    free(c);
    return NULL;
  }
  mjtNum signs[5];
  c->ngear = List(m, instance, aGears, 1, kMaxGears, c->gear);
  c->nfull = List(m, instance, aFullSpeeds, 2, kMaxFull, c->full_w);
  if (c->ngear < 0 || List(m, instance, aLaunch, 2, 2, c->launch) < 0 ||
      List(m, instance, aSigns, 5, 5, signs) < 0 || c->nfull < 0 ||
      List(m, instance, aFullTorques, c->nfull, c->nfull, c->full_T) < 0) {
    free(c);
    return NULL;
  }
  for (int i = 0; i < c->nfull; i++) {
    if (!(c->full_T[i] > 0) || (i > 0 && !(c->full_w[i] > c->full_w[i - 1]))) {
      mju_warning("%s instance '%s': full_load_speeds must rise and full_load_torques be positive",
                  kPluginName, HcvtInstanceName(m, instance));
      free(c);
      return NULL;
    }
  }
  for (int g = 0; g < c->ngear; g++) {
    if (!(c->gear[g] > 0)) {
      mju_warning("%s instance '%s': gear_ratios must be positive", kPluginName,
                  HcvtInstanceName(m, instance));
      free(c);
      return NULL;
    }
  }
  for (int i = 0; i < 5; i++) {
    if (fabs(signs[i]) != 1.0) {
      mju_warning("%s instance '%s': config key 'signs' has %g: each must be -1 or 1", kPluginName,
                  HcvtInstanceName(m, instance), signs[i]);
      free(c);
      return NULL;
    }
  }
  c->s_engine = signs[0], c->s_left = signs[1], c->s_right = signs[2], c->s_shaft3 = signs[3];
  c->s_motor = signs[4];

  // control period: a whole number of timesteps
  c->nstep = HcvtControlSteps(m, instance, kPluginName, c->dt);
  if (c->nstep < 0) {
    free(c);
    return NULL;
  }

  // the car's elements
  c->engine_dof = HcvtJointDof(m, instance, kPluginName, "engine", 1);
  c->shaft3_dof = HcvtJointDof(m, instance, kPluginName, "shaft3", 1);
  c->fl_dof = HcvtJointDof(m, instance, kPluginName, "front_left_wheel", 1);
  c->fr_dof = HcvtJointDof(m, instance, kPluginName, "front_right_wheel", 1);
  c->left_dof = HcvtJointDof(m, instance, kPluginName, "left_half_shaft", 1);
  c->right_dof = HcvtJointDof(m, instance, kPluginName, "right_half_shaft", 1);
  c->chassis_dof = HcvtJointDof(m, instance, kPluginName, "chassis", 1);
  c->motor_dof = HcvtJointDof(m, instance, kPluginName, "motor_shaft", 0);
  c->cvt = c->motor_dof >= 0;
  c->engine_act = HcvtFind(m, instance, kPluginName, mjOBJ_ACTUATOR, "engine_torque", 1);
  c->clutch = HcvtFind(m, instance, kPluginName, mjOBJ_TENDON, "clutch", 1);
  c->gearbox = HcvtFind(m, instance, kPluginName, mjOBJ_EQUALITY, "gearbox", 1);
  c->differential = HcvtFind(m, instance, kPluginName, mjOBJ_EQUALITY, "differential", 1);
  c->hydraulic = HcvtFind(m, instance, kPluginName, mjOBJ_EQUALITY, "hydraulic", 0);
  int hydrostat = HcvtFind(m, instance, kPluginName, mjOBJ_PLUGIN, "hydrostat", 0);
  c->pump_act = HcvtFind(m, instance, kPluginName, mjOBJ_ACTUATOR, "pump", 0);
  c->motor_act = HcvtFind(m, instance, kPluginName, mjOBJ_ACTUATOR, "motor", 0);
  if (c->engine_dof < 0 || c->shaft3_dof < 0 || c->fl_dof < 0 || c->fr_dof < 0 ||
      c->left_dof < 0 || c->right_dof < 0 || c->chassis_dof < 0 || c->engine_act < 0 ||
      c->clutch < 0 || c->gearbox < 0 || c->differential < 0) {
    free(c);
    return NULL;
  }
  if (c->cvt && c->hydraulic < 0 && (hydrostat < 0 || c->pump_act < 0 || c->motor_act < 0)) {
    mju_warning("%s instance '%s': the CVT car has neither a rigid 'hydraulic' equality nor the "
                "hydrostat's plugin and actuators", kPluginName, HcvtInstanceName(m, instance));
    free(c);
    return NULL;
  }
  if (!c->cvt || c->hydraulic >= 0) {
    c->pump_act = c->motor_act = -1;
  }
  c->pressure_adr = c->pump_act >= 0 ? m->actuator_actadr[c->pump_act] : -1;
  c->relief_adr = c->pump_act >= 0 ? m->plugin_stateadr[hydrostat] : -1;
  c->engine_qpos = m->jnt_qposadr[m->dof_jntid[c->engine_dof]];
  c->chassis_qpos = m->jnt_qposadr[m->dof_jntid[c->chassis_dof]];
  c->ratio_adr = m->tendon_adr[c->clutch] + 1;                  // the shaft3 wrap: -Nt
  c->brake_dof[0] = c->fl_dof, c->brake_dof[1] = c->fr_dof;
  c->brake_dof[2] = c->left_dof, c->brake_dof[3] = c->right_dof;

  // either car's optimal strategy's overrun speed, and the speed band (the efficient CVT's, and
  // with the neutral margin either car's optimal lowest locked speed, OptimalLockSpeed)
  bad |= Scalar(m, instance, aWOverrun, &c->w_overrun);
  bad |= Scalar(m, instance, aSpeedBand, &c->speed_band);
  // CVT: the strategies' data (absent keys read as 0 for the stock truck)
  c->T_wheels_max = INFINITY;
  if (c->cvt) {
    bad |= Scalar(m, instance, aP1, &c->P1);
    bad |= Scalar(m, instance, aCvtNd, &c->cvt_nd);
    bad |= Scalar(m, instance, aK, &c->K);
    bad |= Scalar(m, instance, aVpVm, &c->vp_vm);
    bad |= Scalar(m, instance, aVm, &c->Vm);
    bad |= Scalar(m, instance, aWo, &c->wo);
    bad |= Scalar(m, instance, aWheelTorqueMax, &c->T_wheels_max);
    bad |= Scalar(m, instance, aShiftBand, &c->shift_band);
    bad |= Scalar(m, instance, aOolStep, &c->ool_step);
    bad |= Scalar(m, instance, aOolRate, &c->ool_rate);
    bad |= Scalar(m, instance, aWFloor, &c->w_floor);
    bad |= Scalar(m, instance, aPowerTime, &c->power_time);
    bad |= Scalar(m, instance, aHoldTime, &c->hold_time);
    bad |= Scalar(m, instance, aDamping, &c->damping);
    bad |= Scalar(m, instance, aKleak, &c->Kleak);
    bad |= Scalar(m, instance, aN2, &c->n2);
    bad |= Scalar(m, instance, aSlipInRate, &c->slip_in_rate);
    bad |= Scalar(m, instance, aFuelPerJoule, &c->fuel_per_joule);
    bad |= Scalar(m, instance, aShiftHorizon, &c->shift_horizon);
    bad |= Scalar(m, instance, aOptimalRate, &c->optimal_rate);
    bad |= Scalar(m, instance, aEngineInertia, &c->J_engine);
    c->nup = bad ? -1 : List(m, instance, aUpshifts, 1, kMaxGears, c->up_hat);
    c->nool = bad ? -1 : List(m, instance, aOolSpeeds, 1, kMaxOol, c->ool);
    c->nwheel = bad ? -1 : List(m, instance, aOolWheel, 1, kMaxOolWheel, c->ool_w);
    c->nfuel_w = bad ? -1 : List(m, instance, aFuelSpeeds, 2, kMaxFuelAxis, c->fuel_w);
    c->nfuel_T = bad ? -1 : List(m, instance, aFuelTorques, 2, kMaxFuelAxis, c->fuel_T);
    int nrate = -1;
    if (!bad && c->nfuel_w > 0 && c->nfuel_T > 0 && c->nfuel_w * c->nfuel_T <= kMaxFuel) {
      nrate = c->nfuel_w * c->nfuel_T;
      nrate = List(m, instance, aFuelRates, nrate, nrate, c->fuel_rate);
    } else if (!bad && c->nfuel_w > 0 && c->nfuel_T > 0) {
      mju_warning("%s instance '%s': the fuel grid's %d x %d rates are more than %d", kPluginName,
                  HcvtInstanceName(m, instance), c->nfuel_w, c->nfuel_T, kMaxFuel);
    }
    if (bad || c->nup < 0 || c->nool < 0 || c->nwheel < 0 || nrate < 0) {
      free(c);
      return NULL;
    }
    int rising = 1;
    for (int i = 1; i < c->nwheel; i++) rising &= c->ool_w[i] > c->ool_w[i - 1];
    if (!rising || c->nool % c->nwheel) {
      mju_warning("%s instance '%s': ool_wheel_speeds must rise and ool_speeds have one row of "
                  "speeds per wheel speed (%d numbers for %d wheel speeds)", kPluginName,
                  HcvtInstanceName(m, instance), c->nool, c->nwheel);
      free(c);
      return NULL;
    }
    c->npow = c->nool / c->nwheel;
    if (!RegularAxis(c->fuel_w, c->nfuel_w) || !RegularAxis(c->fuel_T, c->nfuel_T)) {
      mju_warning("%s instance '%s': fuel_speeds and fuel_torques must rise in equal steps",
                  kPluginName, HcvtInstanceName(m, instance));
      free(c);
      return NULL;
    }
    c->k = c->K * c->vp_vm;                                      // D = 1 - k alpha
    if (!(c->k < 1)) {
      mju_warning("%s instance '%s': K Vp / Vm = %g must be below 1 (D = 1 - K Vp alpha / Vm > 0)",
                  kPluginName, HcvtInstanceName(m, instance), c->k);
      free(c);
      return NULL;
    }
  }
  return c;
}


// ---------------------------------------------------------------------------------------------
// the ratio strategies (hcvt_mj.scenarios.cycle.control's docstring)

static mjtNum Pos(mjtNum x) {
  return x > 0 ? x : 0.0;
}

static mjtNum Clip1(mjtNum a) {
  return a < -1 ? -1 : (a > 1 ? 1 : a);
}

static int Efficient(const mjtNum* s) {
  return s[kSStrategy] > 0.5;
}

// overall ratio we / w: nd Nt (stock); nd Nt / (P1 (1 - k alpha)) (Eq. 26)
static mjtNum Ratio(const Cycle* c, mjtNum alpha, mjtNum Nt) {
  return c->cvt ? c->cvt_nd * Nt / (c->P1 * (1.0 - c->k * alpha)) : c->nd * Nt;
}

// alpha that puts the engine at we for wheel speed w in gear Nt (Eq. 26 solved for alpha)
static mjtNum AlphaFor(const Cycle* c, mjtNum w, mjtNum Nt, mjtNum we) {
  mjtNum D = c->cvt_nd * Nt * w / (c->P1 * we);
  return (1.0 - D) / c->k;
}

static int Optimal(const mjtNum* s);
static int OptimalOverrun(const Cycle* c, const mjtNum* s, mjtNum power);
static int StockOverrunGear(const Cycle* c, int gear, mjtNum w);
static void OptimalTarget(const Cycle* c, mjtNum* s);
static mjtNum OptimalAlpha(const Cycle* c, mjtNum w, mjtNum Nt, mjtNum we_ff);
static int OptimalGear(const Cycle* c, int gear, mjtNum w, mjtNum gear_ff, mjtNum we_ff);
static int OptimalRestart(const Cycle* c, const mjtNum* s, mjtNum w);

static mjtNum StrategyAlpha(const Cycle* c, const mjtNum* s, mjtNum w, mjtNum Nt) {
  if (Optimal(s)) return OptimalAlpha(c, w, Nt, s[kSTarget]);
  if (!c->cvt) return 0.0;
  if (Efficient(s)) return Clip1(AlphaFor(c, w, Nt, s[kSTarget]));
  mjtNum demand = (1.0 / c->vp_vm) * (1.0 - Nt * (w / c->wo) / c->P1) / c->K;   // Eq. 43
  return Clip1(demand);
}

// the operating line's speed at wheel speed w in power column j: linear between the table's wheel
// speeds (a nearest row would step the target at each midpoint as the car speeds up), its first
// and last rows outside them; one row (the engine's own line, the default) for every wheel speed
static mjtNum LineSpeed(const Cycle* c, mjtNum w, int j) {
  const mjtNum* W = c->ool_w;
  int n = c->nwheel;
  if (n == 1 || !(w > W[0])) return c->ool[j];
  if (w >= W[n - 1]) return c->ool[(n - 1) * c->npow + j];
  int i = 0;                        // W[i] <= w < W[i + 1]
  while (i < n - 2 && w >= W[i + 1]) i++;
  mjtNum f = (w - W[i]) / (W[i + 1] - W[i]);
  mjtNum a = c->ool[i * c->npow + j], b = c->ool[(i + 1) * c->npow + j];
  return a + f * (b - a);
}

// the efficient strategy's target engine speed: the optimal line at wheel speed w and the filtered
// power (the driver's F v; it follows a rising demand at once and a falling one low-passed over
// power_time), moving at most ool_rate per second; where the driver asks for no power (power <= 0:
// coasting, braking) the overrun speed w_overrun, above the fuel cut's, so that the closed
// throttle burns nothing
static mjtNum WeTarget(const Cycle* c, mjtNum* s, mjtNum w, mjtNum power) {
  mjtNum a = c->dt / c->power_time;
  if (power > s[kSPower]) s[kSPower] = power;
  else s[kSPower] += (power - s[kSPower]) * (a < 1 ? a : 1);
  mjtNum p = s[kSPower];
  // bisect_left over the powers ool_step (j + 1), j = 0 .. npow - 1
  int lo = 0, hi = c->npow;
  while (lo < hi) {
    int mid = (lo + hi) / 2;
    if (c->ool_step * (mid + 1) < p) lo = mid + 1; else hi = mid;
  }
  mjtNum want = p > 0 ? LineSpeed(c, w, lo < c->npow - 1 ? lo : c->npow - 1) : c->w_floor;
  if (!(power > 0)) want = c->w_overrun;
  mjtNum step = c->ool_rate * c->dt, d = want - s[kSTarget];
  s[kSTarget] += d > step ? step : (d < -step ? -step : d);
  return s[kSTarget];
}

static mjtNum FullLoad(const Cycle* c, mjtNum we);

// the engine's fuel rate (kg/s) at speed we and brake torque Te: bilinear on the grid of the fuel
// model's own rates (hcvt_mj.paper.fuel.FuelModel.rate sampled, "fuel_speeds" x "fuel_torques");
// speeds held at the grid's ends; torques held at its first (below minus the motoring torque the
// model's rate is constant: the fuel cut's) and carried on the last cell's slope past its last
// (past the full load the model keeps its fuel per unit work, linear in the torque)
static mjtNum FuelRate(const Cycle* c, mjtNum we, mjtNum Te) {
  int nw = c->nfuel_w, nT = c->nfuel_T;
  mjtNum dw = (c->fuel_w[nw - 1] - c->fuel_w[0]) / (nw - 1);
  mjtNum dT = (c->fuel_T[nT - 1] - c->fuel_T[0]) / (nT - 1);
  mjtNum x = (we - c->fuel_w[0]) / dw, y = (Te - c->fuel_T[0]) / dT;
  x = x > 0 ? (x < nw - 1 ? x : nw - 1) : 0.0;
  y = y > 0 ? y : 0.0;
  int i = (int)x, j = (int)y;
  i = i < nw - 2 ? i : nw - 2;
  j = j < nT - 2 ? j : nT - 2;
  mjtNum fw = x - i, fT = y - j;
  const mjtNum* r0 = c->fuel_rate + i * nT + j;
  const mjtNum* r1 = r0 + nT;
  return (1.0 - fw) * (1.0 - fT) * r0[0] + fw * (1.0 - fT) * r1[0] + (1.0 - fw) * fT * r0[1] +
         fw * fT * r1[1];
}

// the engine's torque for the power the driver asks for at engine speed we: power / we, or the
// closed throttle's (minus the motoring torque: the fuel cut) where the driver asks for none
static mjtNum DemandTorque(const Cycle* c, mjtNum we, mjtNum power) {
  return power > 0 ? power / we : -c->T_mot;
}

// kg: the fuel a shift from engine speed we_now to we_new costs at the driver's power (AN
// ESTIMATE, hcvt_mj.scenarios.cycle.control, SHIFT_HORIZON): the declutched gap, shift_slip_in
// s at the no-load rate at we_now; the flywheel's rev-match J |we_new^2 - we_now^2| / 2; and the
// slip-in's clutch work on the slip the gap leaves, J slip^2 / 2 + T slip t_r / 2 (the demand's
// torque T through the clutch while its capacity rises to it at slip_in_rate, t_r = T /
// slip_in_rate, the slip falling to none), the slip the rev-match's exponential (sync_time) or
// its torque's limit (the motoring torque down, the full load up) leaves after shift_slip_in s;
// the works at the engine's marginal fuel per joule
static mjtNum ShiftCost(const Cycle* c, mjtNum we_now, mjtNum we_new, mjtNum power) {
  mjtNum t = c->shift_slip_in, J = c->J_engine, d = fabs(we_new - we_now);
  mjtNum gap = FuelRate(c, we_now, 0.0) * t;
  mjtNum rev = 0.5 * J * fabs(we_new * we_new - we_now * we_now);
  mjtNum reach = (we_new < we_now ? c->T_mot : FullLoad(c, we_now)) / J * t;
  mjtNum slip = d * exp(-t / c->sync_time);
  slip = slip > d - reach ? slip : d - reach;
  mjtNum T = power > 0 ? power / we_new : 0.0;
  mjtNum clutch = 0.5 * J * slip * slip + 0.5 * T * slip * (T / c->slip_in_rate);
  return gap + (rev + clutch) * c->fuel_per_joule;
}

// whether the efficient strategy's shift out of the speed band from engine speed we_now (the
// present gear's nearest to the target) to we_new (the new gear's) goes, at wheel speed w and the
// driver's power: at once where the present gear cannot carry the demand (the line's cap,
// wheel_torque_max at w, or the engine's full load at we_now) or its engine leaves [neutral_margin
// x idle, rated speed]; else where the fuel it saves over shift_horizon s (the rate at we_now
// less the rate at we_new, the same power) is more than its cost (ShiftCost)
static int ShiftPays(const Cycle* c, mjtNum w, mjtNum we_now, mjtNum we_new, mjtNum power) {
  if (power > c->T_wheels_max * w || we_now < c->neutral_margin * c->w_idle ||
      we_now > c->w_rated || (power > 0 && power / we_now > FullLoad(c, we_now))) {
    return 1;
  }
  mjtNum saved = c->shift_horizon * (FuelRate(c, we_now, DemandTorque(c, we_now, power)) -
                                     FuelRate(c, we_new, DemandTorque(c, we_new, power)));
  return saved > ShiftCost(c, we_now, we_new, power);
}

// the engine speed nearest we that gear `gear`'s stroke gives at wheel speed w (Eq. 26, alpha
// within [-1, 1])
static mjtNum GearSpeed(const Cycle* c, mjtNum w, int gear, mjtNum we) {
  mjtNum cw = c->cvt_nd * c->gear[gear] / c->P1 * w;
  mjtNum lo = cw * (1.0 / (1.0 + c->k)), hi = cw * (1.0 / (1.0 - c->k));
  mjtNum x = we > lo ? we : lo;
  return x < hi ? x : hi;
}

// the efficient strategy's gear for wheel speed w in `gear` with the target engine speed we and
// the driver's power: keep the gear within the speed band of the target, else the gear whose
// alpha holds the target nearest its middle, else one gear towards it; a shift back against the
// last one (hunting: A B A) waits until hold_time after that shift, while the engine stays
// between 0.9 w_floor and the rated speed; and a shift goes only where it pays for itself
// (ShiftPays). The clock (kSInGear) counts from the last gear change; a shift on in the same
// direction (a stroke run out as the car speeds up or slows down) and the first shift after a
// launch go at once.
static int EfficientGear(const Cycle* c, mjtNum* s, mjtNum w, int gear, mjtNum we, mjtNum power) {
  s[kSInGear] += c->dt;
  mjtNum we_now = GearSpeed(c, w, gear, we);
  mjtNum b = 1.0 + c->speed_band;
  if (we / b <= we_now && we_now <= we * b) return gear;
  int best = -1;
  mjtNum best_a = INFINITY;
  for (int g = 0; g < c->ngear; g++) {
    mjtNum a = AlphaFor(c, w, c->gear[g], we);
    if (a >= -1.0 && a <= 1.0 && fabs(a) < best_a) {
      best_a = fabs(a), best = g;
    }
  }
  if (best < 0) {
    if (we_now > we) best = gear + 1 < c->ngear - 1 ? gear + 1 : c->ngear - 1;
    else best = gear - 1 > 0 ? gear - 1 : 0;
  }
  if (best == gear) return gear;
  mjtNum dir = best > gear ? 1.0 : -1.0;
  if (dir * s[kSLastDir] < 0 && s[kSInGear] < c->hold_time && 0.9 * c->w_floor < we_now &&
      we_now < c->w_rated) {
    return gear;
  }
  if (!ShiftPays(c, w, we_now, GearSpeed(c, w, best, we), power)) return gear;
  s[kSInGear] = 0.0;
  s[kSLastDir] = dir;
  return best;
}

// the stock truck's gear for wheel speed w in `gear` with the driver's wheel torque T_wheels (both
// wheels), the demand above the present gear's full load for `over` s: the manual driver's
// upshift wheel speeds `up` with the downshift band (HcvtHysteresisGear), and a kick-down.
// Where the engine torque the demand asks in the schedule's gear, T_wheels / (nd Nt), is more
// than that gear's full load at its speed, and has been in the present gear for kick_delay s
// (the car does not answer the floored pedal), one gear down (if the engine stays below its
// rated-power speed there); an upshift the schedule asks for
// waits while the gear above could not give the demand within kick_release of its full load (the
// hysteresis: no hunting between a gear that cannot and one that just can), unless the engine
// would pass its rated-power speed in the gear it holds
static int StockGear(const Cycle* c, const mjtNum* up, mjtNum w, int gear, mjtNum T_wheels,
                     mjtNum over) {
  int g = HcvtHysteresisGear(up, c->ngear - 1, w, gear, c->down_band);
  while (g > gear) {                // (never held where the gear below passes the rated speed)
    mjtNum r = c->nd * c->gear[g];
    if (T_wheels / r <= c->kick_release * FullLoad(c, r * w) ||
        c->nd * c->gear[g - 1] * w >= c->w_rated) {
      break;
    }
    g--;
  }
  mjtNum r = c->nd * c->gear[g];
  if (g > 0 && T_wheels / r > FullLoad(c, r * w) && (g < gear || over >= c->kick_delay) &&
      c->nd * c->gear[g - 1] * w < c->w_rated) {
    g--;
  }
  return g;
}

// (w_car: the car's speed over the tyre radius, v / R, at which the efficient target is looked up,
// as the stroke is set: the driven wheels ring on their tyres)
static int StrategyGear(const Cycle* c, mjtNum* s, mjtNum w, mjtNum w_car, int gear, mjtNum power,
                        mjtNum T_wheels) {
  if (Optimal(s)) {
    s[kSOverrun] = OptimalOverrun(c, s, power);
    if (s[kSOverrun] > 0.5) {
      return c->cvt ? EfficientGear(c, s, w, gear, c->w_overrun, power)
                    : StockOverrunGear(c, gear, w);
    }
    return OptimalGear(c, gear, w, s[kSFfGear], s[kSFfWe]);
  }
  if (!c->cvt) {                  // the time the demand has been above the gear's full load
    mjtNum r = c->nd * c->gear[gear];
    s[kSOver] = T_wheels / r > FullLoad(c, r * w) ? s[kSOver] + c->dt : 0.0;
    int g = StockGear(c, s + kSUp, w, gear, T_wheels, s[kSOver]);
    if (g != gear) s[kSOver] = 0.0;
    return g;
  }
  if (!Efficient(s)) return HcvtHysteresisGear(c->up_hat, c->nup, w / c->wo, gear, c->shift_band);
  return EfficientGear(c, s, w, gear, WeTarget(c, s, w_car, power), power);
}


// ---------------------------------------------------------------------------------------------
// the optimal strategy: the fuel bound's schedule as feed-forward (hcvt_mj.scenarios.cycle.control's
// docstring; the schedule is hcvt_mj.bound.optimum's, one gear and one engine speed per step,
// written by the loop into userdata for each update). The driver still closes the speed loop.

static int Optimal(const mjtNum* s) {
  return s[kSStrategy] > 1.5;
}

// the optimal CVT's overrun: the driver asks no power and the schedule asks no gear (the bound
// declutched, stopped or braking there). The car then runs as the efficient strategy overruns:
// its gear choice at the overrun speed w_overrun (above the fuel cut's) and the stroke that holds
// it, so that the closed throttle brakes on the fuel cut as the car slows. In its last driving
// gear, the stroke holding the schedule's last driven speed, the stroke ran out as the car slowed
// and the engine fell below the fuel cut, burning at the motoring torque (the twin's UDDS: 7.73
// -> 5.67 % above the bound with ideal parts, 5.58 -> 4.55 % with every loss; HWFET 1.44 -> 1.28
// % and 0.62 -> 0.54 %)
// The stock truck overruns too: its highest gear at or below the present one whose engine turns
// at the overrun speed or faster, so that the closed throttle brakes on the fuel cut as the car
// slows (StockOverrunGear); kept in its own gear, it braked below the cut at the idle's fuel per
// revolution (the MuJoCo car's UDDS: 4.21 -> 4.03 % above the bound with ideal parts, 2.76 ->
// 2.49 % with every loss, 221 and 203 gear changes against 122 and 125; the twin's 3.93 -> 3.37 %
// and 2.75 -> 2.15 %)
static int OptimalOverrun(const Cycle* c, const mjtNum* s, mjtNum power) {
  return !(power > 0) && !(s[kSFfGear] >= 0 && s[kSFfGear] < c->ngear);
}

// the stock truck's gear in the overrun at wheel speed w in `gear`: the highest at or below it
// whose engine turns at w_overrun or faster (nd Nt w), the present one where none does
static int StockOverrunGear(const Cycle* c, int gear, mjtNum w) {
  for (int g = gear; g >= 0; g--) {
    if (Ratio(c, 0.0, c->gear[g]) * w >= c->w_overrun) return g;
  }
  return gear;
}

// the engine speed the optimal CVT's stroke holds (kSTarget), once a period: the schedule's, in
// the overrun the overrun speed, moving at most optimal_rate per second. The schedule's own
// speed is ramped at that rate (the feed-forward's), so it is followed exactly; the rate keeps the
// stroke from jumping between the two speeds as the overrun begins and ends (with the jump the
// flywheel's J w dratio/dt went through the line: UDDS 2.53 x Pmax with ideal parts, the relief
// valve with every loss)
static void OptimalTarget(const Cycle* c, mjtNum* s) {
  mjtNum want = s[kSOverrun] > 0.5 ? c->w_overrun : s[kSFfWe];
  mjtNum step = c->optimal_rate * c->dt, d = want - s[kSTarget];
  s[kSTarget] += d > step ? step : (d < -step ? -step : d);
}

// the gear: the schedule's where it asks for one of the car's gears, else (the schedule in
// neutral or at a stop: no gear asked) the present one; the powertrain shifts to it in drive.
// The CVT keeps its present gear while that gear's stroke can hold the engine within the
// efficient strategy's speed_band of the schedule's speed we_ff at wheel speed w (the bound
// changes gear as it likes, a shift costing it only the flywheel's energy; the car's shift
// declutches, rev-matches and slips in: on 200 s of UDDS the bound's 33 gear changes, all
// followed, cost the car 11 % more fuel than the bound; UDDS 0-300 s realistic: 3.99 % above it
// keeping the gear only where the stroke holds we_ff exactly, 3.59 % with the band)
// The stock truck takes the highest gear at or below the asked one that keeps its engine above
// neutral_margin x idle (the bound locks down to the idle speed; below the margin the powertrain
// declutches: on UDDS 0-300 s the realistic truck swung between drive and neutral every period
// in 5th at 810 rpm).
static int OptimalGear(const Cycle* c, int gear, mjtNum w, mjtNum gear_ff, mjtNum we_ff) {
  if (!(gear_ff >= 0) || !(gear_ff < c->ngear)) return gear;
  int g = (int)gear_ff;
  if (c->cvt && g != gear) {
    mjtNum a = we_ff > 0 && w > 0 ? AlphaFor(c, w, c->gear[gear], we_ff) : 0.0;
    mjtNum we_now = Ratio(c, Clip1(a), c->gear[gear]) * w, b = 1.0 + c->speed_band;
    if (we_ff / b <= we_now && we_now <= we_ff * b) return gear;
  }
  // (into a gear above the present one with the manual driver's downshift band down_band on w:
  // at the margin's edge it swung between the two every few periods)
  mjtNum lo = c->neutral_margin * c->w_idle;
  while (!c->cvt && g > 0 && Ratio(c, 0.0, c->gear[g]) * (g > gear ? w - c->down_band : w) < lo) g--;
  return g;
}

// the gear to slip in from rolling declutched (neutral): the schedule's (OptimalGear) or, none
// asked, the other strategies' choice at this wheel speed (the stock truck's upshift speeds, the
// CVT's Eq. 44 gears), not 1st
static int OptimalRestart(const Cycle* c, const mjtNum* s, mjtNum w) {
  int base = c->cvt ? HcvtHysteresisGear(c->up_hat, c->nup, w / c->wo, 0, 0.0)
                    : HcvtHysteresisGear(s + kSUp, c->ngear - 1, w, 0, 0.0);
  return OptimalGear(c, base, w, s[kSFfGear], s[kSFfWe]);
}

// the CVT's stroke: the alpha that puts the engine at the schedule's speed we_ff at the car's own
// wheel speed w in gear Nt (Eq. 26 solved for alpha), within [-1, 1] (at rest or at a low speed
// the full stroke, as both other strategies); the stock truck has none (0)
static mjtNum OptimalAlpha(const Cycle* c, mjtNum w, mjtNum Nt, mjtNum we_ff) {
  if (!c->cvt) return 0.0;
  if (!(we_ff > 0) || !(w > 0)) return 1.0;
  return Clip1(AlphaFor(c, w, Nt, we_ff));
}


// ---------------------------------------------------------------------------------------------
// the powertrain's state machine (hcvt_mj.scenarios.cycle.control's docstring)

// the full-load torque at engine speed we: the table (the scaled map's full-load column, see
// hcvt_mj.paper.fuel), linear between its speeds, held at its end values outside them
static mjtNum FullLoad(const Cycle* c, mjtNum we) {
  const mjtNum* w = c->full_w;
  const mjtNum* T = c->full_T;
  int n = c->nfull;
  if (!(we > w[0])) return T[0];
  if (we >= w[n - 1]) return T[n - 1];
  int i = 0;
  while (we > w[i + 1]) i++;
  return T[i] + (T[i + 1] - T[i]) * (we - w[i]) / (w[i + 1] - w[i]);
}

// the lowest speed at which the full load reaches T (the table's last speed if it never does)
static mjtNum FullLoadSpeed(const Cycle* c, mjtNum T) {
  const mjtNum* w = c->full_w;
  const mjtNum* TT = c->full_T;
  if (T <= TT[0]) return w[0];
  for (int i = 0; i + 1 < c->nfull; i++) {
    if (TT[i + 1] >= T) return w[i] + (w[i + 1] - w[i]) * (T - TT[i]) / (TT[i + 1] - TT[i]);
  }
  return w[c->nfull - 1];
}

static mjtNum Clip(const Cycle* c, mjtNum we, mjtNum Te) {
  mjtNum hi = FullLoad(c, we);
  Te = Te > -c->T_mot ? Te : -c->T_mot;
  return Te < hi ? Te : hi;
}

// the idle (speed) controller: load + PI toward w_target, within the engine's range
static mjtNum Idle(const Cycle* c, mjtNum* s, mjtNum we, mjtNum w_target, mjtNum load) {
  mjtNum e = w_target - we;
  mjtNum Te = load + c->idle_kp * e + c->idle_ki * (s[kSIdleI] + e * c->dt);
  mjtNum hi = FullLoad(c, we);
  if ((-c->T_mot < Te && Te < hi) || (Te >= hi && e < 0) || (Te <= -c->T_mot && e > 0)) {
    s[kSIdleI] += e * c->dt;
  }
  return Clip(c, we, Te);
}

static void To(mjtNum* s, int state) {
  s[kSState] = state, s[kSTstate] = 0.0, s[kSIdleI] = 0.0;
}

// the driver's force: Eq. 1's road load at v, the feed-forward m_eff (v_ahead - v) / T_p toward
// the schedule's speed T_p ahead, and the integral m ki I of the speed error
static mjtNum DriverForce(const Cycle* c, mjtNum v, mjtNum v_ahead, mjtNum m_eff, mjtNum I) {
  return c->drag * v * fabs(v) + c->rolling * tanh(v / 0.01)
         + m_eff * (v_ahead - v) / c->preview + c->mass * c->driver_ki * I;
}

// the slipping clutch locks: its slip below slip_lock, the gearbox side turning at least
// neutral_margin x idle (the speed below which the locked powertrain declutches: a lock below it
// declutched at once, and a slow roll chattered between drive, neutral and slip-in: US06's CVT
// paper strategy crawled at 3-5 km/h from 546 s, locked at 756 rpm where the full load is 6 N m)
static int SlipInLocks(const Cycle* c, mjtNum we, mjtNum w_gearbox) {
  return fabs(we - w_gearbox) < c->slip_lock && w_gearbox >= c->neutral_margin * c->w_idle;
}

// the optimal strategy's lowest locked engine speed: its schedule's, neutral_margin x (1 +
// speed_band) x idle (hcvt_mj.scenarios.cycle.optimum's followable_limits)
static mjtNum OptimalLockSpeed(const Cycle* c) {
  return c->neutral_margin * (1.0 + c->speed_band) * c->w_idle;
}

// the launch's (or a slip-in's, driving) lock at engine speed we, the gearbox side at w_gearbox,
// the engine locked there at we_locked (the overall ratio times the wheel speed): SlipInLocks;
// the optimal strategy's from standstill where its schedule's would, the locked engine at the
// schedule's lowest locked speed or faster (locked where the gearbox side first reached the
// engine held there, the realistic CVT's leaking line left the locked engine at the neutral
// margin, and the car swung between drive, neutral and slip-in at 6 km/h on UDDS)
static int LaunchLocks(const Cycle* c, const mjtNum* s, mjtNum we, mjtNum w_gearbox,
                       mjtNum we_locked) {
  return SlipInLocks(c, we, w_gearbox) &&
         !(Optimal(s) && s[kSRolling] < 0.5 && we_locked < OptimalLockSpeed(c));
}

// the engine speed the idle controller holds while the clutch slips in at capacity `demand`.
// From standstill: the launch line (launch[0] at no demand .. launch[1] at the peak torque), or
// the lowest speed whose full load gives the demand, or the gearbox side's if that turns faster.
// Rolling after a shift: the gearbox side's speed, so the clutch locks as soon as the engine
// matches it (where the gearbox side turns below neutral_margin x idle the clutch cannot lock:
// from there as from standstill). The optimal strategy launches as the schedule it follows:
// at the lowest speed whose full load gives the demand, from the schedule's lowest locked speed
// up (OptimalLockSpeed; on the launch line its clutch slipped with the engine at 1150-1450 rpm
// where the bound's slips at idle)
static mjtNum LaunchSpeed(const Cycle* c, int rolling, int optimal, mjtNum demand,
                          mjtNum w_gearbox) {
  if (rolling && w_gearbox >= c->neutral_margin * c->w_idle) return w_gearbox;
  mjtNum frac = demand / c->T_max < 1.0 ? demand / c->T_max : 1.0;
  mjtNum lock = OptimalLockSpeed(c);
  mjtNum w = optimal ? lock : c->launch[0] + frac * (c->launch[1] - c->launch[0]);
  // (the full load is held at its first speed's below it, so the lock speed may give the demand)
  mjtNum can = optimal && demand <= FullLoad(c, lock) ? lock : FullLoadSpeed(c, demand);
  w = w > can ? w : can;
  return w > w_gearbox ? w : w_gearbox;
}

// brake blending in drive (clutch locked): the engine torque for the wheel torque T_wheels
// through the overall ratio (plus `extra`, the active damping), within the engine's range; what
// the closed throttle cannot take the brakes take, so that Te ratio - brake = T_wheels whenever
// the wheels ask to slow (T_wheels < 0)
static void BrakeBlend(const Cycle* c, mjtNum we, mjtNum T_wheels, mjtNum ratio, mjtNum extra,
                       mjtNum* Te, mjtNum* brake) {
  *Te = Clip(c, we, T_wheels / ratio + extra);
  *brake = T_wheels < 0 ? Pos(-T_wheels + *Te * ratio) : 0.0;
}

// the efficient and the optimal CVT's and the optimal stock truck's slip-in after a shift
// (rolling) with the gearbox side at w_gearbox: it slips in while the driver brakes too, where the
// engine locked there turns above the neutral margin, so that the closed throttle brakes on its
// fuel cut (the optimal strategy shifts down while braking to keep the engine above the cut: its
// overrun); the paper strategy and the stock truck's manual driver declutch: neutral
static int BrakingSlipIn(const Cycle* c, const mjtNum* s, mjtNum w_gearbox) {
  return (c->cvt ? Efficient(s) : Optimal(s)) && s[kSRolling] > 0.5 &&
         w_gearbox >= c->neutral_margin * c->w_idle;
}

// the optimal stock truck's braking downshift on the car's kinetic energy: while the driver brakes
// (T_wheels < 0) into a gear whose gearbox side turns faster than the engine (w_gearbox), the
// engine idles through the gap (closed throttle above idle: its fuel cut above the cut's speed)
// and the slipping clutch then spins it up, its torque braking the car in place of the brakes'.
// The clutch's capacity: the motoring torque plus the flywheel's J (w_gearbox - we) / sync_time,
// at most what the driver's braking asks at the engine (-T_wheels / ratio); 0 where that cannot
// turn the closed-throttle engine faster (then it rev-matches on fuel, as the other strategies:
// the engine held at the gearbox side's speed by the idle controller, the clutch open)
static mjtNum KineticPull(const Cycle* c, const mjtNum* s, mjtNum we, mjtNum w_gearbox,
                          mjtNum T_wheels, mjtNum ratio) {
  if (c->cvt || !Optimal(s) || !(T_wheels < 0) || !(w_gearbox > we) || !(ratio > 0)) return 0.0;
  mjtNum want = c->T_mot + s[kSJe] * (w_gearbox - we) / c->sync_time;
  mjtNum most = -T_wheels / ratio;
  mjtNum pull = want < most ? want : most;
  return pull > c->T_mot ? pull : 0.0;
}

static Command Cmd(mjtNum Te, int lock, mjtNum capacity, mjtNum brake, int gear, mjtNum alpha) {
  Command cmd = {Te, capacity, brake, alpha, lock, gear};
  return cmd;
}

static Command Powertrain(const Cycle* c, mjtNum* s, mjtNum w, mjtNum we, mjtNum w3, mjtNum v,
                          mjtNum F, int stopping, mjtNum P) {
  s[kSTstate] += c->dt;
  mjtNum T_wheels = F * c->R < c->T_wheels_max ? F * c->R : c->T_wheels_max;
  mjtNum power = Pos(F * v);
  int gear = (int)s[kSGear];
  if ((int)s[kSState] == kStop) {
    if (!stopping && F > 0) {
      s[kSGear] = gear = 0;
      s[kSLastDir] = 0.0;                 // (a launch: no shift to hunt against)
      To(s, kLaunch);
      s[kSRolling] = 0;
    } else {
      return Cmd(Idle(c, s, we, c->w_idle, 0.0), 0, 0.0, c->brake_hold, 0,
                 StrategyAlpha(c, s, w, c->gear[0]));
    }
  }
  int state = (int)s[kSState];
  mjtNum Nt = c->gear[gear];
  mjtNum ratio_was = Ratio(c, s[kSAlpha], Nt);
  // the optimal strategy's stroke follows its (ramped) engine speed through a shift too, so the
  // rev-match's target Nt w3 moves with it and the slip-in locks at the stroke the drive then
  // holds: set once at the shift's start, the stroke jumped at the slip-in by up to 0.9 (the
  // schedule's speed had moved on) and the lock jerked the line to Pmax (UDDS realistic: the
  // relief valve after 3-4 and 4-5 upshifts)
  if (state == kDrive || state == kNeutral || state == kLaunch || (state == kShift && Optimal(s))) {
    s[kSAlpha] = StrategyAlpha(c, s, c->cvt ? v / c->R : w, Nt);
  }
  mjtNum alpha = s[kSAlpha];
  mjtNum ratio = Ratio(c, alpha, Nt);
  if (state == kNeutral) {
    if (v < 0.05 && stopping) {
      To(s, kStop);
      return Cmd(Idle(c, s, we, c->w_idle, 0.0), 0, 0.0, c->brake_hold, 0, alpha);
    }
    if (F > 0 && !stopping) {
      if (Optimal(s)) {
        s[kSGear] = gear = OptimalRestart(c, s, w);
        s[kSOverrun] = 0.0;
      } else {
        s[kSLastDir] = 0.0;
        s[kSGear] = gear = c->cvt ? StrategyGear(c, s, w, v / c->R, 0, power, T_wheels)
                                  : HcvtHysteresisGear(s + kSUp, c->ngear - 1, w, 0, 0.0);
      }
      To(s, kLaunch);
      s[kSRolling] = 0;
      state = kLaunch;
    } else {
      return Cmd(Idle(c, s, we, c->w_idle, 0.0), 0, 0.0, Pos(-T_wheels), gear, alpha);
    }
  }
  if (state == kLaunch) {
    Nt = c->gear[gear];
    ratio = Ratio(c, alpha, Nt);
    if (F <= 0 && BrakingSlipIn(c, s, Nt * w3)) {
      // the efficient CVT's slip-in after a shift while the driver brakes: the engine held at the
      // gearbox side's speed, locked on the match, so that the closed throttle brakes with the car
      // on its fuel cut (declutched, it idled at the idle rate until the driver asked for power)
      if (SlipInLocks(c, we, Nt * w3)) {
        To(s, kDrive);
        s[kSTeCeiling] = c->slip_in_rate * c->dt;
        return Cmd(0.0, 1, 0.0, Pos(-T_wheels), gear, alpha);
      }
      mjtNum pull = KineticPull(c, s, we, Nt * w3, T_wheels, ratio);
      if (pull > 0) return Cmd(-c->T_mot, 0, pull, Pos(-T_wheels - pull * ratio), gear, alpha);
      return Cmd(Idle(c, s, we, Nt * w3, 0.0), 0, 0.0, Pos(-T_wheels), gear, alpha);
    }
    if (F <= 0) {
      To(s, kNeutral);
      return Cmd(Idle(c, s, we, c->w_idle, 0.0), 0, 0.0, Pos(-T_wheels), gear, alpha);
    }
    mjtNum demand = T_wheels / ratio;
    demand = demand < c->clutch_max * c->T_max ? demand : c->clutch_max * c->T_max;
    if (c->cvt) {                 // the CVT's line: the clutch slips in at a rate
      mjtNum was = isfinite(s[kSCapacity]) ? s[kSCapacity] : 0.0, most = was + c->slip_in_rate * c->dt;
      demand = demand < most ? demand : most;
    }
    if (LaunchLocks(c, s, we, Nt * w3, ratio * w)) {
      To(s, kDrive);
      mjtNum Te = Clip(c, we, T_wheels / ratio);
      if (c->cvt) {            // the torque rises from the clutch's capacity at the lock
        mjtNum was = isfinite(s[kSCapacity]) ? s[kSCapacity] : 0.0;
        Te = Te < was + c->slip_in_rate * c->dt ? Te : was + c->slip_in_rate * c->dt;
      }
      s[kSTeCeiling] = Te + c->slip_in_rate * c->dt;
      return Cmd(Te, 1, 0.0, 0.0, gear, alpha);
    }
    mjtNum w_launch = LaunchSpeed(c, s[kSRolling] > 0.5, Optimal(s), demand, Nt * w3);
    return Cmd(Idle(c, s, we, w_launch, demand), 0, demand, 0.0, gear, alpha);
  }
  if (state == kShift) {
    Nt = c->gear[gear];
    mjtNum target = Nt * w3;
    mjtNum brake = Pos(-T_wheels);
    // (the optimal strategy's braking downshift: the engine idles through the gap, KineticPull)
    int kinetic = KineticPull(c, s, we, target, T_wheels, ratio) > 0;
    if (s[kSTstate] >= c->shift_timeout ||
        (s[kSTstate] >= c->shift_slip_in && (kinetic || fabs(we - target) < 0.25 * target))) {
      To(s, kLaunch);                  // the driver lets the clutch slip the rest in
      s[kSRolling] = 1;
    }
    if (kinetic) return Cmd(Idle(c, s, we, c->w_idle, 0.0), 0, 0.0, brake, gear, alpha);
    mjtNum Te = s[kSJe] * (target - we) / c->sync_time;
    Te = Te > -c->T_mot ? Te : -c->T_mot;
    mjtNum hi = FullLoad(c, we);
    return Cmd(Te < hi ? Te : hi, 0, 0.0, brake, gear, alpha);
  }
  // drive: clutch locked
  int next = StrategyGear(c, s, w, v / c->R, gear, power, T_wheels);
  if (next != gear) {
    s[kSGear] = next;
    s[kSAlpha] = StrategyAlpha(c, s, w, c->gear[next]);
    To(s, kShift);
    return Cmd(0.0, 0, 0.0, Pos(-T_wheels), next, s[kSAlpha]);
  }
  if (ratio * w < c->neutral_margin * c->w_idle) {
    To(s, kNeutral);
    return Cmd(Idle(c, s, we, c->w_idle, 0.0), 0, 0.0, Pos(-T_wheels), gear, alpha);
  }
  mjtNum damp = 0.0;
  if (c->pump_act >= 0) {         // the compressible line: damp the flywheel on the line
    mjtNum w2 = c->n2 * we / Nt;  // the pump's speed (Eq. 7), the stroke its leakage takes
    mjtNum leak = c->Kleak > 0 && w2 != 0 ? c->Kleak * P / (c->vp_vm * c->Vm * w2) : 0.0;
    damp = -c->damping * (we - Ratio(c, alpha - leak, Nt) * w);
  }
  // the flywheel's torque of the ratio's change over the next period, J w dratio/dt, from the
  // engine rather than through the line
  // (outside the ramp below: a ramp that held it back would leave it to the line)
  damp += s[kSJe] * w * (ratio - ratio_was) / c->dt;
  if (c->cvt) {                   // after the lock the demand's torque rises at most slip_in_rate
    if (T_wheels / ratio > s[kSTeCeiling]) T_wheels = s[kSTeCeiling] * ratio;
    s[kSTeCeiling] += c->slip_in_rate * c->dt;
  }
  mjtNum Te, brake;
  BrakeBlend(c, we, T_wheels, ratio, damp, &Te, &brake);
  return Cmd(Te, 1, 0.0, brake, gear, alpha);
}


// ---------------------------------------------------------------------------------------------
// actuation (hcvt_mj.model.clutch.ClutchBrakes, hcvt_mj.model.couplings.Couplings.set_alpha)

static void Actuate(const Cycle* c, const mjModel* m, mjData* d, mjtNum* s, const Command* cmd) {
  mjModel* mm = (mjModel*)m;     // the commands live in the model: see the header
  if (cmd->gear != (int)s[kSGearSet]) {
    mm->wrap_prm[c->ratio_adr] = -c->gear[cmd->gear];
    s[kSGearSet] = cmd->gear;
  }
  int locked = s[kSLocked] > 0.5;
  if (cmd->lock) {
    if (!locked) {           // the gearbox equality on, zero residual at the present positions
      mjtNum* row = mm->eq_data + mjNEQDATA * c->gearbox;
      row[1] = -m->wrap_prm[c->ratio_adr];
      row[2] = row[3] = row[4] = 0.0;
      HcvtZeroResidual(m, d, c->gearbox);
      d->eq_active[c->gearbox] = 1;
      mm->tendon_frictionloss[c->clutch] = 0.0;
      s[kSLocked] = 1, s[kSCapacity] = 0.0;
    }
  } else if (locked) {
    d->eq_active[c->gearbox] = 0;
    mm->tendon_frictionloss[c->clutch] = Pos(cmd->capacity);
    s[kSLocked] = 0, s[kSCapacity] = cmd->capacity;
  } else if (cmd->capacity != s[kSCapacity]) {
    mm->tendon_frictionloss[c->clutch] = Pos(cmd->capacity);
    s[kSCapacity] = cmd->capacity;
  }
  if (cmd->brake != s[kSBrake]) {
    mjtNum t = Pos(cmd->brake);
    mjtNum f = 0.5 * c->front_share * t, r = 0.5 * (1.0 - c->front_share) * t;
    mm->dof_frictionloss[c->brake_dof[0]] = mm->dof_frictionloss[c->brake_dof[1]] = f;
    mm->dof_frictionloss[c->brake_dof[2]] = mm->dof_frictionloss[c->brake_dof[3]] = r;
    s[kSBrake] = cmd->brake;
  }
  if (c->cvt && cmd->alpha != s[kSAlphaSet]) {
    if (c->pump_act >= 0) {
      d->ctrl[c->pump_act] = cmd->alpha;
    } else {                 // the rigid line: slope Vp alpha / Vm at unchanged residual (Eq. 11)
      HcvtReanchor(m, d, c->hydraulic, cmd->alpha * c->vp_vm);
    }
    s[kSAlphaSet] = cmd->alpha;
  }
  d->ctrl[c->engine_act] = cmd->Te;
}


// ---------------------------------------------------------------------------------------------
// the probe (as hcvt_mj.run.probe.CarProbe reads the car; the constraint rows' power per kind)

// `forces`: 0 before the first step (t = 0, in the forward's passive stage: no constraint force
// of this state is solved yet): the constraint-derived columns are then 0
static void Probe(const Cycle* c, const mjModel* m, const mjData* d, mjtNum* row, int forces) {
  const mjtNum* qv = d->qvel;
  const mjtNum* vc = qv + c->chassis_dof;
  row[cV] = HcvtForwardSpeed(d, c->chassis_qpos, c->chassis_dof);
  row[cWl] = c->s_left * qv[c->left_dof], row[cWr] = c->s_right * qv[c->right_dof];
  row[cW] = 0.5 * (row[cWl] + row[cWr]);
  row[cWe] = c->s_engine * qv[c->engine_dof];
  row[cW3] = c->s_shaft3 * qv[c->shaft3_dof];
  row[cWfl] = qv[c->fl_dof], row[cWfr] = qv[c->fr_dof];
  row[cWh] = c->cvt ? c->s_motor * qv[c->motor_dof] : 0.0;
  row[cQe] = d->qpos[c->engine_qpos];
  row[cClutch] = -d->qfrc_constraint[c->engine_dof];
  // Eq. 25: the mean of the torques the differential passes to the two half shafts
  row[cTw] = forces ? HcvtEqualityTorque(m, d, c->differential, c->left_dof, 0.5 * c->s_left,
                                     c->right_dof, 0.5 * c->s_right) : 0.0;
  if (c->hydraulic >= 0) {        // Eq. 8: the rigid line's torque on the motor shaft is Vm P
    row[cP] = forces ? HcvtEqualityTorque(m, d, c->hydraulic, c->motor_dof, c->s_motor, -1, 0.0)
                       / c->Vm : 0.0;
  } else {
    row[cP] = c->pressure_adr >= 0 ? d->act[c->pressure_adr] : 0.0;
  }
  // the constraint rows' power per kind, in row order (MuJoCo orders them by type)
  mjtNum p[4] = {0, 0, 0, 0};
  for (int r = 0; forces && r < d->nefc; r++) {
    int t = d->efc_type[r];
    int k = t == mjCNSTR_EQUALITY ? 0 : t == mjCNSTR_FRICTION_DOF ? 1
            : t == mjCNSTR_FRICTION_TENDON ? 2 : t >= mjCNSTR_CONTACT_FRICTIONLESS ? 3 : -1;
    if (k >= 0) p[k] += d->efc_force[r] * d->efc_vel[r];
  }
  row[cPeq] = p[0], row[cPfdof] = p[1], row[cPften] = p[2], row[cPcon] = p[3];
  mjtNum road = 0, all = 0;
  for (int i = 0; i < 6; i++) road += d->qfrc_passive[c->chassis_dof + i] * vc[i];
  for (int i = 0; i < m->nv; i++) all += d->qfrc_passive[i] * qv[i];
  row[cProad] = road, row[cPpassive] = all - road;
  row[cHydIn] = row[cHydOut] = 0.0;
  if (c->pump_act >= 0) HcvtHydrostatPower(d, c->pump_act, c->motor_act, row + cHydIn, row + cHydOut);
  row[cRelief] = c->relief_adr >= 0 ? d->plugin_state[c->relief_adr] : 0.0;
}


// ---------------------------------------------------------------------------------------------
// one control update: probe, driver, powertrain, actuators

static void Update(const Cycle* c, const mjModel* m, mjData* d, mjtNum* s, int forces) {
  mjtNum* row = s;
  const mjtNum* in = d->userdata;
  Probe(c, m, d, row, forces);
  row[cT] = (mjtNum)((long)s[kSStep] / c->nstep) * c->dt;    // k dt, as the loop's sample times
  row[cX] = d->qpos[c->chassis_qpos] - s[kSX0];
  mjtNum v = row[cV], w = row[cW], we = row[cWe];
  if (!isfinite(v)) return;      // the loop reports the divergence
  s[kSFfGear] = in[kInFfGear], s[kSFfWe] = in[kInFfWe];     // the optimal strategy's, this period
  if (c->cvt && Optimal(s)) OptimalTarget(c, s);
  // the driver (before the powertrain's update: its state and ratio of the last period)
  int gear = (int)s[kSGear];
  mjtNum ratio = Ratio(c, s[kSAlpha], c->gear[gear]);
  mjtNum m_eff = s[kSMbase] + (s[kSLocked] > 0.5 ? s[kSJe] * ratio * ratio / (c->R * c->R) : 0.0);
  mjtNum e = in[kInVref] - v;
  if ((int)s[kSState] != kStop) s[kSDriverI] += e * c->dt;
  mjtNum F = DriverForce(c, v, in[kInVahead], m_eff, s[kSDriverI]);
  Command cmd = Powertrain(c, s, w, we, row[cW3], v, F, in[kInStopping] > 0.5, row[cP]);
  Actuate(c, m, d, s, &cmd);
  row[cVref] = in[kInVref];
  row[cTe] = cmd.Te, row[cF] = F, row[cGear] = cmd.gear, row[cNt] = c->gear[cmd.gear];
  row[cAlpha] = cmd.alpha, row[cState] = s[kSState], row[cLocked] = s[kSLocked];
  row[cCapacity] = s[kSCapacity], row[cBrake] = cmd.brake;
}

// arm: the controllers' state at t = 0 (the car settled, the engine at idle)
static void Arm(const Cycle* c, const mjModel* m, mjData* d, mjtNum* s) {
  mju_zero(s, kNState);
  s[kSArmed] = 1;
  s[kSState] = kStop;
  s[kSGearSet] = -1, s[kSAlphaSet] = NAN, s[kSCapacity] = NAN, s[kSBrake] = NAN;
  s[kSLocked] = d->eq_active[c->gearbox];
  s[kSX0] = d->qpos[c->chassis_qpos];
  s[kSStrategy] = d->userdata[kInStrategy];
  for (int g = 0; g + 1 < c->ngear; g++) s[kSUp + g] = d->userdata[kInUpshift + g];
  s[kSTarget] = c->w_floor;
  s[kSAlpha] = StrategyAlpha(c, s, 0.0, c->gear[0]);
  // the inertias the engine and the wheels carry on their own: M's diagonal (the last entry of
  // each row of the CSR mass matrix, computed before the passive stage)
  s[kSJe] = HcvtDiagonal(m, d, c->engine_dof);
  mjtNum Jw = 0;
  for (int i = 0; i < 4; i++) Jw += HcvtDiagonal(m, d, c->brake_dof[i]);
  s[kSMbase] = c->mass + Jw / (c->R * c->R);
}


// ---------------------------------------------------------------------------------------------
// callbacks

static int NState(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return kNState;
}

static int Init(const mjModel* m, mjData* d, int instance) {
  if (m->nuserdata < kInputs) {
    mju_warning("%s instance '%s': the model needs nuserdata >= %d for the schedule's inputs",
                kPluginName, HcvtInstanceName(m, instance), kInputs);
    return -1;
  }
  Cycle* c = Create(m, instance);
  if (!c) return -1;
  d->plugin_data[instance] = (uintptr_t)c;
  mju_zero(d->plugin_state + m->plugin_stateadr[instance], kNState);
  return 0;
}

static void Copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  (void)m;
  HcvtCopyData(dest, src, instance, sizeof(Cycle), kPluginName);
}

static void Reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)plugin_data;
  mju_zero(plugin_state + m->plugin_stateadr[instance], kNState);
}

// the first update, t = 0: in the first forward after the loop armed the plugin
static void Compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  if (!(capability_bit & mjPLUGIN_PASSIVE)) return;
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  if (!c || !HcvtFirstUpdate(d, s, kInArmed, kSArmed)) return;
  Arm(c, m, d, s);
  Update(c, m, d, s, 0);
}

// the updates at the end of every control period
static void Advance(const mjModel* m, mjData* d, int instance) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  if (c && HcvtPeriodEnd(d, s, kInArmed, kSArmed, kSStep, c->nstep)) Update(c, m, d, s, 1);
}

// The laws alone, on instance `instance` of an mjData, exported for their tests (through
// ctypes: tests/test_cycle_strategy.py, tests/test_cycle_laws.py); the plugin itself never calls
// these wrappers. A bad instance or argument gives -1 (NAN).
#define HCVT_EXPORT __attribute__((visibility("default")))

// the efficient strategy's gear choice with the target speed and the driver's power given (its
// dwell clock in plugin_state)
HCVT_EXPORT int hcvt_cycle_efficient_gear(const mjModel* m, mjData* d, int instance, double w,
                                          int gear, double we_target, double power) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  if (!c || !c->cvt || gear < 0 || gear >= c->ngear) return -1;
  return EfficientGear(c, d->plugin_state + m->plugin_stateadr[instance], w, gear, we_target,
                       power);
}

// the engine's fuel rate (kg/s) the efficient gear choice weighs at speed we and torque Te (the
// sampled fuel model, bilinear)
HCVT_EXPORT double hcvt_cycle_fuel_rate(const mjModel* m, const mjData* d, int instance,
                                        double we, double Te) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  return c && c->cvt ? FuelRate(c, we, Te) : NAN;
}

// the fuel (kg) the efficient gear choice counts for a shift from engine speed we_now to we_new
// at the driver's power
HCVT_EXPORT double hcvt_cycle_shift_cost(const mjModel* m, const mjData* d, int instance,
                                         double we_now, double we_new, double power) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  return c && c->cvt ? ShiftCost(c, we_now, we_new, power) : NAN;
}

// the efficient strategy's target engine speed after one control period at wheel speed w and the
// driver's power `power` (its filter and target in plugin_state, moved as the plugin moves them)
HCVT_EXPORT double hcvt_cycle_we_target(const mjModel* m, mjData* d, int instance, double w,
                                        double power) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  if (!c || !c->cvt) return NAN;
  return WeTarget(c, d->plugin_state + m->plugin_stateadr[instance], w, power);
}

// the stock truck's gear (schedule and kick-down) at wheel speed w in `gear` with the wheel torque
// T_wheels, above the gear's full load for `over` s; the upshift speeds the armed state's, or before the plugin is armed the userdata's
HCVT_EXPORT int hcvt_cycle_stock_gear(const mjModel* m, const mjData* d, int instance, double w,
                                      int gear, double T_wheels, double over) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  if (!c || c->cvt || gear < 0 || gear >= c->ngear) return -1;
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  return StockGear(c, s[kSArmed] > 0.5 ? s + kSUp : d->userdata + kInUpshift, w, gear, T_wheels,
                   over);
}

// the driver's force at speed v with the schedule's v_ahead, the effective mass m_eff and the
// integral I of the speed error
HCVT_EXPORT double hcvt_cycle_driver_force(const mjModel* m, const mjData* d, int instance,
                                           double v, double v_ahead, double m_eff, double I) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  return c ? DriverForce(c, v, v_ahead, m_eff, I) : NAN;
}

// the effective mass the driver's feed-forward uses: the car and wheels (the data's, once armed)
// and, clutch locked, the engine's flywheel through the overall ratio of gear and alpha
HCVT_EXPORT double hcvt_cycle_effective_mass(const mjModel* m, const mjData* d, int instance,
                                             int locked, int gear, double alpha) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  if (!c || gear < 0 || gear >= c->ngear) return NAN;
  const mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  mjtNum ratio = Ratio(c, alpha, c->gear[gear]);
  return s[kSMbase] + (locked ? s[kSJe] * ratio * ratio / (c->R * c->R) : 0.0);
}

// the slip-in's lock condition (1 locks) at engine speed we, the gearbox side at w_gearbox
HCVT_EXPORT int hcvt_cycle_slip_in_locks(const mjModel* m, const mjData* d, int instance,
                                         double we, double w_gearbox) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  return c ? SlipInLocks(c, we, w_gearbox) : -1;
}

// the clutch's capacity with which the car's kinetic energy spins the closed-throttle engine up
// in a braking downshift's slip-in (KineticPull; 0: none, the engine rev-matched on fuel) for the
// strategy `strategy` (hcvt_mj.scenarios.cycle.control.STRATEGIES' index), the engine's
// inertia J (kg m^2, the armed run's mass-matrix diagonal) at we, the gearbox side at w_gearbox,
// the driver's wheel torque T_wheels through the overall ratio
HCVT_EXPORT double hcvt_cycle_kinetic_pull(const mjModel* m, const mjData* d, int instance,
                                           int strategy, double J, double we, double w_gearbox,
                                           double T_wheels, double ratio) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  if (!c) return NAN;
  mjtNum s[kNState] = {0};
  s[kSStrategy] = strategy;
  s[kSJe] = J;
  return KineticPull(c, s, we, w_gearbox, T_wheels, ratio);
}

// the launch's lock (1 locks) for the strategy `strategy` (hcvt_mj.scenarios.cycle.control.
// STRATEGIES' index), after a shift (`rolling`) or not, at engine speed we, the gearbox side at
// w_gearbox, the engine locked at we_locked
HCVT_EXPORT int hcvt_cycle_launch_locks(const mjModel* m, const mjData* d, int instance,
                                        int strategy, int rolling, double we, double w_gearbox,
                                        double we_locked) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  if (!c) return -1;
  mjtNum s[kNState] = {0};
  s[kSStrategy] = strategy, s[kSRolling] = rolling;
  return LaunchLocks(c, s, we, w_gearbox, we_locked);
}

// the engine speed held while the clutch slips in at capacity `demand` (rolling: after a shift)
// for the strategy `strategy` (hcvt_mj.scenarios.cycle.control.STRATEGIES' index)
HCVT_EXPORT double hcvt_cycle_launch_speed(const mjModel* m, const mjData* d, int instance,
                                           int strategy, int rolling, double demand,
                                           double w_gearbox) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  mjtNum s[kNState] = {0};
  s[kSStrategy] = strategy;
  return c ? LaunchSpeed(c, rolling, Optimal(s), demand, w_gearbox) : NAN;
}

// the slip-in under braking after a shift (1: it slips in and locks on the closed throttle
// rather than declutching) for the strategy `strategy` (hcvt_mj.scenarios.cycle.control.STRATEGIES'
// index), after a shift (`rolling`) with the gearbox side at w_gearbox
HCVT_EXPORT int hcvt_cycle_braking_slip_in(const mjModel* m, const mjData* d, int instance,
                                           int strategy, int rolling, double w_gearbox) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  if (!c) return -1;
  mjtNum s[kNState] = {0};
  s[kSStrategy] = strategy, s[kSRolling] = rolling;
  return BrakingSlipIn(c, s, w_gearbox);
}

// the full-load torque the controller allows at engine speed we
HCVT_EXPORT double hcvt_cycle_full_load(const mjModel* m, const mjData* d, int instance,
                                        double we) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  return c ? FullLoad(c, we) : NAN;
}

// brake blending in drive: the engine torque and the brake torque (out[0], out[1]) for the wheel
// torque T_wheels through the overall ratio, with `extra` engine torque (the active damping)
HCVT_EXPORT int hcvt_cycle_brake_blend(const mjModel* m, const mjData* d, int instance,
                                       double we, double T_wheels, double ratio, double extra,
                                       double* out) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  if (!c || !(ratio > 0)) return -1;
  BrakeBlend(c, we, T_wheels, ratio, extra, out, out + 1);
  return 0;
}

// the optimal strategy's law: the gear (returned) and the CVT's stroke (*alpha) for the
// schedule's gear gear_ff (0-based, negative: none asked) and engine speed we_ff at wheel speed w
// in the present gear
HCVT_EXPORT int hcvt_cycle_optimal_command(const mjModel* m, mjData* d, int instance,
                                           double w, int gear, double gear_ff, double we_ff,
                                           double* alpha) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  (void)m;
  if (!c || gear < 0 || gear >= c->ngear || !alpha) return -1;
  int g = OptimalGear(c, gear, w, gear_ff, we_ff);
  *alpha = OptimalAlpha(c, w, c->gear[g], we_ff);
  return g;
}

// the optimal strategy's period on the instance's state (the strategy set to optimal): the
// schedule's gear_ff and we_ff read, the CVT's stroke's engine speed moved (OptimalTarget, with
// the overrun of the period before), then the gear at wheel speed w in `gear` with the driver's
// power `power` (StrategyGear: in the overrun the CVT's efficient choice at the overrun speed, the
// stock truck's StockOverrunGear); the engine speed the stroke then holds in *target (the stock
// truck: no stroke, a value it ignores), whether the car overruns in *overrun
HCVT_EXPORT int hcvt_cycle_optimal_overrun(const mjModel* m, mjData* d, int instance, double w,
                                           int gear, double gear_ff, double we_ff, double power,
                                           double* target, int* overrun) {
  const Cycle* c = (const Cycle*)d->plugin_data[instance];
  if (!c || gear < 0 || gear >= c->ngear || !target || !overrun) return -1;
  mjtNum* s = d->plugin_state + m->plugin_stateadr[instance];
  s[kSStrategy] = 2.0;                       // hcvt_mj.scenarios.cycle.control.STRATEGIES
  s[kSFfGear] = gear_ff, s[kSFfWe] = we_ff;
  if (c->cvt) OptimalTarget(c, s);
  int g = StrategyGear(c, s, w, w, gear, power, 0.0);
  *target = s[kSTarget], *overrun = s[kSOverrun] > 0.5;
  return g;
}

mjPLUGIN_LIB_INIT(hcvt_cycle_control) {
  if (mjp_getPlugin(kPluginName, NULL)) return;
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = kPluginName;
  plugin.capabilityflags = mjPLUGIN_PASSIVE;
  plugin.nattribute = kNumAttr;
  plugin.attributes = kAttributes;
  plugin.nstate = NState;
  plugin.init = Init;
  plugin.destroy = HcvtDestroyData;
  plugin.copy = Copy;
  plugin.reset = Reset;
  plugin.compute = Compute;
  plugin.advance = Advance;
  mjp_registerPlugin(&plugin);
}
