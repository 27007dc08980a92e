// The built-in teachers: one registration line each.
#include "teachers/bangbang_excite.h"
#include "teachers/bangbang_pd.h"
#include "teachers/common/teacher.h"
#include "teachers/energy_lqr.h"
#include "teachers/flex_lqg.h"
#include "teachers/furuta_energy_lqr.h"
#include "teachers/muscle_mlprs.h"
#include "teachers/muscle_pid.h"
#include "teachers/uniform_random.h"

namespace demogym {

const TeacherRegistry& BuiltinTeachers() {
  static const TeacherRegistry* registry = [] {
    auto* r = new TeacherRegistry();
    r->Add(BangBangPdSpec(), &MakeBangBangPd);
    r->Add(EnergyLqrSpec(), &MakeEnergyLqr);
    r->Add(FurutaEnergyLqrSpec(), &MakeFurutaEnergyLqr);
    r->Add(MusclePidSpec(), &MakeMusclePid);
    r->Add(MuscleMlprsSpec(), &MakeMuscleMlprs);
    r->Add(BangBangExciteSpec(), &MakeBangBangExcite);
    r->Add(FlexLqgSpec(), &MakeFlexLqg);
    r->Add(UniformRandomSpec(), &MakeUniformRandom);
    return r;
  }();
  return *registry;
}

}  // namespace demogym
