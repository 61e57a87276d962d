#include "hwsim/cable_bench/frame_faults.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace pliant::hwsim {

namespace {
constexpr const char* kNames = "black, blank, no_cable, two_cables, crossing_cable";
}

FrameFault parse_frame_fault(const std::string& name) {
  if (name == "black") return FrameFault::kBlack;
  if (name == "blank") return FrameFault::kBlank;
  if (name == "no_cable") return FrameFault::kNoCable;
  if (name == "two_cables") return FrameFault::kTwoCables;
  if (name == "crossing_cable") return FrameFault::kCrossingCable;
  throw std::invalid_argument(fmt::format("unknown frame fault '{}' (one of: {})", name, kNames));
}

const char* to_string(FrameFault f) {
  switch (f) {
    case FrameFault::kNone: return "none";
    case FrameFault::kBlack: return "black";
    case FrameFault::kBlank: return "blank";
    case FrameFault::kNoCable: return "no_cable";
    case FrameFault::kTwoCables: return "two_cables";
    case FrameFault::kCrossingCable: return "crossing_cable";
  }
  return "?";
}

FaultSchedule::FaultSchedule(const std::string& kinds, double start_s, double duration_s)
    : start_(start_s), duration_(duration_s) {
  if (!(start_s >= 0.0) || !std::isfinite(start_s))
    throw std::invalid_argument(fmt::format("fault start {} s must be finite and >= 0", start_s));
  if (!(duration_s > 0.0) || !std::isfinite(duration_s))
    throw std::invalid_argument(fmt::format("fault duration {} s must be finite and > 0", duration_s));
  std::string item;
  int index = 0;
  auto flush = [&](bool last) {
    if (item.empty()) {
      // "a,,b" or a trailing comma is a typo; an entirely empty list means no faults.
      if (!last || index > 0)
        throw std::invalid_argument(fmt::format("fault list '{}': empty entry at position {}", kinds, index + 1));
      return;
    }
    try {
      kinds_.push_back(parse_frame_fault(item));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(fmt::format("fault list '{}', entry {}: {}", kinds, index + 1, e.what()));
    }
    item.clear();
    ++index;
  };
  for (char c : kinds) {
    if (c == ' ' || c == '\t') continue;
    if (c == ',') {
      flush(false);
      continue;
    }
    item.push_back(c);
  }
  flush(true);
}

int FaultSchedule::window(double t) const {
  if (kinds_.empty() || !(t >= start_)) return -1;
  const double i = std::floor((t - start_) / duration_);
  return i < static_cast<double>(kinds_.size()) ? static_cast<int>(i) : -1;
}

std::vector<Eigen::Vector2d> intruding_cable(const std::vector<Eigen::Vector2d>& c, FrameFault kind) {
  if (c.size() < 2) throw std::invalid_argument("intruding_cable: the centreline needs >= 2 points");
  std::vector<Eigen::Vector2d> out(c.size());
  if (kind == FrameFault::kTwoCables) {
    double length = 0.0, mean_y = 0.0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (i) length += (c[i] - c[i - 1]).norm();
      mean_y += c[i].y() / static_cast<double>(c.size());
    }
    const Eigen::Vector2d shift(0.0, mean_y > 0.0 ? -0.3 * length : 0.3 * length);
    for (std::size_t i = 0; i < c.size(); ++i) out[i] = c[i] + shift;
    return out;
  }
  if (kind == FrameFault::kCrossingCable) {
    const Eigen::Vector2d mid = c[c.size() / 2];
    for (std::size_t i = 0; i < c.size(); ++i) {
      const Eigen::Vector2d d = c[i] - mid;
      out[i] = mid + Eigen::Vector2d(-d.y(), d.x());
    }
    return out;
  }
  throw std::invalid_argument(fmt::format("intruding_cable: fault '{}' has no second cable", to_string(kind)));
}

}  // namespace pliant::hwsim
