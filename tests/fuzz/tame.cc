#include "tests/fuzz/tame.h"

#include <algorithm>
#include <cmath>
#include <exception>

#include "envs/common/registry.h"
#include "teachers/common/parallel_episodes.h"

namespace demogym {
namespace fuzz {
namespace {

using WireOptions = google::protobuf::Map<std::string, v1::OptionValue>;

// the option's number, or NaN when it is absent or not a number
double NumberOf(const WireOptions& options, const std::string& name) {
  const auto it = options.find(name);
  if (it == options.end() || it->second.kind_case() != v1::OptionValue::kNumber) return NAN;
  return it->second.number();
}

// the declared default of a number option of `spec`
double DefaultNumber(const EnvSpec& spec, const std::string& name) {
  for (const OptionSpec& o : spec.options) {
    if (o.name == name && std::holds_alternative<double>(o.default_value)) {
      return std::get<double>(o.default_value);
    }
  }
  return NAN;
}

// raises a valid physics_dt below dt / kMaxSubsteps to that bound
bool TameOptions(const std::string& env_id, WireOptions* options) {
  const EnvSpec* spec = BuiltinEnvs().FindSpec(env_id);
  if (spec == nullptr) return false;
  const double physics_dt = NumberOf(*options, "physics_dt");
  const double floor = spec->dt / kMaxSubsteps;
  if (!(physics_dt >= 1e-6 && physics_dt < floor)) return false;
  (*options)[std::string("physics_dt")].set_number(floor);
  return true;
}

// control steps of an episode of `duration_s` (0: the env's default length)
double StepsOf(const EnvSpec& spec, double duration_s) {
  if (duration_s == 0) return spec.max_episode_steps;
  return std::ceil(duration_s / spec.dt);
}

// shortens *duration_s so that episodes x steps x substeps fits the budget
bool Budget(const EnvSpec& spec, double episodes, int substeps, double* duration_s) {
  if (!std::isfinite(*duration_s) || *duration_s < 0 || episodes <= 0) return false;
  const double cost = episodes * StepsOf(spec, *duration_s) * substeps;
  if (cost <= kMaxBatchSubsteps) return false;
  const double steps = std::max(1.0, std::floor(kMaxBatchSubsteps / (episodes * substeps)));
  *duration_s = steps * spec.dt;
  return true;
}

// episodes an Evaluate runs (0 when the server rejects its protocol)
double EpisodesOf(const v1::Evaluate& e, int max_episodes) {
  try {
    const ExecutionProtocol p =
        ParseExecutionProtocol(e.protocol().empty() ? "grid36" : e.protocol());
    if (p.grid) return 36;
    return p.episodes <= max_episodes ? p.episodes : 0;
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

int SubstepsOf(const std::string& env_id, const WireOptions& options) {
  const EnvSpec* spec = BuiltinEnvs().FindSpec(env_id);
  if (spec == nullptr) return 1;
  double physics_dt = NumberOf(options, "physics_dt");
  if (options.count("physics_dt") == 0) physics_dt = DefaultNumber(*spec, "physics_dt");
  if (!(physics_dt >= 1e-6 && physics_dt <= spec->dt)) return 1;
  return static_cast<int>(std::lround(spec->dt / physics_dt));
}

bool Tame(v1::Request* request, int max_episodes) {
  if (request->has_make()) {
    v1::Make* m = request->mutable_make();
    return TameOptions(m->env_id(), m->mutable_options());
  }
  if (request->has_demonstrate()) {
    v1::Demonstrate* d = request->mutable_demonstrate();
    bool changed = TameOptions(d->env_id(), d->mutable_options());
    const EnvSpec* spec = BuiltinEnvs().FindSpec(d->env_id());
    double duration = d->duration_s();
    const double episodes = std::min<double>(d->episodes(), max_episodes);
    if (spec != nullptr && duration > 0 &&
        Budget(*spec, episodes, SubstepsOf(d->env_id(), d->options()), &duration)) {
      d->set_duration_s(duration);
      changed = true;
    }
    return changed;
  }
  if (request->has_evaluate()) {
    v1::Evaluate* e = request->mutable_evaluate();
    bool changed = TameOptions(e->env_id(), e->mutable_options());
    const EnvSpec* spec = BuiltinEnvs().FindSpec(e->env_id());
    double duration = e->duration_s();
    if (spec != nullptr && Budget(*spec, EpisodesOf(*e, max_episodes),
                                  SubstepsOf(e->env_id(), e->options()), &duration)) {
      e->set_duration_s(duration);
      changed = true;
    }
    return changed;
  }
  return false;
}

}  // namespace fuzz
}  // namespace demogym
