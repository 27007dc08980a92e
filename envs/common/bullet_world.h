// The Bullet side of an env: one fixed-base Featherstone btMultiBody, set up
// as docs/design.md §3 asks (link damping off, no velocity clamp, never asleep) and
// stepped with Bullet's articulated-body algorithm.
//
// Each internal step of length h: clear forces, add gravity m_i g (along -z)
// on every link and the joint forces/torques tau, let
// btMultiBody::computeAccelerationsArticulatedBodyAlgorithmMultiDof solve the
// forward dynamics and update the joint velocities, then
// btMultiBody::stepPositionsMultiDof advance the joint positions with the new
// velocities (semi-implicit Euler). This is exactly the unconstrained path of
// btMultiBodyDynamicsWorld::stepSimulation (solveExternalForces, then
// integrateTransforms) without the collision pipeline the plants here do not
// use, which costs a third of the step and 3 ms per world to build.
#ifndef DEMOGYM_ENVS_COMMON_BULLET_WORLD_H_
#define DEMOGYM_ENVS_COMMON_BULLET_WORLD_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

class btMultiBody;

namespace demogym {

class BulletWorld {
 public:
  // gravity [m/s²] acts along -z.
  explicit BulletWorld(double gravity);
  ~BulletWorld();
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;

  // Takes ownership of a finalized multibody (finalizeMultiDof() called) and
  // zeroes its default damping and velocity clamps.
  btMultiBody* AddMultiBody(std::unique_ptr<btMultiBody> body);
  btMultiBody* body() const { return body_.get(); }

  // Joint coordinates: one position and one velocity per 1-DoF joint.
  void SetJointState(const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& qdot);
  void GetJointState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot) const;

  // The same as one plant state with each joint's position followed by its
  // velocity, [q0, q̇0, q1, q̇1, ...] (cart-pole's and Furuta's state layout);
  // `state` has 2 entries per joint.
  void SetInterleavedJointState(const Eigen::Ref<const Eigen::VectorXd>& state);
  void GetInterleavedJointState(Eigen::Ref<Eigen::VectorXd> state) const;

  // One internal step of length h with joint forces/torques `tau` held.
  void Step(const Eigen::Ref<const Eigen::VectorXd>& tau, double h);

 private:
  struct Scratch;
  double gravity_;
  std::unique_ptr<btMultiBody> body_;
  std::unique_ptr<Scratch> scratch_;
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_COMMON_BULLET_WORLD_H_
