// CurveZMQ key files (docs/design.md §2 remote mode): `demogym keygen --out PREFIX`
// writes PREFIX.key (the secret key, mode 0600) and PREFIX.key.pub (the
// public key). Each holds one 40-character Z85 key on its first line that is
// not a '#' comment. An allow-list file (demogym-server --allow-keys) holds
// one Z85 public key per line; '#' starts a comment, blank lines are skipped,
// so `cat alice.key.pub bob.key.pub > allowed_keys` makes one.
#ifndef DEMOGYM_PROTO_CURVE_KEYS_H_
#define DEMOGYM_PROTO_CURVE_KEYS_H_

#include <set>
#include <string>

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
// The keys of an allow-list file (at least one); InvalidArgument naming the
// file and the line of a malformed entry.
std::set<std::string> ReadAllowList(const std::string& path);
// Writes PREFIX.key (mode 0600) and PREFIX.key.pub; refuses to overwrite.
void WriteCurveKeyPair(const std::string& prefix, const CurveKeyPair& keys);

}  // namespace demogym

#endif  // DEMOGYM_PROTO_CURVE_KEYS_H_
