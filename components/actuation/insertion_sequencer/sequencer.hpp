#pragma once
// Insertion sequencer: the calibration protocol of seed 000 ch. VI (n straight insertions,
// no rotation, at a constant speed to a depth, each a fresh trial) as a pure state machine.
// No DDS; the insertion_sequencer component feeds it the unit readback and publishes its
// commands.
//
// Per trial k = first_trial, first_trial + 1, ...:
//   kInserting: command (speed, 0, k) until the readback depth reaches `depth` (after the
//               unit has acknowledged the new trial: its depth fell below depth / 2, so a
//               stale readback of the previous trial cannot end the new one), or the trial
//               times out (trial_timeout, e.g. the unit stopped at its travel limit).
//   kSettling:  command zero (same trial) for `settle` s, then the next trial.
//   kDone:      after `trials` trials: zero commands (same trial number) forever.
// Safety: a stale readback or an engaged stop gives zero commands and freezes the phase
// timers (settling/timeouts do not advance while holding). Speeds are saturated to
// [0, max_speed].

#include <cstdint>
#include <string>

namespace pliant::actuation {

struct SequencerOptions {
  int trials = 10;
  double speed = 0.001;        ///< m/s
  double depth = 0.150;        ///< m
  double settle = 2.0;         ///< s between trials
  double max_speed = 0.010;    ///< m/s, saturation of the insertion command
  double trial_timeout = 0.0;  ///< s; 0: 2 * depth / speed + 10 s
  std::uint32_t first_trial = 1;
  bool IsValid(std::string* why = nullptr) const;
};

struct SequencerInput {
  double t = 0.0;               ///< s, deployment clock
  bool unit_fresh = false;      ///< a recent unit readback exists
  double depth = 0.0;           ///< m, readback insertion depth
  bool stop = false;            ///< pliant/stop engaged
};

struct SequencerCommand {
  double insertion_speed = 0.0;  ///< m/s
  double rotation_speed = 0.0;   ///< rad/s (always 0: straight insertions)
  std::uint32_t trial = 0;
  bool holding = false;          ///< zero because of a stale input or a stop
  bool saturated = false;        ///< the speed was clamped to max_speed
};

class InsertionSequencer {
 public:
  enum class Phase { kInserting, kSettling, kDone };
  /// Throws std::invalid_argument for invalid options.
  explicit InsertionSequencer(SequencerOptions options);

  SequencerCommand update(const SequencerInput& in);

  Phase phase() const { return phase_; }
  std::uint32_t trial() const { return trial_; }
  int completed() const { return completed_; }
  int timeouts() const { return timeouts_; }
  /// Text of the latest phase change ("" if none since the last call); clears it.
  std::string take_event();

 private:
  SequencerOptions options_;
  Phase phase_ = Phase::kInserting;
  std::uint32_t trial_;
  int completed_ = 0;
  int timeouts_ = 0;
  bool reset_seen_ = false;
  double phase_elapsed_ = 0.0;
  double last_t_ = 0.0;
  bool started_ = false;
  std::string event_;
};

const char* to_string(InsertionSequencer::Phase phase);

}  // namespace pliant::actuation
