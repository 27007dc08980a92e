// The JSON files the learners write (policy files, identification models):
// reading them with errors that say what is wrong and how to get a good one,
// and the number and scaling entries both write.
#ifndef DEMOGYM_LEARNERS_JSON_FILE_H_
#define DEMOGYM_LEARNERS_JSON_FILE_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "learners/mlp.h"

namespace demogym {

// The parsed contents of `path`. NotFound "`what` 'path' does not exist;
// `how_to_make`" for a missing file; InvalidArgument for a directory, an
// unreadable file or invalid JSON (e.g. what = "policy file",
// how_to_make = "train one with `demogym train`").
nlohmann::json ReadJsonFile(const std::string& path, const std::string& what,
                            const std::string& how_to_make);

// The values of `v` as a JSON array of numbers (every double as it is).
nlohmann::json NumbersToJson(const Eigen::Ref<const Eigen::VectorXd>& v);

// A Scaling as {"kind": ScalingKindName(kind), "offset": [...], "scale": [...]}.
nlohmann::json ScalingToJson(const Scaling& s);

// Reads the fields of a parsed JSON file, every error an InvalidArgument
// "SOURCE: field 'PATH' WHAT" (e.g. source = "policy file 'p.json'"), so the
// message names the file and the field and says what is wrong with it.
class JsonFieldReader {
 public:
  explicit JsonFieldReader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& what) const;
  // obj[name]; "is missing" (as `path`) when obj is no object or lacks it.
  const nlohmann::json& Field(const nlohmann::json& obj, const std::string& name,
                              const std::string& path) const;
  int Int(const nlohmann::json& v, const std::string& field) const;
  std::string String(const nlohmann::json& v, const std::string& field) const;
  std::vector<std::string> Strings(const nlohmann::json& v, const std::string& field) const;
  std::vector<int> Ints(const nlohmann::json& v, const std::string& field) const;
  // Finite numbers: exactly `expected` of them, or any count when expected < 0.
  Eigen::VectorXd Doubles(const nlohmann::json& v, const std::string& field,
                          int expected = -1) const;
  // obj[name] as {"kind", "offset", "scale"}, no scale entry 0. With dim >= 0
  // both arrays have dim entries and an identity scaling may omit them; with
  // dim < 0 both are required, of any (equal) length.
  Scaling ScalingField(const nlohmann::json& obj, const std::string& name, int dim = -1) const;

 private:
  std::string source_;
};

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_JSON_FILE_H_
