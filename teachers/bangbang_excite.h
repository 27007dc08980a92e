// bangbang-excite: open-loop bang-bang excitation of FlexArm-v0 for
// identification data (seed 002 §2: "bang-bang signal with ±0.7 V amplitude
// and ±0.5 V amplitude ... to excite the double-link simultaneously", 9 s at
// 0.01 s; docs/design.md §5). The seed's timing (its Fig. 2) is lost; ours:
//
// A doublet at t_s with sign s and half-width T is u = s·A on [t_s, t_s + T)
// and u = −s·A on [t_s + T, t_s + 2T); u = 0 elsewhere.
//   pattern = doublets (default):
//     hub 1 (u1, A = amplitude1 = 0.7 V), T = 0.5 s: doublets at 0.5 s (+−),
//       3.5 s (−+) and 6.5 s (+−);
//     hub 2 (u2, A = amplitude2 = 0.5 V), T = 0.4 s: doublets at 1.0 s (+−),
//       3.0 s (−+), 5.0 s (+−) and 7.0 s (−+).
//     Over the 900-sample `excite` episode both the estimation part (samples
//     0–674, t < 6.75 s) and the validation part (675–899) are excited.
//   pattern = single: each hub +A on [0.5, 1.5) s and −A on [1.5, 2.5) s.
// The times are on the control grid: step k (t = k·dt, k from Reset) holds
// the value at t; a switch at t_s takes effect at step round(t_s / dt).
// The observation is not used; the signal is the same for every seed.
#ifndef DEMOGYM_TEACHERS_BANGBANG_EXCITE_H_
#define DEMOGYM_TEACHERS_BANGBANG_EXCITE_H_

#include <memory>

#include "teachers/common/teacher.h"

namespace demogym {

TeacherSpec BangBangExciteSpec();
std::unique_ptr<Controller> MakeBangBangExcite(const Env& env, const Options& options);

}  // namespace demogym

#endif  // DEMOGYM_TEACHERS_BANGBANG_EXCITE_H_
