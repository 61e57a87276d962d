#include "pliant/runtime/logger.hpp"

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <mutex>

namespace pliant::runtime {

Logger::Logger(std::string name, const Clock* clock) : name_(std::move(name)), clock_(clock) {
  const char* prefixed = std::getenv("PLIANT_LOG_PREFIXED");
  prefixed_by_launcher_ = prefixed && std::string(prefixed) == "1";
  if (const char* level = std::getenv("PLIANT_LOG_LEVEL")) set_level(std::string(level));
}

bool Logger::set_level(const std::string& text) {
  if (text == "debug") level_ = LogLevel::kDebug;
  else if (text == "info") level_ = LogLevel::kInfo;
  else if (text == "warn") level_ = LogLevel::kWarn;
  else if (text == "error") level_ = LogLevel::kError;
  else return false;
  return true;
}

void Logger::write(LogLevel level, const std::string& message) const {
  static const char* names[] = {"DEBUG", "INFO ", "WARN ", "ERROR"};
  std::string stamp;
  if (!clock_ || clock_->kind() == ClockKind::kSim) {
    stamp = fmt::format("t={:.3f}s", clock_ ? clock_->now_s() : 0.0);
  } else {
    const std::int64_t ns = clock_->now_ns();
    const std::time_t secs = static_cast<std::time_t>(ns / 1000000000);
    std::tm tm{};
    gmtime_r(&secs, &tm);
    stamp = fmt::format("{:02}:{:02}:{:02}.{:03}", tm.tm_hour, tm.tm_min, tm.tm_sec, (ns / 1000000) % 1000);
  }
  std::string line = prefixed_by_launcher_
                         ? fmt::format("{} {} {}\n", stamp, names[static_cast<int>(level)], message)
                         : fmt::format("[{}] {} {} {}\n", name_, stamp, names[static_cast<int>(level)], message);
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

}  // namespace pliant::runtime
