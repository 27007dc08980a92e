// The --out checks every writing command makes before its work
// (docs/design.md §9 "Outputs").
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "cli/cli.h"

namespace demogym {
namespace cli {
namespace {

namespace fs = std::filesystem;

// `path` without a trailing slash ("out/" -> "out").
fs::path Normal(const std::string& path) {
  fs::path normal = fs::path(path).lexically_normal();
  if (normal.filename().empty() && normal.has_parent_path()) normal = normal.parent_path();
  return normal;
}

// The folder `path` goes into ("." for a bare name).
fs::path FolderOf(const fs::path& path) {
  return path.has_parent_path() ? path.parent_path() : fs::path(".");
}

// Creates `folder` and its parents (mkdir -p).
void CreateFolders(const fs::path& folder, const std::string& flag, const std::string& path) {
  std::error_code error;
  fs::create_directories(folder, error);
  if (error || !fs::is_directory(folder)) {
    throw CliError("cannot create the folder " + folder.string() + " for " + flag + " " + path +
                   ": " + (error ? error.message() : "a file of that name exists") +
                   "; choose another " + flag);
  }
}

// A new file can be made in `folder`: a probe file created and removed.
void CheckTakesNewFiles(const fs::path& folder, const std::string& flag, const std::string& path) {
  std::string probe = (folder / ".demogym-write-check-XXXXXX").string();
  const int fd = mkstemp(probe.data());
  if (fd < 0) {
    throw CliError("cannot write " + flag + " " + path + ": the folder " + folder.string() +
                   " does not take new files (" + std::strerror(errno) + "); choose another " +
                   flag);
  }
  close(fd);
  unlink(probe.c_str());
}

bool IsNonEmptyFolder(const fs::path& folder) {
  std::error_code error;
  return fs::is_directory(folder, error) && !fs::is_empty(folder, error);
}

}  // namespace

void CheckOutput(const Args& args, const std::string& flag, const std::string& path,
                 OutputKind kind) {
  if (path.empty()) throw UsageError(flag + " needs a path");
  const fs::path target = Normal(path);
  const bool force = args.Has("force");
  std::error_code error;
  const bool exists = fs::exists(target, error);
  const bool is_folder = fs::is_directory(target, error);
  switch (kind) {
    case OutputKind::kFile:
    case OutputKind::kKeptFile:
      if (is_folder) {
        throw UsageError(flag + " " + path + " is a folder; give a file path");
      }
      if (exists && kind == OutputKind::kKeptFile && !force) {
        throw UsageError(flag + " " + path +
                         " already exists; add --force to replace it, or choose another " + flag);
      }
      break;
    case OutputKind::kDataset:
    case OutputKind::kFolder:
    case OutputKind::kKeptFolder:
      if (exists && !is_folder) {
        throw UsageError(flag + " " + path + " is a file; give a folder path");
      }
      if (kind != OutputKind::kFolder && IsNonEmptyFolder(target) && !force) {
        throw UsageError(flag + " " + path + " is not empty (" +
                         (kind == OutputKind::kDataset ? "a dataset or other files"
                                                       : "the results of another run") +
                         "); add --force to replace it, or choose another " + flag);
      }
      break;
  }
  // the folder that receives the new files: a folder output's own (when it
  // exists already), else the one beside it (temporary sibling + rename)
  const bool inside = (kind == OutputKind::kFolder || kind == OutputKind::kKeptFolder) && is_folder;
  const fs::path folder = inside ? target : FolderOf(target);
  CreateFolders(folder, flag, path);
  CheckTakesNewFiles(folder, flag, path);
}

}  // namespace cli
}  // namespace demogym
