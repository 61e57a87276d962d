// foam_bench: the seed-002 rig in one process. Truth foam (FoamTruth: neo-Hookean + viscous
// branch on a fine mesh) clamped on its rig, a KUKA LWR 4+ under an EE twist interface holding
// a hand (rigid payload) with an ATI Net F/T at the wrist (emulated on loopback UDP/TCP) and a
// wrist IMU. The hand closes on the object's grasp patch on request. Everything runs at a fixed
// step on the deployment clock. Model and choices: docs/foam_bench.md.
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <random>

#include "hwsim/foam_bench/foam_truth.hpp"
#include "hwsim/foam_bench/lwr_arm.hpp"
#include "hwsim/foam_bench/netft_emulator.hpp"
#include "pliant/idl/blind_fem_traits.hpp"
#include "pliant/idl/foam_bench_traits.hpp"
#include "pliant/runtime/main.hpp"
#include "sensing/force_observer/frames.hpp"

namespace pliant::hwsim {

namespace {
using force_observer::pose_from_xyz_rpy_deg;
using runtime::worth_logging;
using Vec6 = Eigen::Matrix<double, 6, 1>;

common::Vector3 v3(const Eigen::Vector3d& v) {
  common::Vector3 o;
  o.x(v.x());
  o.y(v.y());
  o.z(v.z());
  return o;
}
}  // namespace

class FoamBench : public runtime::Component {
 public:
  FoamBench() {
    declare_role(runtime::Role::kBench);
    ee_cmd_ = &declare_input<common::TwistStamped>(
        "ee_cmd_vel", "arm/ee_cmd_vel", "grasp-frame twist command in the base frame (J+ resolved)", "sensor");
    hand_cmd_ = &declare_input<actuation::HandCommand>("hand_command", "hand/command", "close / open the hand");
    arm_state_ = &declare_output<actuation::ArmState>("arm_state", "arm/state",
                                                      "joint encoders + the controller's flange kinematics", "sensor");
    imu_ = &declare_output<sensing::ImuSample>("imu", "arm/imu", "wrist IMU (accelerometer + gyro)", "sensor");
    truth_wrench_ = &declare_output<common::WrenchStamped>(
        "truth_wrench", "truth/foam/contact_wrench",
        "TRUTH: wrench the hand applies to the object, object frame, torque about its origin", "sensor");
    truth_mesh_ = &declare_output<estimation::FemMeshState>("truth_mesh", "truth/foam/mesh",
                                                            "TRUTH: the fine truth mesh (its own node order)");
    truth_material_ = &declare_output<estimation::FemMaterial>(
        "truth_material", "truth/foam/material", "TRUTH: drawn long-term small-strain E, nu, density");

    object_ = declare_parameter("object", "bar", "seed Table 1 object").choices({"bar", "block"});
    material_ = declare_parameter("material", "soft", "seed Table 2 foam: soft = Bultex 26, hard = HR 45")
                    .choices({"soft", "hard"});
    seed_ = declare_parameter("seed", 1, "run randomness: E draw (seed), sensor noise and offsets (seed + 1)").min(0);
    noise_seed_ = declare_parameter("noise_seed", -1,
                                    "sensor noise and offsets only (-1: seed + 1): repeated trials on one foam sample "
                                    "(the same E draw) with fresh noise")
                      .min(-1);
    e_scatter_ = declare_parameter("youngs_scatter", 0.08, "run-to-run relative SD of E (lognormal)").range(0.0, 0.5);
    refine_ = declare_parameter("refine", 2, "truth mesh refinement (elements x refine^3)").range(2, 4);
    prony_g_ = declare_parameter("viscous_ratio", 0.25, "viscous branch modulus ratio g (E_inst = E (1 + g))")
                   .range(0.0, 2.0);
    prony_tau_ = declare_parameter("viscous_time", 0.6, "viscous branch relaxation time").range(0.01, 100.0).unit("s");
    sensor_rate_ = declare_parameter("sensor_rate", 500.0, "F/T, IMU and arm-state rate = arm step rate")
                       .range(50.0, 2000.0)
                       .unit("Hz");
    fem_rate_ = declare_parameter("fem_rate", 100.0, "truth FEM step rate (divides sensor_rate)")
                    .range(10.0, 500.0)
                    .unit("Hz");
    mesh_rate_ = declare_parameter("mesh_rate", 10.0, "truth mesh publication rate").range(0.1, 100.0).unit("Hz");
    grasp_point_ = declare_parameter("grasp_point", std::vector<double>{0.5, 0.0, 0.2},
                                     "where the rig puts the grasp patch centre, base frame")
                       .unit("m");
    object_yaw_ = declare_parameter("object_yaw", 90.0, "object frame yaw about the base z axis").unit("deg");
    q_nominal_ = declare_parameter("q_nominal", std::vector<double>{0, -15, 0, 80, 0, -85, 80},
                                   "joint configuration the grasp IK starts from")
                     .unit("deg");
    grasp_in_flange_ = declare_parameter("grasp_in_flange", std::vector<double>{0.055, 0.02, 0.39, 0, 0, 0},
                                         "hand grasp frame on the flange (seed: link7 + (0.055, 0.02, 0.39))");
    sensor_in_flange_ = declare_parameter("sensor_in_flange", std::vector<double>{0, 0, 0.04, 0, 180, 0},
                                          "F/T sensor frame on the flange (seed: +0.04 m z, pi in pitch)");
    imu_in_sensor_ = declare_parameter("imu_in_sensor", std::vector<double>{0.03, 0.0, -0.02, 0, 0, 90},
                                       "IMU frame in the sensor frame");
    hand_mass_ = declare_parameter("hand_mass", 4.3, "hand payload mass (Shadow hand)").range(0.0, 20.0).unit("kg");
    hand_com_ = declare_parameter("hand_com", std::vector<double>{0.004, 0.012, -0.13},
                                  "hand centre of mass in the sensor frame")
                    .unit("m");
    hand_inertia_ = declare_parameter("hand_inertia", std::vector<double>{0.030, 0.032, 0.008},
                                      "hand principal inertia about its COM (sensor axes)")
                        .unit("kg*m^2");
    netft_host_ = declare_parameter("netft_host", "127.0.0.1", "Net F/T emulator bind address (loopback)");
    netft_port_ = declare_parameter("netft_port", 49152, "Net F/T RDT UDP port").range(0, 65535);
    netft_tcp_port_ = declare_parameter("netft_tcp_port", 49151, "Net F/T calibration TCP port").range(0, 65535);
    const NetFtEmulatorOptions ft;
    force_noise_ = declare_parameter("force_noise", ft.force_noise, "F/T force noise SD").range(0.0, 10.0).unit("N");
    torque_noise_ = declare_parameter("torque_noise", ft.torque_noise, "F/T torque noise SD").range(0.0, 1.0).unit("N*m");
    force_drift_ = declare_parameter("force_drift", ft.force_drift, "F/T offset random walk").range(0.0, 1.0).unit("N/sqrt(s)");
    force_offset_ = declare_parameter("force_offset", ft.force_offset, "F/T power-on offset bound").range(0.0, 50.0).unit("N");
    imu_accel_noise_ = declare_parameter("imu_accel_noise", 0.02, "accelerometer noise SD").range(0.0, 10.0).unit("m/s^2");
    imu_accel_bias_ = declare_parameter("imu_accel_bias", 0.05, "accelerometer bias bound per axis").range(0.0, 5.0).unit("m/s^2");
    imu_gyro_noise_ = declare_parameter("imu_gyro_noise", 0.003, "gyro noise SD").range(0.0, 1.0).unit("rad/s");
    imu_latency_ = declare_parameter("imu_latency", 0.004, "IMU sample age at publication").range(0.0, 0.1).unit("s");
    fault_short_every_ = declare_parameter("netft_fault_short_every", 0,
                                           "fault: every n-th RDT record is sent as a 20-byte datagram (0: off)")
                             .range(0, 1e9);
    fault_gap_every_ = declare_parameter("netft_fault_gap_every", 0, "fault: every n-th RDT record is lost (0: off)")
                           .range(0, 1e9);
    fault_stall_ = declare_parameter("netft_fault_stall", std::vector<double>{0.0, 0.0},
                                     "fault: the Net F/T sends nothing from t0 for d seconds: 't0 d' (d 0: off)")
                       .unit("s");
    command_timeout_ = declare_parameter("command_timeout", 0.2, "no ee_cmd_vel this long: the arm stops")
                           .range(0.01, 10.0)
                           .unit("s");

    add_on_sample("ee_cmd_vel", *ee_cmd_, [this](const common::TwistStamped& c) { on_twist(c); });
    add_on_sample("hand_command", *hand_cmd_, [this](const actuation::HandCommand& c) { on_hand(c); });
    add_periodic("physics", sensor_rate_, [this] { physics(); });
    add_periodic("truth_mesh", mesh_rate_, [this] { publish_mesh(); });
    add_periodic("truth_material", 1.0, [this] { publish_material(); });
  }

 private:
  void on_configure() override {
    // Seed Table 2 (E long-term small-strain, drawn per run), nu 0.15, densities.
    const double e_table = *material_ == "soft" ? 9000.0 : 18500.0;
    FoamTruthOptions fo;
    fo.object = *object_;
    fo.refine = static_cast<int>(*refine_);
    fo.material = table_foam(*material_, static_cast<std::uint64_t>(*seed_), *e_scatter_);
    const double draw = fo.material.youngs_modulus / e_table;
    fo.material.prony_g = *prony_g_;
    fo.material.prony_tau = *prony_tau_;
    const double steps_per_fem = *sensor_rate_ / *fem_rate_;
    PLIANT_THROW_UNLESS(std::abs(steps_per_fem - std::round(steps_per_fem)) < 1e-9, runtime::ConfigureError,
                        "fem_rate {} Hz must divide sensor_rate {} Hz", *fem_rate_, *sensor_rate_);
    fem_every_ = static_cast<int>(std::round(steps_per_fem));
    dt_ = 1.0 / *sensor_rate_;
    try {
      T_fg_ = pose_from_xyz_rpy_deg(*grasp_in_flange_);
      T_fs_ = pose_from_xyz_rpy_deg(*sensor_in_flange_);
      T_si_ = pose_from_xyz_rpy_deg(*imu_in_sensor_);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(fmt::format("mount poses: {}", e.what()));
    }
    PLIANT_THROW_UNLESS(grasp_point_->size() == 3 && hand_com_->size() == 3 && hand_inertia_->size() == 3 &&
                            q_nominal_->size() == 7,
                        runtime::ConfigureError, "grasp_point, hand_com, hand_inertia need 3 values, q_nominal 7");
    const auto t0 = std::chrono::steady_clock::now();
    truth_ = std::make_unique<FoamTruth>(fo);
    log().info("truth {} {}: E {:.0f} Pa (table {:.0f}, draw x{:.3f}), nu 0.15, {} kg/m^3, viscous g {} tau {} s; "
               "{} nodes / {} tets (refine {}), patch {} nodes, settled in {:.2f} s",
               *object_, *material_, fo.material.youngs_modulus, e_table, draw, fo.material.density, *prony_g_,
               *prony_tau_, truth_->object().mesh.node_count(), truth_->object().mesh.tet_count(), *refine_,
               truth_->patch_nodes().size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

    // The rig: the object frame such that the grasp patch centre is at grasp_point, yawed.
    Eigen::Vector3d gc = Eigen::Vector3d::Zero();
    for (int g : truth_->object().grasp_nodes) gc += truth_->object().mesh.nodes[g] / 3.0;
    T_bo_.setIdentity();
    T_bo_.linear() = Eigen::AngleAxisd(*object_yaw_ * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d gp((*grasp_point_)[0], (*grasp_point_)[1], (*grasp_point_)[2]);
    T_bo_.translation() = gp - T_bo_.linear() * gc;
    // Grasp frame on the object: at the patch centre, z into the top face (hand from above).
    Eigen::Isometry3d T_og = Eigen::Isometry3d::Identity();
    T_og.translation() = gc;
    T_og.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();

    LwrArmOptions ao;
    ao.tool_in_flange = T_fg_;
    ao.command_timeout = *command_timeout_;
    arm_ = std::make_unique<LwrArm>(ao);
    Vector7d q0;
    for (int i = 0; i < 7; ++i) q0(i) = (*q_nominal_)[i] * M_PI / 180.0;
    try {
      arm_->set_joint_positions(arm_->inverse_kinematics(T_bo_ * T_og, q0));
    } catch (const std::runtime_error& e) {
      throw runtime::ConfigureError(fmt::format("grasp_point ({}, {}, {}) m: {}", gp.x(), gp.y(), gp.z(), e.what()));
    }
    {
      const Vector7d q = arm_->q() * 180.0 / M_PI;
      log().info("arm at the grasp pose: q = [{:.1f} {:.1f} {:.1f} {:.1f} {:.1f} {:.1f} {:.1f}] deg", q(0), q(1), q(2),
                 q(3), q(4), q(5), q(6));
    }

    // Payload (hand) and IMU truth.
    hand_com_s_ = Eigen::Vector3d((*hand_com_)[0], (*hand_com_)[1], (*hand_com_)[2]);
    hand_I_s_ = Eigen::Vector3d((*hand_inertia_)[0], (*hand_inertia_)[1], (*hand_inertia_)[2]).asDiagonal();
    const std::uint64_t noise_seed =
        *noise_seed_ >= 0 ? 1000003ULL * static_cast<std::uint64_t>(*noise_seed_) + 7 : static_cast<std::uint64_t>(*seed_) + 1;
    noise_rng_.seed(noise_seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 3; ++k) imu_bias_(k) = *imu_accel_bias_ * u(noise_rng_);

    NetFtEmulatorOptions no;
    no.host = *netft_host_;
    no.rdt_port = static_cast<std::uint16_t>(*netft_port_);
    no.tcp_port = static_cast<std::uint16_t>(*netft_tcp_port_);
    no.force_noise = *force_noise_;
    no.torque_noise = *torque_noise_;
    no.force_drift = *force_drift_;
    no.force_offset = *force_offset_;
    no.seed = noise_seed + 1;
    no.fault_short_every = static_cast<std::uint32_t>(*fault_short_every_);
    no.fault_gap_every = static_cast<std::uint32_t>(*fault_gap_every_);
    PLIANT_THROW_UNLESS(fault_stall_->size() == 2, runtime::ConfigureError, "netft_fault_stall needs 't0 d'");
    no.fault_stall_at = (*fault_stall_)[0];
    no.fault_stall_duration = (*fault_stall_)[1];
    std::string why;
    PLIANT_THROW_UNLESS(no.IsValid(&why), runtime::ConfigureError, "Net F/T emulator: {}", why);
    try {
      netft_ = std::make_unique<NetFtEmulator>(no);
    } catch (const std::exception& e) {
      throw runtime::ConfigureError(e.what());
    }
    log().info("Net F/T emulator: RDT udp {}:{}, calibration tcp {}:{}, {} counts/N, {} counts/N*m", *netft_host_,
               netft_->rdt_port(), *netft_host_, netft_->tcp_port(), no.calibration.counts_per_force,
               no.calibration.counts_per_torque);
    youngs_ = fo.material.youngs_modulus;
    density_ = fo.material.density;
  }

  void on_activate() override { integrator_.configure(dt_, 200), integrator_.reset(now_s()); }

  void on_finalize() override {
    if (truth_) {
      const auto& c = truth_->counters();
      log().info("finalized: {} FEM steps ({:.2f} ms mean, {:.3f} x real time at {} Hz), {} factorisations, {} "
                 "clamped element evaluations, {} solver failures; arm: {} refused commands, {} timeouts; "
                 "Net F/T: {} records, {} requests ({} bad), {} bias commands, {} calibration queries; faults: {} short, {} lost, {} stalled ticks",
                 c.steps, fem_ms_ / std::max<double>(1.0, static_cast<double>(c.steps)),
                 fem_ms_ * 1e-3 / std::max(1e-9, static_cast<double>(c.steps) / *fem_rate_), *fem_rate_,
                 c.factorizations, c.inverted_elements, c.solver_failures, arm_ ? arm_->refused_commands() : 0,
                 arm_ ? arm_->timeouts() : 0, netft_ ? netft_->counters().records_sent : 0,
                 netft_ ? netft_->counters().requests : 0, netft_ ? netft_->counters().bad_requests : 0,
                 netft_ ? netft_->counters().bias_commands : 0, netft_ ? netft_->calibration_queries() : 0,
                 netft_ ? netft_->counters().faults_short : 0, netft_ ? netft_->counters().faults_gap : 0,
                 netft_ ? netft_->counters().faults_stalled : 0);
    }
    netft_.reset();
  }

  void on_stop(bool engaged, const std::string&) override {
    stopped_ = engaged;
    if (arm_ && engaged) arm_->stop();
  }

  void on_twist(const common::TwistStamped& c) {
    if (!arm_ || stopped_) return;
    Vec6 t;
    t << c.twist().linear().x(), c.twist().linear().y(), c.twist().linear().z(), c.twist().angular().x(),
        c.twist().angular().y(), c.twist().angular().z();
    if (!arm_->command(t, now_s()) && worth_logging(arm_->refused_commands()))
      log().warn("non-finite ee_cmd_vel refused ({} so far)", arm_->refused_commands());
  }

  void on_hand(const actuation::HandCommand& c) {
    if (!truth_) return;
    if (c.close() && !truth_->hand_closed()) {
      T_bg_close_ = arm_->tool();
      truth_->close_hand();
      ever_closed_ = true;
      Eigen::Vector3d gc = Eigen::Vector3d::Zero();
      for (int g : truth_->object().grasp_nodes) gc += truth_->node(g) / 3.0;
      log().info("hand closed at t = {:.3f} s (tool {:.2f} mm from the grasp patch centre)", now_s(),
                 1e3 * (T_bg_close_.translation() - T_bo_ * gc).norm());
    } else if (!c.close() && truth_->hand_closed()) {
      truth_->open_hand();
      log().info("hand opened at t = {:.3f} s", now_s());
    }
  }

  // The sensor's true load [F; T] (sensor frame) and the IMU's true specific force / rate.
  void sensor_truth(Vec6* load, Eigen::Vector3d* f_imu, Eigen::Vector3d* w_imu) {
    const Eigen::Vector3d g(0, 0, -9.81);
    const Eigen::Isometry3d T_bf = arm_->flange();
    const Eigen::Isometry3d T_bs = T_bf * T_fs_;
    const Eigen::Isometry3d T_bi = T_bs * T_si_;
    const Vec6 ts = arm_->point_twist(T_fs_.translation());
    const Vec6 ti = arm_->point_twist((T_fs_ * T_si_).translation());
    const Eigen::Vector3d w = ts.tail<3>();
    Eigen::Vector3d a_s = Eigen::Vector3d::Zero(), a_i = Eigen::Vector3d::Zero(), alpha = Eigen::Vector3d::Zero();
    if (have_prev_) {
      a_s = (ts.head<3>() - prev_vs_) / dt_;
      a_i = (ti.head<3>() - prev_vi_) / dt_;
      alpha = (w - prev_w_) / dt_;
    }
    prev_vs_ = ts.head<3>();
    prev_vi_ = ti.head<3>();
    prev_w_ = w;
    have_prev_ = true;
    const Eigen::Matrix3d R = T_bs.linear();
    // Hand payload: Newton-Euler of a rigid body on the sensor (base axes, about the sensor origin).
    const Eigen::Vector3d c = R * hand_com_s_;
    const Eigen::Vector3d a_c = a_s + alpha.cross(c) + w.cross(w.cross(c));
    const Eigen::Vector3d F = -*hand_mass_ * (a_c - g);
    const Eigen::Matrix3d I = R * hand_I_s_ * R.transpose();
    const Eigen::Vector3d T = c.cross(F) - I * alpha - w.cross(I * w);
    // Contact: the object pushes on the hand with minus what the hand applies to it.
    const Vec6 wh = truth_->hand_wrench();  // object frame, about its origin
    const Eigen::Vector3d Fc = -(T_bo_.linear() * wh.head<3>());
    const Eigen::Vector3d Tc_b0 = -(T_bo_.linear() * wh.tail<3>()) + T_bo_.translation().cross(Fc);
    const Eigen::Vector3d Tc = Tc_b0 - T_bs.translation().cross(Fc);
    load->head<3>() = R.transpose() * (F + Fc);
    load->tail<3>() = R.transpose() * (T + Tc);
    *f_imu = T_bi.linear().transpose() * (a_i - g);
    *w_imu = T_bi.linear().transpose() * w;
  }

  void physics() {
    const double now = now_s();
    const auto r = integrator_.advance(now, [&](double t, double dt) {
      arm_->step(dt, t + dt);
      ++step_count_;
      // Until the hand first closes the object rests on its rig in the settled state the
      // constructor solved: nothing moves it, so no FEM step is needed.
      if (step_count_ % fem_every_ == 0 && (truth_->hand_closed() || ever_closed_)) {
        if (truth_->hand_closed()) {
          const Eigen::Isometry3d M = T_bo_.inverse() * arm_->tool() * T_bg_close_.inverse() * T_bo_;
          truth_->set_grasp_motion(M);
        }
        const auto t0 = std::chrono::steady_clock::now();
        truth_->step(dt * fem_every_);
        fem_ms_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      }
      Vec6 load;
      Eigen::Vector3d f, w;
      sensor_truth(&load, &f, &w);
      netft_->tick(t + dt, load);
      std::normal_distribution<double> n01(0.0, 1.0);
      ImuRow row;
      row.t = t + dt;
      for (int k = 0; k < 3; ++k) {
        row.f(k) = f(k) + imu_bias_(k) + *imu_accel_noise_ * n01(noise_rng_);
        row.w(k) = w(k) + *imu_gyro_noise_ * n01(noise_rng_);
      }
      imu_rows_.push_back(row);
    });
    if (r.skipped_s > 0 && worth_logging(++skips_))
      log().warn("physics fell behind by {:.3f} s and skipped ahead ({} times)", r.skipped_s, skips_);
    if (r.steps == 0) return;
    if (arm_->limited() && worth_logging(++limited_count_)) {
      const Vector7d q = arm_->q() * 180.0 / M_PI;
      log().warn("arm command limited (joint or velocity limit; {} times): q = [{:.1f} {:.1f} {:.1f} {:.1f} {:.1f} "
                 "{:.1f} {:.1f}] deg", limited_count_, q(0), q(1), q(2), q(3), q(4), q(5), q(6));
    }
    publish_arm_state();
    publish_imu(integrator_.time());
    publish_truth_wrench();
  }

  // Stamped with the physics time of the state (the integrator's), not the publication time.
  common::Header physics_header(const std::string& frame) const {
    common::Header h = make_header(frame);
    h.stamp_ns(static_cast<std::int64_t>(std::llround(integrator_.time() * 1e9)));
    return h;
  }

  void publish_arm_state() {
    actuation::ArmState s;
    s.header(physics_header("base"));
    std::vector<double> q(arm_->q().data(), arm_->q().data() + 7), qd(arm_->qdot().data(), arm_->qdot().data() + 7);
    s.joint_position(q);
    s.joint_velocity(qd);
    const Eigen::Isometry3d T = arm_->flange();
    common::Pose p;
    p.position(v3(T.translation()));
    const Eigen::Quaterniond qu(T.linear());
    p.orientation().w(qu.w());
    p.orientation().x(qu.x());
    p.orientation().y(qu.y());
    p.orientation().z(qu.z());
    s.flange(p);
    const Vec6 tw = arm_->point_twist(Eigen::Vector3d::Zero());
    s.flange_twist().linear(v3(tw.head<3>()));
    s.flange_twist().angular(v3(tw.tail<3>()));
    s.limited(arm_->limited());
    s.grasped(truth_->hand_closed());
    arm_state_->write(s);
  }

  void publish_imu(double now) {
    // The sample the IMU read imu_latency ago (the newest row at or before now - latency).
    const double want = now - *imu_latency_;
    const ImuRow* pick = nullptr;
    while (imu_rows_.size() > 1 && imu_rows_[1].t <= want + 1e-9) imu_rows_.pop_front();
    if (!imu_rows_.empty() && imu_rows_.front().t <= want + 1e-9) pick = &imu_rows_.front();
    if (!pick) return;
    sensing::ImuSample m;
    m.header(physics_header("imu"));
    m.linear_acceleration(v3(pick->f));
    m.angular_velocity(v3(pick->w));
    imu_->write(m);
  }

  void publish_truth_wrench() {
    const Vec6 w = truth_->hand_wrench();
    common::WrenchStamped s;
    s.header(physics_header("object"));
    s.wrench().force(v3(w.head<3>()));
    s.wrench().torque(v3(w.tail<3>()));
    truth_wrench_->write(s);
  }

  void publish_mesh() {
    if (!truth_) return;
    estimation::FemMeshState m;
    m.header(make_header("object"));
    const auto& x = truth_->positions();
    m.node_count(static_cast<std::uint32_t>(x.size() / 3));
    m.positions(std::vector<double>(x.data(), x.data() + x.size()));
    // The grasp triangle's frame: centroid; x along p2 - p1, z along (p2 - p1) x (p3 - p1).
    const auto& g = truth_->object().grasp_nodes;
    const Eigen::Vector3d p1 = truth_->node(g[0]), p2 = truth_->node(g[1]), p3 = truth_->node(g[2]);
    const Eigen::Vector3d ex = (p2 - p1).normalized(), ez = (p2 - p1).cross(p3 - p1).normalized();
    Eigen::Matrix3d R;
    R << ex, ez.cross(ex), ez;
    const Eigen::Quaterniond q(R);
    m.pose().position(v3((p1 + p2 + p3) / 3.0));
    m.pose().orientation().w(q.w());
    m.pose().orientation().x(q.x());
    m.pose().orientation().y(q.y());
    m.pose().orientation().z(q.z());
    m.kinetic_energy(truth_->kinetic_energy());
    m.steps(static_cast<std::uint32_t>(truth_->counters().steps));
    m.held(0);
    truth_mesh_->write(m);
  }

  void publish_material() {
    estimation::FemMaterial m;
    m.header(make_header("object"));
    m.youngs_modulus(youngs_);
    m.poisson_ratio(0.15);
    m.nu_fitted(false);
    m.density(density_);
    truth_material_->write(m);
  }

  struct ImuRow {
    double t = 0;
    Eigen::Vector3d f, w;
  };

  runtime::InputPort<common::TwistStamped>* ee_cmd_;
  runtime::InputPort<actuation::HandCommand>* hand_cmd_;
  runtime::OutputPort<actuation::ArmState>* arm_state_;
  runtime::OutputPort<sensing::ImuSample>* imu_;
  runtime::OutputPort<common::WrenchStamped>* truth_wrench_;
  runtime::OutputPort<estimation::FemMeshState>* truth_mesh_;
  runtime::OutputPort<estimation::FemMaterial>* truth_material_;
  runtime::Param<std::string> object_, material_, netft_host_;
  runtime::Param<std::int64_t> seed_, noise_seed_, refine_, netft_port_, netft_tcp_port_, fault_short_every_, fault_gap_every_;
  runtime::Param<double> e_scatter_, prony_g_, prony_tau_, sensor_rate_, fem_rate_, mesh_rate_, object_yaw_, hand_mass_,
      force_noise_, torque_noise_, force_drift_, force_offset_, imu_accel_noise_, imu_accel_bias_, imu_gyro_noise_,
      imu_latency_, command_timeout_;
  runtime::Param<std::vector<double>> grasp_point_, q_nominal_, grasp_in_flange_, sensor_in_flange_, imu_in_sensor_,
      hand_com_, hand_inertia_, fault_stall_;

  std::unique_ptr<FoamTruth> truth_;
  std::unique_ptr<LwrArm> arm_;
  std::unique_ptr<NetFtEmulator> netft_;
  runtime::FixedStepIntegrator integrator_;
  Eigen::Isometry3d T_bo_ = Eigen::Isometry3d::Identity(), T_fg_, T_fs_, T_si_,
                    T_bg_close_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d hand_com_s_, imu_bias_ = Eigen::Vector3d::Zero(), prev_vs_, prev_vi_, prev_w_;
  Eigen::Matrix3d hand_I_s_;
  bool have_prev_ = false, stopped_ = false, ever_closed_ = false;
  std::mt19937_64 noise_rng_;
  std::deque<ImuRow> imu_rows_;
  double dt_ = 0.002, fem_ms_ = 0.0, youngs_ = 0.0, density_ = 0.0;
  int fem_every_ = 5;
  std::uint64_t step_count_ = 0, skips_ = 0, limited_count_ = 0;
};

}  // namespace pliant::hwsim

PLIANT_REGISTER_COMPONENT(pliant::hwsim::FoamBench, "foam_bench",
                          "Seed-002 rig: truth foam FEM, KUKA LWR 4+ with hand, ATI Net F/T emulator (UDP), wrist IMU")
