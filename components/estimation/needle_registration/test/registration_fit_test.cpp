// The registration fit against synthetic stations with a known transform: recovery within
// the noise (and within its own standard errors), robustness to an outlier station, and a
// clear error for too few or degenerate stations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimation/needle_registration/registration_fit.hpp"

namespace pliant::needle_registration {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The deployment's fixture mount and station plan (needle_registration.xml).
const Eigen::Isometry3d kMount = pose_from_mm_deg({0.0, 40.0, -80.0, 30.0, 0.0, 0.0}, "mount");

std::vector<Station> plan_stations(const Eigen::Isometry3d& truth, double sigma_p, double sigma_a, std::mt19937_64& rng,
                                   std::vector<double> depths = {0.0, 0.03, 0.06},
                                   std::vector<double> angles_deg = {0, 60, 120, 180, 240, 300}) {
  std::normal_distribution<double> n01;
  std::vector<Station> out;
  for (double d : depths)
    for (double a : angles_deg) {
      Station s;
      s.depth = d;
      s.angle = a * kDeg;
      const Eigen::Isometry3d F = truth * fixture_in_task(kMount, d, s.angle);
      s.position = F.translation() + sigma_p * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      Eigen::Vector3d axis = F.linear().col(2);
      // Tilt by a random small rotation perpendicular to the axis (sigma_a total tilt).
      const Eigen::Vector3d perp = axis.unitOrthogonal();
      const Eigen::Vector3d perp2 = axis.cross(perp);
      const Eigen::Vector3d w = sigma_a / std::sqrt(2.0) * (n01(rng) * perp + n01(rng) * perp2);
      s.axis = (Eigen::AngleAxisd(w.norm(), w.norm() > 0 ? w.normalized() : perp) * axis).normalized();
      s.frames = 40;
      out.push_back(s);
    }
  return out;
}

double rotation_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

const Eigen::Isometry3d kTruth = pose_from_mm_deg({12.0, -7.0, -160.0, 175.0, 3.0, -20.0}, "truth");

TEST(RegistrationFit, RecoversAKnownTransformFromNoiseFreeStations) {
  std::mt19937_64 rng(1);
  const Fit f = fit_registration(plan_stations(kTruth, 0.0, 0.0, rng), kMount);
  EXPECT_LT((f.tracker_from_task.translation() - kTruth.translation()).norm(), 1e-9);
  EXPECT_LT(rotation_error(f.tracker_from_task, kTruth), 1e-9);
  EXPECT_LT(f.position_rms, 1e-9);
  EXPECT_EQ(f.stations, 18);
  const auto v = mm_deg_from_pose(f.tracker_from_task);
  const Eigen::Isometry3d back = pose_from_mm_deg({v.begin(), v.end()}, "back");
  EXPECT_LT(rotation_error(back, kTruth), 1e-9);
  EXPECT_LT((back.translation() - kTruth.translation()).norm(), 1e-12);
}

// Station means of 40 frames of the Aurora spec noise (1 mm, 0.5 deg per frame, AR(1) with
// a = 0.78, i.e. ~5 effective frames): ~0.45 mm and ~0.22 deg per station.
TEST(RegistrationFit, RecoversAKnownTransformWithinItsStandardErrors) {
  const double sp = 0.45e-3, sa = 0.22 * kDeg;
  std::mt19937_64 rng(7);
  double sum_t2 = 0.0, sum_r2 = 0.0, sum_set = 0.0, sum_ser = 0.0, max_t = 0.0, max_r = 0.0;
  const int runs = 200;
  for (int i = 0; i < runs; ++i) {
    const Fit f = fit_registration(plan_stations(kTruth, sp, sa, rng), kMount);
    const double et = (f.tracker_from_task.translation() - kTruth.translation()).norm();
    const double er = rotation_error(f.tracker_from_task, kTruth);
    sum_t2 += et * et;
    sum_r2 += er * er;
    max_t = std::max(max_t, et);
    max_r = std::max(max_r, er);
    sum_set += f.translation_se.squaredNorm();
    sum_ser += f.rotation_se.squaredNorm();
    EXPECT_NEAR(f.position_rms, std::sqrt(3.0) * sp, 0.6 * sp);
  }
  const double rms_t = std::sqrt(sum_t2 / runs), rms_r = std::sqrt(sum_r2 / runs);
  const double se_t = std::sqrt(sum_set / runs), se_r = std::sqrt(sum_ser / runs);
  std::printf("translation error RMS %.4f mm (max %.4f, SE %.4f), rotation error RMS %.4f deg (max %.4f, SE %.4f)\n",
              rms_t * 1e3, max_t * 1e3, se_t * 1e3, rms_r / kDeg, max_r / kDeg, se_r / kDeg);
  // Measured (these 200 seeded fits): translation 0.192 mm RMS (max 0.45), rotation 0.0876 deg
  // RMS (max 0.20); bounds 1.5x: room for another Ceres / Eigen build.
  EXPECT_LT(rms_t, 1.5 * 0.192e-3);
  EXPECT_LT(rms_r, 1.5 * 0.0876 * kDeg);
  // The reported standard errors describe the actual scatter (within 25 %).
  EXPECT_NEAR(se_t / rms_t, 1.0, 0.25);
  EXPECT_NEAR(se_r / rms_r, 1.0, 0.25);
}

TEST(RegistrationFit, AnOutlierStationDoesNotPullTheFit) {
  std::mt19937_64 rng(3);
  auto st = plan_stations(kTruth, 0.45e-3, 0.22 * kDeg, rng);
  st[5].position += Eigen::Vector3d(0.02, -0.01, 0.0);  // 22 mm off: a frame burst of garbage
  const Fit f = fit_registration(st, kMount);
  EXPECT_LT((f.tracker_from_task.translation() - kTruth.translation()).norm(), 1.0e-3);
  EXPECT_LT(rotation_error(f.tracker_from_task, kTruth), 0.3 * kDeg);
  EXPECT_GT(f.max_position_residual, 0.015);  // the outlier shows in the residual
}

TEST(RegistrationFit, TooFewStationsIsAClearError) {
  std::mt19937_64 rng(1);
  auto st = plan_stations(kTruth, 0.0, 0.0, rng, {0.0}, {0, 120, 240});
  try {
    fit_registration(st, kMount);
    FAIL() << "3 stations accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("3 stations, at least 4 needed"), std::string::npos) << e.what();
  }
}

TEST(RegistrationFit, StationsAllAtOnePointAreDegenerate) {
  std::mt19937_64 rng(1);
  auto st = plan_stations(kTruth, 0.0, 0.0, rng, {0.02, 0.02, 0.02, 0.02, 0.02}, {90});
  try {
    fit_registration(st, kMount);
    FAIL() << "coincident stations accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("all lie at one point"), std::string::npos) << e.what();
  }
}

TEST(RegistrationFit, StationsOnOneLineAreDegenerate) {
  std::mt19937_64 rng(1);
  auto st = plan_stations(kTruth, 0.0, 0.0, rng, {0.0, 0.02, 0.04, 0.06}, {45});
  try {
    fit_registration(st, kMount);
    FAIL() << "collinear stations accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lie on one line"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("visit several shaft angles"), std::string::npos) << e.what();
  }
}

TEST(RegistrationFit, NonFiniteStationIsAClearError) {
  std::mt19937_64 rng(1);
  auto st = plan_stations(kTruth, 0.0, 0.0, rng);
  st[2].position.x() = std::nan("");
  EXPECT_THROW(
      {
        try {
          fit_registration(st, kMount);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("station 2 holds a non-finite value"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
}

TEST(RegistrationFit, PoseConversionRejectsBadInput) {
  EXPECT_THROW(pose_from_mm_deg({1, 2, 3}, "fixture_mount"), std::invalid_argument);
  EXPECT_THROW(pose_from_mm_deg({1, 2, 3, 4, 5, std::nan("")}, "fixture_mount"), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::needle_registration
