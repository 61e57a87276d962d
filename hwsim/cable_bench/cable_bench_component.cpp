// cable_bench: a planar cable held by two velocity-commanded grippers (quasi-static elastica,
// models/cable) watched by a fixed, uncalibrated overhead camera (cable_camera.hpp). Clock
// master of the dlo_shape_servo deployment. Model and wiring: hwsim/cable_bench/README.md,
// docs/cable_bench.md.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>

#include "hwsim/cable_bench/cable_bench_component.hpp"

#include "hwsim/cable_bench/cable_camera.hpp"
#include "hwsim/cable_bench/dual_gripper_bench.hpp"
#include "hwsim/cable_bench/frame_faults.hpp"
#include "planning/cable_routing/layout.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/routing_traits.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::hwsim {

namespace {
using runtime::worth_logging;
actuation::Planar planar(const GripperPose& p) {
  actuation::Planar q;
  q.x(p.x);
  q.y(p.y);
  q.theta(p.theta);
  return q;
}
GripperPose pose(const actuation::Planar& p) { return {p.x(), p.y(), p.theta()}; }
}  // namespace

class CableBench : public runtime::Component {
 public:
  CableBench() {
    declare_role(pliant::runtime::Role::kBench);
    command_ = &declare_input<actuation::DualGripperCommand>("command", "dlo/command",
                                                             "gripper velocities (m/s, m/s, rad/s per gripper)");
    state_ = &declare_output<actuation::DualGripperState>("state", "dlo/gripper_state",
                                                          "gripper poses and velocities (encoders)");
    image_ = &declare_output<sensing::Image>("image", "camera/image", "camera frames (mono8 or bgr8)", "large");
    target_image_ = &declare_output<sensing::Image>(
        "target_image", "camera/target_image",
        "photograph of the target shape (the cable held at the target poses, same camera; published once at "
        "activation): the chain extracts the target contour from it",
        "latched");
    truth_target_contour_ = &declare_output<sensing::Contour2D>(
        "truth_target_contour", "truth/dlo/target_contour_px",
        "TRUTH: projected centreline of the target (px, K points, left end first); scorers only", "latched");
    truth_centreline_ = &declare_output<sensing::Centreline2D>("truth_centreline", "truth/dlo/centreline",
                                                               "TRUTH: cable centreline (m), one per frame");
    truth_contour_ = &declare_output<sensing::Contour2D>(
        "truth_contour", "truth/dlo/contour_px", "TRUTH: projected centreline of the cable axis (px), one per frame");
    truth_target_ = &declare_output<actuation::DualGripperState>(
        "truth_target_grippers", "truth/dlo/target_grippers", "TRUTH: gripper poses of the drawn target", "latched");
    truth_target_centreline_ = &declare_output<sensing::Centreline2D>(
        "truth_target_centreline", "truth/dlo/target_centreline", "TRUTH: target centreline (m)", "latched");

    jaw_ = &declare_input<actuation::JawCommand>("jaw", "routing/jaw",
                                                 "jaw of the left gripper F: closed clamps, open lets the cable slide");
    truth_routing_ = &declare_output<sensing::RoutingTruth>(
        "truth_routing", "truth/routing/state",
        "TRUTH: pins, active cable, active length, contact per pin, tensions at the state rate (only with pins); "
        "scorers only");

    seed_ = declare_parameter("seed", 1, "target draw (seed), texture and sensor noise (seed + 1)").min(0);
    length_ = declare_parameter("cable_length", 0.5, "cable length L").range(0.05, 5.0).unit("m");
    diameter_ = declare_parameter("cable_diameter", 0.00766, "cable diameter (thesis: 7.66 thick, 5.88 thin)")
                    .range(0.0005, 0.05)
                    .unit("m");
    segments_ = declare_parameter("segments", 100, "model segments N (inextensible, straight each)").range(4, 400);
    stiffness_ = declare_parameter("bending_stiffness", 2e-3, "EI (scales energy only)").range(1e-9, 1e3).unit("N*m^2");
    left_start_ = declare_parameter("left_start", std::vector<double>{-0.17, 0.0, 0.6},
                                    "left gripper start pose x y theta (m m rad; theta = cable tangent)");
    right_start_ = declare_parameter("right_start", std::vector<double>{0.17, 0.0, -0.6},
                                     "right gripper start pose x y theta (m m rad)");
    max_linear_speed_ = declare_parameter("max_linear_speed", 0.05, "per-axis speed limit").range(1e-4, 2.0).unit("m/s");
    max_angular_speed_ = declare_parameter("max_angular_speed", 0.5, "rotation speed limit").range(1e-3, 20.0).unit("rad/s");
    workspace_ = declare_parameter("workspace", std::vector<double>{0.35, 0.25, 3.14159},
                                   "|x| |y| |theta| limits of both grippers (m m rad)")
                     .min(1e-3);
    command_timeout_ = declare_parameter("command_timeout", 0.2, "older command: zero velocity").range(0.001, 10.0).unit("s");
    physics_rate_ = declare_parameter("physics_rate", 100.0, "fixed physics step rate").range(10.0, 2000.0).unit("Hz");
    state_rate_ = declare_parameter("state_rate", 100.0, "gripper state rate").range(1.0, 2000.0).unit("Hz");
    frame_rate_ = declare_parameter("frame_rate", 1000.0 / 30.0, "camera frame rate (thesis: 33.3 Hz, 30 ms)")
                      .range(0.1, 200.0)
                      .unit("Hz");
    draw_grippers_ = declare_parameter("draw_grippers", true, "draw the grippers' jaws (they occlude the cable ends)");
    gripper_box_ = declare_parameter("gripper_box", std::vector<double>{0.06, 0.04, 0.03, 0.015},
                                     "jaw length along the cable, width, height, cable length held inside (m)")
                       .min(0.0);
    gripper_level_ = declare_parameter("gripper_level", 205.0, "grey level of the jaws").range(0.0, 255.0).unit("DN");
    lighting_amplitude_ = declare_parameter("lighting_amplitude", 0.10,
                                            "slow global lighting variation: gain 1 +- this (sinusoid)")
                              .range(0.0, 0.9);
    lighting_gradient_ = declare_parameter("lighting_gradient", 0.05,
                                           "slow left-right lighting gradient: +- this at the image edges")
                             .range(0.0, 0.9);
    lighting_period_ = declare_parameter("lighting_period", 60.0, "period of the lighting variation")
                           .range(1.0, 1e6)
                           .unit("s");
    target_photo_lead_ = declare_parameter("target_photo_lead", 20.0,
                                           "the target was photographed this long before activation (its lighting)")
                             .range(0.0, 1e6)
                             .unit("s");
    width_ = declare_parameter("width", 1936, "image width").range(16, 8192).unit("px");
    height_ = declare_parameter("height", 1456, "image height").range(16, 8192).unit("px");
    focal_ = declare_parameter("focal_px", 2000.0, "focal length (fx = fy)").range(10.0, 1e5).unit("px");
    camera_pose_ = declare_parameter("camera_pose", std::vector<double>{},
                                     "camera centre x y z (m) and tilt roll pitch yaw (deg) over a nadir view; "
                                     "unknown to the pipeline; empty: 0.015 -0.02 0.85 3 -6 8, with pins (the "
                                     "routing bench, whole calibration plate in view) -0.10 -0.06 0.95 3 -6 8");
    encoding_ = declare_parameter("encoding", "mono8", "frame encoding").choices({"mono8", "bgr8"});
    cable_color_ = declare_parameter("cable_color", std::vector<double>{32.0, 30.0, 28.0},
                                     "cable albedo B G R (DN); e.g. 40 40 170 for a red cable")
                       .range(0.0, 255.0);
    blur_ = declare_parameter("blur_sigma", 1.0, "optical blur").range(0.0, 20.0).unit("px");
    noise_sd_ = declare_parameter("noise_sd", 2.0, "read noise").range(0.0, 100.0).unit("DN");
    shot_gain_ = declare_parameter("shot_noise_gain", 0.02, "shot noise variance per DN").range(0.0, 10.0);
    contour_points_ = declare_parameter("contour_points", 100, "K points of the truth / target contours").range(2, 10000);
    draw_target_ = declare_parameter("draw_target", true, "draw a random reachable target at configure");
    target_left_ = declare_parameter("target_left", std::vector<double>{},
                                     "target from given poses instead of a draw: left gripper x y theta (m m rad); "
                                     "with target_right");
    target_right_ = declare_parameter("target_right", std::vector<double>{},
                                      "target from given poses: right gripper x y theta (m m rad); with target_left");
    target_translation_ = declare_parameter("target_translation", 0.15, "target: per-axis displacement bound / L")
                              .range(0.0, 1.0);
    target_rotation_ = declare_parameter("target_rotation", 0.5235987755982988, "target: rotation bound (30 deg)")
                           .range(0.0, 3.14159)
                           .unit("rad");
    target_margin_ = declare_parameter("target_margin_px", 60.0, "target contour at least this far inside the image")
                         .range(0.0, 1000.0)
                         .unit("px");

    pins_ = declare_parameter("pins", std::vector<double>{},
                              "routing fixtures: flat list x y r per pin (m, bench plane); renumbered by increasing x "
                              "(ties: y); empty: none");
    pin_height_ = declare_parameter("pin_height", 0.03, "pins' top face above the table").range(0.001, 0.25).unit("m");
    pin_level_ = declare_parameter("pin_level", 150.0, "grey level of the pins' top face (rim darker)")
                     .range(0.0, 255.0)
                     .unit("DN");
    markers_ = declare_parameter("markers", "auto",
                                 "ArUco DICT_4X4_50 calibration markers printed on the table: 'id x y side ...' per "
                                 "marker (m); 'auto': the routing plate (ids 0..3 at (+-0.30, +-0.21), side 0.04) when "
                                 "the bench has pins, none otherwise; 'none' or empty: none");
    random_pins_ = declare_parameter("random_pins", false,
                                     "the routing bundle's random layout of seed (planning/cable_routing/layout.hpp): "
                                     "1-3 pins and M's grasp (cable_length and right_start are then the layout's) "
                                     "instead of `pins`");
    jaw_friction_ = declare_parameter("jaw_friction", 0.2,
                                      "friction force of F's open jaw: the cable slides through it only beyond this")
                        .range(0.0, 100.0)
                        .unit("N");
    pin_friction_ = declare_parameter("pin_friction", 0.0, "Coulomb coefficient between cable and pins (capstan)")
                        .range(0.0, 2.0);
    total_length_ = declare_parameter("cable_total_length", 0.0,
                                      "whole cable: the active length (cable_length at start) can grow to this while F's "
                                      "jaw is open; 0: = cable_length")
                        .range(0.0, 10.0)
                        .unit("m");

    faults_ = declare_parameter("faults", "",
                                "garbage frames to inject, comma-separated, one per window: black, blank, no_cable, "
                                "two_cables, crossing_cable (frame_faults.hpp); empty: none");
    fault_start_ = declare_parameter("fault_start", 5.0, "first fault window starts this long after activation")
                       .range(0.0, 1e6)
                       .unit("s");
    fault_duration_ = declare_parameter("fault_duration", 0.5, "length of each fault window").range(0.01, 1e4).unit("s");
    fault_settle_ = declare_parameter("fault_settle", 0.1,
                                      "gripper travel in a fault window is reported from this long after its start "
                                      "(the pipeline's reaction time)")
                        .range(0.0, 1e4)
                        .unit("s");

    add_on_sample("command", *command_, [this](const actuation::DualGripperCommand& c) {
      if (sim_) sim_->command(pose(c.left()), pose(c.right()), now_s());
    });
    add_on_sample("jaw", *jaw_, [this](const actuation::JawCommand& j) {
      if (!sim_) return;
      if (j.f_closed() != jaw_closed_)
        log().info("F's jaw {} (active length {:.4f} m)", j.f_closed() ? "closes" : "opens",
                   sim_->cable().active_length());
      jaw_closed_ = j.f_closed();
      sim_->set_left_jaw(jaw_closed_, *jaw_friction_);
    });
    add_periodic("physics", physics_rate_, [this] { physics(); });
    add_periodic("state", state_rate_, [this] { publish_state(); });
    add_periodic("camera", frame_rate_, [this] { publish_frame(); });
  }

 private:
  static GripperPose vec_pose(const std::vector<double>& v, const char* name) {
    PLIANT_THROW_UNLESS(v.size() == 3, runtime::ConfigureError, "{} needs 3 values x y theta", name);
    return {v[0], v[1], v[2]};
  }

  // `pins` as x y r triples, sorted by x then y (the task's pin numbers); bad entries name themselves.
  std::vector<Pin> parse_pins() const {
    const auto& v = *pins_;
    PLIANT_THROW_UNLESS(v.size() % 3 == 0, runtime::ConfigureError,
                        "pins: {} values is not a list of x y r triples (pin {} is incomplete)", v.size(), v.size() / 3);
    std::vector<Pin> out;
    for (std::size_t i = 0; i < v.size(); i += 3) {
      PLIANT_THROW_UNLESS(std::isfinite(v[i]) && std::isfinite(v[i + 1]) && v[i + 2] > 0.0 && v[i + 2] < 0.2,
                          runtime::ConfigureError, "pins: entry {} ({} {} {}): needs a finite centre and 0 < r < 0.2 m",
                          i / 3, v[i], v[i + 1], v[i + 2]);
      out.push_back({v[i], v[i + 1], v[i + 2]});
    }
    std::stable_sort(out.begin(), out.end(), [](const Pin& a, const Pin& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    return out;
  }

  std::vector<CalibrationMarker> parse_markers(bool routing) const {
    if (*markers_ == "auto") return routing ? default_calibration_markers() : std::vector<CalibrationMarker>{};
    if (*markers_ == "none" || markers_->find_first_not_of(" \t") == std::string::npos) return {};
    std::vector<double> v;
    {
      std::size_t pos = 0;
      const std::string& text = *markers_;
      while (pos < text.size()) {
        const std::size_t b = text.find_first_not_of(" \t,", pos);
        if (b == std::string::npos) break;
        const std::size_t e = text.find_first_of(" \t,", b);
        const std::string tok = text.substr(b, e == std::string::npos ? std::string::npos : e - b);
        char* end = nullptr;
        const double x = std::strtod(tok.c_str(), &end);
        PLIANT_THROW_UNLESS(end && *end == '\0' && std::isfinite(x), runtime::ConfigureError,
                            "markers: '{}' (value {}) is not a number", tok, v.size());
        v.push_back(x);
        pos = e == std::string::npos ? text.size() : e;
      }
    }
    PLIANT_THROW_UNLESS(v.size() % 4 == 0, runtime::ConfigureError,
                        "markers: {} values is not a list of id x y side quadruples (marker {} is incomplete)", v.size(),
                        v.size() / 4);
    std::vector<CalibrationMarker> out;
    for (std::size_t i = 0; i < v.size(); i += 4) {
      PLIANT_THROW_UNLESS(v[i] >= 0 && v[i] <= 49 && v[i] == std::floor(v[i]), runtime::ConfigureError,
                          "markers: entry {}: id {} must be an integer 0..49 (DICT_4X4_50)", i / 4, v[i]);
      for (const auto& m : out)
        PLIANT_THROW_UNLESS(m.id != static_cast<int>(v[i]), runtime::ConfigureError, "markers: entry {}: id {} twice",
                            i / 4, v[i]);
      out.push_back({static_cast<int>(v[i]), v[i + 1], v[i + 2], v[i + 3]});
    }
    return out;
  }

  void on_configure() override {
    DualGripperOptions o;
    o.cable.length = *length_;
    o.cable.cable_radius = 0.5 * *diameter_;
    o.cable.pin_friction = *pin_friction_;
    PLIANT_THROW_UNLESS(*total_length_ == 0.0 || *total_length_ >= *length_, runtime::ConfigureError,
                        "cable_total_length {} m must be 0 or >= cable_length {} m", *total_length_, *length_);
    o.cable.max_length = *total_length_;
    o.cable.segments = static_cast<int>(*segments_);
    o.cable.bending_stiffness = *stiffness_;
    o.left_start = vec_pose(*left_start_, "left_start");
    o.right_start = vec_pose(*right_start_, "right_start");
    o.max_linear_speed = *max_linear_speed_;
    o.max_angular_speed = *max_angular_speed_;
    PLIANT_THROW_UNLESS(workspace_->size() == 3, runtime::ConfigureError, "workspace needs 3 values");
    o.workspace_half_x = (*workspace_)[0];
    o.workspace_half_y = (*workspace_)[1];
    o.max_abs_theta = (*workspace_)[2];
    o.command_timeout = *command_timeout_;
    std::vector<Pin> pins = parse_pins();
    if (*random_pins_) {
      // The one random layout of the routing bundle (planning/cable_routing/layout.hpp), which
      // routing_eval and the chain's contacts:=random (its task) use too: the pins, and where
      // M grasps the cable (the active length contact 1 needs and M's start pose).
      PLIANT_THROW_UNLESS(pins.empty(), runtime::ConfigureError, "random_pins and pins go not together (pins is set)");
      // The layout is a function of the seed alone: the chain's task (draw_random_task) draws it
      // with the default options, so the bench must not draw with others (its cable radius
      // moved the pins by 0.2 mm, which flips a borderline check: another draw, another task;
      // seed 5 ran the planner on a task of a different layout).
      const planning::routing::RandomLayoutOptions lo;
      PLIANT_THROW_UNLESS(std::abs(lo.f.x - o.left_start.x) < 1e-9 && std::abs(lo.f.y - o.left_start.y) < 1e-9 &&
                              std::abs(lo.f.theta - o.left_start.theta) < 1e-9,
                          runtime::ConfigureError,
                          "random_pins: the random layouts are drawn for F at ({}, {}, {}) (planning/cable_routing/layout.hpp); "
                          "left_start is ({}, {}, {})",
                          lo.f.x, lo.f.y, lo.f.theta, o.left_start.x, o.left_start.y, o.left_start.theta);
      const planning::routing::RandomLayout l = planning::routing::draw_random_layout(static_cast<std::uint64_t>(*seed_), lo);
      PLIANT_THROW_UNLESS(l.ok, runtime::ConfigureError, "random_pins: {}", l.why);
      for (const auto& p : l.pins) pins.push_back({p.center.x(), p.center.y(), p.radius});
      o.cable.length = l.start_length;
      o.right_start = {l.m_start.x, l.m_start.y, l.m_start.theta};
      PLIANT_THROW_UNLESS(*total_length_ == 0.0 || *total_length_ >= l.start_length, runtime::ConfigureError,
                          "random_pins: the layout's start length {:.3f} m exceeds cable_total_length {} m", l.start_length,
                          *total_length_);
      log().info("random layout (seed {}, draw {}): pins {}; task {}; start: active {:.3f} m, M at ({:.3f}, {:.3f})", *seed_,
                 l.draws, planning::routing::format_pins(l.pins), planning::routing::format_task(l.task), l.start_length,
                 l.m_start.x, l.m_start.y);
    }
    for (const Pin& p : pins) o.cable.pins.push_back({p.x, p.y, p.radius});
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    try {
      sim_ = std::make_unique<DualGripperBench>(o);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(pins.empty() ? std::string(e.what()) : fmt::format("pins: {}", e.what()));
    }
    jaw_closed_ = true;
    sim_->set_left_jaw(true, *jaw_friction_);
    routing_ = !pins.empty();
    CameraOptions co;
    co.width = static_cast<int>(*width_);
    co.height = static_cast<int>(*height_);
    const std::int64_t frame_bytes = *width_ * *height_ * (*encoding_ == "bgr8" ? 3 : 1);
    PLIANT_THROW_UNLESS(frame_bytes <= static_cast<std::int64_t>(sensing::IMAGE_MAX_BYTES), runtime::ConfigureError,
                        "a {} x {} {} frame is {} bytes, over the {} bytes sensing::Image carries (IMAGE_MAX_BYTES "
                        "in idl/dlo.idl); lower width/height or use mono8",
                        *width_, *height_, *encoding_, frame_bytes, sensing::IMAGE_MAX_BYTES);
    co.focal_px = *focal_;
    if (camera_pose_->empty()) {
      const CameraOptions pose = routing_ ? routing_camera_options() : CameraOptions{};
      co.position = pose.position;
      co.rpy_deg = pose.rpy_deg;
    } else {
      PLIANT_THROW_UNLESS(camera_pose_->size() == 6, runtime::ConfigureError, "camera_pose needs 6 values");
      co.position = {(*camera_pose_)[0], (*camera_pose_)[1], (*camera_pose_)[2]};
      co.rpy_deg = {(*camera_pose_)[3], (*camera_pose_)[4], (*camera_pose_)[5]};
    }
    RenderOptions ro;
    ro.cable_diameter = *diameter_;
    ro.color = *encoding_ == "bgr8";
    PLIANT_THROW_UNLESS(cable_color_->size() == 3, runtime::ConfigureError, "cable_color needs 3 values B G R");
    ro.cable_bgr = {(*cable_color_)[0], (*cable_color_)[1], (*cable_color_)[2]};
    ro.blur_sigma_px = *blur_;
    ro.noise_sd = *noise_sd_;
    ro.shot_noise_gain = *shot_gain_;
    ro.seed = static_cast<std::uint64_t>(*seed_) + 1;
    ro.draw_grippers = *draw_grippers_;
    PLIANT_THROW_UNLESS(gripper_box_->size() == 4, runtime::ConfigureError,
                        "gripper_box needs 4 values: length width height overlap (m)");
    ro.gripper_length = (*gripper_box_)[0];
    ro.gripper_width = (*gripper_box_)[1];
    ro.gripper_height = (*gripper_box_)[2];
    ro.gripper_overlap = (*gripper_box_)[3];
    ro.gripper_level = *gripper_level_;
    TableFixtures fx;
    fx.pins = pins;
    fx.pin_height = *pin_height_;
    fx.pin_level = *pin_level_;
    fx.pin_rim_level = 0.63 * *pin_level_;
    fx.markers = parse_markers(!pins.empty());
    try {
      camera_ = std::make_unique<CableCamera>(co, ro, fx);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(fmt::format("camera: {}", e.what()));
    }
    for (std::size_t k = 0; k < pins.size(); ++k) {
      const std::vector<Eigen::Vector2d> px{camera_->pin_center_px(pins[k])};
      if (!camera_->inside_image(px, 0.0)) log().warn("pin {} at ({:.3f}, {:.3f}) m is outside the image", k, pins[k].x, pins[k].y);
    }
    for (const auto& m : fx.markers)
      for (const auto& c : camera_->marker_corners_px(m))
        PLIANT_THROW_UNLESS(camera_->inside_image(std::vector<Eigen::Vector2d>{c}, 2.0), runtime::ConfigureError,
                            "markers: marker id {} at ({}, {}) m is not entirely inside the image", m.id, m.x, m.y);
    if (routing_) {
      std::string list;
      for (std::size_t k = 0; k < pins.size(); ++k)
        list += fmt::format("{}{}: ({:.3f}, {:.3f}) r {:.3f}", k ? ", " : "", k, pins[k].x, pins[k].y, pins[k].radius);
      log().info("{} pin(s), numbered by x: {}; jaw friction {:.3f} N, pin friction {:.2f}, cable up to {:.3f} m",
                 pins.size(), list, *jaw_friction_, *pin_friction_, sim_->cable().options().max_length);
    }
    K_ = static_cast<int>(*contour_points_);
    std::vector<Eigen::Vector2d> c, px;
    sim_->cable().sample(K_, &c);
    camera_->project_centreline(c, &px);
    if (!camera_->inside_image(px, 0.0)) log().warn("the start shape is not entirely inside the image");
    log().info("cable L = {:.3f} m, D = {:.2f} mm ({:.1f} px), start energy {:.3g} J; camera {}x{} {}",
               *length_, *diameter_ * 1e3, camera_->diameter_px(c[K_ / 2]), sim_->cable().energy(), co.width, co.height,
               *encoding_);
    const double margin = *target_margin_;
    auto in_view = [&](const std::vector<Eigen::Vector2d>& cl) {
      std::vector<Eigen::Vector2d> p;
      camera_->project_centreline(cl, &p);
      return camera_->inside_image(p, margin);
    };
    PLIANT_THROW_UNLESS(target_left_->empty() == target_right_->empty(), runtime::ConfigureError,
                        "target_left and target_right go together (one is empty)");
    if (!target_left_->empty()) {
      try {
        target_ = DualGripperBench::target_at(o, vec_pose(*target_left_, "target_left"),
                                              vec_pose(*target_right_, "target_right"), K_);
      } catch (const std::invalid_argument& e) {
        throw runtime::ConfigureError(fmt::format("target: {}", e.what()));
      }
      PLIANT_THROW_UNLESS(in_view(target_.centreline), runtime::ConfigureError,
                          "target: the shape at the given poses is not inside the image with {} px margin", margin);
      has_target_ = true;
      log().info("target at the given poses: left ({:.3f}, {:.3f}, {:.1f} deg) right ({:.3f}, {:.3f}, {:.1f} deg)",
                 target_.left.x, target_.left.y, target_.left.theta * 180 / M_PI, target_.right.x, target_.right.y,
                 target_.right.theta * 180 / M_PI);
    } else if (*draw_target_) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(*seed_));
      try {
        target_ = DualGripperBench::draw_target(o, rng, *target_translation_, *target_rotation_, K_, in_view);
      } catch (const std::exception& e) {
        throw runtime::ConfigureError(fmt::format("target: {}", e.what()));
      }
      has_target_ = true;
      log().info("target (seed {}, {} draws): left ({:.3f}, {:.3f}, {:.1f} deg) right ({:.3f}, {:.3f}, {:.1f} deg)",
                 *seed_, target_.attempts, target_.left.x, target_.left.y, target_.left.theta * 180 / M_PI,
                 target_.right.x, target_.right.y, target_.right.theta * 180 / M_PI);
    }
    physics_.configure(1.0 / *physics_rate_, 1000);
    try {
      faults_schedule_ = FaultSchedule(*faults_, *fault_start_, *fault_duration_);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(fmt::format("faults: {}", e.what()));
    }
    if (!faults_schedule_.empty())
      log().info("fault injection: {} window(s) of {:.2f} s from {:.2f} s after activation: {}",
                 faults_schedule_.size(), *fault_duration_, *fault_start_, *faults_);
  }

  void on_activate() override {
    physics_.reset(now_s());
    activated_s_ = physics_.time();
    if (has_target_) publish_target();
  }

  // Slow lighting drift at t s after activation (cable_camera.hpp, lighting_at).
  void light_at(double t) {
    camera_->set_lighting(lighting_at(t, *lighting_amplitude_, *lighting_gradient_, *lighting_period_,
                                      static_cast<std::uint64_t>(*seed_)));
  }

  void on_stop(bool engaged, const std::string&) override {
    log().warn("stop {}: grippers {}", engaged ? "engaged" : "released", engaged ? "hold" : "follow commands again");
  }

  void on_finalize() override {
    if (!sim_) return;
    if (fault_window_ >= 0) report_fault_window();
    const auto& c = sim_->counters();
    log().info("finalized: {} steps, {} stale, {} velocity-clipped, {} workspace-clipped, {} infeasible, {} solver "
               "failures, {} non-finite commands, {} frames",
               c.steps, c.stale_steps, c.clipped_velocity, c.clipped_workspace, c.infeasible, c.solve_failures,
               c.non_finite, image_->published());
  }

  void physics() {
    const double now = now_s();
    const auto r = physics_.advance(now, [&](double t, double dt) {
      if (stop_engaged()) sim_->command({}, {}, t);
      sim_->step(t, dt);
    });
    if (r.skipped_s > 0 && worth_logging(++skipped_))
      log().warn("physics fell behind by {:.3f} s: skipped ahead ({} times)", r.skipped_s, skipped_);
    const auto& c = sim_->counters();
    if (c.infeasible != reported_.infeasible && worth_logging(c.infeasible))
      log().warn("commanded motion would stretch the cable: grippers held ({} steps so far): {}", c.infeasible,
                 sim_->last_failure());
    if (c.solve_failures != reported_.solve_failures && worth_logging(c.solve_failures))
      log().warn("cable solve failed: grippers held ({} steps so far): {}", c.solve_failures, sim_->last_failure());
    if (c.non_finite != reported_.non_finite && worth_logging(c.non_finite))
      log().warn("non-finite command components treated as 0 ({} so far)", c.non_finite);
    if (c.clipped_velocity != reported_.clipped_velocity && worth_logging(c.clipped_velocity))
      log().warn("commands beyond the velocity limits clipped ({} steps so far)", c.clipped_velocity);
    if (c.clipped_workspace != reported_.clipped_workspace && worth_logging(c.clipped_workspace))
      log().warn("grippers stopped at the workspace limits ({} steps so far)", c.clipped_workspace);
    const bool stale = sim_->command_stale(physics_.time());
    if (stale != was_stale_ && command_->received() > 0)
      log().warn(stale ? "command stale (> {} s): grippers stopped" : "commands fresh again (timeout {} s)",
                 *command_timeout_);
    was_stale_ = stale;
    reported_ = c;
  }

  void publish_routing_truth() {
    const auto& cab = sim_->cable();
    sensing::RoutingTruth t;
    t.header(make_header("bench"));
    const auto& pins = cab.options().pins;
    t.pin_centers().resize(pins.size());
    t.pin_radii().resize(pins.size());
    for (std::size_t k = 0; k < pins.size(); ++k) {
      t.pin_centers()[k].x(pins[k].x);
      t.pin_centers()[k].y(pins[k].y);
      t.pin_radii()[k] = pins[k].radius;
    }
    cab.sample(K_, &routing_sample_);
    t.cable().resize(routing_sample_.size());
    for (std::size_t i = 0; i < routing_sample_.size(); ++i) {
      t.cable()[i].x(routing_sample_[i].x());
      t.cable()[i].y(routing_sample_[i].y());
    }
    t.active_length(cab.active_length());
    const auto states = cab.pin_states();
    t.contacts().resize(states.size());
    for (std::size_t k = 0; k < states.size(); ++k) {
      auto& c = t.contacts()[k];
      c.pin(static_cast<std::uint32_t>(k));
      c.touching(states[k].touching);
      c.side(static_cast<std::int8_t>(states[k].side));
      c.wrap_angle(states[k].wrap_angle);
      c.arc_start(states[k].arc_start);
    }
    t.tension_f(cab.tension_left());
    t.tension_m(cab.tension_right());
    truth_routing_->write(t);
  }

  void publish_state() {
    if (routing_) publish_routing_truth();
    actuation::DualGripperState s;
    s.header(make_header("bench"));
    s.left_pose(planar(sim_->left()));
    s.right_pose(planar(sim_->right()));
    s.left_velocity(planar(sim_->left_velocity()));
    s.right_velocity(planar(sim_->right_velocity()));
    s.saturated(sim_->saturated());
    state_->write(s);
  }

  void fill_contour(const std::vector<Eigen::Vector2d>& centreline_m, sensing::Contour2D* c) {
    camera_->project_centreline(centreline_m, &px_);
    c->quality(sensing::ContourQuality::CONTOUR_OK);
    c->reason("");
    c->points().resize(px_.size());
    double len = 0.0;
    for (size_t i = 0; i < px_.size(); ++i) {
      c->points()[i].x(px_[i].x());
      c->points()[i].y(px_[i].y());
      if (i) len += (px_[i] - px_[i - 1]).norm();
    }
    c->length_px(len);
  }

  void fill_image(const cv::Mat& frame, sensing::Image* msg) {
    msg->header(make_header("camera"));
    msg->width(static_cast<std::uint32_t>(frame.cols));
    msg->height(static_cast<std::uint32_t>(frame.rows));
    msg->encoding(frame.channels() == 3 ? "bgr8" : "mono8");
    const std::size_t step = frame.cols * frame.elemSize();
    msg->step(static_cast<std::uint32_t>(step));
    auto& data = msg->data();
    data.resize(step * frame.rows);
    for (int y = 0; y < frame.rows; ++y) std::memcpy(data.data() + y * step, frame.ptr(y), step);
  }

  void fill_centreline(const std::vector<Eigen::Vector2d>& cl, double energy, sensing::Centreline2D* s) {
    s->points().resize(cl.size());
    for (size_t i = 0; i < cl.size(); ++i) {
      s->points()[i].x(cl[i].x());
      s->points()[i].y(cl[i].y());
    }
    s->length(*length_);
    s->bending_energy(energy);
  }

  // The message's pixel buffer as a cv::Mat of the frame's size and type: the camera renders
  // straight into it (no copy of the frame per publish).
  cv::Mat image_buffer() {
    const bool color = *encoding_ == "bgr8";
    const int w = static_cast<int>(*width_), h = static_cast<int>(*height_), ch = color ? 3 : 1;
    image_msg_.width(static_cast<std::uint32_t>(w));
    image_msg_.height(static_cast<std::uint32_t>(h));
    image_msg_.encoding(color ? "bgr8" : "mono8");
    image_msg_.step(static_cast<std::uint32_t>(w * ch));
    image_msg_.data().resize(static_cast<std::size_t>(w) * h * ch);
    return cv::Mat(h, w, color ? CV_8UC3 : CV_8UC1, image_msg_.data().data());
  }

  void publish_frame() {
    const std::int64_t stamp = now_ns();
    sim_->cable().nodes(&nodes_);
    const FrameFault fault = track_fault_window();
    light_at(now_s() - activated_s_);
    cv::Mat frame = image_buffer();
    const void* buffer = frame.data;
    switch (fault) {
      case FrameFault::kNone: camera_->render(nodes_, &frame); break;
      case FrameFault::kBlack: camera_->render_uniform(0, &frame); break;
      case FrameFault::kBlank: camera_->render_uniform(255, &frame); break;
      case FrameFault::kNoCable: camera_->render(std::vector<const std::vector<Eigen::Vector2d>*>{}, &frame); break;
      case FrameFault::kTwoCables:
      case FrameFault::kCrossingCable: {
        intruder_ = intruding_cable(nodes_, fault);
        camera_->render(std::vector<const std::vector<Eigen::Vector2d>*>{&nodes_, &intruder_}, &frame);
        break;
      }
    }
    if (frame.data != buffer) fill_image(frame, &image_msg_);  // the camera reallocated (not expected)
    image_msg_.header(make_header("camera"));
    image_msg_.header().stamp_ns(stamp);
    const std::uint64_t seq = image_->published();
    image_->write(image_msg_);

    sim_->cable().sample(K_, &sample_);
    sensing::Contour2D tc;
    tc.header(make_header("camera"));
    tc.header().stamp_ns(stamp);
    fill_contour(sample_, &tc);
    tc.source_seq(seq);
    truth_contour_->write(tc);
    sensing::Centreline2D cl;
    cl.header(make_header("bench"));
    cl.header().stamp_ns(stamp);
    fill_centreline(sample_, sim_->cable().energy(), &cl);
    truth_centreline_->write(cl);
  }

  // Which fault (if any) this frame carries; logs each window's start and, at its end, the
  // gripper travel after the settle time (0 when the pipeline rejected the frames and the
  // servo held).
  FrameFault track_fault_window() {
    const double t = now_s() - activated_s_;
    const int w = faults_schedule_.window(t);
    if (w != fault_window_) {
      if (fault_window_ >= 0) report_fault_window();
      fault_window_ = w;
      fault_frames_ = 0;
      fault_travel_m_ = fault_travel_rad_ = 0.0;
      fault_tracking_ = false;
      if (w >= 0)
        log().warn("fault window {}/{} '{}' [{:.2f}, {:.2f}) s: injecting garbage frames", w + 1, faults_schedule_.size(),
                   to_string(faults_schedule_.kind(w)), faults_schedule_.window_start(w), faults_schedule_.window_end(w));
    }
    if (w < 0) return FrameFault::kNone;
    ++fault_frames_;
    const GripperPose l = sim_->left(), r = sim_->right();
    if (fault_tracking_) {
      fault_travel_m_ += std::hypot(l.x - fault_left_.x, l.y - fault_left_.y) +
                         std::hypot(r.x - fault_right_.x, r.y - fault_right_.y);
      fault_travel_rad_ += std::abs(l.theta - fault_left_.theta) + std::abs(r.theta - fault_right_.theta);
    }
    if (t >= faults_schedule_.window_start(w) + *fault_settle_) {
      fault_tracking_ = true;
      fault_left_ = l;
      fault_right_ = r;
    }
    return faults_schedule_.kind(w);
  }

  void report_fault_window() {
    log().warn("fault window {}/{} '{}' ended: {} frames; grippers moved {:.4f} mm and {:.4f} deg after the first "
               "{:.2f} s",
               fault_window_ + 1, faults_schedule_.size(), to_string(faults_schedule_.kind(fault_window_)),
               fault_frames_, fault_travel_m_ * 1e3, fault_travel_rad_ * 180.0 / M_PI, *fault_settle_);
  }

  // The target as the thesis had it: a photograph of the cable held at the target poses (same
  // camera, grippers drawn, the lighting of target_photo_lead s earlier). Only the truth topic
  // carries its projection.
  void publish_target() {
    light_at(-*target_photo_lead_);
    camera_->render(target_.centreline, &frame_);
    sensing::Image img;
    fill_image(frame_, &img);
    img.header().seq(0);
    target_image_->write(img);
    sensing::Contour2D c;
    c.header(make_header("camera"));
    fill_contour(target_.centreline, &c);
    c.source_seq(0);
    truth_target_contour_->write(c);
    actuation::DualGripperState g;
    g.header(make_header("bench"));
    g.left_pose(planar(target_.left));
    g.right_pose(planar(target_.right));
    g.saturated(false);
    truth_target_->write(g);
    sensing::Centreline2D tcl;
    tcl.header(make_header("bench"));
    fill_centreline(target_.centreline, target_.energy, &tcl);
    truth_target_centreline_->write(tcl);
  }

  runtime::InputPort<actuation::DualGripperCommand>* command_;
  runtime::InputPort<actuation::JawCommand>* jaw_;
  runtime::OutputPort<sensing::RoutingTruth>* truth_routing_;
  runtime::Param<std::vector<double>> pins_;
  runtime::Param<std::string> markers_;
  runtime::Param<bool> random_pins_;
  runtime::Param<double> pin_height_, pin_level_, jaw_friction_, pin_friction_, total_length_;
  bool routing_ = false, jaw_closed_ = true;
  std::vector<Eigen::Vector2d> routing_sample_;
  runtime::OutputPort<actuation::DualGripperState>* state_;
  runtime::OutputPort<sensing::Image>* image_;
  runtime::OutputPort<sensing::Image>* target_image_;
  runtime::OutputPort<sensing::Contour2D>* truth_target_contour_;
  runtime::OutputPort<sensing::Centreline2D>* truth_centreline_;
  runtime::OutputPort<sensing::Contour2D>* truth_contour_;
  runtime::OutputPort<actuation::DualGripperState>* truth_target_;
  runtime::OutputPort<sensing::Centreline2D>* truth_target_centreline_;
  runtime::Param<std::int64_t> seed_, segments_, width_, height_, contour_points_;
  runtime::Param<double> length_, diameter_, stiffness_, max_linear_speed_, max_angular_speed_, command_timeout_,
      physics_rate_, state_rate_, frame_rate_, focal_, blur_, noise_sd_, shot_gain_, target_translation_,
      target_rotation_, target_margin_, gripper_level_, lighting_amplitude_, lighting_gradient_, lighting_period_,
      target_photo_lead_;
  runtime::Param<std::vector<double>> left_start_, right_start_, workspace_, camera_pose_, cable_color_, target_left_,
      target_right_, gripper_box_;
  runtime::Param<std::string> encoding_, faults_;
  runtime::Param<double> fault_start_, fault_duration_, fault_settle_;
  runtime::Param<bool> draw_target_, draw_grippers_;

  std::unique_ptr<DualGripperBench> sim_;
  std::unique_ptr<CableCamera> camera_;
  CableTarget target_;
  bool has_target_ = false;
  int K_ = 100;
  runtime::FixedStepIntegrator physics_{0.01, 1000};
  std::uint64_t skipped_ = 0;
  bool was_stale_ = true;
  DualGripperBench::Counters reported_;
  cv::Mat frame_;
  sensing::Image image_msg_;
  std::vector<Eigen::Vector2d> nodes_, sample_, px_, intruder_;
  FaultSchedule faults_schedule_;
  double activated_s_ = 0.0;
  int fault_window_ = -1, fault_frames_ = 0;
  bool fault_tracking_ = false;
  GripperPose fault_left_, fault_right_;
  double fault_travel_m_ = 0.0, fault_travel_rad_ = 0.0;
};

std::unique_ptr<runtime::Component> make_cable_bench() { return std::make_unique<CableBench>(); }

}  // namespace pliant::hwsim
