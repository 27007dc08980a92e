#include "core/files.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "core/status.h"

namespace demogym {

void WriteFileAtomically(const std::string& path, const std::string& bytes,
                         const std::string& what) {
  const std::string prefix = "cannot write " + what + " '" + path + "': ";
  const std::string temp = path + ".tmp." + std::to_string(getpid());
  std::FILE* f = std::fopen(temp.c_str(), "wb");
  if (f == nullptr) {
    throw InvalidArgument(prefix + std::strerror(errno) +
                          " (does its directory exist and is it writable?)");
  }
  // write and flush to the disk, then swap the file in
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() &&
                       std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  const int write_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    std::remove(temp.c_str());
    throw InvalidArgument(prefix + std::strerror(written ? errno : write_errno) +
                          " (is the disk full?)");
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temp.c_str());
    throw InvalidArgument(prefix + reason);
  }
}

}  // namespace demogym
