// insertion_sequencer: runs the calibration protocol (mode calibration: n straight
// insertions, each a fresh trial) or the registration tour (mode registration: the stations
// the needle_registration fit needs) on the needle insertion unit. Wiring contract:
// docs/needle_insertion.md.
#include <cmath>
#include <memory>

#include "actuation/insertion_sequencer/sequencer.hpp"
#include "pliant/idl/actuation_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::actuation {

class InsertionSequencerComponent : public runtime::Component {
 public:
  InsertionSequencerComponent() {
    unit_state_ = &declare_input<InsertionUnitState>("unit_state", "needle/unit_state", "insertion unit readback");
    command_ = &declare_output<InsertionCommand>("command", "needle/command", "insertion unit command");
    trials_ = declare_parameter("trials", 10, "straight insertions to run").range(1, 10000);
    speed_ = declare_parameter("speed", 0.001, "insertion speed").range(1e-5, 0.1).unit("m/s");
    depth_ = declare_parameter("depth", 0.150, "insertion depth of each trial").range(0.001, 1.0).unit("m");
    settle_ = declare_parameter("settle", 2.0, "pause between trials").range(0.0, 3600.0).unit("s");
    max_speed_ = declare_parameter("max_speed", 0.010, "saturation of the insertion command").range(1e-5, 0.1).unit("m/s");
    trial_timeout_ = declare_parameter("trial_timeout", 0.0, "give up a trial after this long; 0: 2 depth/speed + 10 s")
                         .range(0.0, 1e5)
                         .unit("s");
    first_trial_ = declare_parameter("first_trial", 1, "trial number of the first insertion").range(1, 1e9);
    input_timeout_ = declare_parameter("input_timeout", 1.0, "unit_state older than this is stale: zero commands")
                         .range(0.001, 60.0)
                         .unit("s");
    mode_ = declare_parameter("mode", "calibration",
                              "calibration: straight insertions; registration: the registration tour")
                .choices({"calibration", "registration"});
    const RegistrationTourOptions r;
    depths_ = declare_parameter("depths", r.depths, "registration: carriage depths of the stations, non-decreasing")
                  .unit("m");
    angles_ = declare_parameter("angles", std::vector<double>{0.0, 60.0, 120.0, 180.0, 240.0, 300.0},
                                "registration: shaft angles visited at each depth")
                  .unit("deg");
    dwell_ = declare_parameter("dwell", r.dwell, "registration: rest at each station").range(0.01, 3600.0).unit("s");
    rotation_speed_ = declare_parameter("rotation_speed", r.rotation_speed, "registration: approach rotation speed limit")
                          .range(0.01, 100.0)
                          .unit("rad/s");
    rate_ = declare_parameter("rate", 50.0, "command rate").range(1.0, 1000.0).unit("Hz");
    add_periodic("command", rate_, [this] { tick(); });
  }

 private:
  void on_configure() override {
    SequencerOptions o;
    o.trials = static_cast<int>(*trials_);
    o.speed = *speed_;
    o.depth = *depth_;
    o.settle = *settle_;
    o.max_speed = *max_speed_;
    o.trial_timeout = *trial_timeout_;
    o.first_trial = static_cast<std::uint32_t>(*first_trial_);
    std::string why;
    if (*mode_ == "registration") {
      RegistrationTourOptions r;
      r.depths = *depths_;
      r.angles.clear();
      for (double a : *angles_) r.angles.push_back(a * M_PI / 180.0);
      r.dwell = *dwell_;
      r.speed = std::min(*speed_, *max_speed_);
      r.rotation_speed = *rotation_speed_;
      r.trial = o.first_trial;
      PLIANT_THROW_UNLESS(r.IsValid(&why), runtime::ConfigureError, "{}", why);
      tour_ = std::make_unique<RegistrationTour>(r);
      seq_.reset();
      log().info("registration tour: {} stations ({} depths x {} angles), {} s each", tour_->stations(),
                 r.depths.size(), r.angles.size(), r.dwell);
      return;
    }
    tour_.reset();
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    if (o.speed > o.max_speed) log().warn("speed {} m/s exceeds max_speed {} m/s: saturated", o.speed, o.max_speed);
    seq_ = std::make_unique<InsertionSequencer>(o);
  }
  void on_activate() override {
    if (seq_) log().info("trial {} starts", seq_->trial());
  }

  void tick() {
    SequencerInput in;
    in.t = now_s();
    in.unit_fresh = !unit_state_->stale(*input_timeout_);
    in.depth = in.unit_fresh ? unit_state_->latest().insertion_depth() : 0.0;
    in.stop = stop_engaged();
    const double angle = in.unit_fresh ? unit_state_->latest().rotation_angle() : 0.0;
    const SequencerCommand c = tour_ ? tour_->update(in, angle) : seq_->update(in);
    if (c.holding != holding_) {
      holding_ = c.holding;
      if (holding_) {
        log().warn("holding: {}", in.stop ? "stop engaged" : "unit_state stale or invalid");
      } else {
        log().info("resuming");
      }
    }
    const std::string event = tour_ ? tour_->take_event() : seq_->take_event();
    if (!event.empty()) log().info("{}", event);
    InsertionCommand cmd;
    cmd.header(make_header("needle_unit"));
    cmd.insertion_speed(c.insertion_speed);
    cmd.rotation_speed(c.rotation_speed);
    cmd.trial(c.trial);
    command_->write(cmd);
  }

  runtime::InputPort<InsertionUnitState>* unit_state_;
  runtime::OutputPort<InsertionCommand>* command_;
  runtime::Param<std::int64_t> trials_, first_trial_;
  runtime::Param<double> speed_, depth_, settle_, max_speed_, trial_timeout_, input_timeout_, rate_, dwell_,
      rotation_speed_;
  runtime::Param<std::string> mode_;
  runtime::Param<std::vector<double>> depths_, angles_;
  std::unique_ptr<InsertionSequencer> seq_;
  std::unique_ptr<RegistrationTour> tour_;
  bool holding_ = false;
};

}  // namespace pliant::actuation

PLIANT_REGISTER_COMPONENT(pliant::actuation::InsertionSequencerComponent, "insertion_sequencer",
                          "Runs n straight needle insertions (calibration protocol) or the registration tour")
