#include "actuation/insertion_sequencer/sequencer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace pliant::actuation {

bool SequencerOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (trials < 1) return fail("trials must be >= 1");
  if (!(std::isfinite(speed) && speed > 0.0)) return fail("speed must be > 0");
  if (!(std::isfinite(depth) && depth > 0.0)) return fail("depth must be > 0");
  if (!(std::isfinite(settle) && settle >= 0.0)) return fail("settle must be >= 0");
  if (!(std::isfinite(max_speed) && max_speed > 0.0)) return fail("max_speed must be > 0");
  if (!(std::isfinite(trial_timeout) && trial_timeout >= 0.0)) return fail("trial_timeout must be >= 0");
  return true;
}

InsertionSequencer::InsertionSequencer(SequencerOptions options) : options_(options), trial_(options.first_trial) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("insertion sequencer: " + why);
  if (options_.trial_timeout == 0.0) options_.trial_timeout = 2.0 * options_.depth / std::min(options_.speed, options_.max_speed) + 10.0;
}

SequencerCommand InsertionSequencer::update(const SequencerInput& in) {
  const double dt = started_ && in.t > last_t_ ? in.t - last_t_ : 0.0;
  started_ = true;
  last_t_ = std::max(last_t_, in.t);

  SequencerCommand cmd;
  cmd.trial = trial_;
  const bool hold = !in.unit_fresh || in.stop || !std::isfinite(in.depth);
  if (hold) {
    cmd.holding = true;
    return cmd;  // zero; phase timers frozen
  }
  phase_elapsed_ += dt;

  switch (phase_) {
    case Phase::kInserting: {
      if (in.depth < 0.5 * options_.depth) reset_seen_ = true;
      if (reset_seen_ && in.depth >= options_.depth) {
        ++completed_;
        event_ = fmt::format("trial {} reached {:.1f} mm", trial_, in.depth * 1e3);
        phase_ = Phase::kSettling;
        phase_elapsed_ = 0.0;
      } else if (phase_elapsed_ > options_.trial_timeout) {
        ++completed_;
        ++timeouts_;
        event_ = fmt::format("trial {} timed out after {:.1f} s at {:.1f} mm", trial_, phase_elapsed_, in.depth * 1e3);
        phase_ = Phase::kSettling;
        phase_elapsed_ = 0.0;
      }
      break;
    }
    case Phase::kSettling:
      if (phase_elapsed_ >= options_.settle) {
        if (completed_ >= options_.trials) {
          phase_ = Phase::kDone;
          event_ = fmt::format("all {} trials done ({} timed out)", completed_, timeouts_);
        } else {
          ++trial_;
          reset_seen_ = false;
          phase_ = Phase::kInserting;
          phase_elapsed_ = 0.0;
          event_ = fmt::format("trial {} starts", trial_);
        }
      }
      break;
    case Phase::kDone:
      break;
  }
  cmd.trial = trial_;
  if (phase_ == Phase::kInserting) {
    cmd.saturated = options_.speed > options_.max_speed;
    cmd.insertion_speed = std::min(options_.speed, options_.max_speed);
  }
  return cmd;
}

std::string InsertionSequencer::take_event() {
  std::string e;
  e.swap(event_);
  return e;
}

const char* to_string(InsertionSequencer::Phase phase) {
  switch (phase) {
    case InsertionSequencer::Phase::kInserting:
      return "inserting";
    case InsertionSequencer::Phase::kSettling:
      return "settling";
    case InsertionSequencer::Phase::kDone:
      return "done";
  }
  return "?";
}

bool RegistrationTourOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (depths.empty() || angles.empty()) return fail("registration tour: depths and angles need at least one value each");
  for (std::size_t i = 0; i < depths.size(); ++i) {
    if (!(std::isfinite(depths[i]) && depths[i] >= 0.0))
      return fail(fmt::format("registration tour: depths[{}] = {} must be finite and >= 0", i, depths[i]));
    if (i > 0 && depths[i] < depths[i - 1])
      return fail(fmt::format("registration tour: depths[{}] = {} m is below depths[{}] = {} m: the carriage does not "
                              "retract",
                              i, depths[i], i - 1, depths[i - 1]));
  }
  for (std::size_t i = 0; i < angles.size(); ++i)
    if (!std::isfinite(angles[i])) return fail(fmt::format("registration tour: angles[{}] is not finite", i));
  if (!(std::isfinite(dwell) && dwell > 0.0)) return fail("registration tour: dwell must be > 0");
  if (!(std::isfinite(speed) && speed > 0.0)) return fail("registration tour: speed must be > 0");
  if (!(std::isfinite(rotation_speed) && rotation_speed > 0.0)) return fail("registration tour: rotation_speed must be > 0");
  if (!(std::isfinite(gain) && gain > 0.0)) return fail("registration tour: gain must be > 0");
  if (!(depth_tolerance > 0.0 && angle_tolerance > 0.0)) return fail("registration tour: tolerances must be > 0");
  if (!(std::isfinite(move_timeout) && move_timeout > 0.0)) return fail("registration tour: move_timeout must be > 0");
  if (!(std::isfinite(start_delay) && start_delay >= 0.0)) return fail("registration tour: start_delay must be >= 0");
  return true;
}

RegistrationTour::RegistrationTour(RegistrationTourOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  for (std::size_t d = 0; d < options_.depths.size(); ++d)
    for (std::size_t k = 0; k < options_.angles.size(); ++k) {
      const std::size_t a = d % 2 == 0 ? k : options_.angles.size() - 1 - k;
      targets_.emplace_back(options_.depths[d], options_.angles[a]);
    }
}

SequencerCommand RegistrationTour::update(const SequencerInput& in, double angle) {
  const double dt = started_ && in.t > last_t_ ? in.t - last_t_ : 0.0;
  started_ = true;
  last_t_ = std::max(last_t_, in.t);
  SequencerCommand cmd;
  cmd.trial = options_.trial;
  if (!in.unit_fresh || in.stop || !std::isfinite(in.depth) || !std::isfinite(angle)) {
    cmd.holding = true;
    return cmd;
  }
  if (phase_ == Phase::kDone) return cmd;
  phase_elapsed_ += dt;
  if (phase_ == Phase::kStarting) {
    if (phase_elapsed_ < options_.start_delay) return cmd;
    phase_ = Phase::kMoving;
    phase_elapsed_ = 0.0;
  }
  const auto [depth_target, angle_target] = targets_[static_cast<std::size_t>(index_)];
  const double ed = depth_target - in.depth, ea = angle_target - angle;
  auto next_station = [&] {
    phase_elapsed_ = 0.0;
    if (++index_ >= stations()) {
      phase_ = Phase::kDone;
      event_ = fmt::format("registration tour done: {} stations ({} skipped)", stations(), skipped_);
    } else {
      phase_ = Phase::kMoving;
    }
  };
  if (phase_ == Phase::kMoving) {
    const bool depth_ok = ed <= options_.depth_tolerance;  // past it is as good: no retraction
    const bool angle_ok = std::abs(ea) <= options_.angle_tolerance;
    if (depth_ok && angle_ok) {
      phase_ = Phase::kDwelling;
      phase_elapsed_ = 0.0;
      event_ = fmt::format("station {}/{}: {:.3f} mm, {:.2f} deg", index_ + 1, stations(), in.depth * 1e3,
                           angle * 180.0 / M_PI);
    } else if (phase_elapsed_ > options_.move_timeout) {
      ++skipped_;
      event_ = fmt::format("station {}/{} not reached in {:.1f} s (at {:.3f} mm, {:.2f} deg): skipped", index_ + 1,
                           stations(), phase_elapsed_, in.depth * 1e3, angle * 180.0 / M_PI);
      next_station();
    } else {
      // Saturated proportional approach with a floor, so the last micrometres do not take
      // an exponential tail; the acceleration-limited unit stops within a count of either.
      if (!depth_ok)
        cmd.insertion_speed = std::clamp(options_.gain * ed, 0.04 * options_.speed, options_.speed);
      if (!angle_ok) {
        const double w = std::max(options_.gain * std::abs(ea), 0.02 * options_.rotation_speed);
        cmd.rotation_speed = std::copysign(std::min(w, options_.rotation_speed), ea);
      }
    }
  } else if (phase_ == Phase::kDwelling && phase_elapsed_ >= options_.dwell) {
    next_station();
  }
  return cmd;
}

std::string RegistrationTour::take_event() {
  std::string e;
  e.swap(event_);
  return e;
}

}  // namespace pliant::actuation
