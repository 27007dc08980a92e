// The JSON files the learners write (policy files, identification models):
// reading them with errors that say what is wrong and how to get a good one,
// and the number and scaling entries both write.
#ifndef DEMOGYM_LEARNERS_JSON_FILE_H_
#define DEMOGYM_LEARNERS_JSON_FILE_H_

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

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

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_JSON_FILE_H_
