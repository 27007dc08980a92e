// Angle wrapping shared by the envs and the teachers.
#ifndef DEMOGYM_CORE_ANGLES_H_
#define DEMOGYM_CORE_ANGLES_H_

#include <cmath>

namespace demogym {

// theta in [0, 2 pi).
inline double WrapTwoPi(double theta) {
  double a = std::fmod(theta, 2 * M_PI);
  if (a < 0) a += 2 * M_PI;
  return a >= 2 * M_PI ? 0.0 : a;
}

// theta in (-pi, pi].
inline double WrapPi(double theta) {
  double a = std::fmod(theta + M_PI, 2 * M_PI);
  if (a <= 0) a += 2 * M_PI;
  return a - M_PI;
}

}  // namespace demogym

#endif  // DEMOGYM_CORE_ANGLES_H_
