#include "envs/common/bullet_world.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include "core/status.h"

namespace demogym {

// Bullet's work arrays for the articulated-body algorithm, kept across steps.
struct BulletWorld::Scratch {
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;
  btAlignedObjectArray<btQuaternion> q;
};

BulletWorld::BulletWorld(double gravity)
    : gravity_(gravity), scratch_(std::make_unique<Scratch>()) {}

BulletWorld::~BulletWorld() = default;

btMultiBody* BulletWorld::AddMultiBody(std::unique_ptr<btMultiBody> body) {
  if (body_ != nullptr) throw Internal("BulletWorld holds one multibody");
  body_ = std::move(body);
  // no artificial damping, no velocity clamp, never asleep
  body_->setLinearDamping(0);
  body_->setAngularDamping(0);
  body_->setMaxCoordinateVelocity(1e30);
  body_->setCanSleep(false);
  body_->setHasSelfCollision(false);
  body_->setUseGyroTerm(true);
  return body_.get();
}

void BulletWorld::SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qdot) {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    body_->setJointPos(i, q[i]);
    body_->setJointVel(i, qdot[i]);
  }
  body_->clearForcesAndTorques();
  body_->forwardKinematics(scratch_->q, scratch_->v);
}

void BulletWorld::GetJointState(Eigen::Ref<Eigen::VectorXd> q,
                                Eigen::Ref<Eigen::VectorXd> qdot) const {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    q[i] = body_->getJointPos(i);
    qdot[i] = body_->getJointVel(i);
  }
}

void BulletWorld::SetInterleavedJointState(const Eigen::Ref<const Eigen::VectorXd>& state) {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    body_->setJointPos(i, state[2 * i]);
    body_->setJointVel(i, state[2 * i + 1]);
  }
  body_->clearForcesAndTorques();
  body_->forwardKinematics(scratch_->q, scratch_->v);
}

void BulletWorld::GetInterleavedJointState(Eigen::Ref<Eigen::VectorXd> state) const {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    state[2 * i] = body_->getJointPos(i);
    state[2 * i + 1] = body_->getJointVel(i);
  }
}

void BulletWorld::Step(const Eigen::Ref<const Eigen::VectorXd>& tau, double h) {
  // forces: gravity on every link plus the joint forces, applied afresh
  body_->clearForcesAndTorques();
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    body_->addLinkForce(i, btVector3(0, 0, -gravity_ * body_->getLinkMass(i)));
    body_->addJointTorque(i, tau[i]);
  }
  // forward dynamics and velocity update, then positions with the new velocities
  body_->computeAccelerationsArticulatedBodyAlgorithmMultiDof(h, scratch_->r, scratch_->v,
                                                              scratch_->m, false, false, false);
  body_->stepPositionsMultiDof(h);
}

}  // namespace demogym
