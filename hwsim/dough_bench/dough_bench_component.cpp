// dough_bench: the dough disc and its n two-link arms (hwsim/dough_bench/dough_sim.hpp) at a
// fixed physics step on the deployment clock (clock master of the dough deployments). The
// arms' interface is the real one: joint encoders out (one bus frame for all arms,
// quantised), joint-torque commands in (one sample per arm, any writer). A command older than
// command_timeout leaves its arm unpowered (zero torque, counted). The true dough shape goes
// to truth/dough/shape for the scorer only. The drives' status (`dough/drive_status`, with the
// truth's rate: commands received, of them zero-torque holds, command timeouts, dropped
// commands; counts since activation) is what a real rig's drive controller reports, so a scorer
// need not read the n torque streams to count holds (docs/dough.md "Speed"). An overhead camera (the project's renderer,
// hwsim/cable_bench CableCamera::render_regions) photographs the disc from its actual mounting
// (`camera_position`: 0.3 mm higher than the drawing the chain uses) on `dough/image`. With
// `camera_latency` > 0 a frame is delivered that long after its exposure (stamped at the
// exposure) and rendered on a thread of its own meanwhile, so that its 8-20 ms of rendering
// are not spent inside the lockstep round of the exposure instant; the default 0 renders and
// publishes it in that round (docs/dough.md "Speed": no gain measured on a loaded machine).
// Pick-and-place (seed set 2, `grip_force` > 0): each arm's drive adds the gripper's closing
// force, grip_force N at its tip towards the contacts' centroid, on top of the joint-torque
// command, and each finger runs on the hand's radial rail through its initial contact: across
// the rail it is held by the rail (rail_stiffness, rail_damping), along it only the closing
// force and the command act. docs/dough.md.
#include <cmath>
#include <future>
#include <memory>
#include <optional>
#include <random>

#include <cstring>

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/dough_bench/dough_sim.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "models/planar_arm/rig_parameters.hpp"
#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/dough_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

namespace {
using runtime::worth_logging;
}

class DoughBench : public runtime::Component {
 public:
  DoughBench() {
    declare_role(runtime::Role::kBench);
    torque_ = &declare_input<actuation::ArmTorqueCommand>("torque", "dough/torque", "joint torques, one sample per arm", "command_stream");
    encoders_ = &declare_output<actuation::ArmEncoders>("encoders", "dough/encoders", "joint encoders of every arm", "sensor");
    truth_ = &declare_output<sensing::DoughShape>("truth_shape", "truth/dough/shape",
                                                  "TRUTH: boundary, contacts, contact forces, area", "sensor");
    image_ = &declare_output<sensing::Image>("image", "dough/image", "overhead camera frames (mono8)", "large");
    drive_status_ = &declare_output<common::VectorStamped>(
        "drive_status", "dough/drive_status", "the drives' counts: [commands, held commands, timeouts, dropped]", "sensor");
    rig_.declare([this](auto&&... a) { return declare_parameter(std::forward<decltype(a)>(a)...); });
    plant_ = declare_parameter("plant", "nominal", "dough material: nominal (set 1) or perturbed (task 2: m, k1, c1 +25 %, c2 9000)")
                 .choices({"nominal", "perturbed"});
    physics_rate_ = declare_parameter("physics_rate", 100.0, "implicit physics step rate (steps are taken up to now before each publication)")
                        .range(20.0, 20000.0)
                        .unit("Hz");
    encoder_rate_ = declare_parameter("encoder_rate", 100.0, "encoder frame rate").range(1.0, 5000.0).unit("Hz");
    truth_rate_ = declare_parameter("truth_rate", 10.0, "truth_shape rate").range(0.1, 1000.0).unit("Hz");
    counts_ = declare_parameter("encoder_counts", 1048576.0, "encoder resolution, counts per revolution").range(16.0, 1e12);
    max_torque_ = declare_parameter("max_torque", 5.0, "joint torque limit of the drives").range(1e-3, 1e3).unit("N*m");
    mass_scatter_ = declare_parameter("mass_scatter", 0.05,
                                      "relative SD of each arm's true link masses around the specification (log-normal)")
                        .range(0.0, 0.5);
    seed_ = declare_parameter("seed", 1, "randomness of the arms' true link masses").min(0);
    command_timeout_ = declare_parameter("command_timeout", 0.1, "an arm whose newest command is older than this gets zero torque")
                           .range(1e-3, 60.0)
                           .unit("s");
    camera_rate_ = declare_parameter("camera_rate", 5.0, "overhead camera frame rate").range(0.1, 100.0).unit("Hz");
    camera_width_ = declare_parameter("camera_width", 1024, "overhead camera image width").range(16, 4096).unit("px");
    camera_height_ = declare_parameter("camera_height", 768, "overhead camera image height").range(16, 4096).unit("px");
    camera_focal_ = declare_parameter("camera_focal_px", 1400.0, "overhead camera focal length").range(1.0, 1e5).unit("px");
    camera_position_ = declare_parameter("camera_position", std::vector<double>{0.0, 0.0, 0.5003},
                                         "the camera's actual mounting over the table (its drawing: 0, 0, 0.5)")
                           .range(-10.0, 10.0)
                           .unit("m");
    camera_rpy_ = declare_parameter("camera_rpy_deg", std::vector<double>{0.0, 0.0, 0.0}, "the camera's actual tilt from straight down")
                      .range(-45.0, 45.0)
                      .unit("deg");
    camera_seed_ = declare_parameter("camera_seed", 7, "table texture and sensor noise").min(0);
    camera_latency_ = declare_parameter("camera_latency", 0.0,
                                        "exposure to delivery of a frame (readout and transfer; rendered meanwhile on a "
                                        "thread of its own); 0: published in the exposure instant's round")
                          .range(0.0, 10.0)
                          .unit("s");
    grip_force_ = declare_parameter("grip_force", 0.0,
                                    "pick-and-place: the gripper's closing force per finger (set 2: M g / (3 mu) = 1.78 N); 0: none")
                      .range(0.0, 20.0)
                      .unit("N");
    rail_k_ = declare_parameter("rail_stiffness", 1000.0, "pick-and-place: the finger rails' stiffness across the rail").range(0.0, 1e5).unit("N/m");
    rail_c_ = declare_parameter("rail_damping", 20.0, "pick-and-place: the finger rails' damping across the rail").range(0.0, 1e4).unit("N*s/m");
    add_periodic("camera", camera_rate_, [this] { publish_image(); });
    add_on_sample("torque", *torque_, [this](const actuation::ArmTorqueCommand& c) { on_torque(c); });
    add_periodic("encoders", encoder_rate_, [this] { publish_encoders(); });
    add_periodic("truth", truth_rate_, [this] { publish_truth(); });
  }

 private:
  void on_configure() override {
    DoughSimOptions o;
    o.arms = static_cast<int>(*rig_.arms);
    o.material = *plant_ == "perturbed" ? DoughMaterial::Perturbed() : DoughMaterial::Nominal();
    o.radius = *rig_.radius;
    o.link = rig_.link();
    o.reach = *rig_.reach;
    o.max_torque = *max_torque_;
    o.gripper.closing_force = *grip_force_;
    o.gripper.rail_stiffness = *rail_k_;
    o.gripper.rail_damping = *rail_c_;
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    sim_ = std::make_unique<DoughSim>(o);
    // The arms as built: link masses scattered around the specification (the controllers use
    // the specification), applied by rebuilding each arm's parameters.
    std::mt19937_64 rng(static_cast<std::uint64_t>(*seed_));
    std::normal_distribution<double> g(0.0, 1.0);
    std::vector<double> f;
    for (int i = 0; i < 2 * o.arms; ++i) f.push_back(std::exp(*mass_scatter_ * g(rng) - 0.5 * *mass_scatter_ * *mass_scatter_));
    sim_->scale_link_masses(f);
    last_command_.assign(o.arms, -1e300);
    command_.assign(o.arms, Eigen::Vector2d::Zero());
    PLIANT_THROW_UNLESS(camera_position_->size() == 3 && camera_rpy_->size() == 3, runtime::ConfigureError,
                        "camera_position and camera_rpy_deg need 3 values each");
    CameraOptions cam;
    cam.width = static_cast<int>(*camera_width_);
    cam.height = static_cast<int>(*camera_height_);
    cam.focal_px = *camera_focal_;
    for (int k = 0; k < 3; ++k) cam.position[k] = (*camera_position_)[k], cam.rpy_deg[k] = (*camera_rpy_)[k];
    RenderOptions ro;
    ro.background_level = 70.0;  // dark table, light dough (kDoughLevel)
    ro.background_contrast = 10.0;
    ro.seed = static_cast<std::uint64_t>(*camera_seed_);
    PLIANT_THROW_UNLESS(*camera_latency_ * *camera_rate_ < 1.0, runtime::ConfigureError,
                        "camera_latency {} s must be shorter than the frame period 1/camera_rate = {} s", *camera_latency_,
                        1.0 / *camera_rate_);
    try {
      camera_ = std::make_unique<CableCamera>(cam, ro);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(fmt::format("camera: {}", e.what()));
    }
    physics_.configure(1.0 / *physics_rate_, 100000);
    log().info("dough: {} nodes, {} elements, {} plant; {} arms (link masses x{:.3f}..x{:.3f} of spec)",
               sim_->network().mesh().node_count(), sim_->network().mesh().element_count(), *plant_, o.arms,
               *std::min_element(f.begin(), f.end()), *std::max_element(f.begin(), f.end()));
  }

  void on_activate() override { physics_.reset(now_s()); }

  void on_finalize() override {
    if (pending_frame_) pending_frame_->rendered.wait();  // the renderer's thread is done with the camera
    if (!sim_) return;
    const auto& c = sim_->counters();
    log().info("finalized: {} steps, {} commands ({} held, {} dropped), {} timeouts, {} saturated, {} non-finite, {} Newton failures, "
               "{} IK failures",
               c.steps, commands_, held_, dropped_, timeouts_, c.saturated_commands, c.non_finite_commands, c.newton_failures,
               c.ik_failures);
  }

  void on_stop(bool engaged, const std::string&) override {
    if (engaged && sim_) {
      for (auto& c : command_) c.setZero();
      sim_->zero_torques();
    }
    log().warn("stop {}", engaged ? "engaged: every arm unpowered (a gripper keeps its closing force)" : "released");
  }

  void on_torque(const actuation::ArmTorqueCommand& c) {
    if (!sim_) return;
    ++commands_;
    if (c.arm() < 0 || c.arm() >= sim_->arms()) {
      ++dropped_;
      if (worth_logging(dropped_)) log().warn("torque command for arm {} dropped: the rig has {} arms ({} so far)", c.arm(), sim_->arms(), dropped_);
      return;
    }
    held_ += c.held();
    if (stop_engaged()) return;
    physics();  // the command acts from now on
    command_[c.arm()] = Eigen::Vector2d(c.shoulder(), c.elbow());
    last_command_[c.arm()] = now_s();
  }

  void physics() {
    const double now = now_s();
    for (int i = 0; i < sim_->arms(); ++i)
      if (now - last_command_[i] > *command_timeout_ && last_command_[i] > -1e299) {
        command_[i].setZero();
        last_command_[i] = -1e300;
        ++timeouts_;
        if (worth_logging(timeouts_)) log().warn("arm {}: no torque command for {} s, unpowered ({} timeouts so far)", i, *command_timeout_, timeouts_);
      }
    const auto before = sim_->counters();
    const auto r = physics_.advance(now, [&](double, double dt) {
      apply_torques();
      sim_->step(dt);
    });
    if (r.skipped_s > 0 && worth_logging(++skipped_)) log().warn("physics fell behind by {:.3f} s: skipped ({} times)", r.skipped_s, skipped_);
    const auto& c = sim_->counters();
    if (c.newton_failures != before.newton_failures && worth_logging(c.newton_failures))
      log().warn("implicit step did not converge ({} steps so far)", c.newton_failures);
    if (c.ik_failures != before.ik_failures && worth_logging(c.ik_failures))
      log().warn("a contact left its arm's workspace ({} so far)", c.ik_failures);
  }

  // Joint torques of every arm: its newest command (zero under a stop or after the timeout).
  // The gripper's closing force and rails (grip_force > 0) are the physics' (GripperOptions).
  void apply_torques() {
    for (int i = 0; i < sim_->arms(); ++i) sim_->set_torque(i, stop_engaged() ? Eigen::Vector2d::Zero() : command_[i]);
  }

  // The camera's exposure: the true boundary now, rendered into image_msg_ (stamped now) at
  // once (camera_latency 0) or on a thread of its own, delivered by deliver_frame().
  void publish_image() {
    deliver_frame(true);  // the previous frame first (one frame in flight: the camera is not re-entrant)
    if (image_->matched() == 0) return;  // nobody looks: no frame rendered (a deployment without observer)
    physics();
    image_msg_.header(make_header("camera"));
    if (*camera_latency_ <= 0.0) {
      render(sim_->boundary());
      image_->write(image_msg_);
      return;
    }
    const std::int64_t due = now_ns() + std::llround(*camera_latency_ * 1e9);
    pending_frame_.emplace(PendingFrame{due, std::async(std::launch::async, [this, b = sim_->boundary()] { render(b); })});
  }

  // Publishes the frame in flight once its delivery time has come (or now, `force`), after
  // waiting for its renderer: the same frames at the same sim instants whatever the wall time.
  void deliver_frame(bool force) {
    if (!pending_frame_ || (!force && now_ns() < pending_frame_->due_ns)) return;
    std::future<void> rendered = std::move(pending_frame_->rendered);
    pending_frame_.reset();
    rendered.get();  // rethrows the renderer's error here, on the executor
    image_->write(image_msg_);
  }

  void render(const std::vector<Eigen::Vector2d>& boundary) {
    camera_->render_regions({boundary}, kDoughLevel, &frame_);
    sensing::Image& m = image_msg_;
    m.width(static_cast<std::uint32_t>(frame_.cols));
    m.height(static_cast<std::uint32_t>(frame_.rows));
    m.encoding("mono8");
    m.step(static_cast<std::uint32_t>(frame_.cols));
    m.data().resize(static_cast<std::size_t>(frame_.cols) * frame_.rows);
    for (int y = 0; y < frame_.rows; ++y) std::memcpy(m.data().data() + static_cast<std::size_t>(y) * frame_.cols, frame_.ptr(y), frame_.cols);
  }

  void publish_encoders() {
    deliver_frame(false);
    physics();
    actuation::ArmEncoders e;
    e.header(make_header("object"));
    const double quantum = 2.0 * M_PI / *counts_;
    for (int i = 0; i < sim_->arms(); ++i) {
      const auto q = sim_->joint_positions(i), qd = sim_->joint_velocities(i);
      for (int k = 0; k < 2; ++k) {
        e.positions().push_back(std::round(q[k] / quantum) * quantum);
        e.velocities().push_back(qd[k]);
      }
    }
    encoders_->write(e);
  }

  void publish_truth() {
    deliver_frame(false);
    physics();
    sensing::DoughShape s;
    s.header(make_header("object"));
    auto v2 = [](const Eigen::Vector2d& p) {
      common::Vector2 v;
      v.x(p.x());
      v.y(p.y());
      return v;
    };
    for (const auto& p : sim_->boundary()) s.boundary().push_back(v2(p));
    for (int i = 0; i < sim_->arms(); ++i) {
      s.contacts().push_back(v2(sim_->contact_position(i)));
      s.forces().push_back(v2(sim_->contact_force(i)));
    }
    s.area(sim_->area());
    truth_->write(s);
    common::VectorStamped d;
    d.header(make_header("object"));
    d.data(std::vector<double>{double(commands_), double(held_), double(timeouts_), double(dropped_)});
    drive_status_->write(d);
  }

  runtime::InputPort<actuation::ArmTorqueCommand>* torque_;
  runtime::OutputPort<actuation::ArmEncoders>* encoders_;
  runtime::OutputPort<sensing::DoughShape>* truth_;
  runtime::OutputPort<sensing::Image>* image_;
  runtime::OutputPort<common::VectorStamped>* drive_status_;
  static constexpr double kDoughLevel = 215.0;  // DN, the dough's grey in the frame (wheat dough, lit)
  runtime::Param<double> camera_rate_, camera_focal_, grip_force_;
  runtime::Param<std::int64_t> camera_width_, camera_height_, camera_seed_;
  runtime::Param<std::vector<double>> camera_position_, camera_rpy_;
  std::unique_ptr<CableCamera> camera_;
  cv::Mat frame_;
  sensing::Image image_msg_;
  std::vector<Eigen::Vector2d> command_;
  runtime::Param<double> rail_k_, rail_c_;
  dough::RigParameters rig_;
  runtime::Param<std::string> plant_;
  runtime::Param<double> physics_rate_, encoder_rate_, truth_rate_, counts_, max_torque_, mass_scatter_, command_timeout_;
  runtime::Param<std::int64_t> seed_;
  std::unique_ptr<DoughSim> sim_;
  runtime::FixedStepIntegrator physics_{0.01, 100000};
  std::vector<double> last_command_;
  std::uint64_t commands_ = 0, held_ = 0, dropped_ = 0, timeouts_ = 0, skipped_ = 0;
  runtime::Param<double> camera_latency_;
  // The frame in flight (camera_latency > 0): its renderer writes camera_, frame_ and
  // image_msg_ until `rendered` is ready; nothing else touches them meanwhile. Declared last:
  // destroyed (its renderer waited for) before what it uses.
  struct PendingFrame {
    std::int64_t due_ns = 0;
    std::future<void> rendered;
  };
  std::optional<PendingFrame> pending_frame_;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::DoughBench, "dough_bench",
                          "Dough disc (three-element network) held by n two-link arms: encoders out, joint torques in (truth)")
