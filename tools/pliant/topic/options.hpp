#pragma once
// Command-line parsing shared by `pliant topic ...` and `pliant ps`.

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/pliant/commands.hpp"

namespace pliant::topic {

/// A bad command line. The commands print it with their usage and exit with kExitUsage (64).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Exit codes of every topic/ps/control command (script contract): tools/pliant/commands.hpp.
using cli::kExitDataError;
using cli::kExitIncomplete;
using cli::kExitNotFound;
using cli::kExitOk;
using cli::kExitUsage;

struct OptionSpec {
  std::string name;  ///< "--count"
  bool takes_value;
};

/// Options may come before, between or after positionals, as "--name value" or "--name=value".
/// Unknown options, a missing value, a value given to a flag or a repeated option throw UsageError.
class ParsedArgs {
 public:
  static ParsedArgs parse(const std::vector<std::string>& args, const std::vector<OptionSpec>& spec);

  bool has(const std::string& name) const { return values_.count(name) != 0; }
  std::optional<std::string> get(const std::string& name) const;
  /// The option as an integer in [min, max], `fallback` if absent.
  long long get_int(const std::string& name, long long fallback, long long min, long long max) const;
  /// The option as a finite number in [min, max], `fallback` if absent.
  double get_double(const std::string& name, double fallback, double min, double max) const;
  const std::vector<std::string>& positionals() const { return positionals_; }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positionals_;
};

/// Options every command takes.
struct CommonOptions {
  int domain = 0;         ///< --domain N; default $PLIANT_DOMAIN, else 0
  double wait_s = 1.5;    ///< --wait S: how long discovery may take
  std::string qos_file;   ///< --qos-file F; empty: the shipped profiles
};

/// The specs of the common options, to append to a command's own.
std::vector<OptionSpec> common_option_specs();
/// Reads the common options (and $PLIANT_DOMAIN); throws UsageError on bad values.
CommonOptions common_options(const ParsedArgs& args);

/// Parses a whole number in [min, max]; throws UsageError naming `what`.
long long parse_int(const std::string& text, const std::string& what, long long min, long long max);

}  // namespace pliant::topic
