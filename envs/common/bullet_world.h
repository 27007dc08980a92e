// A Bullet Featherstone world holding one fixed-base btMultiBody, set up as
// SPEC §3 asks: gravity along -z, link damping off, no sleeping, no
// collision shapes (the plants here have none), and generalised forces
// applied by the env before each internal step.
#ifndef DEMOGYM_ENVS_COMMON_BULLET_WORLD_H_
#define DEMOGYM_ENVS_COMMON_BULLET_WORLD_H_

#include <Eigen/Core>
#include <memory>

class btBroadphaseInterface;
class btCollisionDispatcher;
class btDefaultCollisionConfiguration;
class btMultiBody;
class btMultiBodyConstraintSolver;
class btMultiBodyDynamicsWorld;

namespace demogym {

class BulletWorld {
 public:
  // gravity [m/s²] acts along -z.
  explicit BulletWorld(double gravity);
  ~BulletWorld();
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;

  // Takes ownership of a finalized multibody (finalizeMultiDof() called),
  // zeroes its default damping and velocity clamps, and adds it to the world.
  btMultiBody* AddMultiBody(std::unique_ptr<btMultiBody> body);
  btMultiBody* body() const { return body_.get(); }

  // Joint coordinates: one position and one velocity per 1-DoF joint.
  void SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& qdot);
  void GetJointState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot) const;

  // One internal step of length h with joint forces/torques `tau` held.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& tau, double h);

 private:
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btBroadphaseInterface> broadphase_;
  std::unique_ptr<btMultiBodyConstraintSolver> solver_;
  std::unique_ptr<btMultiBodyDynamicsWorld> world_;
  std::unique_ptr<btMultiBody> body_;
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_COMMON_BULLET_WORLD_H_
