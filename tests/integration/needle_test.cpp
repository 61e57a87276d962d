// Needle insertion bundle, end to end: `pliant launch deployments/needle_insertion.xml` (and
// needle_calibration.xml) as a process, with the real bench, driver, EKF, steering and
// scorer processes over DDS on the sim clock; assertions on the launcher's `result:` line.
//
// Each test uses its own DDS domain (and hence its own tracker pty /tmp/pliant-aurora-<d>),
// in 140..149 and 55..56 (away from the launch/topic tests' domains). The chain's tracker
// registration is measured: the first case of a ctest run runs needle_registration.xml once
// (about 50 s of sim time) and every case hands that record to its deployments under test
// (registration_run below). Fast insertions (4-5 mm/s instead
// of 1 mm/s) at a high real-time factor keep the file within a few minutes on a loaded
// 2-core machine. Environment (set by ctest): PLIANT_SOURCE_DIR, PLIANT_BUILD_DIR.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/deployment_run.hpp"
#include "tests/support/topic_probe.hpp"

namespace {

using pliant::testing::read_text_file;
using pliant::testing::started_pid;

using pliant::testing::run_deployment;
using pliant::testing::source_dir;
using Outcome = pliant::testing::DeploymentOutcome;

Outcome run(const std::string& deployment, const std::vector<std::string>& args, const std::string& tag,
            double duration_s = 100.0) {
  return run_deployment(deployment, args, tag, duration_s);
}

// The registration procedure through its deployment, once per run of this file: ctest runs
// every case as its own process, so the first case that needs a record measures it (on its
// own domain, before its deployments use it) and the later cases of the same ctest
// invocation read that record and the launcher's log (flock-serialised). The key is the
// parent process (ctest, or the shell that runs the binary) and its start time, so another
// ctest run never sees it; a record older than the binaries or the deployment that made it
// is measured again. The record is at registration_path().
std::string registration_key() {
  const pid_t parent = ::getppid();
  std::string start = "0";
  // /proc/<pid>/stat field 22 is the start time (after the ')' that ends the command name).
  const std::string stat = read_text_file("/proc/" + std::to_string(parent) + "/stat");
  const std::size_t close = stat.rfind(')');
  if (close != std::string::npos) {
    std::istringstream fields(stat.substr(close + 2));
    std::string f;
    for (int i = 3; i <= 22 && fields >> f; ++i)
      if (i == 22) start = f;
  }
  return std::to_string(parent) + "_" + start;
}
std::string registration_path() { return "/tmp/pliant_needle_test_registration_" + registration_key() + ".txt"; }

// Modification time of a file (0 if it does not exist).
double mtime_s(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0.0;
  return static_cast<double>(st.st_mtim.tv_sec) + 1e-9 * static_cast<double>(st.st_mtim.tv_nsec);
}

const Outcome& registration_run(int domain) {
  static std::optional<Outcome> outcome;
  if (outcome) return *outcome;
  const std::string record = registration_path(), log = record + ".log", lock = record + ".lock";
  const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd >= 0) ::flock(fd, LOCK_EX);
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  double newest_input = mtime_s(source_dir() + "/deployments/needle_registration.xml");
  for (const char* bin : {"needle_bench", "magnetic_tracker", "insertion_sequencer", "needle_registration"})
    newest_input = std::max(newest_input, mtime_s(std::string(build ? build : ".") + "/bin/" + bin));
  const double made = std::min(mtime_s(record), mtime_s(log));
  if (made > newest_input) {
    Outcome o;
    o.log = read_text_file(log);
    pliant::testing::parse_result(o.log, &o);
    o.exit_code = o.have_result && o.success ? 0 : -1;
    std::printf("[registration] shared record %s (measured by an earlier case of this run)\n", record.c_str());
    outcome = o;
  } else {
    ::unlink(record.c_str());
    outcome = run("needle_registration.xml",
                  {"domain:=" + std::to_string(domain), "rtf:=20", "registration_file:=" + record, "--clock-mode",
                   "lockstep"},  // lockstep: a loaded machine lost stations on the free clock (16-17 of 18)
                  "registration", 150.0);
    if (outcome->have_result && outcome->success) {
      std::ofstream(log) << outcome->log;
    } else {
      ::unlink(log.c_str());  // the next case measures it again
    }
  }
  if (fd >= 0) ::close(fd);  // releases the lock
  return *outcome;
}
// The argument every chain deployment of these tests gets (fails the test when the
// registration did not produce a record).
std::string registration_arg(int domain) {
  const Outcome& o = registration_run(domain);
  EXPECT_TRUE(o.have_result && o.success) << o.tail();
  return "registration_file:=" + registration_path();
}

// Fast insertion: 4 mm/s (the EKF scales its angle process noise with the speed itself,
// README of needle_ekf) at rtf 5. Higher factors starve the 40 Hz tracker poll on a loaded 2-core
// machine (0.25 s of sim time is 25 ms of wall time at rtf 10) and the steering holds on a
// stale estimate.
// No calibration record here (the deployment reads $PLIANT_NEEDLE_CALIBRATION by default):
// these tests pin the wiring with the dissertation's calibrated curvature (the `curvature`
// arg); the calibration -> record path has its own test below.
std::vector<std::string> insertion_args(int domain, const std::string& target) {
  return {"domain:=" + std::to_string(domain), "target:=" + target, "rtf:=5", "speed:=0.004", "curvature_file:=",
          registration_arg(domain)};
}
// The same on the lockstep clock (no component falls behind, so a loaded machine slows the
// run down instead of starving the tracker poll and the steering; same inputs, same result).
// rtf 20 is a ceiling: since fe6188e the insertion reaches ~6 on an idle machine. Table 6.1
// and the robustness pair run here; the tracker kill, the registered insertion and the
// calibration stay on the paced free clock.
std::vector<std::string> lockstep_insertion_args(int domain, const std::string& target) {
  auto a = insertion_args(domain, target);
  for (auto& x : a)
    if (x == "rtf:=5") x = "rtf:=20";
  a.insert(a.end(), {"--clock-mode", "lockstep"});
  return a;
}

// ---------------------------------------------------------------------------------------
// Table 6.1: trials 1 (shallow, +y), 5 (straight ahead, deep) and 8 (far -y, Fig. 6.20).
// Paper: 2.15, 1.60 and 0.98 mm; success = true tip within 2.0 mm (needle_metrics).
TEST(NeedleInsertion, Table61TargetsAreReachedWithin2mm) {
  const std::vector<std::pair<int, std::string>> trials{{1, "3.6 14.9 78.1"}, {5, "0.1 0.9 127.5"},
                                                        {8, "-5.9 -40.3 121.0"}};
  int domain = 140;
  for (const auto& [trial, target] : trials) {
    SCOPED_TRACE("Table 6.1 trial " + std::to_string(trial) + ", target " + target);
    const Outcome o =
        run("needle_insertion.xml", lockstep_insertion_args(domain++, target), "t61_" + std::to_string(trial));
    ASSERT_TRUE(o.have_result) << o.tail();
    EXPECT_EQ(o.exit_code, 0) << o.tail();
    EXPECT_TRUE(o.success) << o.tail();
    EXPECT_LE(o.at("tip_error_mm"), 2.0);
    // The controller stops on its estimate: that must be close to the target too.
    EXPECT_LE(o.at("estimated_error_mm"), 2.0);
    // It inserted (and did not run past the target).
    const double target_z = std::strtod(target.substr(target.rfind(' ')).c_str(), nullptr);
    EXPECT_GT(o.at("depth_mm"), 0.8 * target_z);
    EXPECT_LT(o.at("depth_mm"), 1.2 * target_z);
  }
}

// ---------------------------------------------------------------------------------------
// Calibration: 3 straight insertions to the protocol's 150 mm at 2 mm/s (the protocol's
// 1 mm/s doubled for wall time: the bench's speed effect makes that needle 2 % straighter,
// and the truth it is scored against is that of the same insertions); curvature_fit's mean
// radius vs the bench's true radii of the same trials. The fit's error of the mean is
// radius_se_mm; for n runs it must agree with the run-to-run spread radius_sd/sqrt(n) (the SE
// of a mean). The true radii are those of the same needles, so the trial-to-trial draw cancels
// and the residual is the fit's own error: |error| <= 3 SE of the mean (z = 3, ~0.3 % false
// alarms). Every insertion must pass the fit's split-half check (insertions == n): it failed
// 1 run in 4 before the check's SEs included the tracker noise's serial correlation
// (curvature_fit README, "Correlated tracker noise").
TEST(NeedleCalibration, ThreeTrialsIdentifyTheRadiusWithinItsStandardError) {
  const int n = 3;
  const std::string record = "/tmp/pliant_needle_test_calibration_" + std::to_string(::getpid()) + ".txt";
  ::unlink(record.c_str());
  const Outcome o = run("needle_calibration.xml",
                        {"domain:=145", "trials:=" + std::to_string(n), "speed:=0.002", "rtf:=8",
                         "radius_tolerance_pct:=5", "calibration_file:=" + record, registration_arg(145)},
                        "calibration", 240.0);
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_EQ(o.exit_code, 0) << o.tail();
  const double r = o.at("radius_mm"), se = o.at("radius_se_mm"), sd = o.at("radius_sd_mm");
  const double truth = o.at("true_radius_mm"), err_pct = o.at("radius_error_pct");
  ASSERT_TRUE(std::isfinite(r) && std::isfinite(se) && std::isfinite(sd) && std::isfinite(truth)) << o.tail();
  EXPECT_EQ(o.at("insertions"), n);
  // The bench draws r ~ N(121, 3.5) mm: the identified radius is a plausible needle.
  EXPECT_GT(r, 121.0 - 4 * 3.5);
  EXPECT_LT(r, 121.0 + 4 * 3.5);
  EXPECT_NEAR(err_pct, 100.0 * (r - truth) / truth, 1e-3);
  // SE of the mean consistent with the reported spread.
  EXPECT_NEAR(se, sd / std::sqrt(static_cast<double>(n)), 0.05 * sd / std::sqrt(static_cast<double>(n)) + 1e-3);
  const double tol_pct = 100.0 * 3.0 * std::max(se, sd / std::sqrt(static_cast<double>(n))) / truth;
  // The tolerance itself must be meaningful (else the check could not fail): SD 3.5 mm
  // of 121 mm over 3 runs gives ~5 %; far larger means the fit is broken.
  EXPECT_LT(tol_pct, 10.0);
  EXPECT_LE(std::abs(err_pct), tol_pct) << "radius " << r << " mm vs true " << truth << " mm, SE " << se;
  // The record the insertion deployment reads (its curvature_file) holds the same result.
  const std::string text = read_text_file(record);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("\\ncurvature ([0-9.eE+-]+)\\n"))) << record << ":\n" << text;
  EXPECT_NEAR(std::strtod(m[1].str().c_str(), nullptr), 1e3 / r, 1e-3 * 1e3 / r);
  EXPECT_NE(text.find("\ninsertions " + std::to_string(n) + "\n"), std::string::npos) << text;
  ::unlink(record.c_str());
}

// ---------------------------------------------------------------------------------------
// Robustness (Fig. 6.18 in spirit): the controller and the filter believe a curvature 15 %
// below the needle's (true kappa = 1.15 kappa_hat, needle radius fixed at 121 mm). With the
// moderate gains of the steering README (poles -20, -5 +- 8.7j /m) and the target
// (-45, 30, 125) mm from the zero entry pose, the nominal law misses it and the robust one
// reaches it.
TEST(NeedleInsertion, RobustLawReachesATargetTheNominalLawMissesUnderCurvatureError) {
  const std::string kappa_hat = std::to_string(1.0 / 0.121 / 1.15);
  auto args = [&](int domain, const std::string& variant) {
    auto a = lockstep_insertion_args(domain, "-45 30 125");
    a.insert(a.end(), {"curvature:=" + kappa_hat, "radius_sd:=0", "entry_angles:=0 0 0", "poles:=20 10 0.5",
                       "variant:=" + variant});
    return a;
  };
  const Outcome nominal = run("needle_insertion.xml", args(146, "nominal"), "nominal");
  const Outcome robust = run("needle_insertion.xml", args(147, "robust"), "robust");
  ASSERT_TRUE(nominal.have_result) << nominal.tail();
  ASSERT_TRUE(robust.have_result) << robust.tail();
  EXPECT_FALSE(nominal.success) << "nominal tip error " << nominal.at("tip_error_mm") << " mm";
  EXPECT_GT(nominal.at("tip_error_mm"), 4.0);
  EXPECT_TRUE(robust.success) << robust.tail();
  EXPECT_LE(robust.at("tip_error_mm"), 2.0);
  EXPECT_LT(robust.at("tip_error_mm"), nominal.at("tip_error_mm"));
}

// ---------------------------------------------------------------------------------------
// The tracker driver is killed (SIGKILL) mid-insertion: the launcher respawns it (respawn
// policy of the deployment), the EKF bridges the gap on the unit readback, and the insertion
// still ends with a result and the needle not run past the target. "Mid-insertion" is read
// off the insertion unit's own readback (needle/unit_state), and "respawned" off the tracker's
// samples (a new writer on tracker/measurement), not off timings or the launcher's wording.
TEST(NeedleInsertion, TrackerKilledMidInsertionIsRespawnedAndTheInsertionEnds) {
  // 2 mm/s at rtf 5: ~8 s of wall time of inserting towards Table 6.1 trial 1 (78 mm deep).
  // The respawn is under test here, not the law's reach. The deep targets (trials 4, 6) at
  // 2 mm/s sometimes end at a 10-28 mm closest approach with the rotation saturated, with or
  // without the kill (before the EKF modelled the coil offset).
  const int domain = 148;
  const std::string target = "3.6 14.9 78.1";
  constexpr double kKillDepth = 0.025;  // m: a third of the way in
  using pliant::actuation::InsertionUnitState;
  using pliant::sensing::TrackerMeasurement;
  using SampleInfo = eprosima::fastdds::dds::SampleInfo;
  const std::string registration = registration_arg(domain);  // before the probes join the domain
  pliant::testing::TopicProbe<InsertionUnitState> unit(domain, "needle/unit_state", "reliable");
  pliant::testing::TopicProbe<TrackerMeasurement> tracker(domain, "tracker/measurement", "sensor");
  const pliant::testing::LaunchedDeployment l = pliant::testing::start_deployment(
      "needle_insertion.xml",
      {"domain:=" + std::to_string(domain), "target:=" + target, "rtf:=5", "speed:=0.002", "curvature_file:=",
       registration},
      120.0, "tracker_kill");
  const auto at_kill_depth =
      unit.wait_for([&](const InsertionUnitState& u, const SampleInfo&) { return u.insertion_depth() >= kKillDepth; },
                    90.0);
  ASSERT_TRUE(at_kill_depth.has_value()) << "the unit never reached " << kKillDepth * 1e3 << " mm:\n"
                                         << read_text_file(l.log_path);
  ASSERT_TRUE(tracker.next(10.0).has_value()) << "no tracker measurement while inserting:\n" << read_text_file(l.log_path);
  const auto first_writer = tracker.last_info().publication_handle;
  // The pid to kill is only in the launcher's log.
  const std::optional<pid_t> pid = started_pid(read_text_file(l.log_path), "tracker", 0);
  ASSERT_TRUE(pid.has_value()) << read_text_file(l.log_path);
  ASSERT_EQ(::kill(*pid, SIGKILL), 0) << "tracker pid " << *pid;
  // The respawned driver publishes again, from a new writer, while the needle is still in.
  const auto respawned = tracker.wait_for(
      [&](const TrackerMeasurement&, const SampleInfo& info) { return info.publication_handle != first_writer; },
      60.0);
  EXPECT_TRUE(respawned.has_value()) << "no measurement from a respawned tracker after the kill:\n"
                                     << read_text_file(l.log_path);
  const Outcome o = pliant::testing::wait_deployment(l, 150.0);
  std::printf("[tracker_kill] killed at %.1f mm, %.1f s wall, exit %d\n", at_kill_depth->insertion_depth() * 1e3,
              o.wall_s, o.exit_code);
  for (const auto& [k, v] : o.figures) std::printf("    %s = %g\n", k.c_str(), v);
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_TRUE(o.exit_code == 0 || o.exit_code == 2) << o.tail();
  EXPECT_TRUE(std::isfinite(o.at("tip_error_mm")));
  EXPECT_GT(o.at("depth_mm"), kKillDepth * 1e3);  // it went on inserting after the kill
  EXPECT_LT(o.at("depth_mm"), 78.1 + 10.0);        // stopped, not run through the target
  // The respawned driver feeds the filter again, so the loop closes on the target: as
  // close as without the kill (the success bound), measured 0.22 mm.
  EXPECT_LE(o.at("tip_error_mm"), 2.0) << o.tail();
  if (o.have_result) std::remove(l.log_path.c_str());
}

// ---------------------------------------------------------------------------------------
// Registration (issue 14): the procedure through its deployment (fixture coil over the real
// pty, the unit's registration tour, the Ceres fit), scored here against the bench's
// placement, which only this test reads (from the deployment file: the chain never sees
// it); then an insertion whose tracker uses the fitted record.
std::vector<double> deployment_default(const std::string& file, const std::string& arg) {
  const std::string text = read_text_file(source_dir() + "/deployments/" + file);
  std::smatch m;
  EXPECT_TRUE(std::regex_search(text, m, std::regex("<arg name=\"" + arg + "\" default=\"([^\"]*)\"")))
      << file << " has no default for " << arg;
  std::vector<double> v;
  std::istringstream ss(m[1].str());
  for (double x; ss >> x;) v.push_back(x);
  return v;
}

std::map<std::string, double> record_values(const std::string& path) {
  std::map<std::string, double> out;
  std::istringstream ss(read_text_file(path));
  for (std::string line; std::getline(ss, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string k;
    double v;
    if (ls >> k >> v) out[k] = v;
  }
  return out;
}

// R = Rz(yaw) Ry(pitch) Rx(roll) of x y z mm, roll pitch yaw deg, as 3x3 row-major.
std::array<double, 9> rotation_rpy(double r, double p, double y) {
  const double d = M_PI / 180.0;
  r *= d, p *= d, y *= d;
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p), cy = std::cos(y),
               sy = std::sin(y);
  return {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, sy * cp, sy * sp * sr + cy * cr,
          sy * sp * cr - cy * sr, -sp, cp * sr, cp * cr};
}

TEST(NeedleRegistration, TheProcedureMeasuresThePlacementAndAnInsertionUsesIt) {
  const Outcome& reg = registration_run(55);
  ASSERT_TRUE(reg.have_result) << reg.tail();
  ASSERT_TRUE(reg.success) << reg.tail();
  EXPECT_EQ(reg.at("stations"), 18);  // 3 depths x 6 angles, none lost
  const auto rec = record_values(registration_path());
  ASSERT_EQ(rec.count("yaw"), 1u) << read_text_file(registration_path());
  const std::vector<double> truth = deployment_default("needle_registration.xml", "entry_in_tracker");
  ASSERT_EQ(truth.size(), 6u);
  EXPECT_EQ(truth, deployment_default("needle_insertion.xml", "entry_in_tracker"));  // the same phantom
  const double dx = rec.at("x") - truth[0], dy = rec.at("y") - truth[1], dz = rec.at("z") - truth[2];
  const double t_err = std::sqrt(dx * dx + dy * dy + dz * dz);
  const auto Ra = rotation_rpy(rec.at("roll"), rec.at("pitch"), rec.at("yaw"));
  const auto Rb = rotation_rpy(truth[3], truth[4], truth[5]);
  double trace = 0.0;  // trace(Ra^T Rb)
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) trace += Ra[3 * k + i] * Rb[3 * k + i];
  const double r_err = std::acos(std::clamp((trace - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
  std::printf("[registration] translation error %.3f mm (%.3f %.3f %.3f), rotation error %.4f deg; residual %.3f mm "
              "/ %.3f deg RMS; SE %.3f %.3f %.3f mm, %.4f %.4f %.4f deg\n",
              t_err, dx, dy, dz, r_err, reg.at("position_rms_mm"), reg.at("axis_rms_deg"), rec.at("se_x"),
              rec.at("se_y"), rec.at("se_z"), rec.at("se_rx"), rec.at("se_ry"), rec.at("se_rz"));
  // Measured (2026-12-20, seed 1, domain 57): 0.69 mm and 0.13 deg off the placement, residual
  // 0.71 mm / 0.18 deg RMS, SE 0.11 mm / 0.03-0.06 deg. The error is the room's distortion
  // (<= 1 mm, smooth, a common offset over the fixture's 8 cm) that no fit of a rigid
  // transform can remove, so its bound is the distortion bound plus 3 SE of the noise. The
  // rotation error comes from the distortion's gradient over the fixture's stations (at most
  // 12.6 um/mm, i.e. 0.72 deg in the worst case): bound 0.36 deg, 2.8x the measured 0.13.
  EXPECT_LT(t_err, 1.0 + 3 * 0.11);
  EXPECT_LT(r_err, 0.36);
  EXPECT_LT(reg.at("position_rms_mm"), 1.5);
  EXPECT_GT(reg.at("position_rms_mm"), 0.05);  // the bench's noise is in the residual: not a copy
  // An insertion whose tracker uses the record (Table 6.1 trial 1).
  const Outcome o = run("needle_insertion.xml", insertion_args(56, "3.6 14.9 78.1"), "registered_insertion");
  ASSERT_TRUE(o.have_result) << o.tail();
  EXPECT_TRUE(o.success) << o.tail();
  EXPECT_LE(o.at("tip_error_mm"), 2.0);
}

// No chain component is given the bench's placement: `pliant check --json` resolves every
// needle deployment with a distinctive entry_in_tracker, which must appear once (the
// bench's parameter) and never as a tracker `registration`.
TEST(NeedleRegistration, NoChainComponentIsGivenTheBenchPlacement) {
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  ASSERT_NE(build, nullptr);
  const std::string placement = "1.5 -2.5 -151.5 178 1 2";
  for (const char* file : {"needle_registration.xml", "needle_calibration.xml", "needle_insertion.xml",
                           "needle_insertion_liver.xml"}) {
    SCOPED_TRACE(file);
    const std::string cmd = std::string(build) + "/bin/pliant check --json " + source_dir() + "/deployments/" + file +
                            " 'entry_in_tracker:=" + placement + "' 2>&1";
    std::string out;
    if (FILE* p = ::popen(cmd.c_str(), "r")) {
      char buf[4096];
      for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
      ASSERT_EQ(::pclose(p), 0) << out;
    }
    std::size_t count = 0;
    for (std::size_t at = out.find(placement); at != std::string::npos; at = out.find(placement, at + 1)) ++count;
    EXPECT_EQ(count, 1u) << out;
    EXPECT_NE(out.find("\"entry_in_tracker\": \"" + placement + "\""), std::string::npos) << out;
    EXPECT_EQ(out.find("\"registration\":"), std::string::npos) << out;
  }
}

// At the end of the run: remove the shared-memory segments the processes left behind.
class ShmClean : public ::testing::Environment {
 public:
  void TearDown() override {
    if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) std::fprintf(stderr, "fastdds shm clean failed\n");
  }
};
[[maybe_unused]] ::testing::Environment* const kShmClean = ::testing::AddGlobalTestEnvironment(new ShmClean);

}  // namespace
