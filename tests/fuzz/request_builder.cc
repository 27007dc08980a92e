#include "tests/fuzz/request_builder.h"

#include <cfloat>
#include <cmath>
#include <limits>
#include <variant>

#include "envs/common/registry.h"
#include "teachers/common/teacher.h"

namespace demogym {
namespace fuzz {
namespace {

using WireOptions = google::protobuf::Map<std::string, v1::OptionValue>;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// the values validation code trips on
constexpr double kSpecial[] = {0.0,  -0.0,   1.0,      -1.0, kNaN, kInf,  -kInf,   1e-300,
                               1e-9, 1e-6,   1e6,      1e9,  1e12, 1e300, DBL_MAX, DBL_MIN,
                               0.5,  3.1416, 4.9e-324, 2.0,  36.0, 1e-3,  0.01,    0.02};

// the text options' choices (cli/ and envs/ spell them so) and a few near misses
constexpr const char* kWords[] = {"swing",
                                  "track",
                                  "mlprs",
                                  "mixed",
                                  "heun",
                                  "semi_implicit_euler",
                                  "two_pi",
                                  "pi",
                                  "none",
                                  "clamping",
                                  "back_calculation",
                                  "fixed",
                                  "random",
                                  "grid36",
                                  "",
                                  "Swing",
                                  "mapminmax",
                                  "zscore",
                                  "tansig",
                                  "logsig",
                                  "purelin"};

// the registries, built once
const EnvRegistry& Envs() { return BuiltinEnvs(); }
const TeacherRegistry& Teachers() { return BuiltinTeachers(); }

// Which physical quantities a number comes from.
struct Context {
  const EnvSpec* env = nullptr;  // nullptr: an unknown env id
  double dt() const { return env != nullptr ? env->dt : 0.01; }
  int obs_dim() const { return env != nullptr ? env->observation_space.dim() : 4; }
  int act_dim() const { return env != nullptr ? env->action_space.dim() : 1; }
  int state_dim() const { return env != nullptr ? env->state_dim : 4; }
};

std::string ConsumeName(FuzzedDataProvider* in) { return in->ConsumeRandomLengthString(24); }

// a number near `around` or at an edge: scaled, special, a divisor or
// multiple of the control period dt, small integers, anything
double ConsumeNumber(FuzzedDataProvider* in, double around, double dt) {
  switch (in->ConsumeIntegralInRange<int>(0, 7)) {
    case 0:
      return around;
    case 1:
      return around * in->PickValueInArray({0.5, 2.0, 0.1, 10.0, -1.0, 0.0, 1e-3, 1e3, 1e6});
    case 2:
      return in->PickValueInArray(kSpecial);
    case 3:
      return dt / in->ConsumeIntegralInRange<int>(1, 400);
    case 4:
      return dt * in->ConsumeIntegralInRange<int>(1, 1000);
    case 5:
      return in->ConsumeIntegralInRange<int>(-10, 1000);
    case 6:
      return in->ConsumeFloatingPoint<double>();
    default:
      return around + in->ConsumeFloatingPointInRange<double>(-1.0, 1.0);
  }
}

std::string ConsumeWord(FuzzedDataProvider* in) {
  if (in->ConsumeIntegralInRange<int>(0, 3) == 0) return ConsumeName(in);
  return in->PickValueInArray(kWords);
}

// how many list entries: one of the sizes the env cares about, or any
int ConsumeListSize(FuzzedDataProvider* in, const Context& c, int declared) {
  switch (in->ConsumeIntegralInRange<int>(0, 5)) {
    case 0:
      return declared;
    case 1:
      return c.obs_dim();
    case 2:
      return c.state_dim() * in->ConsumeIntegralInRange<int>(1, 3);
    case 3:
      return c.act_dim();
    default:
      return in->ConsumeIntegralInRange<int>(0, 9);
  }
}

void ConsumeList(FuzzedDataProvider* in, const Context& c, const std::vector<double>& around,
                 v1::DoubleList* out) {
  const int n = ConsumeListSize(in, c, static_cast<int>(around.size()));
  const double base = in->ConsumeBool() ? 0.0 : 1.0;
  for (int i = 0; i < n; ++i) {
    const double near = i < static_cast<int>(around.size()) ? around[i] : base;
    out->add_values(ConsumeNumber(in, near, c.dt()));
  }
}

// a value of the declared type near the default, or any other type, or none
void ConsumeValue(FuzzedDataProvider* in, const OptionSpec* spec, const Context& c,
                  v1::OptionValue* out) {
  const OptionValue fallback = 1.0;
  const OptionValue& d = spec != nullptr ? spec->default_value : fallback;
  int kind = in->ConsumeIntegralInRange<int>(0, 7);
  if (kind <= 2) kind = static_cast<int>(d.index()) + 1;  // the declared type, mostly
  switch (kind) {
    case 1:
      out->set_number(
          ConsumeNumber(in, std::holds_alternative<double>(d) ? std::get<double>(d) : 1.0, c.dt()));
      return;
    case 2:
      out->set_text(in->ConsumeBool() && std::holds_alternative<std::string>(d)
                        ? std::get<std::string>(d)
                        : ConsumeWord(in));
      return;
    case 3: {
      static const std::vector<double> kNone;
      ConsumeList(
          in, c,
          std::holds_alternative<std::vector<double>>(d) ? std::get<std::vector<double>>(d) : kNone,
          out->mutable_list());
      return;
    }
    case 4:
      out->set_flag(in->ConsumeBool());
      return;
    default:
      return;  // no kind set
  }
}

// up to 4 options named from `specs` (or anything) with values as above
void ConsumeOptions(FuzzedDataProvider* in, const std::vector<OptionSpec>& specs, const Context& c,
                    WireOptions* out) {
  const int n = in->ConsumeIntegralInRange<int>(0, 4);
  for (int i = 0; i < n; ++i) {
    const size_t k = in->ConsumeIntegralInRange<size_t>(0, specs.size());
    const OptionSpec* spec = k < specs.size() ? &specs[k] : nullptr;
    const std::string name = spec != nullptr ? spec->name : ConsumeName(in);
    ConsumeValue(in, spec, c, &(*out)[name]);
  }
}

// a registered env id mostly, else any string; *c describes it
std::string ConsumeEnvId(FuzzedDataProvider* in, Context* c) {
  const std::vector<EnvSpec>& specs = Envs().specs();
  const size_t k = in->ConsumeIntegralInRange<size_t>(0, specs.size());
  if (k < specs.size()) {
    c->env = &specs[k];
    return specs[k].id;
  }
  c->env = nullptr;
  return ConsumeName(in);
}

// one of the env's teachers mostly, else another one's or any string
std::string ConsumeTeacherId(FuzzedDataProvider* in, const std::string& env_id,
                             const TeacherSpec** spec) {
  const std::vector<std::string> own = Teachers().TeachersFor(env_id);
  const std::vector<TeacherSpec>& all = Teachers().specs();
  std::string id;
  switch (in->ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
    case 1:
      if (!own.empty()) id = own[in->ConsumeIntegralInRange<size_t>(0, own.size() - 1)];
      break;
    case 2:
      id = all[in->ConsumeIntegralInRange<size_t>(0, all.size() - 1)].id;
      break;
    default:
      id = ConsumeName(in);
  }
  *spec = Teachers().Find(id);
  return id;
}

void ConsumeTeacherOptions(FuzzedDataProvider* in, const TeacherSpec* teacher, const Context& c,
                           WireOptions* out) {
  static const std::vector<OptionSpec> kNone;
  ConsumeOptions(in, teacher != nullptr ? teacher->options : kNone, c, out);
}

double ConsumeDuration(FuzzedDataProvider* in) {
  if (in->ConsumeIntegralInRange<int>(0, 7) == 0) return in->ConsumeFloatingPoint<double>();
  return in->PickValueInArray(
      {0.05, 0.01, 0.2, 1.0, 5.0, 30.0, 0.0, -1.0, kNaN, kInf, 1e6, 2e6, 1e-9, 0.5});
}

void ConsumeStates(FuzzedDataProvider* in, const Context& c, int per_episode,
                   google::protobuf::RepeatedPtrField<v1::State>* out) {
  const int n = in->PickValueInArray({0, 0, 1, per_episode, 2, 3});
  for (int k = 0; k < n; ++k) {
    const int dim = in->ConsumeIntegralInRange<int>(0, 5) == 0
                        ? in->ConsumeIntegralInRange<int>(0, 9)
                        : c.state_dim();
    v1::State* s = out->Add();
    for (int i = 0; i < dim; ++i) {
      s->add_values(ConsumeNumber(in, in->PickValueInArray({0.0, M_PI, 0.1, -1.0}), c.dt()));
    }
  }
}

void ConsumeScaling(FuzzedDataProvider* in, int dim, v1::Scaling* out) {
  out->set_kind(in->PickValueInArray({"none", "mapminmax", "zscore", "", "minmax"}));
  const int n = in->ConsumeBool() ? dim : in->ConsumeIntegralInRange<int>(0, 5);
  const int m = in->ConsumeIntegralInRange<int>(0, 3) == 0 ? n + 1 : n;
  for (int i = 0; i < n; ++i) out->add_offset(ConsumeNumber(in, 0.0, 1.0));
  for (int i = 0; i < m; ++i) out->add_scale(ConsumeNumber(in, 1.0, 1.0));
}

// names of the env's observation (or sin/cos of them), or anything
void ConsumeLayout(FuzzedDataProvider* in, const std::vector<std::string>& names, int count,
                   google::protobuf::RepeatedPtrField<std::string>* out) {
  const int mode = in->ConsumeIntegralInRange<int>(0, 3);
  if (mode == 0) return;  // none: the net reads the observation as it is
  for (int i = 0; i < count && i < 16; ++i) {
    if (mode == 3 || names.empty()) {
      *out->Add() = ConsumeName(in);
      continue;
    }
    const std::string& name = names[i % names.size()];
    *out->Add() = mode == 1 ? name
                            : in->PickValueInArray({"sin(", "cos(", ""}) + name +
                                  (in->ConsumeBool() ? ")" : "");
  }
}

// an MLP that fits the env, nearly fits it, or does not fit at all
void ConsumePolicy(FuzzedDataProvider* in, const Context& c, const std::string& env_id,
                   v1::Mlp* out) {
  std::vector<uint32_t> sizes;
  switch (in->ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
    case 1: {
      sizes.push_back(c.obs_dim());
      const int hidden = in->ConsumeIntegralInRange<int>(0, 2);
      for (int l = 0; l < hidden; ++l) sizes.push_back(in->ConsumeIntegralInRange<uint32_t>(1, 8));
      sizes.push_back(c.act_dim());
      break;
    }
    case 2: {
      const int n = in->ConsumeIntegralInRange<int>(0, 5);
      for (int l = 0; l < n; ++l) sizes.push_back(in->ConsumeIntegralInRange<uint32_t>(0, 10));
      break;
    }
    default:
      sizes = {static_cast<uint32_t>(c.obs_dim()),
               in->PickValueInArray<uint32_t>({1u << 14, 16000u, 1u << 16, 1u << 31, 0xFFFFFFFFu}),
               static_cast<uint32_t>(c.act_dim())};
  }
  for (uint32_t n : sizes) out->add_layer_sizes(n);
  const int layers = static_cast<int>(sizes.size());
  const int activations = std::max(0, layers - 1 + in->PickValueInArray({0, 0, 0, -1, 1}));
  for (int l = 0; l < activations; ++l) {
    out->add_activations(
        in->PickValueInArray({"tansig", "purelin", "logsig", "tansig", "relu", ""}));
  }
  // W_l (n_l x n_{l-1}) and b_l per layer
  int64_t weights = 0;
  for (int l = 1; l < layers; ++l) weights += int64_t{sizes[l]} * (int64_t{sizes[l - 1]} + 1);
  if (weights > 4096) weights = in->ConsumeIntegralInRange<int>(0, 64);
  weights += in->PickValueInArray({0, 0, 0, -1, 1});
  for (int64_t k = 0; k < weights; ++k) {
    out->add_weights(in->ConsumeIntegralInRange<int>(0, 15) == 0
                         ? in->PickValueInArray(kSpecial)
                         : in->ConsumeFloatingPointInRange<double>(-2.0, 2.0));
  }
  const int n_in = layers > 0 ? static_cast<int>(sizes.front()) : 0;
  const int n_out = layers > 0 ? static_cast<int>(sizes.back()) : 0;
  if (in->ConsumeIntegralInRange<int>(0, 3) == 0) {
    ConsumeScaling(in, n_in, out->mutable_input_scaling());
  }
  if (in->ConsumeIntegralInRange<int>(0, 3) == 0) {
    ConsumeScaling(in, n_out, out->mutable_output_scaling());
  }
  switch (in->ConsumeIntegralInRange<int>(0, 3)) {
    case 0:
    case 1:
      out->set_env_id(env_id);
      break;
    case 2:
      out->set_env_id(Envs().specs().front().id);
      break;
    default:
      break;  // any env
  }
  static const std::vector<std::string> kNone;
  ConsumeLayout(in, c.env != nullptr ? c.env->observation_space.names : kNone, n_in,
                out->mutable_observation_layout());
  ConsumeLayout(in, c.env != nullptr ? c.env->action_space.names : kNone, n_out,
                out->mutable_action_layout());
}

uint64_t ConsumeSeed(FuzzedDataProvider* in) {
  return in->ConsumeBool() ? in->ConsumeIntegralInRange<uint64_t>(0, 9)
                           : in->ConsumeIntegral<uint64_t>();
}

// a handle of this input mostly, else a number (none, closed, another client's)
uint64_t ConsumeHandle(FuzzedDataProvider* in, const Session& s, const MadeHandle** made) {
  *made = nullptr;
  if (!s.handles.empty() && in->ConsumeIntegralInRange<int>(0, 7) != 0) {
    *made = &s.handles[in->ConsumeIntegralInRange<size_t>(0, s.handles.size() - 1)];
    return (*made)->id;
  }
  return in->PickValueInArray<uint64_t>({0, 1, 2, 3, 1000, ~uint64_t{0}});
}

void BuildMake(FuzzedDataProvider* in, v1::Make* m) {
  Context c;
  m->set_env_id(ConsumeEnvId(in, &c));
  static const std::vector<OptionSpec> kNone;
  ConsumeOptions(in, c.env != nullptr ? c.env->options : kNone, c, m->mutable_options());
  m->set_num_envs(in->PickValueInArray<uint32_t>({0, 1, 1, 2, 3, 8, 9, 17, 0xFFFFFFFFu}));
  m->set_seed(ConsumeSeed(in));
  const int teacher = in->ConsumeIntegralInRange<int>(0, 3);
  if (teacher == 0) return;
  const TeacherSpec* spec = nullptr;
  if (teacher != 3) m->set_label_with_teacher(ConsumeTeacherId(in, m->env_id(), &spec));
  ConsumeTeacherOptions(in, spec, c, m->mutable_teacher_options());
}

void BuildReset(FuzzedDataProvider* in, const Session& s, v1::Reset* r) {
  const MadeHandle* h = nullptr;
  r->set_handle(ConsumeHandle(in, s, &h));
  const int n = h != nullptr ? h->num_envs : 1;
  const int seeds = in->PickValueInArray({0, 0, 1, n, 2, 5});
  for (int k = 0; k < seeds; ++k) r->add_seeds(ConsumeSeed(in));
  Context c;
  if (h != nullptr) c.env = BuiltinEnvs().FindSpec(h->env_id);
  ConsumeStates(in, c, n, r->mutable_initial_states());
  if (in->ConsumeIntegralInRange<int>(0, 7) == 0) {
    ConsumeValue(in, nullptr, c, &(*r->mutable_options())[std::string("sensor_noise_deg")]);
  }
}

void BuildStepOn(FuzzedDataProvider* in, const Session& s, v1::Step* step) {
  const MadeHandle* h = nullptr;
  step->set_handle(ConsumeHandle(in, s, &h));
  const int expected = h != nullptr ? h->num_envs * h->act_dim : 1;
  const int n =
      in->ConsumeIntegralInRange<int>(0, 5) != 0 ? expected : in->ConsumeIntegralInRange<int>(0, 9);
  for (int k = 0; k < n; ++k) step->add_actions(ConsumeNumber(in, 0.0, 1.0));
}

void BuildDemonstrate(FuzzedDataProvider* in, v1::Demonstrate* d) {
  Context c;
  d->set_env_id(ConsumeEnvId(in, &c));
  static const std::vector<OptionSpec> kNone;
  ConsumeOptions(in, c.env != nullptr ? c.env->options : kNone, c, d->mutable_options());
  const TeacherSpec* teacher = nullptr;
  if (in->ConsumeIntegralInRange<int>(0, 7) != 0) {
    d->set_teacher_id(ConsumeTeacherId(in, d->env_id(), &teacher));
  }
  ConsumeTeacherOptions(in, teacher, c, d->mutable_teacher_options());
  const uint32_t episodes = in->PickValueInArray<uint32_t>({1, 1, 2, 0, 3, 0xFFFFFFFFu});
  d->set_episodes(episodes);
  d->set_seed(ConsumeSeed(in));
  const int seeds = in->PickValueInArray({0, 0, static_cast<int>(std::min(episodes, 3u)), 1, 3});
  for (int k = 0; k < seeds; ++k) d->add_seeds(ConsumeSeed(in));
  d->set_init_mode(static_cast<v1::Demonstrate::InitMode>(in->ConsumeIntegralInRange<int>(0, 3)));
  ConsumeStates(in, c, static_cast<int>(std::min(episodes, 3u)), d->mutable_initial_states());
  d->set_duration_s(ConsumeDuration(in));
  d->set_first_episode(in->PickValueInArray<uint32_t>({0, 0, 1, 7, 0xFFFFFFFFu}));
  if (in->ConsumeIntegralInRange<int>(0, 2) == 0) {
    ConsumePolicy(in, c, d->env_id(), d->mutable_pupil());
  }
  if (in->ConsumeBool()) d->set_beta(in->PickValueInArray({0.0, 0.5, 1.0, -0.1, 1.5, kNaN}));
}

void BuildEvaluate(FuzzedDataProvider* in, v1::Evaluate* e) {
  Context c;
  e->set_env_id(ConsumeEnvId(in, &c));
  static const std::vector<OptionSpec> kNone;
  ConsumeOptions(in, c.env != nullptr ? c.env->options : kNone, c, e->mutable_options());
  const TeacherSpec* teacher = nullptr;
  switch (in->ConsumeIntegralInRange<int>(0, 4)) {
    case 0:
    case 1:
      e->set_teacher_id(ConsumeTeacherId(in, e->env_id(), &teacher));
      break;
    case 2:
    case 3:
      ConsumePolicy(in, c, e->env_id(), e->mutable_policy());
      break;
    default:
      break;  // no controller
  }
  ConsumeTeacherOptions(in, teacher, c, e->mutable_teacher_options());
  e->set_protocol(
      in->ConsumeIntegralInRange<int>(0, 7) == 0
          ? ConsumeName(in)
          : in->PickValueInArray<std::string>(
                {"grid36", "random:2,5", "random:1,0", "random:3,1", "random:0,1", "random:-1,2",
                 "random:2", "grid", "", "random:99999999999,1", "random:2,18446744073709551616"}));
  e->set_seed(ConsumeSeed(in));
  e->set_duration_s(ConsumeDuration(in));
  e->set_return_trajectories(in->ConsumeBool());
  // the episode range: inside, at the edges and past the protocol's list
  if (in->ConsumeBool()) {
    e->set_first_episode(in->PickValueInArray<uint32_t>({0, 1, 2, 35, 36, 0xFFFFFFFFu}));
    e->set_episodes(in->PickValueInArray<uint32_t>({0, 1, 2, 36, 37, 0xFFFFFFFFu}));
  }
}

}  // namespace

Kind ConsumeKind(FuzzedDataProvider* in) {
  return static_cast<Kind>(in->ConsumeIntegralInRange<int>(0, static_cast<int>(Kind::kCount) - 1));
}

void BuildRequest(Kind kind, FuzzedDataProvider* in, Session* session, v1::Request* request) {
  // mostly a fresh request_id; sometimes the last one again (a retry)
  const bool retry = session->last_request_id != 0 && in->ConsumeIntegralInRange<int>(0, 7) == 0;
  request->set_request_id(retry ? session->last_request_id : session->next_request_id++);
  session->last_request_id = request->request_id();
  switch (kind) {
    case Kind::kPing:
      request->mutable_ping();
      return;
    case Kind::kListEnvs:
      request->mutable_list_envs();
      return;
    case Kind::kMake:
      BuildMake(in, request->mutable_make());
      return;
    case Kind::kReset:
      BuildReset(in, *session, request->mutable_reset());
      return;
    case Kind::kStep:
      BuildStepOn(in, *session, request->mutable_step());
      return;
    case Kind::kClose: {
      const MadeHandle* h = nullptr;
      request->mutable_close()->set_handle(ConsumeHandle(in, *session, &h));
      return;
    }
    case Kind::kDemonstrate:
      BuildDemonstrate(in, request->mutable_demonstrate());
      return;
    case Kind::kEvaluate:
      BuildEvaluate(in, request->mutable_evaluate());
      return;
    default:
      request->mutable_ping();  // kRawFrame and kStepRun are the caller's
      return;
  }
}

void BuildStep(const MadeHandle& h, FuzzedDataProvider* in, Session* session,
               v1::Request* request) {
  request->set_request_id(session->next_request_id++);
  session->last_request_id = request->request_id();
  v1::Step* step = request->mutable_step();
  step->set_handle(h.id);
  const double value = in->ConsumeIntegralInRange<int>(0, 31) == 0
                           ? in->PickValueInArray(kSpecial)
                           : in->ConsumeFloatingPointInRange<double>(-50.0, 50.0);
  for (int k = 0; k < h.num_envs * h.act_dim; ++k) step->add_actions(value);
}

}  // namespace fuzz
}  // namespace demogym
