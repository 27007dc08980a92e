// Reading the JSON files the learners write (policy files, identification
// models), with errors that say what is wrong and how to get a good one.
#ifndef DEMOGYM_LEARNERS_JSON_FILE_H_
#define DEMOGYM_LEARNERS_JSON_FILE_H_

#include <nlohmann/json.hpp>
#include <string>

namespace demogym {

// The parsed contents of `path`. NotFound "`what` 'path' does not exist;
// `how_to_make`" for a missing file; InvalidArgument for a directory, an
// unreadable file or invalid JSON (e.g. what = "policy file",
// how_to_make = "train one with `demogym train`").
nlohmann::json ReadJsonFile(const std::string& path, const std::string& what,
                            const std::string& how_to_make);

}  // namespace demogym

#endif  // DEMOGYM_LEARNERS_JSON_FILE_H_
