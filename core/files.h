// Writing files so that a crash or a full disk never leaves half a file:
// a temporary sibling, fsync, then rename over the target.
#ifndef DEMOGYM_CORE_FILES_H_
#define DEMOGYM_CORE_FILES_H_

#include <string>

namespace demogym {

// Writes `bytes` to `path` atomically. On failure the target is untouched,
// the temporary is removed, and InvalidArgument says "cannot write `what`
// 'path': reason" (e.g. what = "policy file").
void WriteFileAtomically(const std::string& path, const std::string& bytes,
                         const std::string& what);

}  // namespace demogym

#endif  // DEMOGYM_CORE_FILES_H_
