#include "closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "actuation/needle_steering/steering_law.hpp"
#include "estimation/needle_ekf/chi_square.hpp"
#include "estimation/needle_ekf/ekf.hpp"
#include "estimation/needle_ekf/ekf_component_logic.hpp"
#include "hwsim/needle_bench/aurora_emulator.hpp"
#include "hwsim/needle_bench/needle_tissue.hpp"
#include "sensing/magnetic_tracker/tracker_conversion.hpp"

namespace pliant::needle_mc {

namespace ec = estimation::ekf_component;

bool ClosedLoopOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (noise != "spec" && noise != "paper" && noise != "none") return fail("noise must be spec, paper or none");
  if (filter_noise != "spec" && filter_noise != "paper") return fail("filter_noise must be spec or paper");
  if (variant != "nominal" && variant != "robust") return fail("variant must be nominal or robust");
  if (poles.size() != 3) return fail("poles needs c, w0, zeta");
  if (process_noise.size() != 6) return fail("process_noise needs 6 values");
  if (!(speed > 0.0 && speed <= 0.01)) return fail("speed must be in (0, 0.01] m/s");
  if (!(kappa_scale > 0.0)) return fail("kappa_scale must be > 0");
  if (!(coil_offset >= 0.0 && coil_offset <= 0.05)) return fail("coil_offset must be in [0, 0.05] m");
  if (!(max_time > 0.0)) return fail("max_time must be > 0");
  if (!(curvature_sd > 0.0 && curvature_sd < 1.0)) return fail("curvature_sd must be in (0, 1)");
  if (!(curvature_psd >= 0.0)) return fail("curvature_psd must be >= 0");
  return true;
}

InsertionOutcome run_insertion(const ClosedLoopOptions& o, const Eigen::Vector3d& target_m, std::uint64_t seed) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("ClosedLoopOptions: " + why);
  // Deployment defaults (needle_insertion.xml / needle_insertion_liver.xml).
  const double kappa_hat = o.liver ? 4.0 : 1.0 / 0.121;
  hwsim::NeedleTissueOptions to;
  to.radius_mean = (o.liver ? 0.25 : 0.121) / o.kappa_scale;
  to.radius_sd = o.radius_sd >= 0.0 ? o.radius_sd : (o.liver ? 0.015 : 0.0035);
  if (o.liver) to.curvature_profile = {0.0, 0.32, 0.04, 0.25, 0.08, 0.20};
  to.entry_angles = o.entry_angles_deg * M_PI / 180.0;
  to.seed = seed;
  to.coil_offset = o.coil_offset;
  if (!o.honest_bench) to.effects = hwsim::TissueEffects::none();
  hwsim::NeedleTissueSim plant(to);

  const std::vector<double> entry_in_tracker = {0, 0, -150, 180, 0, 0};
  const Eigen::Isometry3d T_tracker_task = hwsim::pose_from_xyz_rpy(entry_in_tracker);
  const auto registration = sensing::tracker::registration_from_parameter(entry_in_tracker);
  hwsim::AuroraEmulatorOptions ao = hwsim::bench_tracker_options(o.noise);
  if (!o.honest_bench) {
    ao.noise_correlation_s = 0.0;
    ao.distortion_mm = 0.0;
    ao.latency_s = 0.0;
  }
  const auto profile = ec::noise_profile(o.filter_noise);
  hwsim::CoilMeasurementModel tracker(ao, seed + 1);
  hwsim::CoilTruthHistory coil_history(1.0);
  int control_steps = 0, at_limit = 0;
  double sensor_error = std::numeric_limits<double>::quiet_NaN();

  estimation::NeedleEkfOptions eo;
  eo.position_sigma_m = profile->position_sigma_m;
  eo.axis_sigma_rad = profile->axis_sigma_rad;
  eo.coil_offset = o.filter_models_coil ? o.coil_offset : 0.0;
  for (int i = 0; i < 6; ++i) eo.q_diag[i] = o.process_noise[static_cast<std::size_t>(i)];
  eo.estimate_curvature = o.curvature_state;
  eo.curvature_sd = o.curvature_sd;
  eo.curvature_psd = o.curvature_psd;
  estimation::NeedleEkf ekf(eo);
  bool ekf_started = false;

  needle::SteeringOptions so;
  so.set_poles(o.poles[0], o.poles[1], o.poles[2]);
  so.insertion_speed = o.speed;
  so.max_insertion_speed = 0.01;
  so.max_rotation_speed = o.max_rotation_speed;
  so.robust = o.variant == "robust";
  so.stop_window = o.stop_window;
  so.stop_hysteresis = o.stop_hysteresis;
  needle::SteeringLaw law(so);
  law.reset(target_m);

  constexpr int kPhysicsHz = 200, kEncoderEvery = 2, kTrackerEvery = 5, kControlEvery = 5;
  const double dt = 1.0 / kPhysicsHz;
  hwsim::UnitReadback encoders;
  ec::EncoderOdometry odometry;  // as needle_ekf predicts: encoder-position increments
  ec::OdometryTrack odometry_track;  // ... from where the last prediction ended
  double u1 = 0.0, u2 = 0.0;
  double filter_t = 0.0;
  InsertionOutcome out;
  out.estimated_error = std::numeric_limits<double>::quiet_NaN();
  const std::uint32_t trial = 1;
  plant.command(0.0, 0.0, trial);
  for (long k = 0;; ++k) {
    const double t = k * dt;
    if (t > o.max_time) {
      out.reason = "time limit";
      break;
    }
    if (k % kEncoderEvery == 0) {
      encoders = plant.read_encoders();
      odometry.add(t, encoders.insertion_depth, encoders.rotation_angle);
    }
    {
      const hwsim::CoilPose cp = plant.coil_pose();
      hwsim::CoilTruth truth;
      truth.position_mm = (T_tracker_task * cp.position) * 1e3;
      truth.orientation = Eigen::Quaterniond(T_tracker_task.linear()) * cp.orientation;
      coil_history.push(t, truth);
    }
    if (k % kTrackerEvery == 0) {
      const hwsim::CoilReading r = tracker.read(coil_history.at(t - ao.latency_s), k / kTrackerEvery);
      ndi::ToolFrame f;
      f.handle = 0x0A;
      f.status = r.pose_ok ? ndi::ToolStatus::kValid : ndi::ToolStatus::kMissing;
      f.rotation = r.rotation;
      for (int i = 0; i < 3; ++i) f.position_mm[i] = r.position_mm[i];
      if (!r.in_volume) f.port_status |= ndi::port_status::kOutOfVolume;
      const auto s = sensing::tracker::to_task_frame(f, *registration, to.coil_offset);
      if (s.status == sensing::tracker::SampleStatus::kOk) sensor_error = (s.tip_position - target_m).norm();
      if (s.status == sensing::tracker::SampleStatus::kOk) {
        if (!ekf_started) {
          ekf.reset(ec::state_from_position_axis(s.tip_position, s.axis, 0.0));
          ekf_started = true;
        } else {
          const ec::Speeds readback{encoders.insertion_speed, encoders.rotation_speed, false};
          ec::PredictionSpeeds u;
          if (o.telescoping_odometry) {
            u = ec::prediction_speeds(odometry_track, odometry, filter_t, t, true, readback);
          } else if (const auto odo = odometry.mean_speeds(filter_t, t, ec::kOdometryMaxExtrapolation_s)) {
            u = {odo->first, odo->second, true};  // the ablation: restart from the readbacks each time
          } else {
            u = {readback.u1, readback.u2, false};
          }
          ekf.predict(u.u1, u.u2, kappa_hat, t - filter_t);
          const auto ur = ekf.update(estimation::Measurement::PositionAxis(s.tip_position, s.axis));
          if (ur.accepted) {
            out.nees.push_back(ekf.nees(plant.tip_state()));
            const needle::State e = estimation::state_error(plant.tip_state(), ekf.state());
            out.state_ratio.push_back(e.cwiseProduct(e).cwiseQuotient(ekf.covariance().diagonal()));
            out.component_nees += out.state_ratio.back();
          }
          else ++out.gated;
        }
        filter_t = t;
      }
    }
    if (k % kControlEvery == 0 && ekf_started) {
      const needle::Command c = law.step(ekf.state(), kappa_hat, encoders.insertion_depth);
      u1 = c.u1;
      u2 = c.u2;
      ++control_steps;
      if (c.saturated) ++at_limit;  // the law asked for more rotation than the limit
      plant.command(u1, u2, trial);
      if (c.stop) {
        out.stopped = true;
        out.reason = needle::to_string(c.reason);
        out.estimated_error = c.error;
        break;
      }
    }
    plant.step(dt);
  }
  if (!out.nees.empty()) out.component_nees /= static_cast<double>(out.nees.size());
  out.tip_error = (plant.tip_position() - target_m).norm();
  out.sensor_tip_error = sensor_error;
  out.rotation_limit_share = control_steps > 0 ? static_cast<double>(at_limit) / control_steps : 0.0;
  if (!std::isfinite(out.estimated_error)) out.estimated_error = (ekf.state().head<3>() - target_m).norm();
  out.depth = plant.inserted_length();
  out.true_curvature_scale = plant.radius_stats().count > 0 ? 1.0 / (plant.radius_stats().mean * kappa_hat) : 1.0;
  out.estimated_curvature_scale = ekf.curvature_scale();
  out.curvature_scale_sd = std::sqrt(ekf.curvature_scale_variance());
  out.duration = plant.time();
  return out;
}

NeesSummary ensemble_nees(const std::vector<std::vector<double>>& all_runs, std::size_t min_updates) {
  NeesSummary s;
  std::vector<const std::vector<double>*> runs;
  for (const auto& v : all_runs) {
    if (v.size() >= min_updates) runs.push_back(&v);
    else ++s.excluded;
  }
  if (runs.empty()) return s;
  std::size_t K = runs.front()->size();
  for (const auto* v : runs) K = std::min(K, v->size());
  const int R = static_cast<int>(runs.size());
  s.runs = R;
  s.updates = K;
  if (K == 0) return s;
  s.step_lo = estimation::chi_square_quantile(0.025, 6 * R) / R;
  s.step_hi = estimation::chi_square_quantile(0.975, 6 * R) / R;
  int inside = 0;
  double total = 0.0;
  std::vector<double> m(K, 0.0);
  for (std::size_t k = 0; k < K; ++k) {
    for (const auto* v : runs) m[k] += (*v)[k];
    m[k] /= R;
    total += m[k];
    if (m[k] >= s.step_lo && m[k] <= s.step_hi) ++inside;
  }
  s.mean = total / static_cast<double>(K);
  s.share_inside = static_cast<double>(inside) / static_cast<double>(K);
  for (int d = 0; d < 10; ++d) s.profile.push_back(m[static_cast<std::size_t>(d) * K / 10]);
  return s;
}

}  // namespace pliant::needle_mc
