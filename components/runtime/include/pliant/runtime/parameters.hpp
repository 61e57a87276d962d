#pragma once
// Typed component parameters: declaration (name, type, default, range, unit, description),
// parsing from deployment text and validation. Shared by components (at configure) and by
// `pliant check` (before anything starts) so both accept exactly the same values.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace pliant::runtime {

enum class ParameterType { kBool, kInteger, kReal, kString, kPath, kRealVector };

/// "bool", "integer", "real", "string", "path", "real_vector" (the --describe spelling).
const char* to_string(ParameterType type);
std::optional<ParameterType> parameter_type_from_string(const std::string& text);

/// bool | integer | real | string (also path) | fixed-size real vector.
using ParameterValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>>;

/// Text form as written in a deployment: "true", "42", "0.5", "abc", "1 2 3".
std::string format_value(const ParameterValue& value);

struct ParameterSpec {
  std::string name;
  ParameterType type = ParameterType::kReal;
  ParameterValue default_value = 0.0;
  std::optional<double> min;            ///< inclusive; integer, real and every vector element
  std::optional<double> max;            ///< inclusive
  std::vector<std::string> choices;     ///< string only; empty: any string
  std::size_t size = 0;                 ///< real_vector only: exact number of elements
  bool must_exist = false;              ///< path only: checked when the value is applied
  std::string unit;                     ///< SI unit of the value (documentation)
  std::string description;
  /// May be set while the component runs (`pliant param set`); static parameters are read at
  /// configure and need a restart. --describe writes it as "dynamic": true|false.
  bool dynamic = false;

  /// Parses deployment text into a value of this type and validates it. On failure returns
  /// nullopt and sets *error to a message naming the parameter and the offending text.
  std::optional<ParameterValue> parse(const std::string& text, std::string* error) const;
  /// Checks type, range, choices, size and (paths) existence. Message names parameter and value.
  bool validate(const ParameterValue& value, std::string* error) const;
  /// The accepted values as a user reads them: "[0, 10]", "[0, inf]", "one of: a, b"; "" when
  /// any value of the type is accepted.
  std::string range_text() const;

  nlohmann::json to_json() const;
  /// Inverse of to_json; throws ParameterError on malformed JSON.
  static ParameterSpec from_json(const nlohmann::json& json);
};

}  // namespace pliant::runtime
