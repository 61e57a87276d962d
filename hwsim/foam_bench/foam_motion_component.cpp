// foam_motion: the scripted arm motion of the force-observer test (a procedure, not a model).
//   1. calibration: with the hand open, the wrist swings about two horizontal axes through the
//      flange (no contact: the payload identification's motion), then returns to its start pose
//      under a P loop on the measured flange pose;
//   2. closes the hand, waits `settle`;
//   3. grasped phase by `mode`: excite = translational sinusoids of the grasp frame; step = a
//      smooth ramp to `offset`, then hold; probe = the calibration's probing (hold at rest, then
//      each of `probe_offsets` in turn, a (1 - cos) ramp of `probe_move` s and a still hold of
//      `probe_hold` s, then back to rest); handover = nothing (another component, pose_servo,
//      commands the arm from then on: foam_motion stops writing);
//   4. holds. Commands the bench's ee_cmd_vel at `rate`.
#include <Eigen/Geometry>

#include <cmath>
#include <utility>
#include <vector>

#include "models/fem/seed_protocol.hpp"
#include "pliant/idl/foam_bench_traits.hpp"
#include "pliant/runtime/main.hpp"
#include "sensing/force_observer/frames.hpp"

namespace pliant::hwsim {

class FoamMotion : public runtime::Component {
 public:
  FoamMotion() {
    arm_in_ = &declare_input<actuation::ArmState>("arm_state", "arm/state", "arm state (flange pose)", "sensor");
    twist_out_ = &declare_output<common::TwistStamped>("ee_cmd_vel", "arm/ee_cmd_vel", "grasp-frame twist, base frame",
                                                       "sensor");
    hand_out_ = &declare_output<actuation::HandCommand>("hand_command", "hand/command", "close / open");
    rate_ = declare_parameter("rate", 100.0, "command rate").range(10.0, 1000.0).unit("Hz");
    start_delay_ = declare_parameter("start_delay", 1.0, "wait before moving").range(0.0, 60.0).unit("s");
    calibration_time_ = declare_parameter("calibration_time", 10.0, "swing duration (no contact)").range(0.0, 600.0).unit("s");
    swing_ = declare_parameter("swing", 0.5, "swing amplitude of the tilt").range(0.0, 1.2).unit("rad");
    return_time_ = declare_parameter("return_time", 3.0, "P-loop return to the start pose").range(0.1, 60.0).unit("s");
    settle_ = declare_parameter("settle", 1.0, "after the hand closes").range(0.0, 60.0).unit("s");
    excite_time_ = declare_parameter("excite_time", 12.0, "grasped motion duration").range(0.0, 600.0).unit("s");
    amplitude_ = declare_parameter("amplitude", std::vector<double>{0.02, 0.0, 0.02},
                                   "excitation amplitude per base axis").unit("m");
    frequency_ = declare_parameter("frequency", std::vector<double>{0.1, 0.1, 0.0833},
                                   "excitation frequency per base axis").unit("Hz");
    mode_ = declare_parameter("mode", "excite",
                              "grasped phase: excite = sinusoids (amplitude, frequency); step = move the grasp by "
                              "offset over excite_time / 2, then hold")
                .choices({"excite", "step", "probe", "handover"});
    offset_ = declare_parameter("offset", std::vector<double>{0.0, 0.0, 0.03}, "step mode: grasp displacement, base frame")
                  .unit("m");
    pose_ = declare_parameter("pose", 0,
                              "step mode: the seed's sensing pose K (bar 1..6, block 1..3; models/fem/seed_protocol.hpp) "
                              "replaces offset; 0: offset")
                .range(0, 6);
    object_ = declare_parameter("object", "bar", "step mode with pose: the object whose pose table applies")
                  .choices({"bar", "block"});
    probe_offsets_ = declare_parameter("probe_offsets", std::vector<double>{},
                                       "probe mode: grasp displacements from rest, base frame, 3 values per probe "
                                       "(empty: 8 mm along base y, then 15 mm up)")
                         .unit("m");
    probe_move_ = declare_parameter("probe_move", 1.5, "probe mode: ramp between probes").range(0.05, 60.0).unit("s");
    probe_hold_ = declare_parameter("probe_hold", 3.5, "probe mode: still hold at rest and at each probe")
                      .range(0.05, 600.0)
                      .unit("s");
    grasp_in_flange_ = declare_parameter("grasp_in_flange", std::vector<double>{0.055, 0.02, 0.39, 0, 0, 0},
                                         "hand grasp frame on the flange (hand design)");
    add_periodic("command", rate_, [this] { tick(); });
  }

 private:
  void on_configure() override {
    try {
      T_fg_ = force_observer::pose_from_xyz_rpy_deg(*grasp_in_flange_);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(fmt::format("grasp_in_flange: {}", e.what()));
    }
    PLIANT_THROW_UNLESS(amplitude_->size() == 3 && frequency_->size() == 3 && offset_->size() == 3,
                        runtime::ConfigureError, "amplitude, frequency and offset need 3 values");
    step_.assign(offset_->begin(), offset_->end());
    if (*pose_ > 0) {
      Eigen::Vector3d o;
      try {
        o = fem::seed_sensing_pose(*object_, static_cast<int>(*pose_));
      } catch (const std::invalid_argument& e) {
        throw runtime::ConfigureError(fmt::format("pose: {}", e.what()));
      }
      const Eigen::Vector3d b = fem::rig_object_to_base(o);
      step_ = {b.x(), b.y(), b.z()};
      log().info("pose {} of the {}: ({:g}, {:g}, {:g}) mm in the object frame, step offset ({:g}, {:g}, {:g}) m base",
                 *pose_, *object_, 1e3 * o.x(), 1e3 * o.y(), 1e3 * o.z(), b.x(), b.y(), b.z());
    }
    const std::vector<double> probes =
        probe_offsets_->empty() ? std::vector<double>{0.0, 0.008, 0.0, 0.0, 0.0, 0.015} : std::vector<double>(*probe_offsets_);
    PLIANT_THROW_UNLESS(probes.size() % 3 == 0, runtime::ConfigureError, "probe_offsets needs 3 values per probe, got {}",
                        probes.size());
    waypoints_.assign(1, Eigen::Vector3d::Zero());
    for (std::size_t k = 0; k < probes.size(); k += 3) waypoints_.emplace_back(probes[k], probes[k + 1], probes[k + 2]);
    waypoints_.emplace_back(Eigen::Vector3d::Zero());
  }
  void on_activate() override { t0_ = now_s(); }

  Eigen::Isometry3d flange() const {
    const auto& s = arm_in_->latest();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const auto& o = s.flange().orientation();
    T.linear() = Eigen::Quaterniond(o.w(), o.x(), o.y(), o.z()).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(s.flange().position().x(), s.flange().position().y(), s.flange().position().z());
    return T;
  }

  Eigen::Isometry3d tool() const { return flange() * T_fg_; }

  Eigen::Matrix<double, 6, 1> hold(const Eigen::Isometry3d& target) const {
    const Eigen::Isometry3d T = tool();
    Eigen::Matrix<double, 6, 1> tw;
    tw.head<3>() = 4.0 * (target.translation() - T.translation());
    const Eigen::AngleAxisd aa(target.linear() * T.linear().transpose());
    tw.tail<3>() = 4.0 * aa.angle() * aa.axis();
    return tw;
  }

  void send(const Eigen::Matrix<double, 6, 1>& tw) {
    common::TwistStamped c;
    c.header(make_header("base"));
    c.twist().linear().x(tw(0));
    c.twist().linear().y(tw(1));
    c.twist().linear().z(tw(2));
    c.twist().angular().x(tw(3));
    c.twist().angular().y(tw(4));
    c.twist().angular().z(tw(5));
    twist_out_->write(c);
  }

  // Probe mode: the grasp offset (base frame) and its rate s seconds into the grasped phase.
  std::pair<Eigen::Vector3d, Eigen::Vector3d> probe_offset(double s) const {
    const double H = *probe_hold_, M = *probe_move_;
    if (s < H) return {waypoints_.front(), Eigen::Vector3d::Zero()};
    const double r = s - H;
    const auto k = static_cast<std::size_t>(r / (M + H));
    if (k + 1 >= waypoints_.size()) return {waypoints_.back(), Eigen::Vector3d::Zero()};
    const double q = r - static_cast<double>(k) * (M + H);
    const Eigen::Vector3d a = waypoints_[k], b = waypoints_[k + 1];
    if (q >= M) return {b, Eigen::Vector3d::Zero()};
    const double u = 0.5 * (1.0 - std::cos(M_PI * q / M)), du = 0.5 * M_PI / M * std::sin(M_PI * q / M);
    return {a + u * (b - a), du * (b - a)};
  }

  void tick() {
    if (!arm_in_->has_sample()) return;
    const double t = now_s() - t0_;
    if (!have_start_) {
      start_ = tool();
      have_start_ = true;
      log().info("start pose at ({:.4f}, {:.4f}, {:.4f}) m", start_.translation().x(), start_.translation().y(),
                 start_.translation().z());
    }
    Eigen::Matrix<double, 6, 1> tw = Eigen::Matrix<double, 6, 1>::Zero();
    const double t_cal = *start_delay_, t_ret = t_cal + *calibration_time_, t_close = t_ret + *return_time_,
                 t_exc = t_close + *settle_, t_end = t_exc + *excite_time_;
    if (t < t_cal) {
      tw = hold(start_);
    } else if (t < t_ret) {
      // Tilt about base x and y: angle(t) = swing * sin(2 pi f t) per axis, f 0.1 / 0.15 Hz.
      const double s = t - t_cal;
      const double fx = 0.1, fy = 0.15;
      tw(3) = *swing_ * 2 * M_PI * fx * std::cos(2 * M_PI * fx * s);
      tw(4) = *swing_ * 2 * M_PI * fy * std::cos(2 * M_PI * fy * s);
      // About the flange (the wrist swings in place): v_tool = w x (p_tool - p_flange).
      const Eigen::Vector3d lever = tool().translation() - flange().translation();
      tw.head<3>() = tw.tail<3>().cross(lever);
    } else if (t < t_close) {
      tw = hold(start_);
    } else if (!closed_) {
      actuation::HandCommand h;
      h.header(make_header("base"));
      h.close(true);
      hand_out_->write(h);
      closed_ = true;
      const Eigen::Isometry3d T = tool();
      log().info("hand closed {:.2f} mm / {:.3f} deg from the start pose", 1e3 * (T.translation() - start_.translation()).norm(),
                 Eigen::AngleAxisd(T.linear() * start_.linear().transpose()).angle() * 180.0 / M_PI);
      hold_ = T;
    } else if (*mode_ == "handover") {
      if (!done_) log().info("hand closed: the arm is handed over (no more commands from here)");
      done_ = true;
      return;
    } else if (t < t_exc) {
      tw = hold(hold_);
    } else if (*mode_ == "probe") {
      const auto [off, rate] = probe_offset(t - t_exc);
      Eigen::Isometry3d target = hold_;
      target.translation() += off;
      tw.head<3>() = rate;
      tw += hold(target);
    } else if (t < t_end && *mode_ == "step") {
      // Smooth ramp (1 - cos) to the offset over half the span, then hold it.
      const double T = 0.5 * *excite_time_, s = std::min(t - t_exc, T);
      const double u = 0.5 * (1.0 - std::cos(M_PI * s / T)), du = t - t_exc < T ? 0.5 * M_PI / T * std::sin(M_PI * s / T) : 0.0;
      Eigen::Isometry3d target = hold_;
      for (int k = 0; k < 3; ++k) {
        target.translation()(k) += u * step_[k];
        tw(k) = du * step_[k];
      }
      tw += hold(target);
    } else if (t < t_end) {
      const double s = t - t_exc;
      Eigen::Isometry3d target = hold_;
      for (int k = 0; k < 3; ++k) {
        const double w = 2 * M_PI * (*frequency_)[k];
        target.translation()(k) += (*amplitude_)[k] * std::sin(w * s);
        tw(k) = (*amplitude_)[k] * w * std::cos(w * s);  // feed-forward
      }
      tw += hold(target);
    } else {
      if (!done_) {
        log().info("grasped motion done at t = {:.2f} s: holding", t);
        if (*mode_ == "step")
          for (int k = 0; k < 3; ++k) hold_.translation()(k) += step_[k];
      }
      done_ = true;
      tw = hold(hold_);
    }
    send(tw);
  }

  runtime::InputPort<actuation::ArmState>* arm_in_;
  runtime::OutputPort<common::TwistStamped>* twist_out_;
  runtime::OutputPort<actuation::HandCommand>* hand_out_;
  runtime::Param<double> rate_, start_delay_, calibration_time_, swing_, return_time_, settle_, excite_time_;
  runtime::Param<std::vector<double>> amplitude_, frequency_, grasp_in_flange_, offset_, probe_offsets_;
  runtime::Param<double> probe_move_, probe_hold_;
  runtime::Param<std::int64_t> pose_;
  runtime::Param<std::string> object_;
  std::vector<double> step_;  // step mode: the offset in use (base frame, m)
  std::vector<Eigen::Vector3d> waypoints_;
  runtime::Param<std::string> mode_;
  Eigen::Isometry3d T_fg_, start_, hold_;
  double t0_ = 0;
  bool have_start_ = false, closed_ = false, done_ = false;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::FoamMotion, "foam_motion",
                          "Scripted arm motion: no-contact calibration swing, grasp, grasped excitation")
