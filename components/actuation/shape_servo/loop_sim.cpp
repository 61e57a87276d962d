#include "actuation/shape_servo/loop_sim.hpp"

#include "estimation/interaction_matrix/rest_pairs.hpp"

#include <random>

namespace pliant::dlo {

LoopResult run_loop(const Plant& plant, const Pose6& start, const Contour& target, const LoopConfig& cfg) {
  LoopResult res;
  FourierFeatures fourier(cfg.fourier);
  LearnedFeatures learned(cfg.learned);
  std::vector<InteractionEstimator> est;
  est.emplace_back(cfg.interaction);
  for (const auto& o : cfg.shadows) est.emplace_back(o);
  res.prediction_error.resize(est.size());
  res.prediction_error_relative.resize(est.size());
  ShapeServo servo(cfg.servo);
  std::mt19937 noise_rng(cfg.noise_seed);
  std::normal_distribution<double> noise(0.0, cfg.noise_px > 0 ? cfg.noise_px : 1.0);

  auto observe = [&](const Pose6& r) {
    Contour c = plant(r);
    if (cfg.noise_px > 0)
      for (Eigen::Index i = 0; i < c.rows(); ++i) {
        c(i, 0) += noise(noise_rng);
        c(i, 1) += noise(noise_rng);
      }
    return c;
  };
  auto features = [&](const Contour& c, Eigen::VectorXd* s) {
    if (cfg.features == FeatureKind::kFourier) {
      *s = fourier.fit(c).s;
      return true;
    }
    if (!learned.ready()) return false;
    *s = learned.project(c);
    return true;
  };

  servo.reset(start);
  Pose6 pose = start;
  PairTracker tracker;  // same pair formation as the interaction_matrix component
  int rest = 0;
  for (int guard = 0; guard < 100000; ++guard, ++rest) {
    const Contour c = observe(pose);
    const double ase = average_shape_error(c, target);
    res.ase_px.push_back(ase);
    if (cfg.keep_contours_every > 0 && rest % cfg.keep_contours_every == 0) {
      res.contours.push_back(c);
      res.contour_rest_index.push_back(rest);
    }
    // 1. Features of this rest in the current model; close the pair with the reference (a
    //    motion below min_motion keeps the old reference: motions accumulate into one pair).
    Eigen::VectorXd s;
    if (features(c, &s)) {
      if (auto pair = tracker.on_rest(s, pose, rest, est[0])) {
        for (std::size_t k = 0; k < est.size(); ++k) {
          const PairUpdate u = est[k].add_pair(pair->ds, pair->dr);
          if (u.accepted && u.predicted) {
            res.prediction_error[k].push_back(u.prediction_error);
            res.prediction_error_relative[k].push_back(u.prediction_error_relative);
          }
        }
      }
    }
    // 2. Learned model adaptation on the same rest contour; the tracker drops its reference
    //    and the next on_rest (same rest, new model) takes it again.
    if (cfg.features == FeatureKind::kLearned && learned.add_sample(c, pose)) {
      for (std::size_t k = 0; k < est.size(); ++k) {
        if (k == 0) {
          std::string why;
          tracker.on_model(learned.version(), learned.previous_version(), learned.transition(), &est[0], &why);
        } else if (est[k].rows() > 0  // shadows follow the driving estimator's model change
                    && learned.transition().size() > 0) {
          est[k].remap(learned.transition());
        }
      }
      s = learned.project(c);
      tracker.on_rest(s, pose, rest, est[0]);
    }
    // 3. Decision.
    Eigen::VectorXd s_star;
    Eigen::MatrixXd L;
    if (s.size() > 0) {
      Eigen::VectorXd tmp;
      features(target, &tmp);
      s_star = tmp;
      if (est[0].valid() && est[0].rows() == s.size()) L = est[0].L();
    }
    const ServoStep st = servo.step(pose, s.size() > 0 ? s : Eigen::VectorXd(), s_star, ase, L);
    res.phases.push_back(st.phase);
    res.feature_dimension.push_back(static_cast<int>(s.size()));
    if (st.phase == ServoPhase::kConverged || st.phase == ServoPhase::kFailed) {
      res.converged = st.phase == ServoPhase::kConverged;
      res.reason = st.reason;
      res.final_ase_px = ase;
      res.final_contour = c;
      break;
    }
    if (st.increment.isZero(0.0)) {
      // Holding without a usable estimate is not progress: count it as a failed run.
      res.reason = st.reason.empty() ? "servo produced no motion" : st.reason;
      res.final_ase_px = ase;
      res.final_contour = c;
      break;
    }
    pose += st.increment;
  }
  res.iterations = servo.iterations();
  res.init_motions = servo.initialisation_motions();
  return res;
}

}  // namespace pliant::dlo
