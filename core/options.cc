#include "core/options.h"

#include <cmath>
#include <sstream>

#include "core/status.h"

namespace demogym {
namespace {

const char* TypeName(const OptionValue& value) {
  switch (value.index()) {
    case 0:
      return "number";
    case 1:
      return "text";
    case 2:
      return "list of numbers";
    default:
      return "flag";
  }
}

std::string FormatNumber(double x) {
  std::ostringstream out;
  out.precision(12);
  out << x;
  return out.str();
}

}  // namespace

std::string FormatOptionValue(const OptionValue& value) {
  if (const double* x = std::get_if<double>(&value)) return FormatNumber(*x);
  if (const std::string* s = std::get_if<std::string>(&value)) return "\"" + *s + "\"";
  if (const bool* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  const std::vector<double>& list = std::get<std::vector<double>>(value);
  std::string out = "[";
  for (size_t i = 0; i < list.size(); ++i) {
    if (i > 0) out += ", ";
    out += FormatNumber(list[i]);
  }
  return out + "]";
}

OptionReader::OptionReader(std::string env_id, const std::vector<OptionSpec>& specs,
                           const Options& options)
    : env_id_(std::move(env_id)), specs_(specs), options_(options) {
  // every given name must be declared, with the declared type
  for (const auto& [name, value] : options_) {
    const OptionSpec* spec = nullptr;
    for (const OptionSpec& s : specs_) {
      if (s.name == name) spec = &s;
    }
    if (spec == nullptr) {
      std::string known;
      for (const OptionSpec& s : specs_) known += (known.empty() ? "" : ", ") + s.name;
      throw InvalidArgument("unknown option '" + name + "' for " + env_id_ +
                            "; known options: " + known);
    }
    const bool number_as_list = value.index() == 0 && spec->default_value.index() == 2;
    if (value.index() != spec->default_value.index() && !number_as_list) {
      throw InvalidArgument("option '" + name + "' of " + env_id_ + " takes a " +
                            TypeName(spec->default_value) + " (default " +
                            FormatOptionValue(spec->default_value) + "), got a " + TypeName(value));
    }
    if (const double* x = std::get_if<double>(&value); x != nullptr && !std::isfinite(*x)) {
      throw InvalidArgument("option '" + name + "' of " + env_id_ + " must be finite, got " +
                            FormatNumber(*x));
    }
  }
}

const OptionValue& OptionReader::Lookup(const std::string& name) const {
  auto it = options_.find(name);
  if (it != options_.end()) return it->second;
  for (const OptionSpec& s : specs_) {
    if (s.name == name) return s.default_value;
  }
  throw Internal("option '" + name + "' is read by " + env_id_ + " but not declared");
}

bool OptionReader::IsSet(const std::string& name) const { return options_.count(name) > 0; }

double OptionReader::GetNumber(const std::string& name) const {
  const OptionValue& value = Lookup(name);
  if (const double* x = std::get_if<double>(&value)) return *x;
  throw InvalidArgument("option '" + name + "' of " + env_id_ + " must be a number");
}

double OptionReader::GetNumberIn(const std::string& name, double lo, double hi) const {
  const double x = GetNumber(name);
  if (!(x >= lo && x <= hi)) {
    throw InvalidArgument("option '" + name + "' of " + env_id_ + " must lie in [" +
                          FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " + FormatNumber(x));
  }
  return x;
}

std::string OptionReader::GetText(const std::string& name) const {
  const OptionValue& value = Lookup(name);
  if (const std::string* s = std::get_if<std::string>(&value)) return *s;
  throw InvalidArgument("option '" + name + "' of " + env_id_ + " must be text");
}

std::string OptionReader::GetChoice(const std::string& name,
                                    const std::vector<std::string>& choices) const {
  const std::string text = GetText(name);
  std::string listed;
  for (const std::string& c : choices) {
    if (c == text) return text;
    listed += (listed.empty() ? "" : " | ") + c;
  }
  throw InvalidArgument("option '" + name + "' of " + env_id_ + " must be one of " + listed +
                        ", got \"" + text + "\"");
}

std::vector<double> OptionReader::GetList(const std::string& name) const {
  const OptionValue& value = Lookup(name);
  if (const double* x = std::get_if<double>(&value)) return {*x};
  if (const auto* list = std::get_if<std::vector<double>>(&value)) {
    for (double x : *list) {
      if (!std::isfinite(x)) {
        throw InvalidArgument("option '" + name + "' of " + env_id_ +
                              " must hold finite numbers only");
      }
    }
    return *list;
  }
  throw InvalidArgument("option '" + name + "' of " + env_id_ + " must be a list of numbers");
}

bool OptionReader::GetFlag(const std::string& name) const {
  const OptionValue& value = Lookup(name);
  if (const bool* b = std::get_if<bool>(&value)) return *b;
  throw InvalidArgument("option '" + name + "' of " + env_id_ + " must be true or false");
}

}  // namespace demogym
