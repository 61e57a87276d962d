// force_observer: the seed's sensor model (eqs. 1-5) as a real ATI Net F/T client. Reads RDT
// records over UDP, maps counts to N / N*m with the device's own calibration (TCP query),
// timestamps them from ft_sequence, aligns them with the wrist IMU and the arm state (delay
// compensation), identifies the hand payload by least squares while the hand is open (the
// no-contact calibration motion), then publishes the contact wrench the hand applies to the
// object, in the object frame (Ad_g^T), averaged over `window` samples, with a covariance.
// Algorithms: wrench_observer.hpp; wire formats: netft/netft_protocol.hpp.
#include <cmath>
#include <deque>
#include <memory>
#include <optional>

#include "models/fem/tet_mesh.hpp"
#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/foam_bench_traits.hpp"
#include "pliant/runtime/main.hpp"
#include "sensing/force_observer/frames.hpp"
#include "sensing/force_observer/netft/netft_client.hpp"
#include "sensing/force_observer/wrench_observer.hpp"

namespace pliant::force_observer {

namespace {
using runtime::worth_logging;
common::Vector3 v3(const Eigen::Vector3d& v) {
  common::Vector3 o;
  o.x(v.x());
  o.y(v.y());
  o.z(v.z());
  return o;
}
Eigen::Vector3d ev(const common::Vector3& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

class ForceObserver : public runtime::Component {
 public:
  ForceObserver() {
    arm_in_ = &declare_input<actuation::ArmState>("arm_state", "arm/state", "arm encoders + flange kinematics", "sensor");
    imu_in_ = &declare_input<sensing::ImuSample>("imu", "arm/imu", "wrist IMU", "sensor");
    command_in_ = &declare_input<sensing::ForceObserverCommand>("command", "force_observer/command",
                                                                "tare / identify requests");
    wrench_out_ = &declare_output<sensing::ContactWrench>(
        "contact_wrench", "foam/contact_wrench", "wrench the hand applies to the object, object frame", "sensor");
    grasp_out_ = &declare_output<common::PoseStamped>(
        "grasp_pose", "foam/grasp_pose",
        "kinematic grasp frame in the object frame (rest: the object's grasp point, hand z into the top face), "
        "once the hand has closed; one per published wrench, same stamp",
        "sensor");
    payload_out_ = &declare_output<common::VectorStamped>(
        "payload", "force_observer/payload",
        "identified payload: mass kg, com x y z m (sensor frame), mass SE kg, force residual RMS N, samples");

    host_ = declare_parameter("netft_host", "127.0.0.1", "Net F/T address (numeric IPv4)");
    port_ = declare_parameter("netft_port", 49152, "Net F/T RDT UDP port").range(1, 65535);
    tcp_port_ = declare_parameter("netft_tcp_port", 49151, "Net F/T calibration TCP port").range(1, 65535);
    internal_rate_ = declare_parameter("internal_rate", 7000.0, "Net F/T ft_sequence rate (device spec)")
                         .range(1.0, 1e5)
                         .unit("Hz");
    ft_delay_ = declare_parameter("ft_delay", 0.002, "F/T signal-chain delay (device spec: one record)")
                    .range(0.0, 0.1)
                    .unit("s");
    imu_delay_ = declare_parameter("imu_delay", 0.004, "IMU sample age at publication (device spec)")
                     .range(0.0, 0.1)
                     .unit("s");
    acceleration_source_ = declare_parameter("acceleration_source", "imu",
                                             "specific force at the sensor from the IMU, or from the arm kinematics "
                                             "(gravity from the flange orientation + differentiated velocity)")
                               .choices({"imu", "kinematics"});
    window_ = declare_parameter("window", 50, "moving-average window (seed: 50 samples, 0.1 s at 500 Hz)").range(1, 5000);
    still_hold_ = declare_parameter("still_hold", 0.0,
                                    "drift compensation: once the arm (flange twist) has been still for this long, "
                                    "the wrench is held at its value then and any change while still goes into "
                                    "the offset (a rigid grasp that does not move cannot change the contact); "
                                    "0: off")
                      .range(0.0, 100.0)
                      .unit("s");
    still_speed_ = declare_parameter("still_speed", 2e-4, "still_hold: flange speed below which the arm is still")
                       .range(0.0, 1.0)
                       .unit("m/s");
    still_rate_ = declare_parameter("still_rate", 2e-3, "still_hold: flange angular rate below which the arm is still")
                      .range(0.0, 10.0)
                      .unit("rad/s");
    still_guard_ = declare_parameter("still_guard", 0.05,
                                     "still_hold: when the arm moves again, the offset taken over this last span is "
                                     "given back (the arm state reports a start a few samples after the sensor feels "
                                     "it: the first motion's inertia and contact change are not drift)")
                       .range(0.0, 10.0)
                       .unit("s");
    force_drift_ = declare_parameter("force_drift", 0.0,
                                     "offset drift of the force channels, random walk per axis (device "
                                     "specification); > 0 adds its variance since the payload identification (or "
                                     "the last tare) to the published covariance, through Ad_g^T: the object-frame "
                                     "covariance then says which combinations the drift reaches (not the torque "
                                     "about the sensor); 0: off")
                       .range(0.0, 1.0)
                       .unit("N/sqrt(s)");
    torque_drift_ = declare_parameter("torque_drift", 0.0, "the same for the torque channels (with force_drift)")
                        .range(0.0, 1.0)
                        .unit("N*m/sqrt(s)");
    poll_rate_ = declare_parameter("poll_rate", 1000.0, "socket poll rate").range(10.0, 10000.0).unit("Hz");
    stale_timeout_ = declare_parameter("stale_timeout", 0.1, "no record for this long: the stream is stale")
                         .range(0.005, 10.0)
                         .unit("s");
    alignment_wait_ = declare_parameter("alignment_wait", 0.05,
                                        "a record waits this long for IMU / arm samples covering its time")
                          .range(0.001, 1.0)
                          .unit("s");
    min_samples_ = declare_parameter("min_calibration_samples", 1000, "payload identification needs this many")
                       .range(10, 10000000);
    object_ = declare_parameter("object", "bar", "seed object: its grasp patch centre defines the object frame")
                  .choices({"bar", "block"});
    sensor_in_flange_ = declare_parameter("sensor_in_flange", std::vector<double>{0, 0, 0.04, 0, 180, 0},
                                          "F/T sensor frame on the flange (mount design)");
    imu_in_sensor_ = declare_parameter("imu_in_sensor", std::vector<double>{0.03, 0.0, -0.02, 0, 0, 90},
                                       "IMU frame in the sensor frame (mount design)");
    grasp_in_flange_ = declare_parameter("grasp_in_flange", std::vector<double>{0.055, 0.02, 0.39, 0, 0, 0},
                                         "hand grasp frame on the flange (hand design)");

    add_periodic("poll", poll_rate_, [this] { poll(); });
    add_on_sample("arm_state", *arm_in_, [this](const actuation::ArmState& s) { on_arm(s); });
    add_on_sample("imu", *imu_in_, [this](const sensing::ImuSample& s) { on_imu(s); });
    add_on_sample("command", *command_in_, [this](const sensing::ForceObserverCommand& c) { on_command(c); });
  }

 private:
  struct Pending {
    double t = 0;
    Vector6d raw;
  };

  void on_configure() override {
    try {
      T_fs_ = pose_from_xyz_rpy_deg(*sensor_in_flange_);
      T_si_ = pose_from_xyz_rpy_deg(*imu_in_sensor_);
      T_fg_ = pose_from_xyz_rpy_deg(*grasp_in_flange_);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(fmt::format("mount poses: {}", e.what()));
    }
    // The object frame from the object's design geometry: the grasp frame sits at the grasp
    // triangle's centroid, z into the top face.
    const fem::BoxObject obj = fem::make_object(*object_, 1);
    Eigen::Vector3d gc = Eigen::Vector3d::Zero();
    for (int g : obj.grasp_nodes) gc += obj.mesh.nodes[g] / 3.0;
    T_og_.setIdentity();
    T_og_.translation() = gc;
    T_og_.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    netft::ClientOptions co;
    co.host = *host_;
    co.rdt_port = static_cast<std::uint16_t>(*port_);
    co.tcp_port = static_cast<std::uint16_t>(*tcp_port_);
    std::string why;
    PLIANT_THROW_UNLESS(co.IsValid(&why), runtime::ConfigureError, "netft: {}", why);
    try {
      client_ = std::make_unique<netft::Client>(co);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(e.what());
    }
    ma_ = MovingAverage(static_cast<std::size_t>(*window_));
    PayloadIdentifierOptions po;
    po.min_samples = static_cast<std::size_t>(*min_samples_);
    identifier_ = PayloadIdentifier(po);
  }

  void on_activate() override { next_connect_ = now_s(); }

  void on_deactivate() override {
    if (client_ && streaming_) client_->send(netft::Command::kStop);
    streaming_ = false;
  }

  void on_finalize() override {
    if (!client_) return;
    const auto& c = client_->counters();
    log().info("finalized: {} records, {} malformed, {} lost in {} gaps, {} out of order, {} not aligned, {} "
               "non-finite, {} published, {} stale episodes",
               c.records, c.malformed, c.lost, c.gaps, c.out_of_order, unaligned_, nonfinite_, published_, stale_count_);
  }

  // ---- inputs ---------------------------------------------------------------------------
  void on_arm(const actuation::ArmState& s) {
    const auto& o = s.flange().orientation();
    Eigen::Quaterniond q(o.w(), o.x(), o.y(), o.z());
    if (q.coeffs().dot(last_q_.coeffs()) < 0) q.coeffs() = -q.coeffs();  // continuous sign for interpolation
    last_q_ = q;
    Eigen::VectorXd x(14);
    x << ev(s.flange().position()), q.w(), q.x(), q.y(), q.z(), ev(s.flange_twist().linear()),
        ev(s.flange_twist().angular()), s.grasped() ? 1.0 : 0.0;
    if (!arm_.push(1e-9 * static_cast<double>(s.header().stamp_ns()), x) && worth_logging(arm_.rejected()))
      log().warn("arm_state sample refused (non-finite or out of order; {} so far)", arm_.rejected());
  }

  void on_imu(const sensing::ImuSample& s) {
    Eigen::VectorXd x(6);
    x << ev(s.linear_acceleration()), ev(s.angular_velocity());
    const double t = 1e-9 * static_cast<double>(s.header().stamp_ns()) - *imu_delay_;
    if (!imu_.push(t, x) && worth_logging(imu_.rejected()))
      log().warn("imu sample refused (non-finite or out of order; {} so far)", imu_.rejected());
  }

  void on_command(const sensing::ForceObserverCommand& c) {
    if (c.action() == "tare") {
      if (ma_.size() == 0) {
        log().warn("tare requested before any contact wrench: ignored");
        return;
      }
      tare_ = ma_.mean();  // the raw mean: the output is zero from here (a second tare was added to the first)
      drift_.setZero();
      drift_history_.clear();
      holding_ = false;  // a hold from before the tare would hold a pre-tare wrench
      still_since_ = -1.0;
      drift_since_ = -1.0;  // the drift's variance restarts at the next sample
      ma_.clear();
      window_t_.clear();
      log().info("tare: contact wrench zeroed (offset now F = ({:.3f}, {:.3f}, {:.3f}) N)", tare_(0), tare_(1), tare_(2));
    } else if (c.action() == "identify") {
      identifier_.clear();
      payload_.reset();
      log().info("payload identification restarted");
    } else {
      log().warn("unknown command action '{}' (tare | identify)", c.action());
    }
  }

  // ---- the device -----------------------------------------------------------------------
  void connect() {
    try {
      cal_ = client_->read_calibration();
    } catch (const std::exception& e) {
      if (worth_logging(++connect_failures_)) log().warn("{} (retrying every 0.5 s; {} tries)", e.what(), connect_failures_);
      next_connect_ = now_s() + 0.5;
      return;
    }
    log().info("Net F/T at {}:{}: {} counts/N, {} counts/N*m", *host_, *port_, cal_.counts_per_force,
               cal_.counts_per_torque);
    have_cal_ = true;
    start_stream();
  }

  void start_stream() {
    if (!client_->send(netft::Command::kStartRealtime)) {
      log().warn("start request failed: {}", client_->last_error());
      return;
    }
    streaming_ = true;
    anchored_ = false;
    last_rx_ = now_s();
  }

  void poll() {
    const double now = now_s();
    if (!have_cal_) {
      if (now >= next_connect_) connect();
      return;
    }
    const auto before = client_->counters();
    client_->poll([&](const netft::Record& r) { on_record(r, now); }, 2000);
    const auto& c = client_->counters();
    if (c.malformed != before.malformed && worth_logging(c.malformed))
      log().warn("malformed datagram dropped: {} ({} so far)", client_->last_malformed(), c.malformed);
    if (c.gaps != before.gaps && worth_logging(c.gaps))
      log().warn("RDT sequence jump: {} records lost in {} gaps so far", c.lost, c.gaps);
    if (c.out_of_order != before.out_of_order && worth_logging(c.out_of_order))
      log().warn("out-of-order RDT record dropped ({} so far)", c.out_of_order);
    if (c.records != before.records) {
      if (stale_) {
        // The window would average across the gap: refill it (invalid until full).
        ma_.clear();
        window_t_.clear();
        log().info("RDT stream resumed after {:.3f} s", now - last_rx_);
      }
      stale_ = false;
      last_rx_ = now;
    } else if (streaming_ && now - last_rx_ > *stale_timeout_) {
      if (!stale_) {
        stale_ = true;
        ++stale_count_;
        log().warn("RDT stream stale: no record for {:.3f} s (episode {}); the contact wrench is invalid until "
                   "it resumes",
                   now - last_rx_, stale_count_);
        publish_invalid();
      }
      if (now - last_request_ > *stale_timeout_) {
        last_request_ = now;
        client_->send(netft::Command::kStartRealtime);  // the device may have restarted
        anchored_ = false;
      }
    }
    process_pending(now);
  }

  void on_record(const netft::Record& r, double now) {
    // Time of the record from ft_sequence (device clock), anchored to the earliest arrival.
    if (!anchored_) {
      anchored_ = true;
      anchor_t_ = now;
      anchor_seq_ = r.ft_sequence;
    }
    double t = anchor_t_ + static_cast<double>(netft::sequence_step(anchor_seq_, r.ft_sequence)) / *internal_rate_;
    if (t > now) {
      anchor_t_ -= t - now;
      t = now;
    } else if (now - t > 0.5) {
      anchor_t_ = now;  // the device clock jumped (restart): re-anchor
      anchor_seq_ = r.ft_sequence;
      t = now;
    }
    const auto si = netft::to_si(r.counts, cal_);
    Pending p;
    p.t = t - *ft_delay_;
    for (int k = 0; k < 6; ++k) p.raw(k) = si[k];
    pending_.push_back(p);
  }

  bool motion_at(double t, SensorMotion* m, Eigen::Isometry3d* T_bs, bool* grasped) const {
    const double h = 0.002;
    Eigen::VectorXd a, am, ap;
    if (!arm_.at(t, &a) || !arm_.at(t + h, &ap)) return false;
    const bool central = arm_.at(t - h, &am);
    if (!central) am = a;
    const double span = central ? 2 * h : h;
    Eigen::Quaterniond q(a(3), a(4), a(5), a(6));
    q.normalize();
    Eigen::Isometry3d T_bf = Eigen::Isometry3d::Identity();
    T_bf.linear() = q.toRotationMatrix();
    T_bf.translation() = a.head<3>();
    *T_bs = T_bf * T_fs_;
    const Eigen::Matrix3d R = T_bs->linear();
    const Eigen::Vector3d w = a.segment<3>(10);
    const Eigen::Vector3d alpha = (ap.segment<3>(10) - am.segment<3>(10)) / span;
    m->omega = R.transpose() * w;
    m->alpha = R.transpose() * alpha;
    *grasped = a(13) > 0.5;
    if (*acceleration_source_ == "imu") {
      Eigen::VectorXd imu;
      if (!imu_.at(t, &imu)) return false;
      m->specific_force = specific_force_at_sensor(imu.head<3>(), T_si_.linear(), T_si_.translation(), m->omega,
                                                   m->alpha);
    } else {
      auto vs = [&](const Eigen::VectorXd& x) {
        Eigen::Quaterniond qq(x(3), x(4), x(5), x(6));
        qq.normalize();
        return Eigen::Vector3d(x.segment<3>(7) + x.segment<3>(10).cross(qq * T_fs_.translation()));
      };
      const Eigen::Vector3d acc = (vs(ap) - vs(am)) / span;
      m->specific_force = R.transpose() * (acc - Eigen::Vector3d(0, 0, -9.81));
    }
    return true;
  }

  void process_pending(double now) {
    while (!pending_.empty()) {
      const Pending& p = pending_.front();
      SensorMotion m;
      Eigen::Isometry3d T_bs;
      bool grasped = false;
      if (!motion_at(p.t, &m, &T_bs, &grasped)) {
        if (now - p.t > *alignment_wait_ || arm_.oldest() > p.t) {
          ++unaligned_;
          if (worth_logging(unaligned_))
            log().warn("F/T record at {:.3f} s dropped: no arm/IMU samples cover it ({} so far)", p.t, unaligned_);
          pending_.pop_front();
          continue;
        }
        return;  // wait for the IMU / arm samples
      }
      if (!p.raw.allFinite()) {
        ++nonfinite_;
        pending_.pop_front();
        continue;
      }
      handle(p, m, T_bs, grasped);
      pending_.pop_front();
    }
  }

  void handle(const Pending& p, const SensorMotion& m, const Eigen::Isometry3d& T_bs, bool grasped) {
    if (!payload_) {
      if (!grasped) {
        identifier_.add(m, p.raw);
        return;
      }
      // The hand has closed: the no-contact motion is over.
      try {
        payload_ = identifier_.solve();
      } catch (const std::runtime_error& e) {
        if (!identification_failed_)
          log().error("{}: no contact wrench until the hand is opened and a calibration motion is made", e.what());
        identification_failed_ = true;
        return;
      }
      identification_failed_ = false;
      T_bo_ = T_bs * T_fs_.inverse() * T_fg_ * T_og_.inverse();
      have_object_ = true;
      log().info("payload identified from {} samples: mass {:.4f} kg (SE {:.2g}), com ({:.1f}, {:.1f}, {:.1f}) mm, "
                 "bias F ({:.3f}, {:.3f}, {:.3f}) N, residual {:.4f} N / {:.5f} N*m; object frame at ({:.3f}, "
                 "{:.3f}, {:.3f}) m",
                 payload_->samples, payload_->mass, std::sqrt(payload_->covariance(0, 0)), 1e3 * payload_->com.x(),
                 1e3 * payload_->com.y(), 1e3 * payload_->com.z(), payload_->bias(0), payload_->bias(1),
                 payload_->bias(2), payload_->residual_force_rms, payload_->residual_torque_rms,
                 T_bo_.translation().x(), T_bo_.translation().y(), T_bo_.translation().z());
      publish_payload();
    }
    if (!have_object_) return;
    // eq. 3: F_c = F_meas - b - F_nc (object on hand, sensor frame); eq. 5: to the object frame;
    // the hand's wrench on the object is its negative.
    const Vector6d contact_s = p.raw - payload_->bias - payload_->wrench(m);
    const Matrix6d X = wrench_adjoint_transpose(T_bo_.inverse() * T_bs);
    const Vector6d w_o = -(X * contact_s);
    ma_.push(w_o);
    window_t_.push_back(p.t);
    while (window_t_.size() > ma_.size()) window_t_.pop_front();
    Vector6d mean = ma_.mean() - tare_;
    if (*still_hold_ > 0.0) {
      Eigen::VectorXd a;
      const bool still = arm_.at(p.t, &a) && a.segment<3>(7).norm() < *still_speed_ &&
                         a.segment<3>(10).norm() < *still_rate_;
      if (!still) {
        still_since_ = -1.0;
        if (holding_) {
          const Vector6d back = drift_ - drift_history_.front().second;
          drift_ = drift_history_.front().second;
          log().info("arm moving: hold released (offset drift taken so far F = ({:.4f}, {:.4f}, {:.4f}) N; the last "
                     "{:.3f} s, F ({:.4f}, {:.4f}, {:.4f}) N, given back)",
                     drift_(0), drift_(1), drift_(2), *still_guard_, back(0), back(1), back(2));
        }
        drift_history_.clear();
        holding_ = false;
      } else if (still_since_ < 0.0) {
        still_since_ = p.t;
      }
      mean -= drift_;
      if (still && ma_.full() && p.t - still_since_ >= *still_hold_) {
        if (!holding_) {
          held_ = mean;
          holding_ = true;
          drift_history_.emplace_back(p.t, drift_);
          ++holds_;
          if (worth_logging(holds_)) log().info("arm still for {:.1f} s: wrench held ({} holds)", *still_hold_, holds_);
        }
        drift_ += mean - held_;  // what changes while nothing moves is the sensor's offset
        mean = held_;
        drift_history_.emplace_back(p.t, drift_);
        while (drift_history_.size() > 1 && drift_history_[1].first <= p.t - *still_guard_) drift_history_.pop_front();
      }
    }
    // The average describes the mean time of its samples (the window centre: for a linear
    // trend it equals the wrench then); the stamp says so, 49 ms behind the newest sample.
    double t_mean = 0.0;
    for (double ti : window_t_) t_mean += ti;
    t_mean /= static_cast<double>(window_t_.size());
    const auto A = payload_->regressor(m);
    Matrix6d cov = ma_.sample_covariance() / static_cast<double>(std::max<std::size_t>(1, ma_.size())) +
                   X * A * payload_->covariance * A.transpose() * X.transpose();
    if (*force_drift_ > 0.0 || *torque_drift_ > 0.0) {
      // The offset's random walk since the bias was last known (identification or tare): its
      // variance grows linearly, independently per sensor channel; Ad_g^T correlates it in the
      // object frame (a force offset is a torque offset about any point but the sensor).
      if (drift_since_ < 0.0) drift_since_ = p.t;
      const double tau = std::max(p.t - drift_since_, 1.0 / *internal_rate_);
      Vector6d q;
      q << Eigen::Vector3d::Constant(*force_drift_ * *force_drift_ * tau),
          Eigen::Vector3d::Constant(*torque_drift_ * *torque_drift_ * tau);
      cov += X * q.asDiagonal() * X.transpose();
    }
    sensing::ContactWrench out;
    auto h = make_header("object");
    h.stamp_ns(static_cast<std::int64_t>(std::llround(t_mean * 1e9)));
    out.header(h);
    out.wrench().force(v3(mean.head<3>()));
    out.wrench().torque(v3(mean.tail<3>()));
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) out.covariance()[6 * r + c] = cov(r, c);
    out.valid(!stale_ && ma_.full());
    out.dropped(static_cast<std::uint32_t>(dropped()));
    wrench_out_->write(out);
    ++published_;
    // The grasp pose from the arm kinematics, in the object frame, at the same time.
    const Eigen::Isometry3d T_og = T_bo_.inverse() * T_bs * T_fs_.inverse() * T_fg_;
    common::PoseStamped g;
    auto hg = h;
    hg.stamp_ns(static_cast<std::int64_t>(std::llround(p.t * 1e9)));  // the pose is the newest sample's
    g.header(hg);
    g.pose().position(v3(T_og.translation()));
    const Eigen::Quaterniond q(T_og.linear());
    g.pose().orientation().w(q.w());
    g.pose().orientation().x(q.x());
    g.pose().orientation().y(q.y());
    g.pose().orientation().z(q.z());
    grasp_out_->write(g);
  }

  std::uint64_t dropped() const {
    const auto& c = client_->counters();
    return c.malformed + c.lost + c.out_of_order + unaligned_ + nonfinite_;
  }

  void publish_invalid() {
    sensing::ContactWrench out;
    out.header(make_header("object"));
    out.valid(false);
    out.dropped(static_cast<std::uint32_t>(dropped()));
    wrench_out_->write(out);
  }

  void publish_payload() {
    common::VectorStamped v;
    v.header(make_header("sensor"));
    v.data({payload_->mass, payload_->com.x(), payload_->com.y(), payload_->com.z(),
            std::sqrt(payload_->covariance(0, 0)), payload_->residual_force_rms,
            static_cast<double>(payload_->samples)});
    payload_out_->write(v);
  }

  runtime::InputPort<actuation::ArmState>* arm_in_;
  runtime::InputPort<sensing::ImuSample>* imu_in_;
  runtime::InputPort<sensing::ForceObserverCommand>* command_in_;
  runtime::OutputPort<sensing::ContactWrench>* wrench_out_;
  runtime::OutputPort<common::VectorStamped>* payload_out_;
  runtime::OutputPort<common::PoseStamped>* grasp_out_;
  runtime::Param<std::string> host_, acceleration_source_, object_;
  runtime::Param<std::int64_t> port_, tcp_port_, window_, min_samples_;
  runtime::Param<double> internal_rate_, ft_delay_, imu_delay_, poll_rate_, stale_timeout_, alignment_wait_;
  runtime::Param<std::vector<double>> sensor_in_flange_, imu_in_sensor_, grasp_in_flange_;

  std::unique_ptr<netft::Client> client_;
  netft::Calibration cal_;
  bool have_cal_ = false, streaming_ = false, stale_ = false, anchored_ = false, have_object_ = false,
       identification_failed_ = false;
  double next_connect_ = 0, last_rx_ = 0, last_request_ = -1e9, anchor_t_ = 0;
  std::uint32_t anchor_seq_ = 0;
  std::uint64_t connect_failures_ = 0, unaligned_ = 0, nonfinite_ = 0, published_ = 0, stale_count_ = 0;
  std::deque<Pending> pending_;
  std::deque<double> window_t_;  // times of the samples in ma_
  TimedBuffer arm_{2.0}, imu_{2.0};
  Eigen::Quaterniond last_q_ = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d T_fs_, T_si_, T_fg_, T_og_, T_bo_ = Eigen::Isometry3d::Identity();
  MovingAverage ma_{50};
  PayloadIdentifier identifier_;
  std::optional<Payload> payload_;
  Vector6d tare_ = Vector6d::Zero();
  // still_hold: offset drift taken while the arm is still, the held wrench.
  runtime::Param<double> still_hold_, still_speed_, still_rate_, still_guard_, force_drift_, torque_drift_;
  double drift_since_ = -1.0;  // time the drift variance counts from (-1: the next sample)
  Vector6d drift_ = Vector6d::Zero(), held_ = Vector6d::Zero();
  // still_hold: (sample time, offset) while holding, the front the newest at or before
  // still_guard ago (or the offset before the hold).
  std::deque<std::pair<double, Vector6d>> drift_history_;
  double still_since_ = -1.0;
  bool holding_ = false;
  std::uint64_t holds_ = 0;
};

}  // namespace pliant::force_observer

PLIANT_REGISTER_COMPONENT(pliant::force_observer::ForceObserver, "force_observer",
                          "ATI Net F/T RDT client: payload identification, gravity/inertia compensation, contact "
                          "wrench in the object frame with covariance")
