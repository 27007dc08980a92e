#include "learners/json_file.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "core/status.h"

namespace demogym {

nlohmann::json ReadJsonFile(const std::string& path, const std::string& what,
                            const std::string& how_to_make) {
  namespace fs = std::filesystem;
  const std::string name = what + " '" + path + "'";
  std::error_code ec;
  if (!fs::exists(path, ec)) throw NotFound(name + " does not exist; " + how_to_make);
  if (fs::is_directory(path, ec)) throw InvalidArgument(name + " is a directory, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidArgument("cannot read " + name);
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidArgument(name + " is not valid JSON: " + e.what());
  }
}

nlohmann::json NumbersToJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

nlohmann::json ScalingToJson(const Scaling& s) {
  return {{"kind", ScalingKindName(s.kind)},
          {"offset", NumbersToJson(s.offset)},
          {"scale", NumbersToJson(s.scale)}};
}

using json = nlohmann::json;

void JsonFieldReader::Fail(const std::string& field, const std::string& what) const {
  throw InvalidArgument(source_ + ": field '" + field + "' " + what);
}

const json& JsonFieldReader::Field(const json& obj, const std::string& name,
                                   const std::string& path) const {
  if (!obj.is_object()) Fail(path, "is missing");
  const auto it = obj.find(name);
  if (it == obj.end()) Fail(path, "is missing");
  return *it;
}

int JsonFieldReader::Int(const json& v, const std::string& field) const {
  if (!v.is_number_integer() || v.get<int64_t>() < std::numeric_limits<int>::min() ||
      v.get<int64_t>() > std::numeric_limits<int>::max()) {
    Fail(field, "must be an integer");
  }
  return static_cast<int>(v.get<int64_t>());
}

std::string JsonFieldReader::String(const json& v, const std::string& field) const {
  if (!v.is_string()) Fail(field, "must be a string, got " + std::string(v.type_name()));
  return v.get<std::string>();
}

std::vector<std::string> JsonFieldReader::Strings(const json& v, const std::string& field) const {
  if (!v.is_array()) Fail(field, "must be an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_string()) Fail(field, "entry " + std::to_string(i) + " is not a string");
    out.push_back(v[i].get<std::string>());
  }
  return out;
}

std::vector<int> JsonFieldReader::Ints(const json& v, const std::string& field) const {
  if (!v.is_array()) Fail(field, "must be an array of integers");
  std::vector<int> out;
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number_integer() || v[i].get<int64_t>() < std::numeric_limits<int>::min() ||
        v[i].get<int64_t>() > std::numeric_limits<int>::max()) {
      Fail(field, "entry " + std::to_string(i) + " is not an integer");
    }
    out.push_back(static_cast<int>(v[i].get<int64_t>()));
  }
  return out;
}

Eigen::VectorXd JsonFieldReader::Doubles(const json& v, const std::string& field,
                                         int expected) const {
  if (!v.is_array()) Fail(field, "must be an array of numbers");
  if (expected >= 0 && static_cast<int>(v.size()) != expected) {
    Fail(field,
         "has " + std::to_string(v.size()) + " entries, expected " + std::to_string(expected));
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number()) Fail(field, "entry " + std::to_string(i) + " is not a number");
    out[static_cast<Eigen::Index>(i)] = v[i].get<double>();
    if (!std::isfinite(out[static_cast<Eigen::Index>(i)])) {
      Fail(field, "entry " + std::to_string(i) + " is not finite");
    }
  }
  return out;
}

Scaling JsonFieldReader::ScalingField(const json& obj, const std::string& name, int dim) const {
  const json& v = Field(obj, name, name);
  if (!v.is_object()) Fail(name, "must be an object with kind, offset and scale");
  Scaling s = Scaling::Identity(dim < 0 ? 0 : dim);
  const std::string kind = String(Field(v, "kind", name + ".kind"), name + ".kind");
  try {
    s.kind = ParseScalingKind(kind);
  } catch (const Error& e) {
    Fail(name + ".kind", std::string("is invalid: ") + e.what());
  }
  // identity scalings of a known size may omit offset and scale
  if (dim < 0 || s.kind != ScalingKind::kNone || v.contains("offset") || v.contains("scale")) {
    s.offset = Doubles(Field(v, "offset", name + ".offset"), name + ".offset", dim);
    s.scale = Doubles(Field(v, "scale", name + ".scale"), name + ".scale",
                      static_cast<int>(s.offset.size()));
  }
  for (Eigen::Index i = 0; i < s.scale.size(); ++i) {
    if (s.scale[i] == 0.0) Fail(name + ".scale", "entry " + std::to_string(i) + " is 0");
  }
  return s;
}

}  // namespace demogym
