#include "hwsim/foam_bench/foam_press.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace pliant::hwsim {

void PressOptions::validate() const {
  std::string why;
  if (!material.IsValid(&why)) throw std::invalid_argument("PressOptions: material: " + why);
  if (!(edge > 0.0 && edge < 10.0)) throw std::invalid_argument("PressOptions: edge must be in (0, 10) m");
  if (targets.empty()) throw std::invalid_argument("PressOptions: targets must not be empty");
  for (double t : targets)
    if (!(t >= 0.0 && t < 0.8 * edge)) throw std::invalid_argument("PressOptions: targets must be in [0, 0.8 edge) m");
  if (!(speed > 0.0)) throw std::invalid_argument("PressOptions: speed must be > 0");
  if (!(dt > 0.0 && dt <= 0.1)) throw std::invalid_argument("PressOptions: dt must be in (0, 0.1] s");
  if (!(sample_rate > 0.0 && sample_rate <= 1.0 / dt)) throw std::invalid_argument("PressOptions: sample_rate must be in (0, 1/dt]");
  if (!(force_noise >= 0.0)) throw std::invalid_argument("PressOptions: force_noise must be >= 0");
}

std::vector<PressSample> run_press(const PressOptions& o) {
  o.validate();
  FoamTruthOptions fo;
  fo.object = "cube";
  fo.cube_edge = o.edge;
  fo.refine = o.refine;
  fo.material = o.material;
  fo.gravity = Eigen::Vector3d::Zero();
  fo.newton_iterations = 4;
  FoamTruth cube(fo);
  cube.close_hand();  // the plate touches and holds the top face
  std::mt19937_64 rng(o.noise_seed);
  std::normal_distribution<double> noise(0.0, o.force_noise);
  std::vector<PressSample> out;
  const int every = std::max(1, static_cast<int>(std::lround(1.0 / (o.sample_rate * o.dt))));
  double pos = 0.0, t = 0.0;
  int step = 0;
  out.push_back({0.0, 0.0, noise(rng)});
  for (double target : o.targets) {
    while (std::abs(target - pos) > 1e-12) {
      const double move = std::min(o.speed * o.dt, std::abs(target - pos));
      pos += target > pos ? move : -move;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(0, 0, -pos);
      cube.set_grasp_motion(T);
      cube.step(o.dt);
      t += o.dt;
      if (cube.counters().solver_failures > 0)
        throw std::runtime_error("run_press: the truth's solver failed at " + std::to_string(1e3 * pos) + " mm");
      if (++step % every == 0) out.push_back({t, pos, -cube.patch_wrench()(2) + noise(rng)});
    }
  }
  return out;
}

}  // namespace pliant::hwsim
