// bangbang-excite: open-loop bang-bang excitation of FlexArm-v0 for
// identification data (seed 002 §2: "bang-bang signal with ±0.7 V amplitude
// and ±0.5 V amplitude ... to excite the double-link simultaneously", 9 s at
// 0.01 s; docs/design.md §5). The seed's timing (its Fig. 2) is lost; ours:
//
// A doublet at t_s with sign s and half-width T is u = s·A on [t_s, t_s + T)
// and u = −s·A on [t_s + T, t_s + 2T); u = 0 elsewhere.
//   pattern = doublets (default): hub 1 (u1, A = amplitude1 = 0.7 V, T = 0.5 s)
//     at 0.3 s (+−), 3.0 s (−+) and 6.8 s (+−); hub 2 (u2, A = amplitude2 =
//     0.5 V, T = 0.4 s) at 1.5 s (+−), 4.2 s (−+) and 8.0 s (+−). Each hub-2
//     doublet starts 0.2 s after a hub-1 doublet ends, so the hubs never
//     switch together. A +− doublet moves its hub forward and −+ back, so the
//     estimation part (samples 0–674, t < 6.75 s) takes each hub out and back
//     and the validation part (675–899) replays the opening pair from about
//     the same rest: the validation signals stay inside the range the
//     estimation part covers (no extrapolation), and both parts are excited
//     (docs/decisions.md "Sysid-flexarm" has the timings measured).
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
