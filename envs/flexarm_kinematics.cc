#include "envs/flexarm_kinematics.h"

#include <cmath>

namespace demogym {
namespace {

Eigen::Vector2d Axis(double angle) { return Eigen::Vector2d(std::cos(angle), std::sin(angle)); }
Eigen::Vector2d Perp(const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); }

// Appends the N + 1 bodies of one link: hub body, N - 1 segments, tip body.
void AppendLink(double hub_offset, double hub_inertia, double mass_per_length, double length, int n,
                double tip_mass, double tip_inertia, std::vector<PlanarBody>* chain) {
  const double l = length / n;
  const double half = 0.5 * mass_per_length * l;  // mass of a half segment
  // hub: the rotor at the joint (no mass of its own) + the root half segment
  chain->push_back({hub_offset, half, 0.25 * l, half * 0.25 * l * l / 12 + hub_inertia});
  for (int j = 1; j < n; ++j) {
    const double m = mass_per_length * l;
    chain->push_back({j == 1 ? 0.5 * l : l, m, 0.5 * l, m * l * l / 12});
  }
  // tip body: the last half segment (COM l/4) + point masses at l/2
  const double m = half + tip_mass;
  const double com = m > 0 ? (half * 0.25 * l + tip_mass * 0.5 * l) / m : 0.25 * l;
  const double inertia = half * 0.25 * l * l / 12 + half * std::pow(0.25 * l - com, 2) +
                         tip_mass * std::pow(0.5 * l - com, 2) + tip_inertia;
  chain->push_back({n == 1 ? 0.5 * l : l, m, com, inertia});
}

}  // namespace

double FlexArmParams::spring_stiffness(int link) const {
  return (link == 0 ? bending_stiffness1 : bending_stiffness2) / segment_length(link);
}

std::vector<PlanarBody> BuildFlexArmChain(const FlexArmParams& p) {
  std::vector<PlanarBody> chain;
  const int n = p.segments;
  AppendLink(0.0, p.hub1_inertia, p.mass_per_length1, p.length1, n, p.motor2_mass + p.tip1_mass,
             p.motor2_inertia, &chain);
  AppendLink(0.5 * p.segment_length(0), p.hub2_inertia, p.mass_per_length2, p.length2, n,
             p.tip2_mass, 0.0, &chain);
  return chain;
}

void ChainPoses(const std::vector<PlanarBody>& chain, const Eigen::Ref<const Eigen::VectorXd>& q,
                Eigen::Matrix2Xd* joints, Eigen::VectorXd* angles) {
  const int n = static_cast<int>(chain.size());
  joints->resize(2, n);
  angles->resize(n);
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double parent_angle = 0;
  for (int i = 0; i < n; ++i) {
    p += chain[i].joint_offset * Axis(parent_angle);
    joints->col(i) = p;
    parent_angle += q[i];
    (*angles)[i] = parent_angle;
  }
}

Eigen::Vector2d ChainPointPosition(const std::vector<PlanarBody>& chain,
                                   const Eigen::Ref<const Eigen::VectorXd>& q, int b, double r) {
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double angle = 0;
  for (int i = 0; i <= b; ++i) {
    p += chain[i].joint_offset * Axis(angle);
    angle += q[i];
  }
  return p + r * Axis(angle);
}

Eigen::Vector2d ChainPointAcceleration(const std::vector<PlanarBody>& chain,
                                       const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdd, int b,
                                       double r) {
  // a(joint i) = a(joint i-1) + wdot_{i-1} perp(d_i e_{i-1}) - w_{i-1}^2 d_i e_{i-1}
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  double angle = 0, w = 0, wdot = 0;
  for (int i = 0; i <= b; ++i) {
    const Eigen::Vector2d d = chain[i].joint_offset * Axis(angle);
    a += wdot * Perp(d) - w * w * d;
    angle += q[i];
    w += qd[i];
    wdot += qdd[i];
  }
  const Eigen::Vector2d d = r * Axis(angle);
  return a + wdot * Perp(d) - w * w * d;
}

Eigen::Vector2d FlexArmTipAccelerations(const FlexArmParams& p,
                                        const std::vector<PlanarBody>& chain,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd,
                                        const Eigen::Ref<const Eigen::VectorXd>& qdd) {
  Eigen::Vector2d a;
  const int tips[2] = {p.segments, 2 * p.segments + 1};
  for (int k = 0; k < 2; ++k) {
    const int b = tips[k];
    const double alpha = q.head(b + 1).sum();
    const Eigen::Vector2d acc =
        ChainPointAcceleration(chain, q, qd, qdd, b, 0.5 * p.segment_length(k));
    a[k] = Perp(Axis(alpha)).dot(acc);
  }
  return a;
}

Eigen::Vector2d FlexArmTipDeflections(const FlexArmParams& p, const std::vector<PlanarBody>& chain,
                                      const Eigen::Ref<const Eigen::VectorXd>& q) {
  Eigen::Matrix2Xd joints;
  Eigen::VectorXd angles;
  ChainPoses(chain, q, &joints, &angles);
  Eigen::Vector2d w;
  const int hubs[2] = {0, p.segments + 1};
  const int tips[2] = {p.segments, 2 * p.segments + 1};
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d tip =
        joints.col(tips[k]) + 0.5 * p.segment_length(k) * Axis(angles[tips[k]]);
    w[k] = Perp(Axis(angles[hubs[k]])).dot(tip - joints.col(hubs[k]));
  }
  return w;
}

}  // namespace demogym
