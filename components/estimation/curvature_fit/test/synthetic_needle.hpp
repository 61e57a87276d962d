#pragma once
// Synthetic needle paths for the curvature-fit tests: constant-curvature arcs in arbitrary
// 3-D planes, optionally with a bevel flip (the "two-curve" run of seed 000), sampled at
// fixed insertion-depth steps with Gaussian tracker noise. Deterministic for a given engine.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace pliant::curvature_fit::test {

struct Sample {
  Eigen::Vector3d position;  // m, world
  double depth;              // m, arc length from the entry point
};

// Path in a local frame: the needle enters at the origin along +z and bends towards +y with
// radius `radius`; at depth `flip_depth` the bevel is rotated 180 deg and it bends towards -y.
// `rotation` and `origin` place the local frame in the world.
struct NeedlePath {
  double radius = 0.121;  // m
  double flip_depth = std::numeric_limits<double>::infinity();  // m
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();

  // Local (y, z) after arc length s on a circle through the origin with heading angle 0.
  Eigen::Vector3d local(double s) const {
    if (!std::isfinite(radius)) return Eigen::Vector3d(0.0, 0.0, s);
    const double s1 = std::min(s, flip_depth);
    Eigen::Vector3d p(0.0, radius * (1.0 - std::cos(s1 / radius)), radius * std::sin(s1 / radius));
    if (s > flip_depth) {
      // Continue from (p, heading a) with curvature of the opposite sign.
      const double a = flip_depth / radius;
      const double ds = s - flip_depth;
      const double b = a - ds / radius;  // heading decreases now
      // Centre of the second circle sits on the other side of the tangent.
      const Eigen::Vector3d c2 = p + radius * Eigen::Vector3d(0.0, -std::cos(a), std::sin(a));
      p = c2 + radius * Eigen::Vector3d(0.0, std::cos(b), -std::sin(b));
    }
    return p;
  }
  Eigen::Vector3d at(double s) const { return origin + rotation * local(s); }
  // Centre, normal and unit inward (towards the centre) direction of the first arc.
  Eigen::Vector3d center() const { return origin + rotation * Eigen::Vector3d(0.0, radius, 0.0); }
  Eigen::Vector3d normal() const { return rotation * Eigen::Vector3d::UnitX(); }
  Eigen::Vector3d inward(double s) const {
    return (center() - at(s)).normalized();
  }
};

// A uniformly random orientation and an origin within +-0.2 m: "an arbitrary tilted plane".
inline NeedlePath random_path(std::mt19937& rng, double radius) {
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  NeedlePath path;
  path.radius = radius;
  path.rotation = Eigen::Quaterniond(n01(rng), n01(rng), n01(rng), n01(rng)).normalized()
                      .toRotationMatrix();
  path.origin = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return path;
}

// Samples at depths 0, step, ..., length, with isotropic Gaussian noise `sigma` per axis.
inline std::vector<Sample> sample_path(const NeedlePath& path, double length, double step,
                                       double sigma, std::mt19937& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Sample> out;
  const int n = static_cast<int>(std::floor(length / step + 1e-9)) + 1;
  for (int i = 0; i < n; ++i) {
    const double s = i * step;
    const Eigen::Vector3d noise(n01(rng), n01(rng), n01(rng));
    out.push_back({path.at(s) + sigma * noise, s});
  }
  return out;
}

inline std::vector<Eigen::Vector3d> positions(const std::vector<Sample>& samples) {
  std::vector<Eigen::Vector3d> p;
  p.reserve(samples.size());
  for (const auto& s : samples) p.push_back(s.position);
  return p;
}

// The reference protocol: 150 mm at 1 mm steps (151 points).
inline std::vector<Eigen::Vector3d> noisy_arc(const NeedlePath& path, double sigma,
                                              std::mt19937& rng) {
  return positions(sample_path(path, 0.150, 0.001, sigma, rng));
}

}  // namespace pliant::curvature_fit::test
