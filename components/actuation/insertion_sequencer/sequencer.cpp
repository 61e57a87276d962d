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

}  // namespace pliant::actuation
