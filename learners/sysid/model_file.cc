#include "learners/sysid/model_file.h"

#include <cmath>
#include <vector>

#include "core/files.h"
#include "core/status.h"
#include "learners/json_file.h"

namespace demogym {
namespace sysid {
namespace {

using nlohmann::json;
constexpr const char* kFormat = "demogym-sysid-model";
constexpr int kVersion = 1;

}  // namespace

json ModelToJson(const SysidModel& model, const json& training) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["model"] = ModelName(model.type());
  j["unit"] = UnitKindName(model.type().unit);
  j["structure"] = StructureName(model.type().structure);
  const ModelOrders& o = model.orders();
  j["orders"] = {{"na", o.na}, {"nb", o.nb}, {"nk", o.nk}, {"nc", o.nc}};
  j["hidden"] = model.hidden();
  j["inputs"] = model.input_names;
  j["outputs"] = model.output_names;
  j["num_inputs"] = model.num_inputs();
  j["num_outputs"] = model.num_outputs();
  j["input_scaling"] = ScalingToJson(model.input_scaling());
  j["output_scaling"] = ScalingToJson(model.output_scaling());
  json nets = json::array();
  for (const MisoUnit& u : model.units()) {
    json n = {{"num_regressors", u.num_regressors()}, {"weights", NumbersToJson(u.weights())}};
    if (u.kind() == UnitKind::kMlp) {
      n["layer_sizes"] = u.mlp().layer_sizes();
      std::vector<std::string> act;
      for (Activation a : u.mlp().activations()) act.push_back(ActivationName(a));
      n["activations"] = act;
    }
    nets.push_back(n);
  }
  for (const ElmanNetwork& e : model.elman()) {
    nets.push_back({{"num_regressors", e.num_regressors()},
                    {"hidden", e.hidden()},
                    {"weights", NumbersToJson(e.weights())}});
  }
  j["networks"] = nets;
  j["training"] = training;
  return j;
}

SysidModel ModelFromJson(const json& j, const std::string& source, json* training) {
  const JsonFieldReader r(source);
  if (!j.is_object()) throw InvalidArgument(source + " is not a JSON object");
  if (r.String(r.Field(j, "format", "format"), "format") != kFormat) {
    r.Fail("format", std::string("must be \"") + kFormat + "\" (is this a policy file?)");
  }
  if (r.Int(r.Field(j, "version", "version"), "version") != kVersion) {
    r.Fail("version", "must be " + std::to_string(kVersion));
  }
  ModelType type;
  try {
    type.unit = ParseUnitKind(r.String(r.Field(j, "unit", "unit"), "unit"));
    type.structure = ParseStructure(r.String(r.Field(j, "structure", "structure"), "structure"));
  } catch (const Error& e) {
    throw InvalidArgument(source + ": " + e.what());
  }
  const json& oj = r.Field(j, "orders", "orders");
  ModelOrders o;
  o.na = r.Int(r.Field(oj, "na", "orders.na"), "orders.na");
  o.nb = r.Int(r.Field(oj, "nb", "orders.nb"), "orders.nb");
  o.nk = r.Int(r.Field(oj, "nk", "orders.nk"), "orders.nk");
  o.nc = r.Int(r.Field(oj, "nc", "orders.nc"), "orders.nc");
  std::vector<int> hidden;
  const json& hj = r.Field(j, "hidden", "hidden");
  if (!hj.is_array()) r.Fail("hidden", "must be an array of layer sizes");
  for (const json& h : hj) hidden.push_back(r.Int(h, "hidden"));
  const int m = r.Int(r.Field(j, "num_inputs", "num_inputs"), "num_inputs");
  const int p = r.Int(r.Field(j, "num_outputs", "num_outputs"), "num_outputs");
  if (m < 0 || p < 1) r.Fail("num_outputs", "must be >= 1 (and num_inputs >= 0)");
  try {
    SysidModel model(type, o, m, p, hidden);
    model.input_names = r.Strings(r.Field(j, "inputs", "inputs"), "inputs");
    model.output_names = r.Strings(r.Field(j, "outputs", "outputs"), "outputs");
    model.set_scalings(r.ScalingField(j, "input_scaling"), r.ScalingField(j, "output_scaling"));
    const json& nets = r.Field(j, "networks", "networks");
    if (!nets.is_array() || static_cast<int>(nets.size()) != p) {
      r.Fail("networks", "must list one network per output (" + std::to_string(p) + ")");
    }
    for (int i = 0; i < p; ++i) {
      const std::string path = "networks[" + std::to_string(i) + "].weights";
      const Eigen::VectorXd w = r.Doubles(r.Field(nets[i], "weights", path), path);
      if (type.unit == UnitKind::kElman) {
        (*model.mutable_elman())[i].set_weights(w);
      } else {
        (*model.mutable_units())[i].set_weights(w);
      }
    }
    if (training != nullptr) *training = j.value("training", json::object());
    return model;
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.rfind(source, 0) == 0) throw;
    throw InvalidArgument(source + ": " + what);
  }
}

void SaveModel(const std::string& path, const SysidModel& model, const json& training) {
  WriteFileAtomically(path, ModelToJson(model, training).dump(2) + "\n", "model file");
}

SysidModel LoadModel(const std::string& path, json* training) {
  const json j = ReadJsonFile(path, "model file", "fit one with `demogym sysid fit`");
  return ModelFromJson(j, "model file '" + path + "'", training);
}

json FitStagesJson(const FitReport& report) {
  json stages = json::array();
  for (size_t s = 0; s < report.stages.size(); ++s) {
    stages.push_back({{"stage", report.stages[s]},
                      {"epochs", report.epochs[s]},
                      {"stop_reason", report.stop_reasons[s]},
                      {"mse_final_scaled", report.mse_final[s]}});
  }
  return stages;
}

json FitTrainingJson(const SysidOptions& options, const FitReport& report) {
  return {{"epochs", options.epochs},
          {"weight_decay", options.weight_decay},
          {"skip", options.skip},
          {"seed", options.seed},
          {"truncated_jacobian", options.truncated_jacobian},
          {"estimation_samples", report.num_samples},
          {"stages", FitStagesJson(report)},
          {"seconds", report.seconds}};
}

json CorrelationReportToJson(const CorrelationReport& report) {
  json tests = json::array();
  for (const CorrelationTest& t : report.tests) {
    tests.push_back({{"name", t.name},
                     {"input", t.input},
                     {"lags", t.lags},
                     {"values", t.values},
                     {"band", t.band},
                     {"outside", t.outside},
                     {"max_abs", t.max_abs},
                     {"pass", t.pass}});
  }
  json verdicts = json::object();
  for (size_t v = 0; v < report.names.size(); ++v) {
    verdicts[report.names[v]] = static_cast<bool>(report.verdicts[v]);
  }
  return {{"pass", report.pass},
          {"verdicts", verdicts},
          {"band", 1.96 / std::sqrt(static_cast<double>(report.samples))},
          {"samples", report.samples},
          {"tests", tests}};
}

}  // namespace sysid
}  // namespace demogym
