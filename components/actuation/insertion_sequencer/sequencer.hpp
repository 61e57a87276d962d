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
#include <vector>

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

// Registration tour (issue 14: the tracker-to-entry registration procedure): the unit visits
// the stations depths x angles (depth-major; the angles alternate direction from one depth
// to the next, so the shaft never unwinds a full turn), approaching each with a saturated
// proportional law on the encoder readback, then stands still for `dwell` s while the
// tracker records the fixture coil (needle_registration fits the transform). The carriage
// never retracts, so depths must not decrease. Same safety as the calibration protocol: a
// stale readback or an engaged stop gives zero commands and freezes the timers.
struct RegistrationTourOptions {
  std::vector<double> depths{0.0, 0.03, 0.06};   ///< m, non-decreasing
  std::vector<double> angles{0.0, 1.0471975511965976, 2.0943951023931953, 3.141592653589793,
                             4.1887902047863905, 5.235987755982989};  ///< rad
  double dwell = 1.5;              ///< s at rest per station
  double speed = 0.005;            ///< m/s, approach speed limit
  double rotation_speed = 2.0;     ///< rad/s, approach limit
  double gain = 4.0;               ///< 1/s, proportional approach
  double depth_tolerance = 2e-5;   ///< m: a station's depth is reached
  double angle_tolerance = 3e-3;   ///< rad (the shaft encoder's count is 1.5e-3)
  double move_timeout = 30.0;      ///< s to reach a station, else it is skipped (counted)
  /// s of zero commands before the first station: the tracker connects and delivers its
  /// first frames 1-2 s (sim) after the deployment starts, which would cost the first station.
  double start_delay = 3.0;
  std::uint32_t trial = 1;
  bool IsValid(std::string* why = nullptr) const;
};

class RegistrationTour {
 public:
  enum class Phase { kStarting, kMoving, kDwelling, kDone };
  /// Throws std::invalid_argument for invalid options.
  explicit RegistrationTour(RegistrationTourOptions options);
  /// `in.depth` is the readback depth; `angle` the readback shaft angle (rad, unwrapped).
  SequencerCommand update(const SequencerInput& in, double angle);
  Phase phase() const { return phase_; }
  int station() const { return index_; }  ///< 0-based index of the current station
  int stations() const { return static_cast<int>(targets_.size()); }
  int skipped() const { return skipped_; }
  std::string take_event();

 private:
  RegistrationTourOptions options_;
  std::vector<std::pair<double, double>> targets_;  // (depth, angle)
  Phase phase_ = Phase::kStarting;
  int index_ = 0;
  int skipped_ = 0;
  double phase_elapsed_ = 0.0;
  double last_t_ = 0.0;
  bool started_ = false;
  std::string event_;
};

}  // namespace pliant::actuation
