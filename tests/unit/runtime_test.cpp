// Runtime behaviour a component author relies on: parameter parsing and validation,
// --describe, command-line errors, configure errors naming parameter and value.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>

#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/errors.hpp"
#include "pliant/runtime/parameters.hpp"

using pliant::runtime::ParameterSpec;
using pliant::runtime::ParameterType;
using pliant::runtime::ParameterValue;

namespace {

ParameterSpec real_spec(double lo, double hi) {
  ParameterSpec s;
  s.name = "gain";
  s.type = ParameterType::kReal;
  s.default_value = 1.0;
  s.min = lo;
  s.max = hi;
  return s;
}

struct RunResult {
  int code = -1;
  std::string output;
};

RunResult run(const std::string& command) {
  RunResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p)) r.output += buf.data();
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string bin(const std::string& name) {
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  return std::string(build ? build : "build") + "/bin/" + name;
}

}  // namespace

TEST(Parameters, RealParsesAndChecksRange) {
  auto s = real_spec(0.0, 10.0);
  std::string err;
  auto v = s.parse(" 2.5 ", &err);
  ASSERT_TRUE(v) << err;
  EXPECT_DOUBLE_EQ(std::get<double>(*v), 2.5);
  EXPECT_FALSE(s.parse("11", &err));
  EXPECT_NE(err.find("gain"), std::string::npos);
  EXPECT_NE(err.find("11"), std::string::npos);
  EXPECT_NE(err.find("range"), std::string::npos);
  EXPECT_FALSE(s.parse("abc", &err));
  EXPECT_NE(err.find("'abc'"), std::string::npos);
  EXPECT_FALSE(s.parse("nan", &err));
  EXPECT_FALSE(s.parse("1,5", &err)) << "decimal comma must be rejected, not read as 1";
}

TEST(Parameters, IntegerRejectsFractionsAndOverflow) {
  ParameterSpec s;
  s.name = "count";
  s.type = ParameterType::kInteger;
  s.default_value = std::int64_t{0};
  s.min = 0;
  std::string err;
  ASSERT_TRUE(s.parse("42", &err));
  EXPECT_FALSE(s.parse("4.2", &err));
  EXPECT_FALSE(s.parse("-1", &err));
  EXPECT_FALSE(s.parse("99999999999999999999999", &err));
}

TEST(Parameters, BoolSpellings) {
  ParameterSpec s;
  s.name = "enabled";
  s.type = ParameterType::kBool;
  s.default_value = false;
  std::string err;
  for (const char* t : {"true", "1", "yes", "on"}) EXPECT_TRUE(std::get<bool>(*s.parse(t, &err))) << t;
  for (const char* t : {"false", "0", "no", "off"}) EXPECT_FALSE(std::get<bool>(*s.parse(t, &err))) << t;
  EXPECT_FALSE(s.parse("maybe", &err));
}

TEST(Parameters, FixedSizeVector) {
  ParameterSpec s;
  s.name = "target";
  s.type = ParameterType::kRealVector;
  s.size = 3;
  s.default_value = std::vector<double>{0, 0, 0};
  s.min = -200;
  s.max = 200;
  std::string err;
  auto v = s.parse("3.6 14.9, 78.1", &err);
  ASSERT_TRUE(v) << err;
  EXPECT_EQ(std::get<std::vector<double>>(*v), (std::vector<double>{3.6, 14.9, 78.1}));
  EXPECT_FALSE(s.parse("1 2", &err));
  EXPECT_NE(err.find("expected 3"), std::string::npos);
  EXPECT_FALSE(s.parse("1 2 300", &err));
  EXPECT_NE(err.find("element 2"), std::string::npos);
  EXPECT_FALSE(s.parse("1 x 3", &err));
}

TEST(Parameters, StringChoicesAndPaths) {
  ParameterSpec s;
  s.name = "variant";
  s.type = ParameterType::kString;
  s.default_value = std::string("nominal");
  s.choices = {"nominal", "robust"};
  std::string err;
  EXPECT_TRUE(s.parse("robust", &err));
  EXPECT_FALSE(s.parse("fancy", &err));
  EXPECT_NE(err.find("nominal, robust"), std::string::npos);
  ParameterSpec p;
  p.name = "file";
  p.type = ParameterType::kPath;
  p.default_value = std::string();
  p.must_exist = true;
  EXPECT_FALSE(p.parse("/definitely/not/here", &err));
  EXPECT_TRUE(p.parse("/", &err));
}

TEST(Parameters, JsonRoundTrip) {
  auto s = real_spec(-1.0, 1.0);
  s.unit = "1/m";
  s.description = "a gain";
  const auto back = ParameterSpec::from_json(s.to_json());
  EXPECT_EQ(back.name, s.name);
  EXPECT_EQ(back.type, s.type);
  EXPECT_EQ(*back.min, -1.0);
  EXPECT_EQ(*back.max, 1.0);
  EXPECT_EQ(back.unit, "1/m");
  EXPECT_FALSE(back.dynamic);
  EXPECT_EQ(s.to_json()["dynamic"], false) << "--describe states dynamic for every parameter";
  s.dynamic = true;
  EXPECT_TRUE(ParameterSpec::from_json(s.to_json()).dynamic);
  EXPECT_THROW(ParameterSpec::from_json(nlohmann::json{{"name", "x"}}), pliant::runtime::ParameterError);
}

TEST(Parameters, RangeTextAsListed) {
  EXPECT_EQ(real_spec(0.0, 10.0).range_text(), "[0, 10]");
  ParameterSpec s = real_spec(0.0, 1.0);
  s.max.reset();
  EXPECT_EQ(s.range_text(), "[0, inf]");
  s.min.reset();
  EXPECT_EQ(s.range_text(), "");
  s.type = ParameterType::kString;
  s.choices = {"a", "b"};
  EXPECT_EQ(s.range_text(), "one of: a, b");
}

TEST(Clock, SimTimeIsMonotonic) {
  pliant::runtime::Clock c(pliant::runtime::ClockKind::kSim);
  EXPECT_EQ(c.now_ns(), 0);
  c.advance_to(5'000'000);
  c.advance_to(1'000'000);  // a late, older tick must not move time back
  EXPECT_EQ(c.now_ns(), 5'000'000);
}

TEST(ComponentProcess, DescribeListsPortsParametersActivities) {
  auto r = run(bin("test_listener") + " --describe");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["type"], "test_listener");
  EXPECT_EQ(j["role"], "none") << "no role declared: neither a scorer nor a bench";
  ASSERT_EQ(j["ports"].size(), 1u);
  EXPECT_EQ(j["ports"][0]["name"], "in");
  EXPECT_EQ(j["ports"][0]["direction"], "input");
  EXPECT_EQ(j["ports"][0]["type"], "pliant::common::VectorStamped");
  EXPECT_EQ(j["ports"][0]["topic"], "chatter");
  bool has_expect = false;
  for (const auto& p : j["parameters"]) {
    has_expect |= p["name"] == "expect" && p["type"] == "integer";
    EXPECT_TRUE(p.contains("dynamic") && p["dynamic"].is_boolean()) << p.dump();
  }
  EXPECT_TRUE(has_expect);
  ASSERT_EQ(j["activities"].size(), 2u);
  EXPECT_EQ(j["activities"][0]["kind"], "on_sample");
  EXPECT_EQ(j["activities"][1]["kind"], "periodic");
}

TEST(ComponentProcess, BadCommandLineExits2) {
  auto r = run(bin("test_talker") + " --clock moon");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("'moon'"), std::string::npos) << r.output;
  r = run(bin("test_talker") + " --run-id");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--run-id needs a value"), std::string::npos) << r.output;
  r = run(bin("test_talker") + " --remap nosuchport=x --domain 229");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("nosuchport"), std::string::npos) << r.output;
}

TEST(ComponentProcess, BadParameterIsAConfigureErrorNamingIt) {
  auto r = run("timeout 20 " + bin("test_talker") + " --name t --domain 229 --autostart --param rate=fast");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("parameter 'rate' = 'fast'"), std::string::npos) << r.output;
  r = run("timeout 20 " + bin("test_talker") + " --name t --domain 229 --autostart --param nosuch=1");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("unknown parameter 'nosuch'"), std::string::npos) << r.output;
}

TEST(ComponentProcess, ConfigureFailureFromTheComponent) {
  auto r = run("timeout 20 " + bin("test_talker") + " --name t --domain 229 --autostart --param fail_on_configure=true");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("fail_on_configure is set"), std::string::npos) << r.output;
}
