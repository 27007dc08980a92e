// The server's allow-list of CURVE client keys (docs/design.md §11.1,
// demogym-server --allow-keys): one Z85 public key per line, text after the
// key a comment; '#' starts a comment, blank lines are skipped, so
// `cat alice.key.pub bob.key.pub > allowed_keys` makes one (the key files:
// core/curve_keys.h).
#ifndef DEMOGYM_SERVER_ALLOW_LIST_H_
#define DEMOGYM_SERVER_ALLOW_LIST_H_

#include <set>
#include <string>

namespace demogym {

// The keys of an allow-list file (at least one); InvalidArgument naming the
// file and the line of a malformed entry.
std::set<std::string> ReadAllowList(const std::string& path);

}  // namespace demogym

#endif  // DEMOGYM_SERVER_ALLOW_LIST_H_
