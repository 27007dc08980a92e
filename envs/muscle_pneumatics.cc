#include "envs/muscle_pneumatics.h"

#include <algorithm>
#include <cmath>

namespace demogym {

double MuscleParams::a() const {
  const double t = std::tan(braid_angle);
  return 3.0 / (t * t);
}

double MuscleParams::b() const {
  const double s = std::sin(braid_angle);
  return 1.0 / (s * s);
}

double MuscleParams::max_contraction() const { return (1.0 - std::sqrt(b() / a())) / end_effect; }

double MuscleForce(const MuscleParams& m, double p_gauge, double eps) {
  const double c = 1.0 - m.end_effect * eps;
  const double f = M_PI * m.rest_radius * m.rest_radius * p_gauge * (m.a() * c * c - m.b());
  // past eps_max (or below atmosphere) the braid cannot push
  if (eps >= m.max_contraction() || !(f > 0.0)) return 0.0;
  return f;
}

double MuscleVolume(const MuscleParams& m, double eps) {
  const double s = std::sin(m.braid_angle), c = std::cos(m.braid_angle);
  const double l = 1.0 - eps;
  return M_PI * m.rest_radius * m.rest_radius * m.rest_length / (s * s) * l *
             (1.0 - l * l * c * c) +
         m.dead_volume;
}

double MuscleVolumeSlope(const MuscleParams& m, double eps) {
  const double s = std::sin(m.braid_angle), c = std::cos(m.braid_angle);
  const double l = 1.0 - eps;
  return M_PI * m.rest_radius * m.rest_radius * m.rest_length / (s * s) *
         (3.0 * l * l * c * c - 1.0);
}

double ValveMassFlow(const ValveParams& v, double p_from, double p_to, double t_up) {
  // the flow runs from the higher pressure to the lower
  if (p_to > p_from) return -ValveMassFlow(v, p_to, p_from, t_up);
  if (!(p_from > 0.0)) return 0.0;
  const double x = p_to / p_from;
  const double choked = v.sonic_conductance * v.reference_density * p_from *
                        std::sqrt(v.reference_temperature / t_up);
  auto subsonic = [&](double ratio) {
    const double y = (ratio - v.critical_ratio) / (1.0 - v.critical_ratio);
    return choked * std::sqrt(std::max(0.0, 1.0 - y * y));
  };
  if (x <= v.critical_ratio) return choked;
  if (x <= v.laminar_ratio) return subsonic(x);
  return subsonic(v.laminar_ratio) * (1.0 - x) / (1.0 - v.laminar_ratio);
}

double ChamberMassFlow(const PneumaticParams& pp, double p, ValveCommand valves) {
  double q = 0.0;
  if (valves.inlet) q += ValveMassFlow(pp.valve, pp.gas.supply(), p, pp.gas.temperature);
  if (valves.exhaust) q -= ValveMassFlow(pp.valve, p, pp.gas.atmosphere, pp.gas.temperature);
  return q;
}

double ChamberPressureRate(const PneumaticParams& pp, double p, double volume, double volume_rate,
                           ValveCommand valves) {
  const GasParams& g = pp.gas;
  return g.polytropic_n * g.gas_constant * g.temperature / volume * ChamberMassFlow(pp, p, valves) -
         g.polytropic_n * p / volume * volume_rate;
}

double ChamberRk4Step(const PneumaticParams& pp, double volume, double volume_rate,
                      ValveCommand valves, double h, ChamberState* s) {
  // the mass rate depends on p only, so the four stages of p carry m along
  const double p0 = s->p;
  const double k1 = ChamberPressureRate(pp, p0, volume, volume_rate, valves);
  const double q1 = ChamberMassFlow(pp, p0, valves);
  const double k2 = ChamberPressureRate(pp, p0 + 0.5 * h * k1, volume, volume_rate, valves);
  const double q2 = ChamberMassFlow(pp, p0 + 0.5 * h * k1, valves);
  const double k3 = ChamberPressureRate(pp, p0 + 0.5 * h * k2, volume, volume_rate, valves);
  const double q3 = ChamberMassFlow(pp, p0 + 0.5 * h * k2, valves);
  const double k4 = ChamberPressureRate(pp, p0 + h * k3, volume, volume_rate, valves);
  const double q4 = ChamberMassFlow(pp, p0 + h * k3, valves);
  const double dm = h / 6.0 * (q1 + 2.0 * q2 + 2.0 * q3 + q4);
  s->p = p0 + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  s->m += dm;
  return dm;
}

void ChamberVolumeChange(const PneumaticParams& pp, double v0, double v1, ChamberState* s) {
  s->p *= std::pow(v0 / v1, pp.gas.polytropic_n);
}

double PwmOpenTime(double u, double period, double t0, double t1) {
  // open-time so far at t: whole periods plus the open part of the current one
  const double duty = std::min(1.0, std::abs(u)) * period;
  auto open_until = [&](double t) {
    const double k = std::floor(t / period);
    return k * duty + std::min(t - k * period, duty);
  };
  return std::max(0.0, open_until(t1) - open_until(t0));
}

void PwmValves(double u, ValveCommand* muscle1, ValveCommand* muscle2) {
  *muscle1 = ValveCommand{u > 0.0, u < 0.0};
  *muscle2 = ValveCommand{u<0.0, u> 0.0};
}

double MuscleArmParams::contraction1(double theta) const {
  return pre_contraction + pulley_radius * theta / pneumatic.muscle.rest_length;
}

double MuscleArmParams::contraction2(double theta) const {
  return pre_contraction - pulley_radius * theta / pneumatic.muscle.rest_length;
}

double MuscleArmParams::theta_max() const {
  return (pneumatic.muscle.max_contraction() - pre_contraction) * pneumatic.muscle.rest_length /
         pulley_radius;
}

double MuscleArmParams::MuscleTorque(double theta, double p1, double p2) const {
  const MuscleParams& m = pneumatic.muscle;
  const double pa = pneumatic.gas.atmosphere;
  return pulley_radius * (MuscleForce(m, p1 - pa, contraction1(theta)) -
                          MuscleForce(m, p2 - pa, contraction2(theta)));
}

Eigen::Vector4d MuscleArmDerivative(const MuscleArmParams& p, const Eigen::Vector4d& x,
                                    ValveCommand muscle1, ValveCommand muscle2) {
  const MuscleParams& m = p.pneumatic.muscle;
  const double theta = x[0], theta_dot = x[1];
  const double e1 = p.contraction1(theta), e2 = p.contraction2(theta);
  const double de = p.pulley_radius / m.rest_length * theta_dot;  // deps1/dt = -deps2/dt
  Eigen::Vector4d d;
  d[0] = theta_dot;
  d[1] = (p.MuscleTorque(theta, x[2], x[3]) - p.friction * theta_dot) / p.inertia;
  d[2] = ChamberPressureRate(p.pneumatic, x[2], MuscleVolume(m, e1), MuscleVolumeSlope(m, e1) * de,
                             muscle1);
  d[3] = ChamberPressureRate(p.pneumatic, x[3], MuscleVolume(m, e2), -MuscleVolumeSlope(m, e2) * de,
                             muscle2);
  return d;
}

Eigen::Vector4d MuscleArmRk4Step(const MuscleArmParams& p, const Eigen::Vector4d& x,
                                 ValveCommand muscle1, ValveCommand muscle2, double h) {
  const Eigen::Vector4d k1 = MuscleArmDerivative(p, x, muscle1, muscle2);
  const Eigen::Vector4d k2 = MuscleArmDerivative(p, x + 0.5 * h * k1, muscle1, muscle2);
  const Eigen::Vector4d k3 = MuscleArmDerivative(p, x + 0.5 * h * k2, muscle1, muscle2);
  const Eigen::Vector4d k4 = MuscleArmDerivative(p, x + h * k3, muscle1, muscle2);
  return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace demogym
