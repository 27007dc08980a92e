// Named environment options (`Make{options}`), their declared defaults, and a
// reader that validates types and rejects names the env does not know.
#ifndef DEMOGYM_CORE_OPTIONS_H_
#define DEMOGYM_CORE_OPTIONS_H_

#include <map>
#include <string>
#include <variant>
#include <vector>

namespace demogym {

// number | text | list of numbers | flag, as demogym.v1.OptionValue.
using OptionValue = std::variant<double, std::string, std::vector<double>, bool>;
using Options = std::map<std::string, OptionValue>;

// Declared option: name, default and a one-line description with the unit.
// `observation_convention` marks an option that changes what the observation
// means (a unit, a wrap, extra components), not the plant or the noise: a
// policy records such options' values and runs under them (docs/design.md
// §3.3, §7.4).
struct OptionSpec {
  std::string name;
  OptionValue default_value;
  std::string description;
  bool observation_convention = false;
};

// Human-readable rendering ("0.5", "\"pi\"", "[1, 2]", "true").
std::string FormatOptionValue(const OptionValue& value);

// Reads options for one env. Every getter falls back to the declared default;
// a wrong type or an undeclared name throws InvalidArgument naming the option,
// the expected type and the known names.
class OptionReader {
 public:
  OptionReader(std::string env_id, const std::vector<OptionSpec>& specs, const Options& options);

  double GetNumber(const std::string& name) const;
  // A number that must lie in [lo, hi]; the error says the allowed range.
  double GetNumberIn(const std::string& name, double lo, double hi) const;
  std::string GetText(const std::string& name) const;
  // One of `choices`; the error lists them.
  std::string GetChoice(const std::string& name, const std::vector<std::string>& choices) const;
  // A list of numbers; a single number is accepted as a list of one.
  std::vector<double> GetList(const std::string& name) const;
  bool GetFlag(const std::string& name) const;
  // True if the caller set the option explicitly.
  bool IsSet(const std::string& name) const;

 private:
  const OptionValue& Lookup(const std::string& name) const;

  std::string env_id_;
  const std::vector<OptionSpec>& specs_;
  const Options& options_;
};

}  // namespace demogym

#endif  // DEMOGYM_CORE_OPTIONS_H_
