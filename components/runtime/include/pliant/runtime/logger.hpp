#pragma once
// One logger per process: level, deployment time and instance name on every line, to stderr.
// When started by `pliant launch` (PLIANT_LOG_PREFIXED=1) the launcher already prefixes the
// instance name, so it is left out here.

#include <fmt/format.h>

#include <cstdint>
#include <string>

#include "pliant/runtime/clock.hpp"

namespace pliant::runtime {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

class Logger {
 public:
  Logger(std::string name, const Clock* clock);
  void set_level(LogLevel level) { level_ = level; }
  LogLevel level() const { return level_; }
  /// Parses "debug|info|warn|error"; false on anything else.
  bool set_level(const std::string& text);

  template <class... Args>
  void debug(fmt::format_string<Args...> f, Args&&... args) const {
    if (level_ <= LogLevel::kDebug) write(LogLevel::kDebug, fmt::format(f, std::forward<Args>(args)...));
  }
  template <class... Args>
  void info(fmt::format_string<Args...> f, Args&&... args) const {
    if (level_ <= LogLevel::kInfo) write(LogLevel::kInfo, fmt::format(f, std::forward<Args>(args)...));
  }
  template <class... Args>
  void warn(fmt::format_string<Args...> f, Args&&... args) const {
    if (level_ <= LogLevel::kWarn) write(LogLevel::kWarn, fmt::format(f, std::forward<Args>(args)...));
  }
  template <class... Args>
  void error(fmt::format_string<Args...> f, Args&&... args) const {
    write(LogLevel::kError, fmt::format(f, std::forward<Args>(args)...));
  }
  void write(LogLevel level, const std::string& message) const;

 private:
  std::string name_;
  const Clock* clock_;
  LogLevel level_ = LogLevel::kInfo;
  bool prefixed_by_launcher_ = false;
};

/// Rate limiting for a counted, recurring event (dropped samples, garbled frames): true for
/// the 1st, 10th, 100th, ... occurrence, so a log stays readable however often it happens.
inline bool worth_logging(std::uint64_t count) {
  if (count == 0) return false;
  while (count >= 10 && count % 10 == 0) count /= 10;
  return count == 1;
}

}  // namespace pliant::runtime
