// CurveZMQ keys and key files (docs/design.md §2 remote mode, §11.1), shared
// by the server, the C++ client and the CLI: `demogym keygen --out PREFIX`
// writes PREFIX.key (the secret key, mode 0600) and PREFIX.key.pub (the
// public key). Each holds one 40-character Z85 key on its first line that is
// not a '#' comment. (The server's allow-list of such keys:
// server/allow_list.h.) Library demogym_curve_keys, which links libzmq.
#ifndef DEMOGYM_CORE_CURVE_KEYS_H_
#define DEMOGYM_CORE_CURVE_KEYS_H_

#include <istream>
#include <string>
#include <vector>

namespace demogym {

struct CurveKeyPair {
  std::string public_key;  // Z85, 40 characters
  std::string secret_key;  // Z85, 40 characters
};

// True when libzmq was built with CURVE (libsodium).
bool CurveAvailable();
// A fresh key pair (zmq_curve_keypair). Throws FailedPrecondition without CURVE.
CurveKeyPair NewCurveKeyPair();
// The public key of a Z85 secret key (zmq_curve_public); InvalidArgument if
// `secret_key` is not one.
std::string CurvePublicKey(const std::string& secret_key);
// True for 40 characters of the Z85 alphabet.
bool IsZ85Key(const std::string& text);
// The key of a key file; InvalidArgument naming the file and `what`
// ("server public key", ...) when it cannot be read or holds no key.
std::string ReadCurveKeyFile(const std::string& path, const std::string& what);
// The entries of a key file read from `in`: each line trimmed of blanks,
// without the empty lines and the '#' comments (no keygen key starts with
// '#'), with its line number (from 1).
struct KeyFileLine {
  int number = 0;
  std::string text;
};
std::vector<KeyFileLine> KeyFileLines(std::istream& in);
// Writes PREFIX.key (mode 0600) and PREFIX.key.pub; refuses to overwrite.
void WriteCurveKeyPair(const std::string& prefix, const CurveKeyPair& keys);

}  // namespace demogym

#endif  // DEMOGYM_CORE_CURVE_KEYS_H_
