#include "estimation/fem_deformation/pose_extraction.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pliant::fem {
namespace {

TEST(PoseExtraction, HandComputedTriangle) {
  // Right triangle in the plane z = 1: centroid (1/3, 1/3, 1) * ..., normal +z, x along p2-p1.
  const Eigen::Vector3d p1(0, 0, 1), p2(3, 0, 1), p3(0, 3, 1);
  const TrianglePose pose = extract_pose(p1, p2, p3);
  EXPECT_LT((pose.position - Eigen::Vector3d(1, 1, 1)).norm(), 1e-15);
  EXPECT_LT((pose.normal - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_NEAR(pose.orientation.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
}

TEST(PoseExtraction, TiltedTriangleGivesItsFrame) {
  // p1 = (1,2,3); p2 - p1 = (0, 0, 2) (x axis -> world z); p3 - p1 = (0, -1, 0).
  // n = (0,0,2) x (0,-1,0) = (2, 0, 0): z axis -> world x; y = z x x = x_w x z_w = -y_w.
  const Eigen::Vector3d p1(1, 2, 3), p2(1, 2, 5), p3(1, 1, 3);
  const TrianglePose pose = extract_pose(p1, p2, p3);
  EXPECT_LT((pose.position - Eigen::Vector3d(1, 5.0 / 3.0, 11.0 / 3.0)).norm(), 1e-14);
  EXPECT_LT((pose.normal - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  Eigen::Matrix3d expected;
  expected << 0, 0, 1, 0, -1, 0, 1, 0, 0;  // columns: x -> +z_w, y -> -y_w, z -> +x_w
  EXPECT_LT((pose.orientation.toRotationMatrix() - expected).norm(), 1e-12);
  // The offset composes on the right (in the triangle frame).
  const Eigen::Quaterniond off(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const TrianglePose turned = extract_pose(p1, p2, p3, off);
  EXPECT_LT((turned.orientation.toRotationMatrix() - expected * off.toRotationMatrix()).norm(), 1e-12);
}

TEST(PoseExtraction, SeedEquationEightReadings) {
  const Eigen::Vector3d n(0, 0, 5);
  const Eigen::Quaterniond printed = seed_quaternion(n, M_PI / 2), code = seed_quaternion(n, M_PI / 4);
  EXPECT_NEAR(printed.w(), 0.0, 1e-15);  // 180 deg about n
  EXPECT_NEAR(Eigen::AngleAxisd(printed).angle(), M_PI, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(code).angle(), M_PI / 2, 1e-12);
  // Either depends on n only: the triangle turned about its normal gives the same quaternion,
  // the triangle frame does not.
  const Eigen::Vector3d p1(0, 0, 0), p2(1, 0, 0), p3(0, 1, 0);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const TrianglePose a = extract_pose(p1, p2, p3), b = extract_pose(Rz * p1, Rz * p2, Rz * p3);
  EXPECT_NEAR(seed_quaternion(a.normal, M_PI / 4).angularDistance(seed_quaternion(b.normal, M_PI / 4)), 0.0, 1e-12);
  EXPECT_NEAR(a.orientation.angularDistance(b.orientation), 0.3, 1e-12);
}

TEST(PoseExtraction, RotationError) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  EXPECT_LT((rotation_error(b, a) - Eigen::Vector3d(0, 0.3, 0)).norm(), 1e-12);
  Eigen::Quaterniond neg = b;
  neg.coeffs() = -neg.coeffs();  // same rotation, other sign
  EXPECT_LT((rotation_error(neg, a) - Eigen::Vector3d(0, 0.3, 0)).norm(), 1e-12);
}

TEST(PoseExtraction, DegenerateOrNonFiniteThrows) {
  const Eigen::Vector3d p(0, 0, 0), q(1, 0, 0);
  EXPECT_THROW(extract_pose(p, q, 2 * q), std::invalid_argument);
  EXPECT_THROW(extract_pose(p, q, Eigen::Vector3d(0, std::nan(""), 0)), std::invalid_argument);
}

}  // namespace
}  // namespace pliant::fem
