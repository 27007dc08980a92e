#include "learners/json_file.h"

#include <filesystem>
#include <fstream>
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

}  // namespace demogym
