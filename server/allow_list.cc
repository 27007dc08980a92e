#include "server/allow_list.h"

#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/curve_keys.h"
#include "core/status.h"

namespace demogym {

std::set<std::string> ReadAllowList(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw InvalidArgument("cannot read the --allow-keys file '" + path +
                          "': " + std::strerror(errno) +
                          "; it lists the clients' public keys (their .key.pub files), one "
                          "per line");
  }
  std::set<std::string> keys;
  for (const KeyFileLine& line : KeyFileLines(in)) {
    // text after the key is a comment
    const std::string key = line.text.substr(0, line.text.find_first_of(" \t"));
    if (!IsZ85Key(key)) {
      throw InvalidArgument("--allow-keys '" + path + "' line " + std::to_string(line.number) +
                            " is not a 40-character Z85 public key");
    }
    keys.insert(key);
  }
  if (keys.empty()) {
    throw InvalidArgument("--allow-keys '" + path +
                          "' lists no public key; add the clients' .key.pub files to it");
  }
  return keys;
}

}  // namespace demogym
