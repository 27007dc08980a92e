// `demogym keygen --out PREFIX`: a CurveZMQ key pair for remote mode.
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "core/curve_keys.h"

namespace demogym {
namespace cli {

extern const char kKeygenUsage[] =
    "usage: demogym keygen --out PREFIX [--json]\n"
    "\n"
    "Writes a CurveZMQ key pair (zmq_curve_keypair): PREFIX.key, the secret key\n"
    "(mode 0600, keep it private), and PREFIX.key.pub, the public key. Never\n"
    "overwrites a file.\n"
    "  server:  demogym-server --bind tcp://0.0.0.0:5555 --curve-secret-key server.key\n"
    "             --allow-keys allowed_keys   (cat the clients' .key.pub files into it)\n"
    "  client:  demogym envs --endpoint tcp://HOST:5555 --curve-server-key server.key.pub\n"
    "             --curve-secret-key client.key\n"
    "  --out    path prefix of the two files (required); its folders are created\n"
    "  --json   {\"secret_key_file\", \"public_key_file\", \"public_key\"} on stdout\n"
    "           (default: text)\n";

int RunKeygen(const std::vector<std::string>& argv) {
  std::vector<FlagSpec> flags = {{"out", true, false}, {"json", false, false}};
  const Args args(argv, flags);
  if (!args.positional().empty()) {
    throw UsageError("unexpected argument '" + args.positional()[0] + "'");
  }
  const std::optional<std::string> prefix = args.Get("out");
  if (!prefix.has_value() || prefix->empty()) throw UsageError("--out PREFIX is required");
  CheckOutput(args, "--out", *prefix + ".key", OutputKind::kFile);
  const CurveKeyPair keys = NewCurveKeyPair();
  WriteCurveKeyPair(*prefix, keys);
  if (args.Has("json")) {
    const nlohmann::json out = {{"secret_key_file", *prefix + ".key"},
                                {"public_key_file", *prefix + ".key.pub"},
                                {"public_key", keys.public_key}};
    std::cout << out.dump() << std::endl;
  } else {
    std::cout << "wrote " << *prefix << ".key (secret, keep private) and " << *prefix
              << ".key.pub (public key " << keys.public_key << ")" << std::endl;
  }
  return 0;
}

}  // namespace cli
}  // namespace demogym
