#include "envs/common/multibody_stepper.h"

namespace demogym {

MultibodyStepper::MultibodyStepper(BulletWorld* world, int dofs, MultibodyScheme scheme)
    : world_(world), scheme_(scheme) {
  for (Eigen::VectorXd* v :
       {&q_, &q_d_, &q1_, &q_d1_, &q_pred_, &q_d_pred_, &tau_, &acc0_, &acc1_}) {
    *v = Eigen::VectorXd::Zero(dofs);
  }
}

void MultibodyStepper::Step(const JointTorqueFunction& torques, double h) {
  // first solve at the start state; Bullet's step leaves q_d + h a0 behind
  world_->GetJointState(q_, q_d_);
  torques(q_, q_d_, &tau_);
  world_->Step(tau_, h);
  if (scheme_ == MultibodyScheme::kSemiImplicitEuler) {
    world_->GetJointState(q1_, q_d1_);
    acc1_ = (q_d1_ - q_d_) / h;
    return;
  }
  world_->GetJointState(q1_, q_d_pred_);
  acc0_ = (q_d_pred_ - q_d_) / h;
  // second solve: Heun at the explicit-Euler prediction, Verlet at the new
  // positions; both with the predicted rates q_d + h a0
  if (scheme_ == MultibodyScheme::kHeun) {
    q_pred_ = q_ + h * q_d_;
  } else {
    q_pred_ = q_ + h * (q_d_ + (0.5 * h) * acc0_);
  }
  world_->SetJointState(q_pred_, q_d_pred_);
  torques(q_pred_, q_d_pred_, &tau_);
  world_->Step(tau_, h);
  world_->GetJointState(q1_, q_d1_);
  acc1_ = (q_d1_ - q_d_pred_) / h;
  if (scheme_ == MultibodyScheme::kHeun) {
    world_->SetJointState(q_ + 0.5 * h * (q_d_ + q_d_pred_), q_d_ + 0.5 * h * (acc0_ + acc1_));
  } else {
    world_->SetJointState(q_pred_, q_d_ + 0.5 * h * (acc0_ + acc1_));
  }
}

}  // namespace demogym
