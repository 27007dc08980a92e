// bangbang-pd: seed 001 teacher 1 (chapter 4.1, appendix A.3), the
// demonstrator of CartPoleSwingUp-v0 (infinite track).
//
// Input: the observation's theta and thetadot; with phi = theta mod 2 pi
//   |phi - pi/18| <= pi/18    (0 <= phi <= 20 deg):    F = -kp (0 - phi) - kd (0 - thetadot)
//   |phi - 35pi/18| <= pi/18  (340 deg <= phi < 360):  F = -kp (2 pi - phi) - kd (0 - thetadot)
//   otherwise (swing):                                  F = swing_force * sign(thetadot)
// kp = 40, kd = 10, swing_force = 1 N (docs/design.md §5, reconstructed); sign(0) = +1
// so a noise-free start at rest moves. The cart position is not used: the
// track is infinite.
#ifndef DEMOGYM_TEACHERS_BANGBANG_PD_H_
#define DEMOGYM_TEACHERS_BANGBANG_PD_H_

#include <memory>

#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec BangBangPdSpec();
std::unique_ptr<Controller> MakeBangBangPd(const Env& env, const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_BANGBANG_PD_H_
