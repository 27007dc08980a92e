#include "envs/flexarm_observer.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <utility>

#include "core/riccati.h"
#include "envs/flexarm_kinematics.h"

namespace demogym {

FlexArmSampledModel SampleFlexArm(const FlexArmModel& model,
                                  const Eigen::Vector2d& torque_constants, double theta2,
                                  double dt) {
  const int n = model.dofs(), i1 = model.params().theta1_index(),
            i2 = model.params().theta2_index();
  const FlexArmLinearModel lin = model.Linearise(theta2);
  const Eigen::MatrixXd Minv = lin.M.inverse();
  const Eigen::MatrixXd Bt = lin.B * torque_constants.asDiagonal();  // n x 2, per volt
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n), Bu = Eigen::MatrixXd::Zero(2 * n, 2);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -Minv * lin.K;
  A.bottomRightCorner(n, n) = -Minv * lin.D;
  Bu.bottomRows(n) = Minv * Bt;
  FlexArmSampledModel s;
  s.theta2 = theta2;
  s.theta1_index = i1;
  s.theta2_index = i2;
  ZeroOrderHold(A, Bu, dt, &s.Ad, &s.Bd);

  // a = Ja qdd at rest (FlexArmTipAccelerations is linear in qdd there)
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n), zero = Eigen::VectorXd::Zero(n);
  q[i2] = theta2;
  s.Ja.resize(2, n);
  for (int j = 0; j < n; ++j) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(n);
    e[j] = 1;
    s.Ja.col(j) = FlexArmTipAccelerations(model.params(), model.chain(), q, zero, e);
  }
  s.C = Eigen::MatrixXd::Zero(4, 2 * n);
  s.D = Eigen::MatrixXd::Zero(4, 2);
  s.C(0, i1) = 1;
  s.C(1, i2) = 1;
  s.C.bottomRows(2) = s.Ja * A.bottomRows(n);
  s.D.bottomRows(2) = s.Ja * Bu.bottomRows(n);
  return s;
}

Eigen::MatrixXd FlexArmKalmanGain(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& Bd,
                                  const Eigen::MatrixXd& C, const Eigen::MatrixXd& measurement_cov,
                                  double input_noise) {
  const Eigen::Index nx = Ad.rows();
  const Eigen::MatrixXd Qw =
      Bd * Bd.transpose() * (input_noise * input_noise) + 1e-12 * Eigen::MatrixXd::Identity(nx, nx);
  const Eigen::MatrixXd P = SolveDiscreteAre(Ad.transpose(), C.transpose(), Qw, measurement_cov);
  const Eigen::MatrixXd S = C * P * C.transpose() + measurement_cov;
  return P * C.transpose() * S.inverse();
}

Eigen::MatrixXd FlexArmMeasurementCovariance(double encoder_step, double accel_noise_std) {
  const double angle_var = std::max(encoder_step * encoder_step / 12, 1e-12);
  const double accel_var = std::pow(std::max(accel_noise_std, 1e-3), 2);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(4, 4);
  R.diagonal() << angle_var, angle_var, accel_var, accel_var;
  return R;
}

FlexArmObserver::FlexArmObserver(FlexArmSampledModel model, Eigen::MatrixXd gain)
    : model_(std::move(model)), L_(std::move(gain)) {
  x_hat_ = Eigen::VectorXd::Zero(model_.Ad.rows());
}

void FlexArmObserver::Start(const Eigen::Vector4d& y) {
  x_hat_.setZero();
  x_hat_[model_.theta1_index] = y[0];
  x_hat_[model_.theta2_index] = y[1];
}

void FlexArmObserver::Update(const Eigen::Vector4d& y, const Eigen::Vector2d& u) {
  x_hat_ = model_.Ad * x_hat_ + model_.Bd * u;
  x_hat_ += L_ * (y - model_.C * x_hat_ - model_.D * u);
}

}  // namespace demogym
