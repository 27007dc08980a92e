#include "experiments/benchmark/suite.h"

#include <algorithm>
#include <fstream>
#include <set>
#include <utility>

#include "core/status.h"
#include "envs/common/registry.h"
#include "experiments/benchmark/builtin_suites.h"

namespace demogym {
namespace {

using nlohmann::json;

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const {
    throw InvalidArgument(source_ + ": " + field + ": " + what);
  }
  const json& Get(const json& object, const std::string& key, const std::string& field) const {
    if (!object.is_object() || !object.contains(key)) Fail(field, "missing");
    return object.at(key);
  }
  std::string Text(const json& object, const std::string& key, const std::string& field) const {
    const json& v = Get(object, key, field);
    if (!v.is_string() || v.get<std::string>().empty()) Fail(field, "must be non-empty text");
    return v.get<std::string>();
  }
  double Number(const json& object, const std::string& key, const std::string& field,
                double fallback, bool required = false) const {
    if (!object.contains(key)) {
      if (required) Fail(field, "missing");
      return fallback;
    }
    const json& v = object.at(key);
    if (!v.is_number()) Fail(field, "must be a number");
    return v.get<double>();
  }
  int Int(const json& object, const std::string& key, const std::string& field, int fallback,
          int min) const {
    const double v = Number(object, key, field, fallback);
    if (v != static_cast<int>(v) || v < min) {
      Fail(field, "must be a whole number >= " + std::to_string(min));
    }
    return static_cast<int>(v);
  }
  std::vector<std::string> Names(const json& object, const std::string& key,
                                 const std::string& field) const {
    std::vector<std::string> out;
    if (!object.contains(key)) return out;
    for (const json& v : object.at(key)) {
      if (!v.is_string()) Fail(field, "must be a list of names");
      out.push_back(v.get<std::string>());
    }
    return out;
  }
  Options OptionsOf(const json& object, const std::string& key, const std::string& field) const {
    Options out;
    if (!object.contains(key)) return out;
    const json& o = object.at(key);
    if (!o.is_object()) Fail(field, "must be an object of option values");
    for (const auto& [name, v] : o.items()) {
      if (v.is_number()) {
        out[name] = v.get<double>();
      } else if (v.is_boolean()) {
        out[name] = v.get<bool>();
      } else if (v.is_string()) {
        out[name] = v.get<std::string>();
      } else if (v.is_array()) {
        std::vector<double> numbers;
        for (const json& x : v) {
          if (!x.is_number()) Fail(field + "." + name, "a list option holds numbers only");
          numbers.push_back(x.get<double>());
        }
        out[name] = numbers;
      } else {
        Fail(field + "." + name, "must be a number, text, flag or list of numbers");
      }
    }
    return out;
  }

 private:
  std::string source_;
};

const std::set<std::string>& LearnerKinds() {
  static const std::set<std::string> kinds = {"bc", "dart", "dagger", "bc-ensemble"};
  return kinds;
}

// The env's numeric options as "a, b, c" (for the error on an unknown axis option).
std::string NumericOptionNames(const EnvSpec& spec) {
  std::string out;
  for (const OptionSpec& o : spec.options) {
    if (!std::holds_alternative<double>(o.default_value)) continue;
    out += (out.empty() ? "" : ", ") + o.name;
  }
  return out;
}

// "robustness": {"budget_index", "protocol", "axes": [{"name", "option", "values"}]}:
// every axis option a numeric option of the built-in env, every step a value
// the env accepts (an env is made with it, so a range error names the option).
BenchmarkRobustness ParseRobustness(const Reader& r, const json& t, const BenchmarkTask& task) {
  BenchmarkRobustness out;
  const std::string f = "tasks." + task.name + ".robustness";
  if (!t.contains("robustness")) return out;
  const json& rb = t.at("robustness");
  if (!rb.is_object()) r.Fail(f, "must be an object {\"budget_index\", \"protocol\", \"axes\"}");
  for (const auto& [key, value] : rb.items()) {
    if (key != "budget_index" && key != "protocol" && key != "axes") {
      r.Fail(f + "." + key, "unknown field (budget_index, protocol, axes)");
    }
  }
  const int last = static_cast<int>(task.budgets.size()) - 1;
  out.budget_index = r.Int(rb, "budget_index", f + ".budget_index", last, 0);
  if (out.budget_index > last) {
    r.Fail(f + ".budget_index", "the task has " + std::to_string(task.budgets.size()) +
                                    " budgets (indices 0.." + std::to_string(last) + ")");
  }
  out.protocol = rb.contains("protocol") ? r.Text(rb, "protocol", f + ".protocol") : "grid36";
  const json& axes = r.Get(rb, "axes", f + ".axes");
  if (!axes.is_array() || axes.empty()) r.Fail(f + ".axes", "give a list of at least one axis");
  const EnvSpec* spec = BuiltinEnvs().FindSpec(task.env_id);
  if (spec == nullptr) {
    r.Fail(f, "env '" + task.env_id + "' is not a built-in env, so its axes cannot be checked");
  }
  std::set<std::string> names, options;
  for (const json& a : axes) {
    BenchmarkAxis axis;
    axis.name = r.Text(a, "name", f + ".axes[].name");
    const std::string af = f + ".axes." + axis.name;
    if (!names.insert(axis.name).second) r.Fail(f + ".axes", "axis '" + axis.name + "' twice");
    axis.option = r.Text(a, "option", af + ".option");
    const auto known = std::find_if(spec->options.begin(), spec->options.end(),
                                    [&](const OptionSpec& o) { return o.name == axis.option; });
    if (known == spec->options.end() || !std::holds_alternative<double>(known->default_value)) {
      r.Fail(af + ".option", "'" + axis.option + "' is not a numeric option of " + task.env_id +
                                 "; its numeric options: " + NumericOptionNames(*spec));
    }
    if (!options.insert(axis.option).second) {
      r.Fail(af + ".option", "option '" + axis.option + "' is swept by two axes");
    }
    const json& values = r.Get(a, "values", af + ".values");
    if (!values.is_array() || values.empty()) r.Fail(af + ".values", "give a list of numbers");
    for (const json& v : values) {
      if (!v.is_number()) r.Fail(af + ".values", "must be a list of numbers");
      const double x = v.get<double>();
      if (std::find(axis.values.begin(), axis.values.end(), x) != axis.values.end()) {
        r.Fail(af + ".values", "value " + FormatOptionValue(x) + " twice");
      }
      axis.values.push_back(x);
    }
    for (double x : axis.values) {
      try {
        BuiltinEnvs().Make(task.env_id, task.AxisStepOptions(axis, x));
      } catch (const Error& e) {
        r.Fail(af + ".values", "value " + FormatOptionValue(x) + ": " + e.what());
      }
    }
    out.axes.push_back(std::move(axis));
  }
  return out;
}

}  // namespace

Options BenchmarkTask::AxisStepOptions(const BenchmarkAxis& axis, double value) const {
  Options out = ExecutionOptions();
  out[axis.option] = value;
  return out;
}

Options BenchmarkTask::ExecutionOptions() const {
  Options out = env_options;
  out.erase("actuator_noise_power");
  out.erase("actuator_noise_hold_s");
  return out;
}

const BenchmarkTask& BenchmarkSuite::Task(const std::string& task) const {
  std::string known;
  for (const BenchmarkTask& t : tasks) {
    if (t.name == task) return t;
    known += (known.empty() ? "" : ", ") + t.name;
  }
  throw InvalidArgument("suite " + name + " has no task '" + task + "'; its tasks: " + known);
}

const BenchmarkLearner& BenchmarkSuite::Learner(const std::string& learner) const {
  std::string known;
  for (const BenchmarkLearner& l : learners) {
    if (l.name == learner) return l;
    known += (known.empty() ? "" : ", ") + l.name;
  }
  throw InvalidArgument("suite " + name + " has no learner '" + learner +
                        "'; its learners: " + known);
}

json BenchmarkSuite::Parameters(const BenchmarkLearner& learner, const BenchmarkTask& task) const {
  json p = learner.parameters;
  if (task.learner_overrides.contains(learner.name)) {
    for (const auto& [key, value] : task.learner_overrides.at(learner.name).items()) p[key] = value;
  }
  return p;
}

json BenchmarkSuite::CellParameters(const BenchmarkLearner& learner, const BenchmarkTask& task,
                                    bool quick_run) const {
  json p = Parameters(learner, task);
  if (!quick_run) return p;
  for (const auto& [key, cap] : quick.learner_caps.items()) {
    if (p.contains(key) && p[key].is_number() && p[key].get<double>() > cap.get<double>()) {
      p[key] = cap;
    }
  }
  return p;
}

BenchmarkSuite ParseSuite(const json& document, const std::string& source) {
  const Reader r(source);
  if (!document.is_object()) r.Fail("(top level)", "a suite file is one JSON object");
  if (document.value("format", "") != "demogym-benchmark-suite") {
    r.Fail("format", "must be \"demogym-benchmark-suite\"");
  }
  BenchmarkSuite s;
  s.document = document;
  s.name = r.Text(document, "name", "name");
  s.version = r.Text(document, "version", "version");
  s.description = document.value("description", "");
  s.seeds = r.Int(document, "seeds", "seeds", 5, 1);
  s.seed_stride = static_cast<uint64_t>(r.Int(document, "seed_stride", "seed_stride", 1000, 1));
  s.primary_protocol = document.value("primary_protocol", "grid36");
  const json bootstrap = document.value("bootstrap", json::object());
  s.bootstrap_reps = r.Int(bootstrap, "reps", "bootstrap.reps", 50000, 10);
  s.profile_reps = r.Int(bootstrap, "profile_reps", "bootstrap.profile_reps", 2000, 10);
  s.bootstrap_seed = static_cast<uint64_t>(r.Int(bootstrap, "seed", "bootstrap.seed", 0, 0));
  const json quick = document.value("quick", json::object());
  s.quick.budget_index = r.Int(quick, "budget_index", "quick.budget_index", 0, 0);
  s.quick.seeds = r.Int(quick, "seeds", "quick.seeds", 2, 1);
  s.quick.epochs = r.Int(quick, "epochs", "quick.epochs", 0, 0);
  s.quick.learner_caps = quick.value("learner_caps", json::object());
  if (!s.quick.learner_caps.is_object()) {
    r.Fail("quick.learner_caps", "an object of learner parameter names and numbers");
  }
  for (const auto& [key, cap] : s.quick.learner_caps.items()) {
    if (!cap.is_number() || cap.get<double>() <= 0) {
      r.Fail("quick.learner_caps." + key, "a positive number");
    }
  }

  std::set<std::string> names;
  for (const json& l : r.Get(document, "learners", "learners")) {
    BenchmarkLearner learner;
    learner.name = r.Text(l, "name", "learners[].name");
    learner.kind = r.Text(l, "kind", "learners." + learner.name + ".kind");
    if (LearnerKinds().count(learner.kind) == 0) {
      r.Fail("learners." + learner.name + ".kind",
             "unknown kind '" + learner.kind + "' (bc, dart, dagger, bc-ensemble)");
    }
    if (!names.insert(learner.name).second) r.Fail("learners", "'" + learner.name + "' twice");
    learner.parameters = l;
    learner.parameters.erase("name");
    learner.parameters.erase("kind");
    s.learners.push_back(std::move(learner));
  }
  if (s.learners.empty()) r.Fail("learners", "the suite needs at least one learner");

  names.clear();
  for (const json& t : r.Get(document, "tasks", "tasks")) {
    BenchmarkTask task;
    task.name = r.Text(t, "name", "tasks[].name");
    const std::string f = "tasks." + task.name;
    if (!names.insert(task.name).second) r.Fail("tasks", "'" + task.name + "' twice");
    task.env_id = r.Text(t, "env_id", f + ".env_id");
    task.teacher = r.Text(t, "teacher", f + ".teacher");
    task.teacher_options = r.OptionsOf(t, "teacher_options", f + ".teacher_options");
    task.env_options = r.OptionsOf(t, "env_options", f + ".env_options");
    task.init = t.value("init", "fixed");
    if (task.init != "fixed" && task.init != "random") {
      r.Fail(f + ".init", "must be fixed or random");
    }
    task.episode_duration_s = r.Number(t, "episode_duration_s", f + ".episode_duration_s", 0, true);
    if (!(task.episode_duration_s > 0)) r.Fail(f + ".episode_duration_s", "must be > 0");
    const json& train = r.Get(t, "train", f + ".train");
    task.train.inputs = r.Names(train, "inputs", f + ".train.inputs");
    task.train.hidden.clear();
    for (const json& h : r.Get(train, "hidden", f + ".train.hidden")) {
      if (!h.is_number_integer() || h.get<int>() < 1) {
        r.Fail(f + ".train.hidden", "must be a list of layer sizes >= 1");
      }
      task.train.hidden.push_back(h.get<int>());
    }
    task.train.target = train.value("target", "applied");
    task.train.goal = r.Number(train, "goal", f + ".train.goal", 0);
    task.train.epochs = r.Int(train, "epochs", f + ".train.epochs", 500, 1);
    task.train.restarts = r.Int(train, "restarts", f + ".train.restarts", 5, 1);
    task.train.net_init = train.value("net_init", "nguyen-widrow");
    if (task.train.net_init != "nguyen-widrow" && task.train.net_init != "linear") {
      r.Fail(f + ".train.net_init", "must be nguyen-widrow or linear");
    }
    for (const json& b : r.Get(t, "budgets", f + ".budgets")) {
      if (!b.is_number_integer() || b.get<int>() < 1) {
        r.Fail(f + ".budgets", "must be a list of label counts >= 1");
      }
      if (!task.budgets.empty() && b.get<int>() <= task.budgets.back()) {
        r.Fail(f + ".budgets", "must be ascending");
      }
      task.budgets.push_back(b.get<int>());
    }
    if (task.budgets.empty()) r.Fail(f + ".budgets", "give at least one budget");
    task.protocols = r.Names(t, "protocols", f + ".protocols");
    if (task.protocols.empty()) r.Fail(f + ".protocols", "give at least one protocol");
    if (std::find(task.protocols.begin(), task.protocols.end(), s.primary_protocol) ==
        task.protocols.end()) {
      r.Fail(f + ".protocols", "must include the primary protocol " + s.primary_protocol);
    }
    task.learner_overrides = t.value("learners", json::object());
    for (const auto& [name, value] : task.learner_overrides.items()) {
      s.Learner(name);  // known
      if (!value.is_object()) r.Fail(f + ".learners." + name, "must be an object of parameters");
    }
    task.robustness = ParseRobustness(r, t, task);
    if (s.quick.budget_index >= static_cast<int>(task.budgets.size())) {
      r.Fail("quick.budget_index",
             "task " + task.name + " has only " + std::to_string(task.budgets.size()) + " budgets");
    }
    s.tasks.push_back(std::move(task));
  }
  if (s.tasks.empty()) r.Fail("tasks", "the suite needs at least one task");
  return s;
}

BenchmarkSuite LoadSuiteFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw NotFound("cannot read the suite file " + path);
  const json document = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (document.is_discarded()) throw InvalidArgument(path + ": not valid JSON");
  return ParseSuite(document, path);
}

std::vector<std::string> BuiltinSuiteNames() {
  std::vector<std::string> names;
  for (const BuiltinSuiteText& s : BuiltinSuiteTexts()) names.push_back(s.name);
  return names;
}

BenchmarkSuite BuiltinSuite(const std::string& name) {
  std::string known;
  for (const BuiltinSuiteText& s : BuiltinSuiteTexts()) {
    if (s.name == name) return ParseSuite(json::parse(s.text), s.file);
    known += (known.empty() ? "" : ", ") + std::string(s.name);
  }
  throw InvalidArgument("unknown suite '" + name + "'; built-in suites: " + known +
                        " (or give --suite-file FILE.json)");
}

}  // namespace demogym
