// Muscle and valve physics of MuscleArmReach-v0 (docs/design.md §4.3, seed 003
// sections 2.1.2 and 3.5), kept apart from the Bullet env so that it can be
// tested alone, and the analytic reference model of the whole arm.
//
// Pneumatic artificial muscle (FESTO MAS-20-like), Tondu-Lopez force with
// the end-effect correction k, gauge pressure p, contraction eps:
//   F(p, eps) = max(0, pi r0^2 p [a (1 - k eps)^2 - b]),
//   a = 3 / tan^2(alpha0),  b = 1 / sin^2(alpha0),
// so that F = 0 at the maximum contraction a (1 - k eps_max)^2 = b:
//   eps_max = (1 - sqrt(b / a)) / k = (1 - 1 / (sqrt(3) cos(alpha0))) / k
// (0.2503 for alpha0 = 25 deg, k = 1.45).
// Chamber volume from the braid geometry (a cylinder of constant thread
// length l0 / cos(alpha0) wound n times), plus the dead volume of fittings
// and tubing:
//   V(eps) = (pi r0^2 l0 / sin^2 alpha0) (1 - eps) [1 - (1 - eps)^2 cos^2 alpha0] + V_dead,
//   dV/deps = (pi r0^2 l0 / sin^2 alpha0) [3 (1 - eps)^2 cos^2 alpha0 - 1]
// (V(0) = pi r0^2 l0 + V_dead: the undeformed cylinder).
//
// Valve (on/off solenoid), ISO 6358-1 mass flow through a sonic conductance
// C and critical pressure ratio b_c, absolute pressures, upstream p_u,
// downstream p_d, x = p_d / p_u, upstream temperature T_u:
//   choked    (x <= b_c):        qm = C rho0 p_u sqrt(T0 / T_u)
//   subsonic  (b_c < x <= x_l):  qm = C rho0 p_u sqrt(T0 / T_u) sqrt(1 - ((x - b_c) / (1 - b_c))^2)
//   laminar   (x_l < x <= 1):    qm = qm(x_l) (1 - x) / (1 - x_l)
// rho0 = 1.185 kg/m^3 at T0 = 293.15 K (ISO 8778 reference air). The
// laminar branch near x = 1 (ISO 6358-3:2014; Simscape's pneumatic valves,
// x_l = 0.999) replaces the subsonic square root, whose slope is infinite at
// x = 1, by a straight line through the same point: the flow stays
// continuous and Lipschitz, so the explicit integrator settles on the
// upstream pressure instead of chattering around it; it changes the flow
// only for |p_u - p_d| < 0.1 % of p_u. The flow is signed: if the
// "downstream" side is at the higher pressure, air flows back.
//
// Chamber (one muscle), polytropic filling and venting with the flow
// temperature T (docs/design.md §4.3), absolute pressure p:
//   dp/dt = (n R T / V) (qm_in - qm_out) - n (p / V) dV/dt,
//   dm/dt = qm_in - qm_out,
// n = 1.2, R = 287 J/(kg K), T = 293 K. The inflow comes from the supply
// (600 kPa gauge), the outflow goes to the atmosphere (101.3 kPa); both
// flows are evaluated with T as the upstream temperature. The chamber mass m
// is tracked beside p: for n != 1 the model implies a chamber temperature
// T_c = p V / (R m) that rises while filling and falls while venting (for
// n = 1 it stays T and m = p V / (R T)).
//
// Arm (reference model): one revolute joint, pulley radius r, muscle 1
// contracts when theta grows:
//   eps1 = eps0 + r theta / l0,  eps2 = eps0 - r theta / l0,
//   J thetaddot = r (F1 - F2) - b_v thetadot,
// with hard stops at |theta| = theta_max = (eps_max - eps0) l0 / r, where a
// muscle would exceed its maximum contraction.
#ifndef DEMOGYM_ENVS_MUSCLE_PNEUMATICS_H_
#define DEMOGYM_ENVS_MUSCLE_PNEUMATICS_H_

#include <Eigen/Core>
#include <cmath>

namespace demogym {

constexpr double kBar = 1e5;  // [Pa]

struct MuscleParams {
  double rest_length = 0.25;                 // l0 [m] (FESTO MAS-20-like)
  double rest_radius = 0.01;                 // r0 [m] (MAS-20: 20 mm inner diameter)
  double braid_angle = 25.0 * M_PI / 180.0;  // alpha0 [rad]
  double end_effect = 1.45;                  // k, Tondu-Lopez end-effect correction
  double dead_volume = 1e-5;                 // V_dead [m^3] (fittings and tubing)

  double a() const;                // 3 / tan^2(alpha0)
  double b() const;                // 1 / sin^2(alpha0)
  double max_contraction() const;  // eps_max: a (1 - k eps)^2 = b
};

struct ValveParams {
  double sonic_conductance = 1e-8;        // C [m^3/(s Pa)] (= 1 dm^3/(s bar))
  double critical_ratio = 0.3;            // b_c
  double laminar_ratio = 0.999;           // x_l, start of the laminar branch
  double reference_density = 1.185;       // rho0 [kg/m^3] (ISO 8778)
  double reference_temperature = 293.15;  // T0 [K] (ISO 8778)
};

struct GasParams {
  double polytropic_n = 1.2;    // n
  double gas_constant = 287.0;  // R [J/(kg K)]
  double temperature = 293.0;   // T [K]
  double atmosphere = 101.3e3;  // absolute [Pa]
  double supply_gauge = 600e3;  // supply above atmosphere [Pa]

  double supply() const { return atmosphere + supply_gauge; }  // absolute [Pa]
};

struct PneumaticParams {
  MuscleParams muscle;
  ValveParams valve;
  GasParams gas;
};

// Tondu-Lopez force [N] at gauge pressure p_gauge [Pa] and contraction eps;
// never negative.
double MuscleForce(const MuscleParams& m, double p_gauge, double eps);
// Chamber volume V(eps) [m^3] and its slope dV/deps [m^3].
double MuscleVolume(const MuscleParams& m, double eps);
double MuscleVolumeSlope(const MuscleParams& m, double eps);

// ISO 6358 mass flow [kg/s] from the port at p_from to the port at p_to
// (absolute [Pa]) at upstream temperature t_up [K]; negative when p_to > p_from.
double ValveMassFlow(const ValveParams& v, double p_from, double p_to, double t_up);

// What the two valves of one muscle do during an interval.
struct ValveCommand {
  bool inlet = false;    // supply -> chamber
  bool exhaust = false;  // chamber -> atmosphere
};

struct ChamberState {
  double p = 101.3e3;  // absolute pressure [Pa]
  double m = 0.0;      // air mass [kg]
};

// Net mass inflow [kg/s] at chamber pressure p.
double ChamberMassFlow(const PneumaticParams& pp, double p, ValveCommand valves);
// dp/dt [Pa/s] at chamber pressure p, volume V, volume rate Vdot.
double ChamberPressureRate(const PneumaticParams& pp, double p, double volume, double volume_rate,
                           ValveCommand valves);

// Advances one chamber by h with classical RK4 on (p, m), V and Vdot held.
// Returns the mass that entered over the step [kg] (RK4's quadrature of the
// net flow; equal to the change of s->m).
double ChamberRk4Step(const PneumaticParams& pp, double volume, double volume_rate,
                      ValveCommand valves, double h, ChamberState* s);

// Polytropic change of a closed chamber from volume v0 to v1 (p V^n = const;
// the mass is unchanged).
void ChamberVolumeChange(const PneumaticParams& pp, double v0, double v1, ChamberState* s);

// PWM of u in [-1, 1] (seed 003 3.5, docs/design.md §4.3): within each period, for
// u > 0 muscle 1's inlet and muscle 2's exhaust are open for |u| period from
// the period's start, for u < 0 muscle 2's inlet and muscle 1's exhaust;
// then all valves close. Time the valves are open within [t0, t1], with t
// measured from the start of a period grid of length `period`.
double PwmOpenTime(double u, double period, double t0, double t1);
// The valve commands while the valves are open for u (muscle 1, muscle 2).
void PwmValves(double u, ValveCommand* muscle1, ValveCommand* muscle2);

// ---- reference model of the whole arm ----
struct MuscleArmParams {
  PneumaticParams pneumatic;
  double pulley_radius = 0.02;   // r [m]
  double pre_contraction = 0.1;  // eps0
  double inertia = 0.1;          // J [kg m^2]
  double friction = 10.0;        // b_v [N m s/rad] (calibrated, muscle_arm.h)

  double contraction1(double theta) const;
  double contraction2(double theta) const;
  double theta_max() const;  // joint stop: a muscle at eps_max
  // r (F1 - F2) [N m] at absolute pressures p1, p2.
  double MuscleTorque(double theta, double p1, double p2) const;
};

// dx/dt at x = [theta, thetadot, p1, p2] (p absolute [Pa]) with the valves
// held (no joint stop; the reference is used inside the stops).
Eigen::Vector4d MuscleArmDerivative(const MuscleArmParams& p, const Eigen::Vector4d& x,
                                    ValveCommand muscle1, ValveCommand muscle2);
Eigen::Vector4d MuscleArmRk4Step(const MuscleArmParams& p, const Eigen::Vector4d& x,
                                 ValveCommand muscle1, ValveCommand muscle2, double h);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_MUSCLE_PNEUMATICS_H_
