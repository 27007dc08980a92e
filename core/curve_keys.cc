#include "core/curve_keys.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/status.h"

namespace demogym {
namespace {

constexpr char kKeygenHint[] = "write a key pair with `demogym keygen --out PREFIX`";

std::string Trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

void WriteFile(const std::string& path, const std::string& text, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL, mode);
  if (fd < 0) {
    throw InvalidArgument("cannot create '" + path + "': " + std::strerror(errno) +
                          (errno == EEXIST ? " (keygen never overwrites a key; pick another "
                                             "--out or remove the old files)"
                                           : ""));
  }
  const ssize_t written = ::write(fd, text.data(), text.size());
  const int close_result = ::close(fd);
  if (written != static_cast<ssize_t>(text.size()) || close_result != 0) {
    throw Internal("could not write '" + path + "'");
  }
}

}  // namespace

bool CurveAvailable() { return zmq_has("curve") != 0; }

CurveKeyPair NewCurveKeyPair() {
  if (!CurveAvailable()) {
    throw FailedPrecondition("this libzmq has no CURVE support (it needs libsodium)");
  }
  // a key file line that starts with '#' is a comment, so no key starts with it
  for (;;) {
    char public_key[41] = {};
    char secret_key[41] = {};
    if (zmq_curve_keypair(public_key, secret_key) != 0) {
      throw Internal(std::string("zmq_curve_keypair failed: ") + zmq_strerror(zmq_errno()));
    }
    if (public_key[0] != '#' && secret_key[0] != '#') return CurveKeyPair{public_key, secret_key};
  }
}

bool IsZ85Key(const std::string& text) {
  static const char kAlphabet[] =
      "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";
  if (text.size() != 40) return false;
  for (char c : text) {
    if (std::strchr(kAlphabet, c) == nullptr || c == '\0') return false;
  }
  return true;
}

std::string CurvePublicKey(const std::string& secret_key) {
  if (!IsZ85Key(secret_key)) throw InvalidArgument("not a 40-character Z85 CURVE secret key");
  char public_key[41] = {};
  if (zmq_curve_public(public_key, secret_key.c_str()) != 0) {
    throw InvalidArgument(std::string("cannot derive a CURVE public key: ") +
                          zmq_strerror(zmq_errno()));
  }
  return public_key;
}

std::vector<KeyFileLine> KeyFileLines(std::istream& in) {
  std::vector<KeyFileLine> lines;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = Trim(line);
    if (!line.empty() && line[0] != '#') lines.push_back({number, line});
  }
  return lines;
}

std::string ReadCurveKeyFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) {
    throw InvalidArgument("cannot read the " + what + " file '" + path +
                          "': " + std::strerror(errno) + "; " + kKeygenHint);
  }
  const std::vector<KeyFileLine> lines = KeyFileLines(in);
  if (lines.empty()) throw InvalidArgument("'" + path + "' holds no " + what + "; " + kKeygenHint);
  if (!IsZ85Key(lines.front().text)) {
    throw InvalidArgument("'" + path + "' does not hold a 40-character Z85 " + what + "; " +
                          kKeygenHint);
  }
  return lines.front().text;
}

void WriteCurveKeyPair(const std::string& prefix, const CurveKeyPair& keys) {
  const std::string secret_path = prefix + ".key";
  const std::string public_path = prefix + ".key.pub";
  struct stat info {};
  if (::stat(secret_path.c_str(), &info) == 0 || ::stat(public_path.c_str(), &info) == 0) {
    throw InvalidArgument("'" + secret_path + "' or '" + public_path +
                          "' already exists; keygen never overwrites a key, pick another --out");
  }
  WriteFile(secret_path,
            "# demogym CURVE secret key (Z85). Keep it private; its public key is in " +
                public_path + "\n" + keys.secret_key + "\n",
            0600);
  WriteFile(public_path, "# demogym CURVE public key (Z85)\n" + keys.public_key + "\n", 0644);
}

}  // namespace demogym
