// The benchmark's results page made by the Python package (cli/benchmark_page.h).
#include "cli/benchmark_page.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

namespace demogym {
namespace cli {
namespace {

namespace fs = std::filesystem;

std::string Quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool Executable(const fs::path& p) {
  return !p.empty() && fs::is_regular_file(p) && access(p.c_str(), X_OK) == 0;
}

// The interpreter, or "" when there is none.
std::string Python() {
  if (const char* given = std::getenv("DEMOGYM_PYTHON"); given != nullptr && *given != '\0') {
    return given;
  }
  if (Executable("/usr/bin/python3")) return "/usr/bin/python3";
  const char* path = std::getenv("PATH");
  std::string dirs = path == nullptr ? "" : path;
  for (size_t start = 0; start <= dirs.size();) {
    const size_t colon = std::min(dirs.find(':', start), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(start, colon - start)) / "python3";
    if (Executable(candidate)) return candidate.string();
    start = colon + 1;
  }
  return "";
}

fs::path BinaryDir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self.parent_path();
}

// This checkout's clients/python when the binary is its build/bin/demogym
// (or the tree the build was configured from), else "" (the installed package).
std::string CheckoutPackageDir() {
  std::vector<fs::path> candidates = {BinaryDir() / ".." / ".." / "clients" / "python"};
#ifdef DEMOGYM_SOURCE_DIR
  candidates.push_back(fs::path(DEMOGYM_SOURCE_DIR) / "clients" / "python");
#endif
  for (const fs::path& c : candidates) {
    std::error_code ec;
    if (fs::exists(c / "demogym" / "report" / "benchmark.py", ec)) {
      return fs::weakly_canonical(c, ec).string();
    }
  }
  return "";
}

}  // namespace

std::string BenchmarkPageCommand(const std::string& dir) {
  std::string command;
  const std::string package = CheckoutPackageDir();
  if (!package.empty()) {
    const char* old = std::getenv("PYTHONPATH");
    command += "PYTHONPATH=" +
               Quoted(package + (old != nullptr && *old != '\0' ? ":" + std::string(old) : "")) +
               " ";
  }
  const fs::path server = BinaryDir() / "demogym-server";
  if (std::getenv("DEMOGYM_SERVER") == nullptr && Executable(server)) {
    command += "DEMOGYM_SERVER=" + Quoted(server.string()) + " ";
  }
  const std::string python = Python();
  return command + Quoted(python.empty() ? "python3" : python) + " -m demogym.report " +
         Quoted(dir);
}

bool WriteBenchmarkPage(const std::string& dir, std::ostream& out) {
  const std::string command = BenchmarkPageCommand(dir);
  const std::string python = Python();
  if (python.empty() || (python.find('/') != std::string::npos && !Executable(python))) {
    out << "page: not made (no python3 " << (python.empty() ? "found" : "at " + python)
        << "); make it with:\n  " << command << "\n";
    return false;
  }
  const int status = std::system((command + " >&2").c_str());
  if (status != 0) {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : status;
    out << "page: not made (the page maker exited with " << code
        << "; is the demogym Python package installed? see its message above); make it with:\n  "
        << command << "\n";
    return false;
  }
  out << "page: " << (fs::path(dir) / "index.html").string() << "\n";
  return true;
}

}  // namespace cli
}  // namespace demogym
