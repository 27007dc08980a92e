// The lumped chain of FlexArm-v0 (docs/design.md §4.4) and its planar
// kinematics, shared by the Bullet env (envs/flexarm.h) and the Eigen
// reference (envs/flexarm_reference.h) so that both integrate the same bodies.
//
// Discretisation (rigid finite elements, Wittbrodt): link k (length L_k, mass
// per length rhoA_k, bending stiffness EI_k) is cut into N segments of length
// l = L_k / N. Rotational springs k_s = EI_k / l sit at x = (j - 1/2) l,
// j = 1..N. The root half segment [0, l/2] is merged into the hub body, the
// N - 1 full segments follow, and the last body [L - l/2, L] carries the tip
// masses. Every joint turns about the vertical axis z of the horizontal plane.
//
// Coordinates q = [theta1, phi_1..phi_N, theta2, psi_1..psi_N] (n = 2N + 2),
// all relative angles: body i turns by q_i relative to body i - 1, so the
// absolute angle of body i is alpha_i = sum_{j <= i} q_j. theta2 is measured
// from the last link-1 body, which is what the motor-2 encoder sees.
//
// Bodies (index = joint index):
//   0       hub 1: J_h1 at the joint + the root half segment of link 1
//   1..N-1  link-1 segments, mass rhoA_1 l_1, COM l_1/2, inertia m l_1^2/12
//   N       last link-1 half segment + the motor-2 assembly (m_h2, J_h2) and
//           accelerometer 1 at the tip (combined COM, parallel-axis inertia)
//   N+1     hub 2: the motor-2 rotor J_r2 + the root half segment of link 2,
//           jointed at the link-1 tip (l_1/2 from joint N)
//   N+2..   link-2 segments, the last with accelerometer 2 at the tip
#ifndef DEMOGYM_ENVS_FLEXARM_KINEMATICS_H_
#define DEMOGYM_ENVS_FLEXARM_KINEMATICS_H_

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace demogym {

// Physical parameters of the arm (docs/design.md §4.4; defaults from the
// FlexArm design, aluminium links 40 mm wide set vertical, 2 mm and 1 mm thick).
struct FlexArmParams {
  int segments = 6;                                     // N per link
  double length1 = 0.5, length2 = 0.5;                  // L_k [m]
  double mass_per_length1 = 0.216;                      // rhoA_1 [kg/m]
  double mass_per_length2 = 0.108;                      // rhoA_2 [kg/m]
  double bending_stiffness1 = 69e9 * 0.04 * 8e-9 / 12;  // EI_1 = 1.84 N m^2
  double bending_stiffness2 = 69e9 * 0.04 * 1e-9 / 12;  // EI_2 = 0.23 N m^2
  double hub1_inertia = 1.2e-4;                         // J_h1 [kg m^2]
  double motor2_mass = 0.40;                            // m_h2 [kg], on the link-1 tip
  double motor2_inertia = 2.0e-4;                       // J_h2 [kg m^2], about its COM
  double hub2_inertia = 5.4e-5;                         // J_r2 [kg m^2], turns with link 2
  double tip1_mass = 0.01, tip2_mass = 0.01;            // accelerometers [kg]
  double friction1 = 5e-3, friction2 = 1e-3;            // viscous hub friction b_k [N m s/rad]
  double coulomb1 = 0.0, coulomb2 = 0.0;                // Coulomb hub friction F_k [N m]
  double damping_beta = 2 * 0.02 / (2 * M_PI * 11.25);  // c = beta k [s]
  double stop_angle = M_PI / 2;                         // joint-2 stop at +-stop_angle [rad]
  double stop_stiffness = 20.0;                         // [N m/rad]
  double stop_damping = 0.2;                            // [N m s/rad]

  int dofs() const { return 2 * segments + 2; }
  int theta1_index() const { return 0; }
  int theta2_index() const { return segments + 1; }
  double segment_length(int link) const { return (link == 0 ? length1 : length2) / segments; }
  // spring constant k = EI / l of link 0 or 1 [N m/rad]
  double spring_stiffness(int link) const;
};

// One rigid body of a planar serial chain of revolute-z joints.
struct PlanarBody {
  double joint_offset =
      0;               // this joint's distance from the parent's joint, along the parent's axis [m]
  double mass = 0;     // [kg]
  double com = 0;      // COM distance from this joint along this body's axis [m]
  double inertia = 0;  // about the COM, z axis [kg m^2]
};

// The N + 1 + N + 1 bodies of the arm, in joint order (see the file comment).
std::vector<PlanarBody> BuildFlexArmChain(const FlexArmParams& p);

// Positions of the joints (columns of `joints`, 2 x n) and absolute angles
// alpha_i = sum_{j <= i} q_j of every body.
void ChainPoses(const std::vector<PlanarBody>& chain, const Eigen::Ref<const Eigen::VectorXd>& q,
                Eigen::Matrix2Xd* joints, Eigen::VectorXd* angles);

// Position of the point at distance r along body b's axis from its joint.
Eigen::Vector2d ChainPointPosition(const std::vector<PlanarBody>& chain,
                                   const Eigen::Ref<const Eigen::VectorXd>& q, int b, double r);

// Acceleration of that point, J(q) qdd + Jdot(q, qd) qd, by the planar
// recursion a_{i} = a_{i-1} + wdot_{i-1} perp(d_i e_{i-1}) - w_{i-1}^2 d_i e_{i-1}
// with e_i = (cos alpha_i, sin alpha_i), perp(x, y) = (-y, x), w_i = sum qd_j.
Eigen::Vector2d ChainPointAcceleration(const std::vector<PlanarBody>& chain,
                                       const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdd, int b,
                                       double r);

// The two tip accelerometers: a_k = n_tip . (J qdd + Jdot qd), n_tip the
// in-plane normal perp(e) of the tip body (positive with the joint angles) [m/s^2].
Eigen::Vector2d FlexArmTipAccelerations(const FlexArmParams& p,
                                        const std::vector<PlanarBody>& chain,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd,
                                        const Eigen::Ref<const Eigen::VectorXd>& qdd);

// Tip deflections [m]: the tip's distance from the line of its hub body,
// perp(e_hub) . (p_tip - p_hub); zero for a straight link.
Eigen::Vector2d FlexArmTipDeflections(const FlexArmParams& p, const std::vector<PlanarBody>& chain,
                                      const Eigen::Ref<const Eigen::VectorXd>& q);

}  // namespace demogym

#endif  // DEMOGYM_ENVS_FLEXARM_KINEMATICS_H_
