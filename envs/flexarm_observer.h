// The linearised, sampled FlexArm-v0 and a steady-state Kalman filter on its
// measurements (docs/design.md §4.4; docs/decisions.md "FlexArm reach",
// "FlexArm imitation: the observer in the observation").
//
// Model: at a hub angle theta2 (theta1 is a symmetry) the reference model
// linearises to M qdd + D qd + K q = B Kt u (envs/flexarm_reference.h); with
// x = [q; qd] (4N + 4 states), dx/dt = A x + B_u u, discretised by a
// zero-order hold over dt. K is zero on the hubs, so the model holds in
// absolute hub angles. Measurements y = [theta1, theta2, a1, a2]: the encoder
// angles and the tip accelerations a = Ja qdd = Ja M^-1 (B Kt u - K q - D qd)
// with Ja the rows n_tip . J(q*) (envs/flexarm_kinematics.h); a reading
// carries the previous action: y_k = C x_k + D u_{k-1}.
// Filter (current-estimate form, x_k|k): measurement noise the encoder step^2
// / 12 on the angles (uniform quantisation) and accel_noise_std^2 on a1, a2;
// process noise a disturbance of std input_noise_v on each drive; the gain
// from the discrete Riccati solver (core/riccati.h).
#ifndef DEMOGYM_ENVS_FLEXARM_OBSERVER_H_
#define DEMOGYM_ENVS_FLEXARM_OBSERVER_H_

#include <Eigen/Core>

#include "envs/flexarm_reference.h"

namespace demogym {

// The sampled linear model at one theta2.
struct FlexArmSampledModel {
  double theta2 = 0;
  int theta1_index = 0, theta2_index = 0;  // of the hub angles in x
  Eigen::MatrixXd Ad, Bd;                  // x_{k+1} = Ad x_k + Bd u_k
  Eigen::MatrixXd C, D;                    // y_k = C x_k + D u_{k-1}
  Eigen::MatrixXd Ja;                      // 2 x n: the tip-normal Jacobians at the straight arm
};

// `torque_constants` [N m/V] turn the volts into hub torques.
FlexArmSampledModel SampleFlexArm(const FlexArmModel& model,
                                  const Eigen::Vector2d& torque_constants, double theta2,
                                  double dt);

// The steady-state Kalman gain L of x_k|k = x_k|k-1 + L (y - C x_k|k-1 -
// D u_{k-1}) for measurement noise covariance `measurement_cov` (4 x 4) and a
// drive disturbance of std `input_noise` [V]; throws Internal when the
// Riccati iteration finds no stabilising solution.
Eigen::MatrixXd FlexArmKalmanGain(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& Bd,
                                  const Eigen::MatrixXd& C, const Eigen::MatrixXd& measurement_cov,
                                  double input_noise);

// The measurement noise covariance of the env's sensors: encoder step^2 / 12
// [rad^2] (at least 1e-12) and accel_noise_std^2 (std at least 1e-3 m/s^2).
Eigen::MatrixXd FlexArmMeasurementCovariance(double encoder_step, double accel_noise_std);

// A fixed steady-state Kalman filter: one design, run step by step.
class FlexArmObserver {
 public:
  FlexArmObserver() = default;
  FlexArmObserver(FlexArmSampledModel model, Eigen::MatrixXd gain);
  // The episode's first measurement y = [theta1, theta2, a1, a2]: at rest,
  // straight, at the encoder angles.
  void Start(const Eigen::Vector4d& y);
  // The next measurement after the action u applied over the step.
  void Update(const Eigen::Vector4d& y, const Eigen::Vector2d& u);
  const Eigen::VectorXd& estimate() const { return x_hat_; }

 private:
  FlexArmSampledModel model_;
  Eigen::MatrixXd L_;
  Eigen::VectorXd x_hat_;
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_FLEXARM_OBSERVER_H_
