// Internal steps of a BulletWorld's multibody with Bullet as the forward
// dynamics (docs/design.md §3.6): every scheme takes its accelerations from
// Bullet's articulated-body algorithm, q_dd(q, q_d) = BulletWorld::Step's
// velocity change / h, with the joint torques re-evaluated at each stage.
//
//   kSemiImplicitEuler  Bullet's own step (one solve): q_d += h q_dd(q, q_d),
//                       q += h q_d. First order: velocity-dependent terms
//                       (Coriolis, dampers) are taken at the old rates.
//   kHeun               Heun's method (two solves): slopes at (q, q_d) and at
//                       the explicit-Euler prediction, averaged. Second
//                       order; on an undamped oscillator its amplification
//                       is sqrt(1 + (omega h)^4 / 4) > 1 (slowly unstable),
//                       harmless for a pendulum at omega h ~ 0.01.
//   kVerlet             velocity Verlet with a predicted velocity (two
//                       solves): a0 = q_dd(q, q_d); q1 = q + h q_d + h^2/2 a0;
//                       a1 = q_dd(q1, q_d + h a0); q_d1 = q_d + h/2 (a0 + a1).
//                       Second order (the predicted rate is O(h^2) off, so
//                       a1 is too); on an undamped linear oscillator it is
//                       Stoermer-Verlet, |amplification| = 1 for omega h < 2
//                       (no energy drift), and it stays stable with strong
//                       damping (stiff spring-damper chains, docs/design.md
//                       §4.4; reasons in docs/decisions.md).
#ifndef DEMOGYM_ENVS_COMMON_MULTIBODY_STEPPER_H_
#define DEMOGYM_ENVS_COMMON_MULTIBODY_STEPPER_H_

#include <Eigen/Core>
#include <functional>
#include <string>

#include "envs/common/bullet_world.h"

namespace demogym {

enum class MultibodyScheme { kSemiImplicitEuler, kHeun, kVerlet };

// The joint forces/torques at a state: tau(q, q_d), written into *tau
// (sized to the dofs).
using JointTorqueFunction =
    std::function<void(const Eigen::VectorXd& q, const Eigen::VectorXd& q_d, Eigen::VectorXd* tau)>;

class MultibodyStepper {
 public:
  // `world` (not owned) must outlive the stepper; `dofs` its joint count.
  MultibodyStepper(BulletWorld* world, int dofs, MultibodyScheme scheme);

  MultibodyScheme scheme() const { return scheme_; }
  // One internal step of length h from the world's joint state; the world
  // holds the new state afterwards.
  void Step(const JointTorqueFunction& torques, double h);
  // Bullet's joint accelerations of the step's last solve: at the start
  // state (semi-implicit Euler), the prediction (Heun), (q1, q_d + h a0)
  // (Verlet).
  const Eigen::VectorXd& last_acceleration() const { return acc1_; }

 private:
  BulletWorld* world_;
  MultibodyScheme scheme_;
  Eigen::VectorXd q_, q_d_, q1_, q_d1_, q_pred_, q_d_pred_, tau_, acc0_, acc1_;
};

}  // namespace demogym

#endif  // DEMOGYM_ENVS_COMMON_MULTIBODY_STEPPER_H_
