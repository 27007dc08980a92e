#include <cstdio>
#include <cstdlib>
#include <memory>
#include "core/trajectory.h"
#include "envs/common/registry.h"
#include "envs/flexarm.h"
#include "teachers/common/rollout.h"
#include "teachers/common/teacher.h"
using namespace demogym;
int main(int argc, char** argv) {
  Options to;
  if (argc > 1) to["feedback"] = std::string(argv[1]);
  for (int i = 3; i + 1 < argc; i += 2) to[argv[i]] = atof(argv[i + 1]);
  Options eo = {{"task", std::string("reach")}};
  auto env = BuiltinEnvs().Make("FlexArm-v0", eo);
  auto c = BuiltinTeachers().Make("flex-lqg", *env, to);
  auto grid = env->ExecutionGrid();
  int g = argc > 2 ? atoi(argv[2]) : 8;
  Trajectory t = RunEpisode(env.get(), c.get(), g, &grid[g]);
  const int n = 14;
  for (int k = 0; k < 600; k += 1) {
    std::printf("%d u %.4f %.4f  th %.5f %.5f rate %.3f %.3f obs %.5f %.5f  a %.3f %.3f\n", k, t.actions(k,0), t.actions(k,1),
      (t.states(k,0)-grid[g][2*n])*180/M_PI, (t.states(k,7)-grid[g][2*n+1])*180/M_PI, t.states(k,14)*180/M_PI, t.states(k,21)*180/M_PI,
      (t.observations(k,0)-grid[g][2*n])*180/M_PI, (t.observations(k,2)-grid[g][2*n+1])*180/M_PI, t.observations(k,4), t.observations(k,5));
  }
}
