// Argument parsing and the server session of the CLI.
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "cli/cli.h"
#include "core/curve_keys.h"
#include "core/endpoint.h"

namespace demogym {
namespace cli {
namespace {

std::string Trim(const std::string& text) {
  const std::size_t begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string::npos) return "";
  const std::size_t end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

std::vector<std::string> SplitCommas(const std::string& text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    parts.push_back(Trim(text.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return parts;
}

// Parses a whole string as a double; false on junk or an empty string.
bool TryParseDouble(const std::string& text, double* value) {
  const std::string trimmed = Trim(text);
  if (trimmed.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double parsed = std::strtod(trimmed.c_str(), &end);
  if (end != trimmed.c_str() + trimmed.size() || errno == ERANGE) return false;
  *value = parsed;
  return true;
}

}  // namespace

std::vector<FlagSpec> CommonFlags() {
  return {
      {"endpoint", true, false},
      {"timeout", true, false},
      {"tries", true, false},
      {"curve-server-key", true, false},
      {"curve-secret-key", true, false},
      {"json", false, false},
      {"help", false, false},
  };
}

std::vector<FlagSpec> SessionFlags() {
  std::vector<FlagSpec> flags = CommonFlags();
  flags.push_back({"threads", true, false});
  return flags;
}

Args::Args(const std::vector<std::string>& argv, std::vector<FlagSpec> flags)
    : flags_(std::move(flags)) {
  // walk the words: "--name value", "--name=value", switches, positionals
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& word = argv[i];
    if (word == "-h") {
      values_["help"].push_back("");
      continue;
    }
    if (word.size() < 3 || word.compare(0, 2, "--") != 0) {
      if (!word.empty() && word[0] == '-' && word.size() > 1 &&
          !std::isdigit(static_cast<unsigned char>(word[1])) && word[1] != '.') {
        throw UsageError("unknown flag '" + word + "'");
      }
      positional_.push_back(word);
      continue;
    }
    std::string name = word.substr(2);
    std::optional<std::string> inline_value;
    const std::size_t equals = name.find('=');
    if (equals != std::string::npos) {
      inline_value = name.substr(equals + 1);
      name = name.substr(0, equals);
    }
    const FlagSpec* spec = nullptr;
    for (const FlagSpec& flag : flags_) {
      if (flag.name == name) spec = &flag;
    }
    if (spec == nullptr) throw UsageError("unknown flag '--" + name + "'");
    if (!spec->takes_value) {
      if (inline_value.has_value()) {
        throw UsageError("flag '--" + name + "' takes no value");
      }
      values_[name].push_back("");
      continue;
    }
    std::string value;
    if (inline_value.has_value()) {
      value = *inline_value;
    } else {
      if (i + 1 >= argv.size()) {
        throw UsageError("flag '--" + name + "' needs a value");
      }
      value = argv[++i];
    }
    std::vector<std::string>& slot = values_[name];
    if (!spec->repeatable && !slot.empty()) {
      throw UsageError("flag '--" + name + "' given more than once");
    }
    slot.push_back(value);
  }
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::optional<std::string> Args::Get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::vector<std::string> Args::GetAll(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return {};
  return it->second;
}

double Args::GetDouble(const std::string& name, double fallback) const {
  const std::optional<std::string> value = Get(name);
  if (!value.has_value()) return fallback;
  return ParseDouble(*value, "--" + name);
}

int64_t Args::GetInt(const std::string& name, int64_t fallback) const {
  const std::optional<std::string> value = Get(name);
  if (!value.has_value()) return fallback;
  const std::string trimmed = Trim(*value);
  char* end = nullptr;
  errno = 0;
  const long long parsed = std::strtoll(trimmed.c_str(), &end, 10);
  if (trimmed.empty() || end != trimmed.c_str() + trimmed.size() || errno == ERANGE) {
    throw UsageError("--" + name + ": '" + *value + "' is not an integer");
  }
  return parsed;
}

uint64_t Args::GetUint64(const std::string& name, uint64_t fallback) const {
  const std::optional<std::string> value = Get(name);
  if (!value.has_value()) return fallback;
  const std::string trimmed = Trim(*value);
  char* end = nullptr;
  errno = 0;
  const unsigned long long parsed = std::strtoull(trimmed.c_str(), &end, 10);
  if (trimmed.empty() || trimmed[0] == '-' || end != trimmed.c_str() + trimmed.size() ||
      errno == ERANGE) {
    throw UsageError("--" + name + ": '" + *value + "' is not a non-negative integer");
  }
  return parsed;
}

std::vector<double> Args::GetDoubleList(const std::string& name) const {
  const std::optional<std::string> value = Get(name);
  if (!value.has_value()) return {};
  return ParseDoubleList(*value, "--" + name);
}

double ParseDouble(const std::string& text, const std::string& what) {
  double value = 0.0;
  if (!TryParseDouble(text, &value)) {
    throw UsageError(what + ": '" + text + "' is not a number");
  }
  return value;
}

std::vector<double> ParseDoubleList(const std::string& text, const std::string& what) {
  std::vector<double> values;
  for (const std::string& part : SplitCommas(text)) {
    double value = 0.0;
    if (!TryParseDouble(part, &value)) {
      throw UsageError(what + ": '" + part + "' in '" + text +
                       "' is not a number (expected v1,v2,...)");
    }
    values.push_back(value);
  }
  return values;
}

OptionValue ParseOptionValue(const std::string& raw) {
  // true/false, a number, a comma list of numbers ([...] allowed), else text
  const std::string text = Trim(raw);
  if (text == "true") return true;
  if (text == "false") return false;
  double number = 0.0;
  if (TryParseDouble(text, &number)) return number;
  std::string list = text;
  if (list.size() >= 2 && list.front() == '[' && list.back() == ']') {
    list = list.substr(1, list.size() - 2);
    if (Trim(list).empty()) return std::vector<double>();
  }
  if (list.find(',') != std::string::npos || list != text) {
    std::vector<double> values;
    bool numeric = true;
    for (const std::string& part : SplitCommas(list)) {
      if (!TryParseDouble(part, &number)) {
        numeric = false;
        break;
      }
      values.push_back(number);
    }
    if (numeric) return values;
  }
  return text;
}

std::pair<std::string, OptionValue> ParseOptionAssignment(const std::string& text) {
  const std::size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw UsageError("--option: '" + text + "' is not of the form name=value");
  }
  return {Trim(text.substr(0, equals)), ParseOptionValue(text.substr(equals + 1))};
}

// ----------------------------------------------------------------- Session

Session::Session(const Args& args) {
  ClientConfig config;
  config.timeout_s = args.GetDouble("timeout", config.timeout_s);
  if (!(config.timeout_s > 0.0)) {
    throw UsageError("--timeout: must be > 0 seconds");
  }
  const int64_t tries = args.GetInt("tries", config.max_tries);
  if (tries < 1 || tries > 1000) throw UsageError("--tries: must be a whole number in [1, 1000]");
  config.max_tries = static_cast<int>(tries);
  const std::optional<std::string> server_key = args.Get("curve-server-key");
  const std::optional<std::string> secret_key = args.Get("curve-secret-key");
  if (server_key.has_value() != secret_key.has_value()) {
    throw UsageError(
        "--curve-server-key FILE (the server's .key.pub) and --curve-secret-key FILE (this "
        "client's .key) go together");
  }
  if (server_key.has_value()) {
    if (!args.Has("endpoint")) {
      throw UsageError(
          "--curve-server-key/--curve-secret-key need --endpoint (the embedded "
          "server is loopback-only and has no CURVE)");
    }
    config.curve_server_key = ReadCurveKeyFile(*server_key, "server public key");
    config.curve_secret_key = ReadCurveKeyFile(*secret_key, "client secret key");
  }
  const std::optional<std::string> endpoint = args.Get("endpoint");
  const int64_t threads = args.GetInt("threads", 0);
  if (args.Has("threads") && (threads < 1 || threads > 4096)) {
    throw UsageError("--threads: must be a whole number in [1, 4096]");
  }
  if (endpoint.has_value()) {
    // one endpoint, or several servers behind one client: A,B,C (docs/design.md §11.10)
    for (const std::string& one : SplitCommas(*endpoint)) {
      if (one.find("://") == std::string::npos) {
        // bad usage, in the words of the clients' check (core/endpoint.h)
        try {
          CheckEndpoint(one, EndpointUse::kConnect, "--endpoint");
        } catch (const Error& e) {
          throw UsageError(e.what());
        }
      }
      endpoint_ += (endpoint_.empty() ? "" : ",") + one;
    }
  } else {
    // an embedded server on a free loopback port, quiet
    ServerConfig server_config;
    server_config.bind = "tcp://127.0.0.1:*";
    server_config.log = false;
    // --threads: this server's workers (0: one per core); with --endpoint the
    // servers' own --threads count (scripts/slurm pass it either way)
    server_config.threads = static_cast<int>(threads);
    server_ = std::make_unique<Server>(server_config, BuiltinEnvs());
    server_->Start();
    endpoint_ = server_->endpoint();
  }
  client_config_ = config;
  client_ = std::make_unique<Client>(endpoint_, config);
}

Session::~Session() {
  client_.reset();
  if (server_ != nullptr) server_->Stop();
}

// ------------------------------------------------------------- options

Options EnvOptionsFromFlags(const Args& args) {
  Options options;
  for (const std::string& assignment : args.GetAll("option")) {
    std::pair<std::string, OptionValue> option = ParseOptionAssignment(assignment);
    options[option.first] = option.second;
  }
  const std::pair<const char*, const char*> shortcuts[] = {
      {"sensor-noise-deg", "sensor_noise_deg"},
      {"actuator-noise-power", "actuator_noise_power"},
      {"actuator-noise-hold", "actuator_noise_hold_s"}};
  for (const auto& [flag, name] : shortcuts) {
    if (!args.Has(flag)) continue;
    if (options.count(name) > 0) {
      throw UsageError("--" + std::string(flag) + " and --option " + name + "=... both given");
    }
    options[name] = args.GetDouble(flag, 0.0);
  }
  return options;
}

Options TeacherOptionsFromFlags(const Args& args) {
  Options options;
  for (const std::string& assignment : args.GetAll("teacher-option")) {
    std::pair<std::string, OptionValue> option = ParseOptionAssignment(assignment);
    options[option.first] = option.second;
  }
  return options;
}

}  // namespace cli
}  // namespace demogym
