#pragma once
// Small text helpers shared by the deployment parser and the checker.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pliant::deployment {

/// " (did you mean 'x'?)" for the closest candidate within a small edit distance, else "".
/// Only close matches are offered: a far-fetched suggestion is worse than none.
std::string did_you_mean(std::string_view wrong, const std::vector<std::string>& candidates);

/// "a, b, c"
std::string join(const std::vector<std::string>& items, std::string_view separator = ", ");

/// Splits on any of `separators`, dropping empty pieces.
std::vector<std::string> split_any(std::string_view text, std::string_view separators);

/// [A-Za-z_][A-Za-z0-9_]*
bool is_identifier(std::string_view text);

/// One or more identifier-like segments ([A-Za-z0-9_]+) separated by single '/', optionally
/// with one leading '/' (absolute). Matches what DDS and the ROS-style tools accept alike.
bool is_resource_name(std::string_view text);

/// Numbers in the C locale, the whole text must be the number (no spaces, no trailing
/// characters); reals must be finite. Independent of the process locale on purpose: a
/// deployment must mean the same on every machine.
std::optional<double> parse_real(std::string_view text);
std::optional<long long> parse_integer(std::string_view text);
/// true/false/1/0/yes/no
std::optional<bool> parse_bool(std::string_view text);

}  // namespace pliant::deployment
