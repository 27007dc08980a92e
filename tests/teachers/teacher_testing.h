// Helpers shared by the teacher tests.
#ifndef DEMOGYM_TESTS_TEACHERS_TEACHER_TESTING_H_
#define DEMOGYM_TESTS_TEACHERS_TEACHER_TESTING_H_

#include <Eigen/Core>

#include "teachers/common/teacher.h"

namespace demogym {

// The first action component `controller` gives for the four-component
// observation [o0, o1, o2, o3] (cart-pole: [x, xdot, theta, thetadot];
// Furuta: [alpha, alphadot, beta, betadot]).
inline double Act(Controller* controller, double o0, double o1, double o2, double o3) {
  Eigen::VectorXd obs = Eigen::Vector4d(o0, o1, o2, o3), action(1);
  controller->Act(obs, action);
  return action[0];
}

}  // namespace demogym

#endif  // DEMOGYM_TESTS_TEACHERS_TEACHER_TESTING_H_
