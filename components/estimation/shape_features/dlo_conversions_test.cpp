// Unit tests of the IDL <-> Eigen conversions used by the DLO components.
#include "estimation/shape_features/dlo_conversions.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace pliant::dlo {
namespace {

sensing::Contour2D contour_msg(int K) {
  sensing::Contour2D m;
  m.quality(sensing::CONTOUR_OK);
  std::vector<common::Vector2> pts(static_cast<std::size_t>(K));
  for (int i = 0; i < K; ++i) {
    pts[static_cast<std::size_t>(i)].x(10.0 * i);
    pts[static_cast<std::size_t>(i)].y(5.0 + i);
  }
  m.points(pts);
  return m;
}

TEST(DloConversionsTest, ContourQualityAndPoints) {
  Contour c;
  std::string why;
  ASSERT_TRUE(contour_from_msg(contour_msg(5), &c, &why));
  EXPECT_EQ(c.rows(), 5);
  EXPECT_EQ(c(3, 0), 30.0);
  EXPECT_EQ(c(3, 1), 8.0);
  sensing::Contour2D bad = contour_msg(5);
  bad.quality(sensing::CONTOUR_AMBIGUOUS);
  bad.reason("two candidates");
  EXPECT_FALSE(contour_from_msg(bad, &c, &why));
  EXPECT_NE(why.find("two candidates"), std::string::npos) << why;
  EXPECT_FALSE(contour_from_msg(contour_msg(1), &c, &why));
  sensing::Contour2D nan = contour_msg(4);
  nan.points()[2].x(NAN);
  EXPECT_FALSE(contour_from_msg(nan, &c, &why));
  EXPECT_NE(why.find("non-finite"), std::string::npos);
}

TEST(DloConversionsTest, PoseCommandAndMatrix) {
  actuation::DualGripperState s;
  s.left_pose().x(1);
  s.left_pose().y(2);
  s.left_pose().theta(3);
  s.right_pose().x(4);
  s.right_pose().y(5);
  s.right_pose().theta(6);
  const Pose6d r = pose_from_msg(s);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r(i), i + 1.0);
  actuation::DualGripperCommand cmd;
  fill_command(r, &cmd);
  EXPECT_EQ(cmd.left().theta(), 3.0);
  EXPECT_EQ(cmd.right().x(), 4.0);
  estimation::InteractionMatrix m;
  m.valid(true);
  m.rows(2);
  m.cols(6);
  std::vector<double> d(12);
  for (int i = 0; i < 12; ++i) d[static_cast<std::size_t>(i)] = i;
  m.data(d);
  const Eigen::MatrixXd L = matrix_from_msg(m);
  ASSERT_EQ(L.rows(), 2);
  EXPECT_EQ(L(1, 0), 6.0);  // row-major
  EXPECT_EQ(L(0, 5), 5.0);
  m.rows(3);  // size mismatch
  EXPECT_EQ(matrix_from_msg(m).size(), 0);
  m.rows(2);
  m.valid(false);
  EXPECT_EQ(matrix_from_msg(m).size(), 0);
  EXPECT_EQ(vector_from(to_std(Eigen::Vector3d(1, 2, 3))), Eigen::Vector3d(1, 2, 3));
}

}  // namespace
}  // namespace pliant::dlo
