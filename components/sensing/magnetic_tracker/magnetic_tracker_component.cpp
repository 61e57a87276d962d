// magnetic_tracker: NDI Aurora (Combined API) driver component. Polls the device through
// pliant_ndi's NdiDriver at `rate` and publishes one sensing::TrackerMeasurement per tool and
// new device frame, in the task frame (metres, tip position; see tracker_conversion.hpp for
// the registration and tip-offset conventions). MISSING / out-of-volume / disabled tools are
// published with that status and a NaN pose, never as a valid pose. A vanished device is
// reported (log + one TOOL_DISABLED sample per handle) and reconnected with the driver's
// backoff; the process keeps running.
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

// Include order: the Eigen-using library headers come first. The generated *TypeObject.h
// headers (pulled in by pliant_idl_traits.hpp / the runtime) put `using namespace
// eprosima::fastrtps::types;` at global scope, whose greedy operator==(T, const ReturnCode_t&)
// makes Eigen's internal enum comparisons ambiguous when Eigen is parsed after them.
#include "estimation/needle_registration/registration_record.hpp"
#include "sensing/magnetic_tracker/ndi_driver.hpp"
#include "sensing/magnetic_tracker/tracker_conversion.hpp"

#include "pliant/idl/sensing_traits.hpp"
#include "pliant/idl/registry.hpp"
#include "pliant/runtime/main.hpp"

namespace pliant::sensing {

class MagneticTracker : public runtime::Component {
 public:
  MagneticTracker() {
    out_ = &declare_output<TrackerMeasurement>(
        "measurement", "tracker/measurement",
        "tool samples in the task frame: tip position (m), coil axis, status; NaN pose unless TOOL_OK");
    device_ = declare_path_parameter("device", "/dev/ttyUSB0",
                                     "serial device of the tracker (e.g. /dev/serial/by-id/usb-NDI_..., or the "
                                     "bench emulator's symlink /tmp/pliant-aurora-<domain>)");
    baud_ = declare_parameter("baud", 115200,
                              "operating baud rate, switched to with COMM after INIT (9600, 19200, 38400, 57600, "
                              "115200, 230400, 921600)")
                .range(9600, 921600)
                .unit("baud");
    rate_ = declare_parameter("rate", 40.0, "poll rate (the Aurora produces ~40 frames/s)").range(1.0, 1000.0).unit("Hz");
    tool_handle_ = declare_parameter("tool_handle", "auto",
                                     "port handle to track, hex as the device prints it (e.g. 0A); auto = every "
                                     "handle the device reports");
    tip_offset_ = declare_parameter("tip_offset", 0.005,
                                    "distance from the coil centre to the needle tip along the coil axis (+z), as "
                                    "in an NDI tool definition")
                      .range(-0.2, 0.2)
                      .unit("m");
    registration_ = declare_parameter("registration", std::vector<double>(6, 0.0),
                                      "pose of the task frame in the tracker frame: x y z (mm), roll pitch yaw "
                                      "(deg), R = Rz(yaw) Ry(pitch) Rx(roll); measurements are published in the "
                                      "task frame");
    registration_file_ = declare_path_parameter(
        "registration_file", "",
        "registration record measured by the registration procedure (needle_registration.xml); when set it "
        "replaces `registration`; a missing or malformed record stops the configure naming file:line");
    binary_ = declare_parameter("binary", false, "poll with BX (binary replies) instead of TX (text)");
    five_dof_ = declare_parameter("five_dof", true,
                                  "the tools are 5-DOF coils (roll about the axis not measured; only the axis is "
                                  "meaningful)");
    add_periodic("poll", rate_, [this] { poll(); });
  }

 private:
  void on_configure() override {
    std::string why;
    std::vector<double> six = *registration_;
    if (!registration_file_->empty()) {
      try {
        const auto loaded = needle_registration::load_registration_record(*registration_file_);
        six.assign(loaded.record.pose.begin(), loaded.record.pose.end());
        log().info("{}", loaded.summary);
      } catch (const std::invalid_argument& e) {
        throw runtime::ConfigureError(e.what());
      }
    }
    auto reg = tracker::registration_from_parameter(six, &why);
    PLIANT_THROW_UNLESS(reg.has_value(), runtime::ConfigureError, "{}", why);
    registration_value_ = *reg;
    auto handles = tracker::parse_tool_handle(*tool_handle_, &why);
    PLIANT_THROW_UNLESS(handles.has_value(), runtime::ConfigureError, "{}", why);

    ndi::NdiDriverOptions o;
    o.device_path = *device_;
    o.baud = static_cast<int>(*baud_);
    o.poll_rate_hz = *rate_;
    o.tool_handles = *handles;
    o.binary = *binary_;
    PLIANT_THROW_UNLESS(o.IsValid(&why), runtime::ConfigureError, "invalid tracker settings: {}", why);
    driver_.reset();
    driver_ = std::make_unique<ndi::NdiDriver>(o, [this](std::string_view m) { log().info("ndi: {}", m); });
    frames_.clear();
    log().info("tracker on {} at {} baud, {} Hz, {}, handle {}, tip offset {} mm", *device_, *baud_, *rate_,
               *binary_ ? "BX" : "TX", *tool_handle_, *tip_offset_ * 1e3);
  }

  void on_deactivate() override {
    if (!driver_) return;
    const auto& c = driver_->counters();
    log().info("tracker totals: {} polls, {} frames, {} repeated frames skipped, {} non-OK samples, {} garbled, "
               "{} timeouts, {} device losses, {} connects",
               c.polls, c.frames_ok, duplicates_, not_ok_, c.garbled, c.timeouts, c.device_lost, c.connects);
    driver_->disconnect(true);
    was_connected_ = false;
  }
  void on_finalize() override { driver_.reset(); }

  static double steady_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }

  void poll() {
    if (!driver_) return;
    const ndi::PollResult r = driver_->update(std::chrono::steady_clock::now());
    const auto& c = driver_->counters();
    const double t = steady_s();  // log rate limits are for humans: wall (steady) time

    if (driver_->connected() && !was_connected_) {
      was_connected_ = true;
      frames_.clear();
      std::string hs;
      for (int h : driver_->handles()) hs += fmt::format("{:02X} ", h);
      log().info("tracker connected (connect #{}), tracking handles [ {}], firmware: {}", c.connects, hs,
                 driver_->firmware_version().substr(0, driver_->firmware_version().find('\n')));
    }

    switch (r.status) {
      case ndi::PollStatus::kOk:
        publish(r.data);
        break;
      case ndi::PollStatus::kNotConnected:
        if (r.message.rfind("connect failed", 0) == 0 && connect_limiter_.allow(t)) {
          log().warn("{}; retrying in {} ms ({} failed attempts so far)", r.message,
                     driver_->current_backoff().count(), c.connect_failures);
        }
        break;
      case ndi::PollStatus::kDeviceLost:
        log().warn("tracker {}; reconnecting with backoff (losses so far: {})", r.message,
                   c.device_lost);
        publish_device_lost();
        was_connected_ = false;
        break;
      case ndi::PollStatus::kTimeout:
        if (timeout_limiter_.allow(t))
          log().warn("tracker poll timed out: {} ({} timeouts in {} polls)", r.message, c.timeouts, c.polls);
        break;
      case ndi::PollStatus::kDeviceError:
        if (error_limiter_.allow(t))
          log().warn("tracker replied ERROR{:02X}: {} ({} device errors in {} polls)", r.device_error, r.message,
                     c.device_errors, c.polls);
        break;
      case ndi::PollStatus::kGarbled:
        break;  // reported below from the counters (set-up garbles count too)
    }
    if (c.garbled > garbled_reported_ && garble_limiter_.allow(t)) {
      log().warn("dropped {} garbled tracker replies so far (bad CRC {}, truncated {}, malformed {}, unparsable {}; "
                 "{} stale bytes) of {} polls",
                 c.garbled, c.bad_crc, c.truncated, c.malformed, c.unparsable, c.stale_bytes, c.polls);
      garbled_reported_ = c.garbled;
    }
  }

  void fill_common(TrackerMeasurement& m, const tracker::TaskSample& s, std::uint16_t system_status) {
    m.header(make_header("task"));
    m.handle(static_cast<std::uint32_t>(s.handle));
    m.frame_number(s.frame_number);
    m.five_dof(*five_dof_);
    m.port_status(s.port_status);
    m.system_status(system_status);
    switch (s.status) {
      case tracker::SampleStatus::kOk: m.status(TOOL_OK); break;
      case tracker::SampleStatus::kMissing: m.status(TOOL_MISSING); break;
      case tracker::SampleStatus::kOutOfVolume: m.status(TOOL_OUT_OF_VOLUME); break;
      case tracker::SampleStatus::kDisabled: m.status(TOOL_DISABLED); break;
    }
    common::Vector3 p, a;
    p.x(s.tip_position.x()), p.y(s.tip_position.y()), p.z(s.tip_position.z());
    a.x(s.axis.x()), a.y(s.axis.y()), a.z(s.axis.z());
    common::Quaternion q;
    q.w(s.orientation.w()), q.x(s.orientation.x()), q.y(s.orientation.y()), q.z(s.orientation.z());
    m.position(p);
    m.axis(a);
    m.orientation(q);
    m.rms_error(s.rms_error);
  }

  void publish(const ndi::TrackingData& data) {
    for (const auto& f : data.tools) {
      if (!frames_.is_new(f.handle, f.frame_number)) {
        ++duplicates_;  // polled twice within one device frame: not a new sample
        continue;
      }
      const auto s = tracker::to_task_frame(f, registration_value_, *tip_offset_);
      TrackerMeasurement m;
      fill_common(m, s, data.system_status);
      out_->write(m);
      if (s.status != tracker::SampleStatus::kOk) {
        ++not_ok_;
        if (status_limiter_.allow(steady_s()))
          log().warn("tool {:02X} {} (frame {}, port status {:#x}); {} non-OK samples so far", f.handle,
                     ndi::tool_status_name(f.status), f.frame_number, f.port_status, not_ok_);
      }
    }
  }

  void publish_device_lost() {
    for (int h : driver_->handles()) {
      tracker::TaskSample s;
      s.status = tracker::SampleStatus::kDisabled;
      s.handle = h;
      TrackerMeasurement m;
      fill_common(m, s, 0);
      out_->write(m);
    }
    frames_.clear();
  }

  runtime::OutputPort<TrackerMeasurement>* out_;
  runtime::Param<std::string> device_;
  runtime::Param<std::int64_t> baud_;
  runtime::Param<double> rate_;
  runtime::Param<std::string> tool_handle_;
  runtime::Param<double> tip_offset_;
  runtime::Param<std::vector<double>> registration_;
  runtime::Param<std::string> registration_file_;
  runtime::Param<bool> binary_;
  runtime::Param<bool> five_dof_;

  std::unique_ptr<ndi::NdiDriver> driver_;
  tracker::Registration registration_value_;
  tracker::DuplicateFrameFilter frames_;
  tracker::RateLimiter connect_limiter_{10.0}, timeout_limiter_{5.0}, error_limiter_{5.0}, garble_limiter_{5.0},
      status_limiter_{5.0};
  std::uint64_t garbled_reported_ = 0;
  std::uint64_t duplicates_ = 0;
  std::uint64_t not_ok_ = 0;
  bool was_connected_ = false;
};

}  // namespace pliant::sensing

PLIANT_REGISTER_COMPONENT(pliant::sensing::MagneticTracker, "magnetic_tracker",
                          "NDI Aurora driver: tool samples in the task frame (tip position, m)")
