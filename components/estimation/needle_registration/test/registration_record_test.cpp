// The registration record: round trip and errors that name the file and line.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <fstream>

#include "estimation/needle_registration/registration_record.hpp"

namespace pliant::needle_registration {
namespace {

std::string temp_path(const char* tag) {
  return "/tmp/pliant_registration_record_test_" + std::string(tag) + "_" + std::to_string(::getpid()) + ".txt";
}

TEST(RegistrationRecord, RoundTrip) {
  const std::string path = temp_path("rt");
  RegistrationRecord r;
  r.pose = {0.25, -0.5, -150.125, 179.5, 0.25, -0.75};
  r.translation_se_mm = {0.1, 0.2, 0.3};
  r.rotation_se_deg = {0.01, 0.02, 0.03};
  r.position_rms_mm = 0.6;
  r.axis_rms_deg = 0.1;
  r.stations = 18;
  std::string why;
  ASSERT_TRUE(write_registration_record(path, r, &why)) << why;
  const auto back = read_registration_record(path, &why);
  ASSERT_TRUE(back.has_value()) << why;
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(back->pose[i], r.pose[i]);
  EXPECT_DOUBLE_EQ(back->translation_se_mm[2], 0.3);
  EXPECT_DOUBLE_EQ(back->rotation_se_deg[1], 0.02);
  EXPECT_EQ(back->stations, 18);
  const auto loaded = load_registration_record(path);
  EXPECT_NE(loaded.summary.find("18 stations"), std::string::npos) << loaded.summary;
  ::unlink(path.c_str());
}

TEST(RegistrationRecord, ErrorsNameTheFileAndLine) {
  const std::string path = temp_path("bad");
  {
    std::ofstream f(path);
    f << "# header\nx 1\ny 2\nz three\n";
  }
  std::string why;
  EXPECT_FALSE(read_registration_record(path, &why).has_value());
  EXPECT_EQ(why, path + ":4: z: 'three' is not a number");
  {
    std::ofstream f(path);
    f << "x 1\ny 2\nz 3\nroll 4\npitch 5\n";
  }
  EXPECT_FALSE(read_registration_record(path, &why).has_value());
  EXPECT_EQ(why, path + ": no 'yaw' line");
  ::unlink(path.c_str());
  try {
    load_registration_record(path);
    FAIL() << "a missing file was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("registration_file: " + path + ": cannot open"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("needle_registration.xml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pliant::needle_registration
