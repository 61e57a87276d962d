// needle_bench: bevel-tip needle in a tissue block + insertion unit (physics truth at a fixed
// step in deployment time) + an NDI Aurora emulator on a pty that tracks a coil behind the
// tip. Wiring contract: docs/needle_insertion.md. Model: hwsim/needle_bench/README.md.
#include <cmath>
#include <memory>
#include <mutex>

#include "hwsim/needle_bench/aurora_emulator.hpp"
#include "hwsim/needle_bench/needle_tissue.hpp"
#include "pliant/idl/pliant_idl_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

namespace {
constexpr double kDeg = M_PI / 180.0;
using runtime::worth_logging;
}  // namespace

class NeedleBench : public runtime::Component {
 public:
  NeedleBench() {
    declare_role(pliant::runtime::Role::kBench);
    command_ = &declare_input<actuation::InsertionCommand>(
        "command", "needle/command", "insertion unit command (u1 >= 0 m/s, u2 rad/s, trial)");
    unit_state_ = &declare_output<actuation::InsertionUnitState>("unit_state", "needle/unit_state",
                                                                 "encoder readback of the insertion unit");
    truth_state_ = &declare_output<estimation::NeedleState>(
        "truth_state", "truth/needle/state", "TRUTH: tip state q in the task frame, true curvature at the tip");
    truth_curvature_ = &declare_output<estimation::NeedleCurvature>(
        "truth_curvature", "truth/needle/curvature", "TRUTH: mean/SD of the true radii of the trials inserted so far");

    physics_rate_ = declare_parameter("physics_rate", 200.0, "fixed physics step rate (deployment clock)")
                        .range(10.0, 5000.0)
                        .unit("Hz");
    unit_state_rate_ = declare_parameter("unit_state_rate", 100.0, "encoder readback rate").range(1.0, 1000.0).unit("Hz");
    truth_rate_ = declare_parameter("truth_rate", 50.0, "truth_state rate (decimated physics)").range(1.0, 5000.0).unit("Hz");

    radius_mean_ = declare_parameter("radius_mean", 0.121, "nominal needle radius of curvature (mean of the per-trial draw)")
                       .range(0.01, 100.0)
                       .unit("m");
    radius_sd_ = declare_parameter("radius_sd", 0.0035, "trial-to-trial SD of the radius").range(0.0, 1.0).unit("m");
    curvature_profile_ = declare_parameter(
                             "curvature_profile", std::vector<double>{},
                             "depth-varying medium: pairs 'depth_m radius_m' (depth along the entry axis, strictly "
                             "increasing; pair i applies from depth_i on), scaled per trial by draw/radius_mean; empty = "
                             "uniform radius_mean")
                             .unit("m");
    seed_ = declare_parameter("seed", 1, "randomness: curvature draws (seed) and tracker noise (seed + 1)").min(0);
    coil_offset_ = declare_parameter("coil_offset", 0.005, "coil centre behind the tip, along the shaft")
                       .range(0.0, 0.05)
                       .unit("m");
    command_timeout_ = declare_parameter("command_timeout", 0.5, "no command for this long: the unit decelerates to zero")
                           .range(0.001, 60.0)
                           .unit("s");
    max_insertion_speed_ = declare_parameter("max_insertion_speed", 0.010, "insertion speed limit")
                               .range(1e-5, 0.1)
                               .unit("m/s");
    max_rotation_speed_ = declare_parameter("max_rotation_speed", 2.0 * M_PI, "shaft rotation speed limit")
                              .range(0.01, 100.0)
                              .unit("rad/s");
    max_insertion_accel_ = declare_parameter("max_insertion_accel", 0.05, "insertion acceleration limit")
                               .range(1e-4, 10.0)
                               .unit("m/s^2");
    max_rotation_accel_ = declare_parameter("max_rotation_accel", 30.0, "rotation acceleration limit")
                              .range(0.01, 1000.0)
                              .unit("rad/s^2");
    travel_ = declare_parameter("travel", 0.2, "carriage travel from the entry point").range(0.001, 1.0).unit("m");
    medium_size_ = declare_parameter("medium_size", std::vector<double>{0.1, 0.1, 0.2},
                                     "tissue block x y z (entry at the centre of the z = 0 face; the paper's "
                                     "medium is 10 x 10 x 20 cm, a calibration phantom needs ~20 cm sideways)")
                       .range(0.01, 1.0)
                       .unit("m");
    depth_resolution_ = declare_parameter("depth_resolution", 1e-6, "insertion encoder resolution")
                            .range(1e-9, 1e-3)
                            .unit("m");
    angle_resolution_ = declare_parameter("angle_resolution", 2.0 * M_PI / 4096.0, "shaft encoder resolution")
                            .range(1e-6, 0.1)
                            .unit("rad");
    entry_angles_ = declare_parameter("entry_angles", std::vector<double>{0.0, 0.0, 0.0},
                                      "tip orientation at the entry, alpha beta gamma (paper: about 3 5 5)")
                        .range(-80.0, 80.0)
                        .unit("deg");
    entry_in_tracker_ = declare_parameter("entry_in_tracker", std::vector<double>{0.0, 0.0, -150.0, 180.0, 0.0, 0.0},
                                          "task (entry) frame in the tracker frame: x y z (mm) roll pitch yaw (deg), "
                                          "T = Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll)");
    fixture_mount_ = declare_parameter(
        "fixture_mount", std::vector<double>{},
        "registration fixture coil (Aurora port 2, handle 0B) on the unit's rotation stage: its pose in the task frame "
        "at depth 0, angle 0, x y z (mm) roll pitch yaw (deg); it rides the carriage and turns with the base; empty: "
        "no fixture coil");
    tracker_device_ = declare_parameter("tracker_device", "/tmp/pliant-aurora-0",
                                        "symlink to the emulated Aurora's pty; empty: no tracker");
    noise_profile_ = declare_parameter("noise_profile", "spec",
                                       "tracker noise: spec = 1 mm / 0.5 deg, paper = 3 mm / 1.5 deg, none")
                         .choices({"spec", "paper", "none"});
    tracker_rate_ = declare_parameter("tracker_rate", 40.0, "Aurora frame rate (deployment clock)").range(1.0, 100.0).unit("Hz");
    // Bench effects the chain does not model (README "Bench effects"); 0 switches one off.
    const TissueEffects fx;
    torsion_deadband_ = declare_parameter("torsion_deadband", fx.torsion_deadband,
                                          "torsional wind-up: tip-roll dead band around the base angle at zero depth")
                            .range(0.0, M_PI)
                            .unit("rad");
    torsion_windup_ = declare_parameter("torsion_windup_per_m", fx.torsion_windup_per_m,
                                        "torsional wind-up: growth of the dead band per m inserted")
                          .range(0.0, 100.0)
                          .unit("rad/m");
    curvature_depth_gradient_ = declare_parameter("curvature_depth_gradient", fx.curvature_depth_gradient,
                                                  "relative change of the curvature per m inserted")
                                    .range(-3.0, 3.0)
                                    .unit("1/m");
    curvature_speed_exponent_ = declare_parameter("curvature_speed_exponent", fx.curvature_speed_exponent,
                                                  "curvature ~ (speed / curvature_reference_speed)^-exponent")
                                    .range(-1.0, 1.0);
    curvature_reference_speed_ = declare_parameter("curvature_reference_speed", fx.curvature_reference_speed,
                                                   "insertion speed where the speed factor is 1")
                                     .range(1e-6, 0.1)
                                     .unit("m/s");
    curvature_engage_length_ = declare_parameter("curvature_engage_length", fx.curvature_engage_length,
                                                 "entry transient: curvature * (1 - exp(-l / this))")
                                   .range(0.0, 0.05)
                                   .unit("m");
    drift_slope_sd_ = declare_parameter("drift_slope_sd", fx.drift_slope_sd,
                                        "lateral tissue drift: stationary SD of the sideways slope per axis")
                          .range(0.0, 0.1)
                          .unit("rad");
    drift_correlation_length_ = declare_parameter("drift_correlation_length", fx.drift_correlation_length,
                                                  "lateral tissue drift: correlation length of the slope")
                                    .range(1e-4, 10.0)
                                    .unit("m");
    slip_ = declare_parameter("slip", fx.slip, "tip advance = (1 - slip) * carriage advance").range(0.0, 0.49);
    const AuroraEmulatorOptions tx = bench_tracker_options("spec");
    tracker_latency_ = declare_parameter("tracker_latency", tx.latency_s,
                                         "Aurora: a frame reports the coil pose this long before the frame time")
                           .range(0.0, 1.0)
                           .unit("s");
    tracker_noise_correlation_ = declare_parameter("tracker_noise_correlation", tx.noise_correlation_s,
                                                   "Aurora: AR(1) time constant of the position and axis noise")
                                     .range(0.0, 60.0)
                                     .unit("s");
    tracker_distortion_ = declare_parameter("tracker_distortion", tx.distortion_mm,
                                            "Aurora: bound of the smooth field-distortion bias across the volume")
                              .range(0.0, 50.0)
                              .unit("mm");
    tracker_distortion_seed_ = declare_parameter("tracker_distortion_seed", 1,
                                                 "Aurora: the room's distortion field (independent of seed)")
                                   .min(0);
    tracker_pace_bytes_ = declare_parameter("tracker_pace_bytes", tx.pace_bytes,
                                            "Aurora: replies leave at the line's byte rate (10 bits per byte)");

    add_on_sample("command", *command_, [this](const actuation::InsertionCommand& c) { on_command(c); });
    add_periodic("physics", physics_rate_, [this] { physics(); });
    add_periodic("unit_state", unit_state_rate_, [this] { publish_unit_state(); });
    add_periodic("truth_state", truth_rate_, [this] { publish_truth_state(); });
    add_periodic("truth_curvature", 1.0, [this] { publish_truth_curvature(); });
  }

 private:
  void on_configure() override {
    NeedleTissueOptions o;
    o.radius_mean = *radius_mean_;
    o.radius_sd = *radius_sd_;
    o.curvature_profile = *curvature_profile_;
    o.entry_angles = Eigen::Vector3d((*entry_angles_)[0], (*entry_angles_)[1], (*entry_angles_)[2]) * kDeg;
    o.coil_offset = *coil_offset_;
    o.command_timeout = *command_timeout_;
    o.seed = static_cast<std::uint64_t>(*seed_);
    o.unit.max_insertion_speed = *max_insertion_speed_;
    o.unit.max_rotation_speed = *max_rotation_speed_;
    o.unit.max_insertion_accel = *max_insertion_accel_;
    o.unit.max_rotation_accel = *max_rotation_accel_;
    o.unit.travel = *travel_;
    o.medium_min = Eigen::Vector3d(-0.5 * (*medium_size_)[0], -0.5 * (*medium_size_)[1], 0.0);
    o.medium_max = Eigen::Vector3d(0.5 * (*medium_size_)[0], 0.5 * (*medium_size_)[1], (*medium_size_)[2]);
    o.unit.depth_resolution = *depth_resolution_;
    o.unit.angle_resolution = *angle_resolution_;
    o.effects.torsion_deadband = *torsion_deadband_;
    o.effects.torsion_windup_per_m = *torsion_windup_;
    o.effects.curvature_depth_gradient = *curvature_depth_gradient_;
    o.effects.curvature_speed_exponent = *curvature_speed_exponent_;
    o.effects.curvature_reference_speed = *curvature_reference_speed_;
    o.effects.curvature_engage_length = *curvature_engage_length_;
    o.effects.drift_slope_sd = *drift_slope_sd_;
    o.effects.drift_correlation_length = *drift_correlation_length_;
    o.effects.slip = *slip_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    sim_ = std::make_unique<NeedleTissueSim>(o);
    try {
      entry_in_tracker_T_ = pose_from_xyz_rpy(*entry_in_tracker_);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(fmt::format("entry_in_tracker: {}", e.what()));
    }
    has_fixture_ = !fixture_mount_->empty();
    if (has_fixture_) {
      try {
        fixture_mount_T_ = pose_from_xyz_rpy(*fixture_mount_);
      } catch (const std::invalid_argument& e) {
        throw runtime::ConfigureError(fmt::format("fixture_mount: {}", e.what()));
      }
    }
    dt_ = 1.0 / *physics_rate_;
    log().info("needle drawn for trial {}: radius {:.2f} mm", sim_->trial(), sim_->trial_radius() * 1e3);
    update_coil_truth();

    if (!tracker_device_->empty()) {
      AuroraEmulatorOptions ao = bench_tracker_options(*noise_profile_);
      ao.symlink_path = *tracker_device_;
      ao.frame_rate_hz = *tracker_rate_;
      ao.seed = static_cast<std::uint64_t>(*seed_) + 1;
      ao.noise_correlation_s = *tracker_noise_correlation_;
      ao.distortion_mm = *tracker_distortion_;
      ao.distortion_seed = static_cast<std::uint64_t>(*tracker_distortion_seed_);
      ao.latency_s = *tracker_latency_;
      ao.pace_bytes = *tracker_pace_bytes_;
      ao.num_tools = has_fixture_ ? 2 : 1;
      PLIANT_THROW_UNLESS(ao.IsValid(&why), runtime::ConfigureError, "tracker options: {}", why);
      try {
        aurora_ = std::make_unique<AuroraEmulator>(
            ao, [this](int tool, double t) { return coil_truth(tool, t); }, [this] { return now_s(); },
            [this] { return clock().runs_while_waiting(); });
      } catch (const std::exception& e) {
        throw runtime::ConfigureError(fmt::format("cannot start the Aurora emulator at '{}': {}", *tracker_device_, e.what()));
      }
      log().info("Aurora emulator on {} ({}), noise profile {} (AR(1) {} s), distortion <= {} mm, latency {} ms, "
                 "paced bytes {}",
                 aurora_->device_path(), aurora_->slave_path(), *noise_profile_, ao.noise_correlation_s,
                 ao.distortion_mm, ao.latency_s * 1e3, ao.pace_bytes);
    } else {
      log().info("no tracker_device: the Aurora emulator is off");
    }
  }

  void on_activate() override {
    sim_->set_time(now_s());
    sim_->set_stop(stop_engaged());
  }

  void on_finalize() override {
    aurora_.reset();
    const auto& c = sim_ ? sim_->counters() : NeedleTissueCounters{};
    log().info("finalized: {} trials, {} non-finite and {} negative commands, {} clamped, {} watchdog stops, {} medium exits",
               c.trials, c.non_finite_commands, c.negative_insertion_commands, c.clamped_commands, c.watchdog_stops,
               c.medium_exits);
  }

  void on_stop(bool engaged, const std::string& reason) override {
    if (sim_) sim_->set_stop(engaged);
    log().warn("stop {}: the insertion unit {}", engaged ? "engaged" : "released",
               engaged ? "decelerates to zero" : "follows commands again");
  }

  void on_command(const actuation::InsertionCommand& c) {
    if (!sim_) return;
    const std::uint32_t before = sim_->trial();
    const std::uint64_t draws_before = sim_->counters().trials;
    sim_->command(c.insertion_speed(), c.rotation_speed(), c.trial());
    if (sim_->trial() != before) {
      if (sim_->counters().trials != draws_before) {
        log().info("trial {}: needle reset to the entry, new radius {:.2f} mm", sim_->trial(), sim_->trial_radius() * 1e3);
        publish_truth_curvature();
      } else {
        log().info("trial {}: starts with the current needle (radius {:.2f} mm)", sim_->trial(),
                   sim_->trial_radius() * 1e3);
      }
      logged_exit_ = logged_travel_ = false;
    }
    report_counters();
  }

  void physics() {
    const double now = now_s();
    // The tissue model keeps its own time; the integrator steps it from there.
    runtime::FixedStepIntegrator integrator(dt_, 1000);
    integrator.reset(sim_->time());
    const auto r = integrator.advance(now, [&](double, double dt) { sim_->step(dt); });
    const int steps = r.steps;
    if (r.skipped_s > 0) {
      ++skipped_;
      if (worth_logging(skipped_))
        log().warn("physics fell behind by {:.3f} s: skipped ahead ({} times)", r.skipped_s, skipped_);
      sim_->set_time(now);
    }
    if (steps == 0) return;
    update_coil_truth();
    if (sim_->out_of_medium() && !logged_exit_) {
      logged_exit_ = true;
      const Eigen::Vector3d p = sim_->tip_position() * 1e3;
      log().warn("trial {}: the tip left the medium at ({:.1f}, {:.1f}, {:.1f}) mm: insertion stopped", sim_->trial(),
                 p.x(), p.y(), p.z());
    }
    if (sim_->at_travel_limit() && !logged_travel_) {
      logged_travel_ = true;
      log().warn("trial {}: carriage at the end of its travel ({:.1f} mm)", sim_->trial(), *travel_ * 1e3);
    }
    report_counters();
  }

  void report_counters() {
    const auto& c = sim_->counters();
    if (c.non_finite_commands != reported_.non_finite_commands && worth_logging(c.non_finite_commands))
      log().warn("non-finite command speeds treated as zero ({} so far)", c.non_finite_commands);
    if (c.negative_insertion_commands != reported_.negative_insertion_commands &&
        worth_logging(c.negative_insertion_commands))
      log().warn("negative insertion speeds clamped to zero: the unit does not retract ({} so far)",
                 c.negative_insertion_commands);
    if (c.clamped_commands != reported_.clamped_commands && worth_logging(c.clamped_commands))
      log().warn("commands beyond the speed limits clamped ({} so far)", c.clamped_commands);
    if (c.watchdog_stops != reported_.watchdog_stops)
      log().warn("no command for {} s: the unit decelerates to zero (watchdog stop {})", *command_timeout_,
                 c.watchdog_stops);
    reported_ = c;
  }

  void publish_unit_state() {
    const UnitReadback rb = sim_->read_encoders();
    actuation::InsertionUnitState s;
    s.header(make_header("needle_unit"));
    s.insertion_depth(rb.insertion_depth);
    s.insertion_speed(rb.insertion_speed);
    s.rotation_angle(rb.rotation_angle);
    s.rotation_speed(rb.rotation_speed);
    s.saturated(rb.saturated);
    s.at_travel_limit(rb.at_travel_limit);
    unit_state_->write(s);
  }

  void publish_truth_state() {
    estimation::NeedleState s;
    s.header(make_header("task"));
    const needle::State& q = sim_->tip_state();
    for (int i = 0; i < 6; ++i) s.q()[i] = q(i);
    s.covariance().fill(0.0);
    s.curvature(sim_->kappa_at_tip());
    s.insertion_depth(sim_->inserted_length());
    s.nis(0.0);
    s.updates(0);
    s.rejected(0);
    truth_state_->write(s);
  }

  void publish_truth_curvature() {
    if (!truth_curvature_->is_open()) return;
    const RadiusStats st = sim_->radius_stats();
    estimation::NeedleCurvature c;
    c.header(make_header("task"));
    c.insertions(st.count);
    if (st.count > 0) {
      c.radius(st.mean);
      c.radius_sd(st.sd);
      c.radius_se(st.sd / std::sqrt(static_cast<double>(st.count)));
      c.curvature(1.0 / st.mean);
      c.curvature_se(c.radius_se() / (st.mean * st.mean));
    } else {
      // No insertion yet: the current needle's drawn radius, with no statistics.
      c.radius(sim_->trial_radius());
      c.curvature(1.0 / sim_->trial_radius());
    }
    c.residual_rms(0.0);
    truth_curvature_->write(c);
  }

  // Coil truth for the emulator thread (mm, tracker frame).
  void update_coil_truth() {
    const CoilPose cp = sim_->coil_pose();
    CoilTruth t;
    t.position_mm = (entry_in_tracker_T_ * cp.position) * 1e3;
    t.orientation = Eigen::Quaterniond(entry_in_tracker_T_.linear()) * cp.orientation;
    t.in_field = true;
    CoilTruth f;
    if (has_fixture_) {
      // The fixture rides the carriage (true depth) and turns with the base (true angle, no
      // torsion: it sits on the stage, not on the shaft); the encoders quantise both.
      Eigen::Isometry3d stage = Eigen::Isometry3d::Identity();
      stage.translation() = Eigen::Vector3d(0.0, 0.0, sim_->carriage_depth());
      stage.linear() = Eigen::AngleAxisd(sim_->shaft_angle(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Isometry3d F = entry_in_tracker_T_ * stage * fixture_mount_T_;
      f.position_mm = F.translation() * 1e3;
      f.orientation = Eigen::Quaterniond(F.linear());
      f.in_field = true;
    }
    std::lock_guard<std::mutex> lock(coil_mutex_);
    coil_history_.push(sim_->time(), t);
    if (has_fixture_) fixture_history_.push(sim_->time(), f);
  }
  // The emulator asks for past poses (its latency): interpolated in the recent history.
  CoilTruth coil_truth(int tool, double t_s) {
    std::lock_guard<std::mutex> lock(coil_mutex_);
    return tool == 1 ? fixture_history_.at(t_s) : coil_history_.at(t_s);
  }

  runtime::InputPort<actuation::InsertionCommand>* command_;
  runtime::OutputPort<actuation::InsertionUnitState>* unit_state_;
  runtime::OutputPort<estimation::NeedleState>* truth_state_;
  runtime::OutputPort<estimation::NeedleCurvature>* truth_curvature_;
  runtime::Param<double> physics_rate_, unit_state_rate_, truth_rate_, radius_mean_, radius_sd_, coil_offset_,
      command_timeout_, max_insertion_speed_, max_rotation_speed_, max_insertion_accel_, max_rotation_accel_, travel_,
      depth_resolution_, angle_resolution_, tracker_rate_, torsion_deadband_, torsion_windup_,
      curvature_depth_gradient_, curvature_speed_exponent_, curvature_reference_speed_, curvature_engage_length_,
      drift_slope_sd_, drift_correlation_length_, slip_, tracker_latency_, tracker_noise_correlation_,
      tracker_distortion_;
  runtime::Param<std::vector<double>> curvature_profile_, entry_angles_, entry_in_tracker_, medium_size_,
      fixture_mount_;
  runtime::Param<std::int64_t> seed_, tracker_distortion_seed_;
  runtime::Param<bool> tracker_pace_bytes_;
  runtime::Param<std::string> tracker_device_, noise_profile_;

  std::unique_ptr<NeedleTissueSim> sim_;
  std::unique_ptr<AuroraEmulator> aurora_;
  Eigen::Isometry3d entry_in_tracker_T_ = Eigen::Isometry3d::Identity();
  double dt_ = 0.005;
  std::uint64_t skipped_ = 0;
  bool logged_exit_ = false, logged_travel_ = false;
  NeedleTissueCounters reported_;
  std::mutex coil_mutex_;
  CoilTruthHistory coil_history_{1.0};
  bool has_fixture_ = false;
  Eigen::Isometry3d fixture_mount_T_ = Eigen::Isometry3d::Identity();
  CoilTruthHistory fixture_history_{1.0};
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::NeedleBench, "needle_bench",
                          "Needle in tissue + insertion unit (physics truth) with an emulated NDI Aurora on a pty")
