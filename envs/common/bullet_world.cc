#include "envs/common/bullet_world.h"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include "envs/common/status.h"

namespace demogym {

BulletWorld::BulletWorld(double gravity)
    : collision_config_(std::make_unique<btDefaultCollisionConfiguration>()),
      dispatcher_(std::make_unique<btCollisionDispatcher>(collision_config_.get())),
      broadphase_(std::make_unique<btDbvtBroadphase>()),
      solver_(std::make_unique<btMultiBodyConstraintSolver>()),
      world_(std::make_unique<btMultiBodyDynamicsWorld>(dispatcher_.get(), broadphase_.get(),
                                                        solver_.get(), collision_config_.get())) {
  world_->setGravity(btVector3(0, 0, -gravity));
}

BulletWorld::~BulletWorld() {
  if (body_ != nullptr) world_->removeMultiBody(body_.get());
}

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
  world_->addMultiBody(body_.get());
  return body_.get();
}

void BulletWorld::SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                                const Eigen::Ref<const Eigen::VectorXd>& qdot) {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    body_->setJointPos(i, q[i]);
    body_->setJointVel(i, qdot[i]);
  }
  body_->clearForcesAndTorques();
  // update link transforms from the new coordinates
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  body_->forwardKinematics(scratch_q, scratch_m);
}

void BulletWorld::GetJointState(Eigen::Ref<Eigen::VectorXd> q,
                                Eigen::Ref<Eigen::VectorXd> qdot) const {
  for (int i = 0; i < body_->getNumLinks(); ++i) {
    q[i] = body_->getJointPos(i);
    qdot[i] = body_->getJointVel(i);
  }
}

void BulletWorld::Step(const Eigen::Ref<const Eigen::VectorXd>& tau, double h) {
  // forces are applied afresh every internal step; gravity is added by the
  // world; maxSubSteps = 0 makes stepSimulation take exactly one step of h
  body_->clearForcesAndTorques();
  for (int i = 0; i < body_->getNumLinks(); ++i) body_->addJointTorque(i, tau[i]);
  world_->stepSimulation(h, 0, h);
}

}  // namespace demogym
