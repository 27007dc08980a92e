#include "envs/flexarm_reference.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace demogym {
namespace {

Eigen::Vector2d Axis(double angle) { return Eigen::Vector2d(std::cos(angle), std::sin(angle)); }
Eigen::Vector2d Perp(const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); }
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}
// regularisation speed of the Coulomb friction [rad/s]
constexpr double kCoulombSpeed = 0.01;

}  // namespace

FlexArmModel::FlexArmModel(const FlexArmParams& params)
    : params_(params), chain_(BuildFlexArmChain(params)), n_(params.dofs()) {
  stiffness_ = Eigen::VectorXd::Zero(n_);
  for (int j = 1; j <= params_.segments; ++j) {
    stiffness_[j] = params_.spring_stiffness(0);
    stiffness_[params_.segments + 1 + j] = params_.spring_stiffness(1);
  }
}

Eigen::MatrixXd FlexArmModel::MassMatrix(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  Eigen::Matrix2Xd joints;
  Eigen::VectorXd angles;
  ChainPoses(chain_, q, &joints, &angles);
  // subtree sums from the tip inwards: mass, first moment about the world
  // origin, and second moment sum (I_i + m_i |c_i|^2)
  Eigen::VectorXd inertia_about_joint(n_);
  Eigen::Matrix2Xd first_moment(2, n_);  // S_k = sum m_i (c_i - p_k)
  double mass = 0, second = 0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int i = n_ - 1; i >= 0; --i) {
    const PlanarBody& b = chain_[i];
    const Eigen::Vector2d c = joints.col(i) + b.com * Axis(angles[i]);
    mass += b.mass;
    moment += b.mass * c;
    second += b.inertia + b.mass * c.squaredNorm();
    const Eigen::Vector2d p = joints.col(i);
    // sum (I + m |c - p|^2) = second - 2 p . moment + mass |p|^2
    inertia_about_joint[i] = second - 2 * p.dot(moment) + mass * p.squaredNorm();
    first_moment.col(i) = moment - mass * p;
  }
  Eigen::MatrixXd m(n_, n_);
  for (int k = 0; k < n_; ++k) {
    for (int j = 0; j <= k; ++j) {
      m(j, k) = inertia_about_joint[k] + (joints.col(k) - joints.col(j)).dot(first_moment.col(k));
      m(k, j) = m(j, k);
    }
  }
  return m;
}

Eigen::VectorXd FlexArmModel::InverseDynamics(const Eigen::Ref<const Eigen::VectorXd>& q,
                                              const Eigen::Ref<const Eigen::VectorXd>& qd,
                                              const Eigen::Ref<const Eigen::VectorXd>& qdd) const {
  // forward: joint and COM accelerations, body rates
  std::vector<Eigen::Vector2d> joint(n_), com_offset(n_), com_acc(n_);
  Eigen::VectorXd w(n_), wdot(n_);
  Eigen::Vector2d p = Eigen::Vector2d::Zero(), a = Eigen::Vector2d::Zero();
  double angle = 0, rate = 0, rate_dot = 0;
  for (int i = 0; i < n_; ++i) {
    const Eigen::Vector2d d = chain_[i].joint_offset * Axis(angle);
    p += d;
    a += rate_dot * Perp(d) - rate * rate * d;
    angle += q[i];
    rate += qd[i];
    rate_dot += qdd[i];
    joint[i] = p;
    w[i] = rate;
    wdot[i] = rate_dot;
    com_offset[i] = chain_[i].com * Axis(angle);
    com_acc[i] = a + rate_dot * Perp(com_offset[i]) - rate * rate * com_offset[i];
  }
  // backward: force f_i transmitted by joint i, moment n_i about joint i
  Eigen::VectorXd tau(n_);
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  double moment = 0;
  for (int i = n_ - 1; i >= 0; --i) {
    const PlanarBody& b = chain_[i];
    const Eigen::Vector2d fi = b.mass * com_acc[i];
    // moment of the outboard force f_{i+1} (acting at joint i+1) about joint i
    if (i + 1 < n_) moment += Cross(joint[i + 1] - joint[i], f);
    moment += b.inertia * wdot[i] + Cross(com_offset[i], fi);
    f += fi;
    tau[i] = moment;
  }
  return tau;
}

double FlexArmModel::StopTorque(double theta2, double theta2_dot) const {
  const double over = std::abs(theta2) - params_.stop_angle;
  if (over <= 0) return 0.0;
  return (theta2 > 0 ? 1.0 : -1.0) * params_.stop_stiffness * over +
         params_.stop_damping * theta2_dot;
}

Eigen::VectorXd FlexArmModel::AppliedForces(const Eigen::Ref<const Eigen::VectorXd>& q,
                                            const Eigen::Ref<const Eigen::VectorXd>& qd,
                                            const Eigen::Vector2d& tau) const {
  Eigen::VectorXd f = -stiffness_.cwiseProduct(q + params_.damping_beta * qd);
  const int i1 = params_.theta1_index(), i2 = params_.theta2_index();
  f[i1] +=
      tau[0] - params_.friction1 * qd[i1] - params_.coulomb1 * std::tanh(qd[i1] / kCoulombSpeed);
  f[i2] += tau[1] - params_.friction2 * qd[i2] -
           params_.coulomb2 * std::tanh(qd[i2] / kCoulombSpeed) - StopTorque(q[i2], qd[i2]);
  return f;
}

Eigen::VectorXd FlexArmModel::Acceleration(const Eigen::Ref<const Eigen::VectorXd>& q,
                                           const Eigen::Ref<const Eigen::VectorXd>& qd,
                                           const Eigen::Vector2d& tau) const {
  const Eigen::VectorXd bias = InverseDynamics(q, qd, Eigen::VectorXd::Zero(n_));
  return MassMatrix(q).ldlt().solve(AppliedForces(q, qd, tau) - bias);
}

Eigen::VectorXd FlexArmModel::Rk4Step(const Eigen::Ref<const Eigen::VectorXd>& x,
                                      const Eigen::Vector2d& tau, double h) const {
  auto f = [&](const Eigen::VectorXd& s) {
    Eigen::VectorXd ds(2 * n_);
    ds.head(n_) = s.tail(n_);
    ds.tail(n_) = Acceleration(s.head(n_), s.tail(n_), tau);
    return ds;
  };
  const Eigen::VectorXd s = x;
  const Eigen::VectorXd k1 = f(s);
  const Eigen::VectorXd k2 = f(s + 0.5 * h * k1);
  const Eigen::VectorXd k3 = f(s + 0.5 * h * k2);
  const Eigen::VectorXd k4 = f(s + h * k3);
  return s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

double FlexArmModel::Energy(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const Eigen::VectorXd q = x.head(n_), qd = x.tail(n_);
  const double over = std::max(0.0, std::abs(q[params_.theta2_index()]) - params_.stop_angle);
  return 0.5 * qd.dot(MassMatrix(q) * qd) + 0.5 * q.dot(stiffness_.cwiseProduct(q)) +
         0.5 * params_.stop_stiffness * over * over;
}

double FlexArmModel::DissipatedPower(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const Eigen::VectorXd q = x.head(n_), qd = x.tail(n_);
  const int i1 = params_.theta1_index(), i2 = params_.theta2_index();
  double p = params_.damping_beta * qd.dot(stiffness_.cwiseProduct(qd));
  p += (params_.friction1 * qd[i1] + params_.coulomb1 * std::tanh(qd[i1] / kCoulombSpeed)) * qd[i1];
  p += (params_.friction2 * qd[i2] + params_.coulomb2 * std::tanh(qd[i2] / kCoulombSpeed)) * qd[i2];
  if (std::abs(q[i2]) > params_.stop_angle) p += params_.stop_damping * qd[i2] * qd[i2];
  return p;
}

FlexArmLinearModel FlexArmModel::Linearise(double theta2) const {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n_);
  q[params_.theta2_index()] = theta2;
  FlexArmLinearModel lin;
  lin.M = MassMatrix(q);
  lin.K = stiffness_.asDiagonal();
  lin.D = params_.damping_beta * lin.K;
  lin.D(params_.theta1_index(), params_.theta1_index()) += params_.friction1;
  lin.D(params_.theta2_index(), params_.theta2_index()) += params_.friction2;
  lin.B = Eigen::MatrixXd::Zero(n_, 2);
  lin.B(params_.theta1_index(), 0) = 1.0;
  lin.B(params_.theta2_index(), 1) = 1.0;
  return lin;
}

Eigen::VectorXd FlexArmModel::RestrictedFrequencies(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                                    const Eigen::Ref<const Eigen::MatrixXd>& K,
                                                    const std::vector<int>& dofs) {
  const int m = static_cast<int>(dofs.size());
  Eigen::MatrixXd mr(m, m), kr(m, m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      mr(i, j) = M(dofs[i], dofs[j]);
      kr(i, j) = K(dofs[i], dofs[j]);
    }
  }
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(kr, mr);
  // zero (rigid-body) modes come out as round-off, well below 1e-9 of the top
  const double floor = 1e-9 * std::max(1.0, eig.eigenvalues().maxCoeff());
  std::vector<double> hz;
  for (int i = 0; i < m; ++i) {
    const double w2 = eig.eigenvalues()[i];
    if (w2 > floor) hz.push_back(std::sqrt(w2) / (2 * M_PI));
  }
  std::sort(hz.begin(), hz.end());
  return Eigen::Map<Eigen::VectorXd>(hz.data(), static_cast<int>(hz.size()));
}

Eigen::VectorXd FlexArmModel::ModalFrequencies(double theta2, bool hubs_locked) const {
  const FlexArmLinearModel lin = Linearise(theta2);
  std::vector<int> dofs;
  for (int i = 0; i < n_; ++i) {
    if (hubs_locked && (i == params_.theta1_index() || i == params_.theta2_index())) continue;
    dofs.push_back(i);
  }
  return RestrictedFrequencies(lin.M, lin.K, dofs);
}

double FlexArmModel::MaxAngularFrequency() const {
  const Eigen::VectorXd hz = ModalFrequencies(0.0, false);
  return hz.size() == 0 ? 0.0 : 2 * M_PI * hz.maxCoeff();
}

}  // namespace demogym
