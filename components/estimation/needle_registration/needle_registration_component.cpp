// needle_registration: the tracker-to-entry registration procedure's fit (issue 14). While the
// insertion_sequencer (mode registration) walks the unit through its stations, this
// component cuts the unit readback and the tracked fixture coil (a magnetic_tracker on the
// fixture's port handle, in the raw tracker frame) into stations (station_collector.hpp);
// once every planned station is in, it fits T_tracker<-task (registration_fit.hpp), writes
// the registration record the chain's tracker reads (registration_record.hpp) and reports the
// fit's residual and standard errors as the task result. Reads no truth: it knows the
// fixture's mount (the unit's design) and what the encoders and the tracker say.
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

// Eigen-using library headers before the generated type headers (see curvature_fit_component).
#include "estimation/needle_registration/registration_fit.hpp"
#include "estimation/needle_registration/registration_record.hpp"
#include "estimation/needle_registration/station_collector.hpp"

#include "pliant/idl/actuation_traits.hpp"
#include "pliant/idl/sensing_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/idl/registry.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::needle_registration {

namespace {
constexpr double kDeg = M_PI / 180.0;
}

class NeedleRegistrationComponent : public runtime::Component {
 public:
  NeedleRegistrationComponent() {
    const CollectorOptions c;
    measurement_ = &declare_input<sensing::TrackerMeasurement>(
        "measurement", "tracker/fixture", "the fixture coil in the tracker frame (a tracker with no registration)");
    unit_ = &declare_input<actuation::InsertionUnitState>("unit_state", "needle/unit_state",
                                                          "insertion unit readback: depth, shaft angle, speeds");
    fixture_mount_ = declare_parameter("fixture_mount", std::vector<double>{0.0, 40.0, -80.0, 30.0, 0.0, 0.0},
                                       "fixture coil on the rotation stage at depth 0, angle 0, in the task frame: "
                                       "x y z (mm) roll pitch yaw (deg), from the unit's drawing");
    depths_ = declare_parameter("depths", std::vector<double>{0.0, 0.03, 0.06},
                                "the procedure's carriage depths (as the sequencer's)")
                  .unit("m");
    angles_ = declare_parameter("angles", std::vector<double>{0.0, 60.0, 120.0, 180.0, 240.0, 300.0},
                                "the procedure's shaft angles at each depth (as the sequencer's)")
                  .unit("deg");
    settle_ = declare_parameter("settle", c.settle, "frames count this long after the unit stopped")
                  .range(0.0, 60.0)
                  .unit("s");
    min_frames_ = declare_parameter("min_frames", c.min_frames, "a station needs this many tracked frames").range(1, 100000);
    frames_per_station_ = declare_parameter("frames_per_station", c.frames_per_station,
                                            "frames averaged into one station")
                              .range(1, 100000);
    min_stations_ = declare_parameter("min_stations", 6, "fewer stations at max_duration: the procedure failed")
                        .range(3, 100000);
    max_position_rms_ = declare_parameter("max_position_rms", 0.003,
                                          "success iff the stations' position residual RMS is within this")
                            .range(1e-6, 1.0)
                            .unit("m");
    registration_file_ = declare_path_parameter(
        "registration_file", "",
        "write the fitted registration here (registration_record.hpp): the chain's tracker registration_file; "
        "empty: no file");
    max_duration_ = declare_parameter("max_duration", 300.0, "fit with what was collected after this long")
                        .range(1.0, 1e6)
                        .unit("s");
    add_on_sample("unit", *unit_, [this](const actuation::InsertionUnitState& u) { on_unit(u); });
    add_on_sample("frame", *measurement_, [this](const sensing::TrackerMeasurement& m) { on_frame(m); });
    add_periodic("check", 10.0, [this] { check(); });
  }

 private:
  void on_configure() override {
    try {
      mount_ = pose_from_mm_deg(*fixture_mount_, "fixture_mount");
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(e.what());
    }
    PLIANT_THROW_UNLESS(!depths_->empty() && !angles_->empty(), runtime::ConfigureError,
                        "depths and angles must each hold at least one value");
    CollectorOptions o;
    o.settle = *settle_;
    o.min_frames = static_cast<int>(*min_frames_);
    o.frames_per_station = static_cast<int>(*frames_per_station_);
    std::string why;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "{}", why);
    collector_.emplace(o);
    planned_ = static_cast<int>(depths_->size() * angles_->size());
    done_ = false;
    start_s_ = -1.0;
    log().info("registration: {} stations planned ({} depths x {} angles), {} frames each after {} s", planned_,
               depths_->size(), angles_->size(), o.frames_per_station, o.settle);
  }

  void on_unit(const actuation::InsertionUnitState& u) {
    if (done_) return;
    collector_->on_unit(static_cast<double>(u.header().stamp_ns()) * 1e-9, u.insertion_depth(), u.insertion_speed(),
                        u.rotation_angle(), u.rotation_speed());
  }

  void on_frame(const sensing::TrackerMeasurement& m) {
    if (done_) return;
    const bool ok = m.status() == sensing::TOOL_OK;
    if (!ok) ++not_ok_;
    const std::size_t before = collector_->stations().size();
    collector_->on_frame(static_cast<double>(m.header().stamp_ns()) * 1e-9, ok,
                         Eigen::Vector3d(m.position().x(), m.position().y(), m.position().z()),
                         Eigen::Vector3d(m.axis().x(), m.axis().y(), m.axis().z()));
    if (collector_->stations().size() != before) {
      const Station& s = collector_->stations().back();
      log().info("station {}/{}: depth {:.3f} mm, angle {:.2f} deg, {} frames, coil at ({:.2f}, {:.2f}, {:.2f}) mm",
                 collector_->stations().size(), planned_, s.depth * 1e3, s.angle / kDeg, s.frames,
                 s.position.x() * 1e3, s.position.y() * 1e3, s.position.z() * 1e3);
    }
  }

  void check() {
    if (done_) return;
    const double now = now_s();
    if (start_s_ < 0.0) start_s_ = now;
    const int have = static_cast<int>(collector_->stations().size());
    const bool timed_out = now - start_s_ > *max_duration_;
    if (have < planned_ && !timed_out) return;
    if (timed_out) collector_->finish();
    done_ = true;
    const auto& st = collector_->stations();
    if (static_cast<int>(st.size()) < *min_stations_) {
      publish_result(false, {{"stations", static_cast<double>(st.size()), "1"}},
                     fmt::format("registration: {} of {} stations after {} s ({} dropped, {} non-OK frames): "
                                 "at least {} needed",
                                 st.size(), planned_, *max_duration_, collector_->dropped(), not_ok_, *min_stations_));
      return;
    }
    FitOptions fo;
    fo.min_stations = static_cast<int>(*min_stations_);
    Fit fit;
    try {
      fit = fit_registration(st, mount_, fo);
    } catch (const std::invalid_argument& e) {
      log().error("{}", e.what());
      publish_result(false, {{"stations", static_cast<double>(st.size()), "1"}}, e.what());
      return;
    }
    RegistrationRecord r;
    r.pose = mm_deg_from_pose(fit.tracker_from_task);
    for (int k = 0; k < 3; ++k) {
      r.translation_se_mm[k] = fit.translation_se[k] * 1e3;
      r.rotation_se_deg[k] = fit.rotation_se[k] / kDeg;
    }
    r.position_rms_mm = fit.position_rms * 1e3;
    r.axis_rms_deg = fit.axis_rms / kDeg;
    r.stations = fit.stations;
    const auto& p = r.pose;
    log().info("registration: {:.3f} {:.3f} {:.3f} mm, {:.3f} {:.3f} {:.3f} deg; SE {:.3f} {:.3f} {:.3f} mm, "
               "{:.4f} {:.4f} {:.4f} deg; residual RMS {:.3f} mm (max {:.3f}), axis {:.3f} deg; {} stations",
               p[0], p[1], p[2], p[3], p[4], p[5], r.translation_se_mm[0], r.translation_se_mm[1],
               r.translation_se_mm[2], r.rotation_se_deg[0], r.rotation_se_deg[1], r.rotation_se_deg[2],
               r.position_rms_mm, fit.max_position_residual * 1e3, r.axis_rms_deg, r.stations);
    std::string why;
    if (!registration_file_->empty()) {
      if (!write_registration_record(*registration_file_, r, &why)) {
        log().error("cannot write the registration record: {}", why);
        publish_result(false, {{"position_rms_mm", r.position_rms_mm, "mm"}}, "registration record: " + why);
        return;
      }
      log().info("registration record written to {}", *registration_file_);
    }
    const bool success = fit.position_rms <= *max_position_rms_;
    std::vector<runtime::Figure> figures{
        {"position_rms_mm", r.position_rms_mm, "mm"},
        {"max_position_residual_mm", fit.max_position_residual * 1e3, "mm"},
        {"axis_rms_deg", r.axis_rms_deg, "deg"},
        {"stations", static_cast<double>(r.stations), "1"},
        {"x_mm", p[0], "mm"}, {"y_mm", p[1], "mm"}, {"z_mm", p[2], "mm"},
        {"roll_deg", p[3], "deg"}, {"pitch_deg", p[4], "deg"}, {"yaw_deg", p[5], "deg"},
        {"se_x_mm", r.translation_se_mm[0], "mm"}, {"se_y_mm", r.translation_se_mm[1], "mm"},
        {"se_z_mm", r.translation_se_mm[2], "mm"}, {"se_rx_deg", r.rotation_se_deg[0], "deg"},
        {"se_ry_deg", r.rotation_se_deg[1], "deg"}, {"se_rz_deg", r.rotation_se_deg[2], "deg"}};
    publish_result(success, figures,
                   success ? fmt::format("registered from {} stations", r.stations)
                           : fmt::format("station residual RMS {:.3f} mm above max_position_rms {:.3f} mm",
                                         r.position_rms_mm, *max_position_rms_ * 1e3));
  }

  runtime::InputPort<sensing::TrackerMeasurement>* measurement_;
  runtime::InputPort<actuation::InsertionUnitState>* unit_;
  runtime::Param<std::vector<double>> fixture_mount_, depths_, angles_;
  runtime::Param<double> settle_, max_position_rms_, max_duration_;
  runtime::Param<std::int64_t> min_frames_, frames_per_station_, min_stations_;
  runtime::Param<std::string> registration_file_;

  Eigen::Isometry3d mount_ = Eigen::Isometry3d::Identity();
  std::optional<StationCollector> collector_;
  int planned_ = 0;
  bool done_ = false;
  double start_s_ = -1.0;
  std::uint64_t not_ok_ = 0;
};

}  // namespace pliant::needle_registration

PLIANT_REGISTER_COMPONENT(pliant::needle_registration::NeedleRegistrationComponent, "needle_registration",
                          "Fits the tracker-to-entry registration from a fixture coil at known encoder poses (Ceres)")
