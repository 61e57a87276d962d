// The calibration file that carries the identified curvature from needle_calibration.xml to
// needle_insertion.xml: round trip, and every way a record can be unusable, named.
#include "estimation/curvature_fit/calibration_record.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

namespace pliant::curvature_fit {
namespace {

std::string temp_path(const char* name) {
  return std::string("/tmp/pliant_calrec_") + std::to_string(::getpid()) + "_" + name;
}

void write_text(const std::string& p, const std::string& text) { std::ofstream(p) << text; }

TEST(CalibrationRecord, RoundTrip) {
  const std::string p = temp_path("ok");
  CurvatureRecord r{8.1234, 0.0912, 0.1231, 0.0013, 0.0041, 10};
  std::string why;
  ASSERT_TRUE(write_curvature_record(p, r, &why)) << why;
  const auto back = read_curvature_record(p, &why);
  ASSERT_TRUE(back) << why;
  EXPECT_DOUBLE_EQ(back->curvature, 8.1234);
  EXPECT_DOUBLE_EQ(back->curvature_se, 0.0912);
  EXPECT_DOUBLE_EQ(back->radius, 0.1231);
  EXPECT_DOUBLE_EQ(back->radius_sd, 0.0041);
  EXPECT_EQ(back->insertions, 10);
  ::unlink(p.c_str());
}

TEST(CalibrationRecord, LoadForTheChainSaysWhatItReadAndWarnsOnFewInsertions) {
  const std::string p = temp_path("load");
  std::string why;
  ASSERT_TRUE(write_curvature_record(p, {8.25, 0.05, 0.1212, 0.001, 0.002, 2}, &why)) << why;
  const auto loaded = load_curvature_record(p);
  EXPECT_DOUBLE_EQ(loaded.record.curvature, 8.25);
  EXPECT_EQ(loaded.summary, "nominal curvature from " + p + ": 8.2500 +- 0.0500 1/m (r = 121.21 mm, 2 insertions)");
  EXPECT_EQ(loaded.warning, p + ": only 2 calibration insertions (the protocol uses 10)");
  ASSERT_TRUE(write_curvature_record(p, {8.25, 0.05, 0.1212, 0.001, 0.002, 10}, &why)) << why;
  EXPECT_EQ(load_curvature_record(p).warning, "");
  ::unlink(p.c_str());
  try {
    load_curvature_record(p);
    FAIL() << "a missing record must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("curvature_file: " + p, 0), 0u) << e.what();
  }
}

TEST(CalibrationRecord, UnusableRecordsAreNamedWithFileAndLine) {
  std::string why;
  EXPECT_FALSE(read_curvature_record(temp_path("absent"), &why));
  EXPECT_NE(why.find("needle_calibration.xml"), std::string::npos) << why;
  const std::string p = temp_path("bad");
  write_text(p, "# c\ncurvature 8\ncurvature_se x\ninsertions 3\n");
  EXPECT_FALSE(read_curvature_record(p, &why));
  EXPECT_NE(why.find(p + ":3: curvature_se"), std::string::npos) << why;
  write_text(p, "curvature 8\ncurvature 9\n");
  EXPECT_FALSE(read_curvature_record(p, &why));
  EXPECT_NE(why.find(":2: curvature appears twice"), std::string::npos) << why;
  write_text(p, "curvature 8\ninsertions 2\n");
  EXPECT_FALSE(read_curvature_record(p, &why));
  EXPECT_NE(why.find("no 'curvature_se'"), std::string::npos) << why;
  write_text(p, "curvature -1\ncurvature_se 0\ninsertions 2\n");
  EXPECT_FALSE(read_curvature_record(p, &why));
  EXPECT_NE(why.find("> 0"), std::string::npos) << why;
  write_text(p, "curvature 8 9\n");
  EXPECT_FALSE(read_curvature_record(p, &why));
  EXPECT_NE(why.find(":1: expected 'key value'"), std::string::npos) << why;
  CurvatureRecord bad{std::nan(""), 0, 0, 0, 0, 0};
  EXPECT_FALSE(write_curvature_record(p, bad, &why));
  EXPECT_FALSE(write_curvature_record("/nonexistent_dir/x", CurvatureRecord{8, 0.1, 0.12, 0, 0, 1}, &why));
  EXPECT_NE(why.find("/nonexistent_dir/x"), std::string::npos) << why;
  ::unlink(p.c_str());
}

}  // namespace
}  // namespace pliant::curvature_fit
