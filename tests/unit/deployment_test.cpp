// Deployment format: parsing, resolution, diagnostics with file:line, and `pliant check`'s
// validation against component descriptions and QoS profiles (tools/pliant).

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tools/pliant/check.hpp"
#include "tools/pliant/deployment.hpp"
#include "tools/pliant/describe.hpp"
#include "tools/pliant/qos_profiles.hpp"

namespace fs = std::filesystem;
using namespace pliant::deployment;

namespace {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "pliant_deploy_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  /// Writes `content` to `name` (subdirectories created) and returns the full path.
  std::string write(const std::string& name, const std::string& content) const {
    const fs::path p = path_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << content;
    return p.string();
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

/// 1-based line of the first occurrence of `needle` in `text`: tests state which element
/// an error belongs to instead of hard-coding numbers that drift when fixtures change.
int line_of(const std::string& text, const std::string& needle) {
  const size_t pos = text.find(needle);
  if (pos == std::string::npos) throw std::runtime_error("fixture has no '" + needle + "'");
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
}

std::string all(const std::vector<Diagnostic>& errors) {
  std::string out;
  for (const auto& e : errors) out += "  " + e.str() + "\n";
  return out;
}

/// The diagnostic in `file` (path suffix) at `line` whose message contains `text`, if any.
const Diagnostic* find_error(const std::vector<Diagnostic>& errors, const std::string& file, int line,
                             const std::string& text) {
  for (const auto& e : errors) {
    const std::string& f = e.where.file;
    const bool file_ok = f.size() >= file.size() && f.compare(f.size() - file.size(), file.size(), file) == 0;
    if (file_ok && e.where.line == line && e.message.find(text) != std::string::npos) return &e;
  }
  return nullptr;
}

#define EXPECT_ERROR(errors, file, line, text)                                                          \
  EXPECT_NE(find_error(errors, file, line, text), nullptr)                                              \
      << "expected " << (file) << ":" << (line) << ": ..." << (text) << "... among:\n" << all(errors)

const char* kTalker = R"({"type":"test_talker","description":"publishes vectors",
  "ports":[{"name":"out","direction":"output","type":"pliant::common::VectorStamped","topic":"chatter","qos":"reliable","description":""}],
  "parameters":[{"name":"rate","type":"real","default":10.0,"min":0.1,"max":1000.0,"unit":"Hz","description":""},
                {"name":"count","type":"integer","default":5,"min":0,"max":100},
                {"name":"enabled","type":"bool","default":true},
                {"name":"mode","type":"string","default":"a","choices":["a","b"]},
                {"name":"target","type":"real_vector","size":3,"default":[0,0,0],"min":-1.0,"max":1.0}],
  "activities":[{"name":"publish","kind":"periodic","rate_hz":10.0,"rate_parameter":"rate"}]})";

const char* kListener = R"({"type":"test_listener","description":"",
  "ports":[{"name":"in","direction":"input","type":"pliant::common::VectorStamped","topic":"chatter","qos":"reliable"}],
  "parameters":[],
  "activities":[{"name":"echo","kind":"on_sample","port":"in"}]})";

const char* kHeaderListener = R"({"type":"header_listener","description":"",
  "ports":[{"name":"in","direction":"input","type":"pliant::common::Header","topic":"chatter"}],
  "parameters":[]})";

const char* kQos = R"~(<?xml version="1.0"?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="pliant_participant"/>
    <data_writer profile_name="reliable"/>
    <data_reader profile_name="reliable"/>
    <data_writer profile_name="sensor"/>
  </profiles>
</dds>
)~";

MapDescribeProvider test_types() {
  return MapDescribeProvider(
      {{"test_talker", kTalker}, {"test_listener", kListener}, {"header_listener", kHeaderListener}});
}

// ---------------------------------------------------------------------------------------
// Parsing and resolution

TEST(Deployment, ResolvesArgsIncludesGroupsEnvAndRespawn) {
  TempDir dir;
  dir.write("common.xml", R"~(<deployment name="common">
  <arg name="x" doc="required by the includer"/>
  <arg name="rate" default="5"/>
  <component name="bench" type="test_talker">
    <param name="target" value="$(arg x)"/>
    <param name="rate" value="$(arg rate)"/>
  </component>
</deployment>
)~");
  const std::string top = R"~(<deployment name="demo" domain="$(arg domain)" clock="sim" real_time_factor="20"
            sim_step="0.002" clock_master="bench" qos_file="$(dirname)/profiles/q.xml">
  <arg name="domain" default="42" doc="DDS domain"/>
  <arg name="target" default="3.6 14.9 78.1"/>
  <arg name="required_thing"/>
  <include file="$(dirname)/common.xml"> <arg name="x" value="$(arg target)"/> </include>
  <group ns="left">
    <group ns="inner">
      <component name="talker" type="test_talker" host="robot1" after="/bench"
                 respawn="true" respawn_delay="0.5" max_retries="4">
        <param name="rate" value="$(arg required_thing)"/>
        <port name="out" topic="chatter" qos="reliable"/>
        <env name="FOO" value="bar"/>
      </component>
    </group>
    <component name="listener" type="test_listener" after="inner/talker">
      <port name="in" topic="/global/chatter" external="true"/>
    </component>
  </group>
</deployment>
)~";
  const std::string path = dir.write("demo.xml", top);
  const ParseResult r = load_deployment(path, {{"required_thing", "7"}});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  const Deployment& d = r.deployment;
  EXPECT_EQ(d.name, "demo");
  EXPECT_EQ(d.domain, 42);
  EXPECT_EQ(d.clock.kind, ClockKind::sim);
  EXPECT_DOUBLE_EQ(d.clock.real_time_factor, 20.0);
  EXPECT_DOUBLE_EQ(d.clock.sim_step, 0.002);
  EXPECT_EQ(d.clock.master, "bench");
  EXPECT_EQ(d.qos_file, (dir.path() / "profiles" / "q.xml").string());
  EXPECT_EQ(d.args.at("target"), "3.6 14.9 78.1");
  EXPECT_EQ(d.args.at("required_thing"), "7");
  EXPECT_EQ(d.source_file, path);

  ASSERT_EQ(d.components.size(), 3u);
  const ComponentSpec& bench = d.components[0];
  EXPECT_EQ(bench.name, "bench");
  ASSERT_NE(bench.find_param("target"), nullptr);
  EXPECT_EQ(bench.find_param("target")->value, "3.6 14.9 78.1");
  EXPECT_EQ(bench.find_param("rate")->value, "5");
  EXPECT_TRUE(bench.location.file.size() > 0 && bench.location.file.find("common.xml") != std::string::npos);
  ASSERT_EQ(bench.location.included_from.size(), 1u);
  EXPECT_EQ(bench.location.included_from[0].line, line_of(top, "<include"));
  EXPECT_TRUE(bench.host.empty());

  const ComponentSpec* talker = d.find_component("left/inner/talker");
  ASSERT_NE(talker, nullptr);
  EXPECT_EQ(talker->type, "test_talker");
  EXPECT_EQ(talker->ns, "left/inner/");
  EXPECT_EQ(talker->host, "robot1");
  EXPECT_EQ(talker->after, std::vector<std::string>{"bench"});
  EXPECT_TRUE(talker->respawn.enabled);
  EXPECT_DOUBLE_EQ(talker->respawn.delay_s, 0.5);
  EXPECT_EQ(talker->respawn.max_retries, 4);
  EXPECT_EQ(talker->find_param("rate")->value, "7");
  EXPECT_EQ(talker->find_param("rate")->location.line, line_of(top, "<param name=\"rate\""));
  ASSERT_EQ(talker->ports.size(), 1u);
  EXPECT_EQ(talker->ports[0].topic, "left/inner/chatter");
  EXPECT_EQ(talker->ports[0].qos, "reliable");
  ASSERT_EQ(talker->env.size(), 1u);
  EXPECT_EQ(talker->env[0].name, "FOO");
  EXPECT_EQ(talker->env[0].value, "bar");
  EXPECT_EQ(talker->location.line, line_of(top, "<component name=\"talker\""));
  EXPECT_TRUE(talker->location.included_from.empty());

  const ComponentSpec* listener = d.find_component("left/listener");
  ASSERT_NE(listener, nullptr);
  EXPECT_EQ(listener->after, std::vector<std::string>{"left/inner/talker"});
  EXPECT_EQ(listener->ports[0].topic, "global/chatter");
  EXPECT_TRUE(listener->ports[0].external);
  EXPECT_FALSE(listener->respawn.enabled);
  EXPECT_EQ(listener->respawn.max_retries, 3);  // documented default
  // Unmapped ports: default topic in the instance's group, absolute defaults stay absolute.
  EXPECT_EQ(listener->topic_for("other", "status"), "left/status");
  EXPECT_EQ(listener->topic_for("other", "/pliant/status"), "pliant/status");
  EXPECT_EQ(listener->topic_for("in", "chatter"), "global/chatter");
}

TEST(Deployment, Substitutions) {
  TempDir dir;
  ::setenv("PLIANT_TEST_SET", "from-env", 1);
  ::unsetenv("PLIANT_TEST_UNSET");
  const std::string path = dir.write("s.xml", R"~(<deployment name="s">
  <arg name="a" default="1"/>
  <arg name="b" default="$(arg a)-$(arg a)"/>
  <component name="c" type="t">
    <param name="env" value="$(env PLIANT_TEST_SET)"/>
    <param name="env_default" value="x$(env PLIANT_TEST_UNSET  two  words )y"/>
    <param name="env_set_default" value="$(env PLIANT_TEST_SET unused)"/>
    <param name="dir" value="$(dirname)/data"/>
    <param name="chain" value="$(arg b)"/>
    <param name="literal" value="costs $5 (or $ 6)"/>
  </component>
</deployment>
)~");
  const ParseResult r = load_deployment(path, {});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  const ComponentSpec& c = r.deployment.components.at(0);
  EXPECT_EQ(c.find_param("env")->value, "from-env");
  EXPECT_EQ(c.find_param("env_default")->value, "xtwo  wordsy");
  EXPECT_EQ(c.find_param("env_set_default")->value, "from-env");
  EXPECT_EQ(c.find_param("dir")->value, (dir.path() / "data").string());
  EXPECT_EQ(c.find_param("chain")->value, "1-1");
  EXPECT_EQ(c.find_param("literal")->value, "costs $5 (or $ 6)");
}

TEST(Deployment, SubstitutionErrors) {
  TempDir dir;
  ::unsetenv("PLIANT_TEST_UNSET");
  const std::string text = R"~(<deployment name="s">
  <arg name="rate" default="1"/>
  <component name="a" type="t">
    <param name="p1" value="$(arg rtae)"/>
    <param name="p2" value="$(env PLIANT_TEST_UNSET)"/>
    <param name="p3" value="$(eval 1+1)"/>
    <param name="p4" value="$(arg rate"/>
  </component>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("s.xml", text), {});
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "\"p1\""), "unknown arg 'rtae'");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "\"p1\""), "did you mean 'rate'");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "\"p2\""), "environment variable 'PLIANT_TEST_UNSET' is not set");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "\"p3\""), "bad substitution '$(eval 1+1)'");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "\"p4\""), "unterminated substitution");
  EXPECT_EQ(r.errors.size(), 4u) << all(r.errors);
}

TEST(Deployment, ArgOverridesFromCommandLine) {
  const char* argv[] = {"demo.xml", "a:=1", "target:=3.6 14.9 78.1", "q:=\"x y\"", "--verbose", "a:=2", "e:="};
  const ArgOverrides o = parse_arg_overrides(7, argv);
  EXPECT_TRUE(o.errors.empty());
  EXPECT_EQ(o.args.at("a"), "2");
  EXPECT_EQ(o.args.at("target"), "3.6 14.9 78.1");
  EXPECT_EQ(o.args.at("q"), "x y");
  EXPECT_EQ(o.args.at("e"), "");
  EXPECT_EQ(o.rest, (std::vector<std::string>{"demo.xml", "--verbose"}));

  const ArgOverrides bad = parse_arg_overrides(std::vector<std::string>{":=x", "1a:=b", "a-b:=c"});
  EXPECT_EQ(bad.errors.size(), 3u);
  EXPECT_TRUE(bad.args.empty());

  TempDir dir;
  const std::string text = R"~(<deployment name="o" domain="$(arg domain)">
  <arg name="domain" default="1"/>
  <arg name="needed"/>
</deployment>
)~";
  const std::string path = dir.write("o.xml", text);
  const ParseResult ok = load_deployment(path, {{"domain", "7"}, {"needed", "x"}});
  ASSERT_TRUE(ok.ok()) << all(ok.errors);
  EXPECT_EQ(ok.deployment.domain, 7);

  const ParseResult missing = load_deployment(path, {});
  EXPECT_ERROR(missing.errors, "o.xml", line_of(text, "\"needed\""), "no default and was not given");
  EXPECT_ERROR(missing.errors, "o.xml", line_of(text, "\"needed\""), "needed:=VALUE");

  const ParseResult unknown = load_deployment(path, {{"needed", "x"}, {"domian", "3"}});
  EXPECT_ERROR(unknown.errors, "o.xml", 1, "arg domian:=3 given on the command line is not declared");
  EXPECT_ERROR(unknown.errors, "o.xml", 1, "did you mean 'domain'");
  EXPECT_EQ(unknown.errors.size(), 1u) << all(unknown.errors);
}

TEST(Deployment, GroupNamesTopicsAndAfter) {
  TempDir dir;
  const std::string text = R"~(<deployment name="g">
  <component name="bench" type="t"/>
  <group ns="a">
    <component name="x" type="t" after="/bench"/>
    <group ns="b/c">
      <component name="y" type="t" after="/a/x z">
        <port name="out" topic="data"/>
        <port name="abs" topic="/truth/data"/>
        <port name="qos_only" qos="sensor"/>
      </component>
      <component name="z" type="t"/>
    </group>
  </group>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("g.xml", text), {});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  const ComponentSpec* y = r.deployment.find_component("a/b/c/y");
  ASSERT_NE(y, nullptr);
  EXPECT_EQ(y->after, (std::vector<std::string>{"a/x", "a/b/c/z"}));
  EXPECT_EQ(y->find_port("out")->topic, "a/b/c/data");
  EXPECT_EQ(y->find_port("abs")->topic, "truth/data");
  EXPECT_EQ(y->find_port("qos_only")->topic, "");
  EXPECT_EQ(y->topic_for("qos_only", "raw"), "a/b/c/raw");
  EXPECT_EQ(r.deployment.find_component("a/x")->after, std::vector<std::string>{"bench"});
  EXPECT_EQ(resolve_name("n/", "/abs"), "abs");
  EXPECT_EQ(resolve_name("n/", "rel"), "n/rel");
}

TEST(Deployment, StructuralErrorsNameFileLineAndElement) {
  TempDir dir;
  const std::string text = R"~(<deployment name="e" domain="x" clock="sim" real_time_factor="0" sim_step="-1">
  <component name="a" type="t" rspawn="true">
    <parm name="p" value="1"/>
  </component>
  <component name="b"/>
  <component name="c" type="t" respawn_delay="-0.5" max_retries="-1" respawn="maybe"/>
  <component name="a" type="t"/>
  <component name="d" type="t" after="nobody a"/>
  <component name="f" type="t">
    <param name="p" value="1"/>
    <param name="p" value="2"/>
    <port name="out" topic="bad topic"/>
  </component>
  <widget/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("e.xml", text), {});
  EXPECT_ERROR(r.errors, "e.xml", 1, "domain=\"x\": not an integer");
  EXPECT_ERROR(r.errors, "e.xml", 1, "real_time_factor=\"0\": must be > 0");
  EXPECT_ERROR(r.errors, "e.xml", 1, "sim_step=\"-1\": must be > 0");
  EXPECT_ERROR(r.errors, "e.xml", 1, "clock=\"sim\" needs clock_master");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "rspawn"), "<component name=\"a\">: unknown attribute 'rspawn' (did you mean 'respawn'?)");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "<parm"), "unknown element <parm> in <component name=\"a\"> (did you mean 'param'?)");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "<component name=\"b\""), "<component name=\"b\">: missing required attribute 'type'");
  const int c_line = line_of(text, "<component name=\"c\"");
  EXPECT_ERROR(r.errors, "e.xml", c_line, "respawn_delay=\"-0.5\": must be >= 0");
  EXPECT_ERROR(r.errors, "e.xml", c_line, "max_retries=\"-1\": must be >= 0");
  EXPECT_ERROR(r.errors, "e.xml", c_line, "respawn=\"maybe\": not a boolean");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "<component name=\"a\" type=\"t\"/>"),
               "duplicate instance name 'a' (first defined at ");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "after=\"nobody a\""), "after: unknown instance 'nobody'");
  const int second_p = line_of(text, "<param name=\"p\" value=\"2\"");
  EXPECT_ERROR(r.errors, "e.xml", second_p, "param 'p' given twice in <component name=\"f\">");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "bad topic"), "topic=\"bad topic\": not a topic name");
  EXPECT_ERROR(r.errors, "e.xml", line_of(text, "<widget"), "unknown element <widget> in <deployment name=\"e\">");
  // Every problem is reported in one run, nothing twice.
  EXPECT_EQ(r.errors.size(), 15u) << all(r.errors);
  // The textual form is "file:line: message".
  const Diagnostic* d = find_error(r.errors, "e.xml", second_p, "given twice");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->str().rfind(d->where.file + ":" + std::to_string(second_p) + ": <param name=\"p\">", 0), 0u) << d->str();
}

TEST(Deployment, SchedulingAttribute) {
  TempDir dir;
  const std::string text = R"~(<deployment name="s" domain="1">
  <arg name="pipeline" default="fifo:10"/>
  <component name="a" type="t" scheduling="$(arg pipeline)"/>
  <component name="b" type="t" scheduling="rr:99"/>
  <component name="c" type="t" scheduling="nice:-20"/>
  <component name="d" type="t" scheduling="inherit"/>
  <component name="e" type="t"/>
  <component name="f" type="t" scheduling="fifo:0"/>
  <component name="g" type="t" scheduling="nice:20"/>
  <component name="h" type="t" scheduling="idle"/>
  <component name="i" type="t" scheduling="deadline:3"/>
  <component name="j" type="t" scheduling="fifo:ten"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("s.xml", text), {{"pipeline", "nice:5"}});
  using Kind = SchedulingPolicy::Kind;
  auto policy = [&](const char* name) { return r.deployment.find_component(name)->scheduling; };
  EXPECT_EQ(policy("a").kind, Kind::kNice);  // the command line overrides the arg's default
  EXPECT_EQ(policy("a").value, 5);
  EXPECT_EQ(policy("b").kind, Kind::kRoundRobin);
  EXPECT_EQ(policy("b").value, 99);
  EXPECT_EQ(policy("c").to_string(), "nice:-20");
  EXPECT_EQ(policy("d").kind, Kind::kInherit);
  EXPECT_EQ(policy("e").kind, Kind::kInherit);  // documented default
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "fifo:0"), "scheduling=\"fifo:0\": '0' is not a priority in [1, 99]");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "nice:20"), "scheduling=\"nice:20\": '20' is not a nice value in [-20, 19]");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "idle"), "scheduling=\"idle\": unknown scheduling; expected inherit");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "deadline"), "unknown policy 'deadline'");
  EXPECT_ERROR(r.errors, "s.xml", line_of(text, "fifo:ten"), "'ten' is not a priority");
  EXPECT_EQ(r.errors.size(), 5u) << all(r.errors);
  // Round trip of the attribute's syntax.
  for (const char* t : {"inherit", "fifo:1", "rr:42", "nice:-3", "nice:19"}) {
    const auto p = SchedulingPolicy::parse(t, nullptr);
    ASSERT_TRUE(p) << t;
    EXPECT_EQ(p->to_string(), t);
  }
}

TEST(Deployment, ClockMasterMustExistAndAfterHint) {
  TempDir dir;
  const std::string text = R"~(<deployment name="m" clock="sim" clock_master="bnch">
  <component name="bench" type="t"/>
  <group ns="g">
    <component name="x" type="t" after="bench"/>
  </group>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("m.xml", text), {});
  EXPECT_ERROR(r.errors, "m.xml", 1, "clock_master=\"bnch\": unknown instance (did you mean 'bench'?)");
  EXPECT_ERROR(r.errors, "m.xml", line_of(text, "<component name=\"x\""),
               "unknown instance 'g/bench' (written 'bench' in group 'g/')");
  EXPECT_ERROR(r.errors, "m.xml", line_of(text, "<component name=\"x\""), "write '/bench'");
  EXPECT_EQ(r.errors.size(), 2u) << all(r.errors);
}

TEST(Deployment, CycleInAfter) {
  TempDir dir;
  const std::string text = R"~(<deployment name="c">
  <component name="a" type="t" after="c"/>
  <component name="b" type="t" after="a"/>
  <component name="c" type="t" after="b"/>
  <component name="self" type="t" after="self"/>
  <component name="ok" type="t" after="a"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("c.xml", text), {});
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "<component name=\"b\""), "start-order cycle a -> c -> b -> a");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "\"self\""), "start-order cycle self -> self");
  EXPECT_EQ(r.errors.size(), 2u) << all(r.errors);
}

TEST(Deployment, IncludeErrorsSayWhereTheFileWasIncluded) {
  TempDir dir;
  const std::string inner = R"~(<deployment name="inner" domain="3">
  <arg name="x"/>
  <arg name="y" default="1"/>
  <component name="c" type="t" respawn_delay="oops"/>
</deployment>
)~";
  const std::string top = R"~(<deployment name="top">
  <include file="inner.xml"/>
  <include file="inner.xml">
    <arg name="x" value="1"/>
    <arg name="z" value="2"/>
  </include>
  <include file="missing.xml"/>
  <include file="self.xml"/>
</deployment>
)~";
  dir.write("inner.xml", inner);
  dir.write("self.xml", "<deployment name=\"self\">\n  <include file=\"self.xml\"/>\n</deployment>\n");
  const ParseResult r = load_deployment(dir.write("top.xml", top), {});
  // The missing arg is reported at the include, where the fix goes.
  const int first_include = line_of(top, "<include file=\"inner.xml\"/>");
  EXPECT_ERROR(r.errors, "top.xml", first_include, "does not set arg 'x'");
  EXPECT_ERROR(r.errors, "top.xml", line_of(top, "name=\"z\""), "declares no arg 'z'");
  EXPECT_ERROR(r.errors, "top.xml", line_of(top, "missing.xml"), "cannot read file");
  EXPECT_ERROR(r.errors, "self.xml", 2, "self.xml -> ");
  // Errors inside the included file carry the include chain.
  const Diagnostic* bad = find_error(r.errors, "inner.xml", line_of(inner, "oops"), "respawn_delay=\"oops\": not a number");
  ASSERT_NE(bad, nullptr) << all(r.errors);
  ASSERT_FALSE(bad->where.included_from.empty());
  EXPECT_NE(bad->str().find("(included from "), std::string::npos) << bad->str();
  EXPECT_ERROR(r.errors, "inner.xml", 1, "attribute 'domain' is only allowed in the top-level deployment file");
  // Both includes define instance "c": the second is a duplicate.
  EXPECT_ERROR(r.errors, "inner.xml", line_of(inner, "<component"), "duplicate instance name 'c'");
}

TEST(Deployment, MalformedXmlAndWrongRoot) {
  TempDir dir;
  const ParseResult bad = load_deployment(dir.write("bad.xml", "<deployment name=\"b\">\n  <component name=\"a\" type=\"t\">\n</deployment>\n"), {});
  ASSERT_EQ(bad.errors.size(), 1u) << all(bad.errors);
  EXPECT_GE(bad.errors[0].where.line, 2);
  EXPECT_NE(bad.errors[0].message.find("malformed XML"), std::string::npos);

  const ParseResult root = load_deployment(dir.write("root.xml", "<launch/>\n"), {});
  EXPECT_ERROR(root.errors, "root.xml", 1, "root element must be <deployment>, not <launch>");

  const ParseResult none = load_deployment((dir.path() / "nope.xml").string(), {});
  EXPECT_ERROR(none.errors, "nope.xml", 0, "cannot read file");
}

// ---------------------------------------------------------------------------------------
// Issue 12: pass_all_args, if/unless, respawn backoff and heartbeat attributes, env defaults

TEST(Deployment, PassAllArgsForwardsEveryArgAndCommandLineReachesTheIncludedFile) {
  TempDir dir;
  dir.write("chain.xml", R"~(<deployment name="chain">
  <arg name="rate"/>
  <arg name="mode" default="a" doc="chain mode"/>
  <arg name="count" default="5" doc="how many"/>
  <component name="talker" type="test_talker">
    <param name="rate" value="$(arg rate)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="count" value="$(arg count)"/>
  </component>
</deployment>
)~");
  const std::string top_text = R"~(<deployment name="top">
  <arg name="rate" default="20" doc="Hz"/>
  <arg name="unused_here" default="x"/>
  <include file="chain.xml" pass_all_args="true">
    <arg name="count" value="7"/>
  </include>
</deployment>
)~";
  const std::string top = dir.write("top.xml", top_text);
  const ParseResult r = load_deployment(top, {{"mode", "b"}});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  const ComponentSpec* t = r.deployment.find_component("talker");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->find_param("rate")->value, "20");  // the includer's arg
  EXPECT_EQ(t->find_param("mode")->value, "b");   // command line, declared only by the chain
  EXPECT_EQ(t->find_param("count")->value, "7");  // an <arg> child wins over pass_all_args

  // What the command line can set: the top level's args, then the chain's that no includer
  // declares and no <arg> child sets.
  std::vector<std::string> names;
  for (const auto& a : r.deployment.arg_specs) names.push_back(a.name);
  EXPECT_EQ(names, (std::vector<std::string>{"rate", "unused_here", "mode"}));
  const ArgSpec& mode = r.deployment.arg_specs[2];
  EXPECT_EQ(mode.default_value, std::optional<std::string>("a"));
  EXPECT_EQ(mode.doc, "chain mode");
  EXPECT_EQ(mode.value, "b");
  EXPECT_EQ(mode.location.line, 3);
  EXPECT_NE(mode.location.file.find("chain.xml"), std::string::npos);
  const std::string text = args_text(r.deployment);
  EXPECT_NE(text.find("mode (default: \"a\") = \"b\"\n    chain mode\n    declared at "), std::string::npos) << text;
  EXPECT_NE(text.find("rate (default: \"20\")\n    Hz\n"), std::string::npos) << text;
  const std::string json = args_json(top, r.deployment);
  EXPECT_NE(json.find("\"name\": \"mode\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"value\": \"b\""), std::string::npos) << json;

  // A command-line arg nobody declares is still an error at the <deployment>.
  const ParseResult typo = load_deployment(top, {{"mdoe", "b"}});
  EXPECT_ERROR(typo.errors, "top.xml", 1, "arg mdoe:=b given on the command line is not declared by <deployment name=\"top\"> (did you mean 'mode'?)");
  // Without pass_all_args the chain's required arg is not set, and the command line does not
  // reach the chain.
  const std::string plain = dir.write("plain.xml", R"~(<deployment name="plain">
  <arg name="rate" default="20"/>
  <include file="chain.xml"/>
</deployment>
)~");
  const ParseResult p = load_deployment(plain, {{"mode", "b"}});
  EXPECT_ERROR(p.errors, "plain.xml", 3, "does not set arg 'rate'");
  EXPECT_ERROR(p.errors, "plain.xml", 1, "arg mode:=b given on the command line is not declared");
  // pass_all_args must be a boolean.
  const std::string bad = dir.write("bad.xml", R"~(<deployment name="bad">
  <include file="chain.xml" pass_all_args="all"/>
</deployment>
)~");
  EXPECT_ERROR(load_deployment(bad, {}).errors, "bad.xml", 2, "pass_all_args=\"all\": not a boolean");
}

TEST(Deployment, IfAndUnlessOnComponentGroupIncludeAndParam) {
  TempDir dir;
  dir.write("extra.xml", R"~(<deployment name="extra">
  <component name="extra" type="test_talker"/>
</deployment>
)~");
  const std::string text = R"~(<deployment name="cond">
  <arg name="on" default="true"/>
  <arg name="off" default="0"/>
  <component name="kept" type="test_talker" if="$(arg on)">
    <param name="rate" value="1" if="$(arg off)"/>
    <param name="rate" value="2" unless="$(arg off)"/>
    <param name="count" value="3" if="$(arg on)" unless="$(arg on)"/>
  </component>
  <component name="dropped" type="test_talker" unless="$(arg on)"/>
  <group ns="g" if="$(arg off)">
    <component name="in_group" type="test_talker"/>
  </group>
  <group ns="h" if="1">
    <component name="in_h" type="test_talker"/>
  </group>
  <include file="extra.xml" if="$(arg off)"/>
  <include file="missing_but_skipped.xml" if="false"/>
</deployment>
)~";
  const std::string path = dir.write("cond.xml", text);
  ParseResult r = load_deployment(path, {});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  std::vector<std::string> names;
  for (const auto& c : r.deployment.components) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"kept", "h/in_h"}));
  const ComponentSpec* kept = r.deployment.find_component("kept");
  ASSERT_EQ(kept->params.size(), 1u);  // rate=2 only; count has if and unless both true
  EXPECT_EQ(kept->params[0].value, "2");
  EXPECT_EQ(kept->params[0].location.line, line_of(text, "value=\"2\""));

  // Flipping the args flips every element, include included.
  r = load_deployment(path, {{"on", "false"}, {"off", "1"}});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  names.clear();
  for (const auto& c : r.deployment.components) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"dropped", "g/in_group", "h/in_h", "extra"}));
}

TEST(Deployment, ConditionsAcceptOnlyTrueFalseOneZero) {
  TempDir dir;
  dir.write("extra.xml", "<deployment name=\"extra\"/>\n");
  const std::string text = R"~(<deployment name="bad">
  <arg name="x" default="yes"/>
  <component name="a" type="test_talker" if="$(arg x)"/>
  <component name="b" type="test_talker">
    <param name="rate" value="1" unless="maybe"/>
  </component>
  <group ns="g" if="TRUE"/>
  <include file="extra.xml" unless=""/>
  <component name="c" type="test_talker" if="$(arg nope)"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("bad.xml", text), {});
  EXPECT_ERROR(r.errors, "bad.xml", line_of(text, "name=\"a\""),
               "<component name=\"a\"> if=\"yes\": not a condition (expected true, false, 1 or 0");
  EXPECT_ERROR(r.errors, "bad.xml", line_of(text, "unless=\"maybe\""), "<param name=\"rate\"> unless=\"maybe\": not a condition");
  EXPECT_ERROR(r.errors, "bad.xml", line_of(text, "<group"), "<group ns=\"g\"> if=\"TRUE\": not a condition");
  EXPECT_ERROR(r.errors, "bad.xml", line_of(text, "<include"), "unless=\"\": not a condition");
  EXPECT_ERROR(r.errors, "bad.xml", line_of(text, "name=\"c\""), "unknown arg 'nope'");
  EXPECT_EQ(r.errors.size(), 5u) << all(r.errors);
  // An element with a bad condition is left out, not guessed.
  EXPECT_EQ(r.deployment.find_component("a"), nullptr);
  ASSERT_NE(r.deployment.find_component("b"), nullptr);
  EXPECT_TRUE(r.deployment.find_component("b")->params.empty());
}

TEST(Deployment, RespawnBackoffUnlimitedRetriesAndHeartbeatTimeout) {
  TempDir dir;
  const std::string text = R"~(<deployment name="r" heartbeat_timeout="8">
  <component name="a" type="t" respawn="true" respawn_delay="0.5" max_retries="unlimited"/>
  <component name="b" type="t" respawn="true" respawn_delay="0.2" respawn_max_delay="1" heartbeat_timeout="2.5"/>
  <component name="c" type="t"/>
  <component name="tight" type="t" respawn="true" respawn_delay="0" max_retries="unlimited"/>
  <component name="finite" type="t" respawn="true" respawn_delay="0" max_retries="4"/>
  <component name="inverted" type="t" respawn="true" respawn_delay="2" respawn_max_delay="1"/>
  <component name="bad_hb" type="t" heartbeat_timeout="0"/>
  <component name="bad_retries" type="t" max_retries="many"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("r.xml", text), {});
  EXPECT_ERROR(r.errors, "r.xml", line_of(text, "name=\"tight\""),
               "<component name=\"tight\">: respawn_delay=\"0\" with max_retries=\"unlimited\" restarts a failing "
               "component in a tight loop for ever");
  EXPECT_ERROR(r.errors, "r.xml", line_of(text, "name=\"inverted\""), "respawn_max_delay=\"1\": must be >= respawn_delay (2 s)");
  EXPECT_ERROR(r.errors, "r.xml", line_of(text, "name=\"bad_hb\""), "heartbeat_timeout=\"0\": must be > 0");
  EXPECT_ERROR(r.errors, "r.xml", line_of(text, "name=\"bad_retries\""), "max_retries=\"many\": not an integer");
  EXPECT_EQ(r.errors.size(), 4u) << all(r.errors);

  const ComponentSpec* a = r.deployment.find_component("a");
  const ComponentSpec* b = r.deployment.find_component("b");
  const ComponentSpec* c = r.deployment.find_component("c");
  ASSERT_TRUE(a && b && c);
  EXPECT_TRUE(a->respawn.unlimited());
  EXPECT_EQ(a->respawn.retries_text(), "unlimited");
  EXPECT_EQ(a->heartbeat_timeout_s, 8.0);  // the deployment's
  EXPECT_EQ(b->heartbeat_timeout_s, 2.5);  // its own
  EXPECT_EQ(c->respawn.max_retries, 3);
  // delay, 2 delay, 4 delay, ... capped.
  EXPECT_DOUBLE_EQ(a->respawn.delay_for(1), 0.5);
  EXPECT_DOUBLE_EQ(a->respawn.delay_for(2), 1.0);
  EXPECT_DOUBLE_EQ(a->respawn.delay_for(4), 4.0);
  EXPECT_DOUBLE_EQ(a->respawn.delay_for(100), 30.0);
  EXPECT_DOUBLE_EQ(b->respawn.delay_for(1), 0.2);
  EXPECT_DOUBLE_EQ(b->respawn.delay_for(3), 0.8);
  EXPECT_DOUBLE_EQ(b->respawn.delay_for(4), 1.0);
  // Without any heartbeat attribute the default stays 5 s.
  const ParseResult d = load_deployment(dir.write("d.xml", "<deployment name=\"d\"><component name=\"x\" type=\"t\"/></deployment>\n"), {});
  ASSERT_TRUE(d.ok()) << all(d.errors);
  EXPECT_EQ(d.deployment.components[0].heartbeat_timeout_s, 5.0);
}

TEST(Deployment, DomainFromTheEnvironmentWithADefault) {
  TempDir dir;
  const std::string path = dir.write("env.xml", R"~(<deployment name="e" domain="$(arg domain)">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)"/>
</deployment>
)~");
  ::unsetenv("PLIANT_DOMAIN");
  ParseResult r = load_deployment(path, {});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  EXPECT_EQ(r.deployment.domain, 0);
  ::setenv("PLIANT_DOMAIN", "17", 1);
  r = load_deployment(path, {});
  EXPECT_EQ(r.deployment.domain, 17);
  r = load_deployment(path, {{"domain", "171"}});  // tests pass their own
  EXPECT_EQ(r.deployment.domain, 171);
  ::unsetenv("PLIANT_DOMAIN");
}

TEST(Deployment, ShippedDeploymentsFollowTheDomainRule) {
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  const fs::path dir = fs::path(src ? src : ".") / "deployments";
  if (!fs::exists(dir)) GTEST_SKIP() << dir << " not found";
  ::unsetenv("PLIANT_DOMAIN");
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".xml") continue;
    ++n;
    const ParseResult r = load_deployment(entry.path().string(), {{"target_file", "x.txt"}});
    EXPECT_EQ(r.deployment.domain, 0) << entry.path();
    bool declared = false;
    for (const auto& a : r.deployment.arg_specs)
      declared |= a.name == "domain" && a.default_value == std::optional<std::string>("$(env PLIANT_DOMAIN 0)");
    EXPECT_TRUE(declared) << entry.path() << ": <arg name=\"domain\" default=\"$(env PLIANT_DOMAIN 0)\"/> expected";
  }
  EXPECT_GE(n, 7);
}

// ---------------------------------------------------------------------------------------
// pliant check

CheckReport check_text(const TempDir& dir, const std::string& text, DescribeProvider& provider,
                       const std::string& default_qos = {}) {
  CheckOptions options;
  options.default_qos_file = default_qos;
  return check_deployment(load_deployment(dir.write("d.xml", text), {}), provider, options);
}

TEST(Check, ValidDeploymentUsesDefaultTopics) {
  TempDir dir;
  const std::string qos = dir.write("q.xml", kQos);
  auto provider = test_types();
  const std::string text = R"~(<deployment name="ok">
  <component name="talker" type="test_talker">
    <param name="rate" value="20"/>
    <param name="target" value="0.1, -0.2 0.3"/>
    <param name="mode" value="b"/>
  </component>
  <component name="listener" type="test_listener"/>
  <group ns="left">
    <component name="talker" type="test_talker"/>
    <component name="listener" type="test_listener"/>
  </group>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider, qos);
  ASSERT_TRUE(r.ok()) << all(r.errors);
  ASSERT_EQ(r.topics.size(), 2u);
  EXPECT_EQ(r.topics[0].name, "chatter");
  EXPECT_EQ(r.topics[1].name, "left/chatter");
  ASSERT_EQ(r.topics[1].endpoints.size(), 2u);
  EXPECT_EQ(r.topics[1].endpoints[0].instance, "left/talker");
  EXPECT_TRUE(r.topics[1].endpoints[0].writer);
  EXPECT_EQ(r.topics[1].endpoints[0].qos, "reliable");
}

TEST(Check, TopicTypeDisagreementNamesBothEndpoints) {
  TempDir dir;
  auto provider = test_types();
  const std::string text = R"~(<deployment name="t">
  <component name="talker" type="test_talker"/>
  <component name="h" type="header_listener"/>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider, dir.write("q.xml", kQos));
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"h\""),
               "topic 'chatter': h.in reads pliant::common::Header but talker.out writes "
               "pliant::common::VectorStamped (");
  EXPECT_EQ(r.errors.size(), 1u) << all(r.errors);
}

TEST(Check, InputWithoutWriterUnlessExternal) {
  TempDir dir;
  auto provider = test_types();
  const std::string text = R"~(<deployment name="w">
  <component name="talker" type="test_talker"/>
  <component name="lonely" type="test_listener">
    <port name="in" topic="chater"/>
  </component>
  <component name="remote" type="test_listener">
    <port name="in" topic="from_other_host" external="true"/>
  </component>
  <component name="wrong" type="test_talker">
    <port name="out" topic="x" external="true"/>
  </component>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider, dir.write("q.xml", kQos));
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "topic=\"chater\""),
               "topic 'chater': lonely.in reads pliant::common::VectorStamped but no component of this deployment writes it (did you mean 'chatter'?)");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "topic=\"x\""), "external=\"true\" only applies to input ports");
  EXPECT_EQ(r.errors.size(), 2u) << all(r.errors);
}

TEST(Check, OnlyScorersReadTruthTopics) {
  TempDir dir;
  const char* scorer = R"({"type":"test_scorer","description":"","role":"scorer",
    "ports":[{"name":"in","direction":"input","type":"pliant::common::VectorStamped","topic":"chatter"}],
    "parameters":[]})";
  const char* bench = R"({"type":"test_bench","description":"","role":"bench",
    "ports":[{"name":"in","direction":"input","type":"pliant::common::VectorStamped","topic":"chatter"}],
    "parameters":[]})";
  MapDescribeProvider provider({{"test_talker", kTalker}, {"test_listener", kListener},
                                {"test_scorer", scorer}, {"test_bench", bench}});
  const std::string text = R"~(<deployment name="truth">
  <component name="bench" type="test_talker">
    <port name="out" topic="truth/state"/>
  </component>
  <component name="scorer" type="test_scorer">
    <port name="in" topic="truth/state"/>
  </component>
  <component name="estimator" type="test_listener">
    <port name="in" topic="truth/state"/>
  </component>
  <component name="other_bench" type="test_bench">
    <port name="in" topic="truth/state"/>
  </component>
  <component name="fine" type="test_listener">
    <port name="in" topic="measured/truth/state" external="true"/>
  </component>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider, dir.write("q.xml", kQos));
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "<component name=\"estimator\"") + 1,
               "<port name=\"in\"> of estimator: reads 'truth/state', but only components whose role is scorer may "
               "read truth/* topics (test_listener declares role none)");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "<component name=\"other_bench\"") + 1,
               "(test_bench declares role bench)");
  EXPECT_EQ(r.errors.size(), 2u) << all(r.errors);
}

TEST(Check, DescriptionRoleMustBeKnown) {
  std::string why;
  EXPECT_FALSE(parse_description(R"({"type":"x","role":"judge"})", &why));
  EXPECT_NE(why.find("'role' is 'judge': expected none, scorer or bench"), std::string::npos) << why;
  const auto d = parse_description(R"({"type":"x"})", &why);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->role, "none");
}

TEST(Check, ParametersAndPortsAgainstDescription) {
  TempDir dir;
  auto provider = test_types();
  const std::string text = R"~(<deployment name="p">
  <component name="talker" type="test_talker">
    <param name="rat" value="1"/>
    <param name="rate" value="5000"/>
    <param name="count" value="2.5"/>
    <param name="enabled" value="perhaps"/>
    <param name="mode" value="c"/>
    <param name="target" value="0 0"/>
    <port name="outt" topic="x"/>
  </component>
  <component name="ghost" type="test_talkr"/>
  <component name="listener" type="test_listener"/>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider, dir.write("q.xml", kQos));
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"rat\""), "test_talker has no parameter 'rat' (did you mean 'rate'?)");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"5000\""), "<param name=\"rate\"> of talker (test_talker, real): parameter 'rate' = '5000'");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"2.5\""), "not an integer");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"perhaps\""), "not a bool");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "value=\"c\""), "not one of a, b");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"0 0\""), "expected 3 numbers, got 2");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"outt\""), "test_talker has no port 'outt' (did you mean 'out'?)");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "\"ghost\""),
               "<component name=\"ghost\" type=\"test_talkr\">: unknown component type 'test_talkr' (did you mean 'test_talker'?)");
  // With an undescribable type the graph is incomplete: no missing-writer guesses.
  EXPECT_EQ(r.errors.size(), 8u) << all(r.errors);
}

TEST(Check, QosProfilesByEndpointKind) {
  TempDir dir;
  const std::string qos = dir.write("profiles/q.xml", kQos);
  auto provider = test_types();
  const std::string text = R"~(<deployment name="q" qos_file="$(dirname)/profiles/q.xml">
  <component name="talker" type="test_talker">
    <port name="out" qos="sensor"/>
  </component>
  <component name="l1" type="test_listener">
    <port name="in" qos="sensor"/>
  </component>
  <component name="l2" type="test_listener">
    <port name="in" qos="relable"/>
  </component>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider);
  // "sensor" exists as a data_writer profile only.
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "<port name=\"in\" qos=\"sensor\""),
               "<port name=\"in\" qos=\"sensor\"> of l1: no data_reader profile 'sensor' in ");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "relable"), "no data_reader profile 'relable'");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "relable"), "(did you mean 'reliable'?)");
  EXPECT_EQ(r.errors.size(), 2u) << all(r.errors);

  // The description's default QoS is checked too, against the profiles file in use.
  const std::string no_reliable = dir.write("q2.xml", "<profiles><data_writer profile_name=\"sensor\"/></profiles>");
  const std::string text2 = "<deployment name=\"q2\">\n  <component name=\"talker\" type=\"test_talker\"/>\n</deployment>\n";
  const CheckReport r2 = check_text(dir, text2, provider, no_reliable);
  EXPECT_ERROR(r2.errors, "d.xml", 2, "port 'out' (default QoS of test_talker): no data_writer profile 'reliable'");

  const CheckReport r3 = check_text(dir, "<deployment name=\"q3\" qos_file=\"nowhere.xml\"/>\n", provider);
  EXPECT_ERROR(r3.errors, "d.xml", 1, "cannot read QoS profiles file");
}

const char* kQosPolicies = R"~(<?xml version="1.0"?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="sensor">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="sensor">
      <qos><reliability><kind>BEST_EFFORT</kind></reliability></qos>
    </data_reader>
    <data_writer profile_name="reliable">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="reliable">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_reader>
    <data_reader profile_name="latched">
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline></qos>
    </data_reader>
  </profiles>
</dds>
)~";

TEST(Check, IncompatibleQosPairsAreRejectedWithBothElements) {
  TempDir dir;
  const std::string qos = dir.write("q.xml", kQosPolicies);
  auto provider = test_types();
  const std::string text = R"~(<deployment name="q" qos_file="q.xml">
  <component name="talker" type="test_talker">
    <port name="out" qos="sensor"/>
  </component>
  <component name="ok" type="test_listener">
    <port name="in" qos="sensor"/>
  </component>
  <component name="strict" type="test_listener">
    <port name="in" qos="reliable"/>
  </component>
  <component name="late" type="test_listener">
    <port name="in" qos="latched"/>
  </component>
  <group ns="g">
    <component name="talker" type="test_talker"/>
    <component name="listener" type="test_listener"/>
  </group>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider);
  const int writer_line = line_of(text, "qos=\"sensor\"/>");
  const std::string writer = "with <port name=\"out\"> of talker (" + (dir.path() / "d.xml").string() + ":" +
                             std::to_string(writer_line) + ", writer profile 'sensor', ";
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "qos=\"reliable\""),
               "<port name=\"in\"> of strict: topic 'chatter': QoS of reader profile 'reliable' (" + qos + ":13) is incompatible " + writer);
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "qos=\"reliable\""), "reliability: BEST_EFFORT writer cannot serve a RELIABLE reader");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "qos=\"latched\""), "durability: VOLATILE writer cannot serve a TRANSIENT_LOCAL reader");
  EXPECT_ERROR(r.errors, "d.xml", line_of(text, "qos=\"latched\""), "deadline: writer offers inf but reader requests 0.1 s");
  // Matching pairs (sensor/sensor; the group's default reliable/reliable) pass.
  EXPECT_EQ(r.errors.size(), 2u) << all(r.errors);

  // The JSON report carries each error's file, line and element, and the wiring.
  const ParseResult parsed = load_deployment((dir.path() / "d.xml").string(), {});
  const std::string json = report_json("d.xml", parsed, r);
  EXPECT_NE(json.find("\"valid\": false"), std::string::npos);
  EXPECT_NE(json.find("\"line\": " + std::to_string(line_of(text, "qos=\"latched\""))), std::string::npos) << json;
  EXPECT_NE(json.find("\"element\": \"<port name=\\\"in\\\"> of late\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"name\": \"g/listener\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"topic\": \"g/chatter\""), std::string::npos) << json;

  // A bad policy value in the profiles file is reported with its line there.
  const std::string broken = dir.write("broken.xml", R"~(<dds><profiles>
  <data_writer profile_name="w"><qos>
    <reliability><kind>RELIABEL</kind></reliability>
  </qos></data_writer>
</profiles></dds>
)~");
  std::string why;
  EXPECT_FALSE(load_qos_profiles(broken, &why));
  EXPECT_EQ(why, broken + ":3: reliability kind 'RELIABEL' (expected RELIABLE or BEST_EFFORT)");
}

TEST(Check, ShippedProfilesResolveToTheirPolicies) {
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  const fs::path shipped = fs::path(src ? src : ".") / "deployments/profiles/pliant_qos.xml";
  if (!fs::exists(shipped)) GTEST_SKIP() << shipped << " not found";
  std::string error;
  const auto p = load_qos_profiles(shipped.string(), &error);
  ASSERT_TRUE(p) << error;
  using pliant::topic::Durability;
  using pliant::topic::Reliability;
  EXPECT_EQ(p->writer_qos.at("sensor").qos.reliability, Reliability::kBestEffort);
  EXPECT_EQ(p->reader_qos.at("reliable").qos.reliability, Reliability::kReliable);
  EXPECT_EQ(p->writer_qos.at("latched").qos.durability, Durability::kTransientLocal);
  EXPECT_EQ(p->reader_qos.at("latched").qos.durability, Durability::kTransientLocal);
}

TEST(Check, QosProfilesParser) {
  TempDir dir;
  std::string error;
  const auto p = load_qos_profiles(dir.write("q.xml", kQos), &error);
  ASSERT_TRUE(p) << error;
  EXPECT_EQ(p->writers, (std::set<std::string>{"reliable", "sensor"}));
  EXPECT_EQ(p->readers, (std::set<std::string>{"reliable"}));
  EXPECT_FALSE(load_qos_profiles(dir.write("bad.xml", "<dds><profiles>"), &error));
  EXPECT_NE(error.find("malformed XML"), std::string::npos) << error;
  // The shipped profiles define every intent for both endpoint kinds.
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  const fs::path shipped = fs::path(src ? src : ".") / "deployments/profiles/pliant_qos.xml";
  if (fs::exists(shipped)) {
    const auto s = load_qos_profiles(shipped.string(), &error);
    ASSERT_TRUE(s) << error;
    for (const char* name : {"reliable", "sensor", "latched", "large"}) {
      EXPECT_TRUE(s->writers.count(name) && s->readers.count(name)) << name;
    }
  }
}

/// Counts describe() calls to pin the per-run cache.
class CountingProvider : public DescribeProvider {
 public:
  explicit CountingProvider(DescribeProvider& inner) : inner_(inner) {}
  DescribeResult describe(const std::string& type) override {
    ++calls[type];
    return inner_.describe(type);
  }
  std::vector<std::string> known_types() const override { return inner_.known_types(); }
  std::map<std::string, int> calls;

 private:
  DescribeProvider& inner_;
};

TEST(Check, DescribesEachTypeOnce) {
  TempDir dir;
  auto map = test_types();
  CountingProvider provider(map);
  const std::string text = R"~(<deployment name="n">
  <component name="t1" type="test_talker"/>
  <component name="t2" type="test_talker"><port name="out" topic="two"/></component>
  <component name="l1" type="test_listener"/>
  <component name="l2" type="test_listener"><port name="in" topic="two"/></component>
</deployment>
)~";
  const CheckReport r = check_text(dir, text, provider, dir.write("q.xml", kQos));
  EXPECT_TRUE(r.ok()) << all(r.errors);
  EXPECT_EQ(provider.calls, (std::map<std::string, int>{{"test_talker", 1}, {"test_listener", 1}}));
}

// A bin directory of fake component executables (shell scripts) for the describe provider.
struct FakeBin {
  explicit FakeBin(const TempDir& dir) : path(dir.path() / "bin") { fs::create_directories(path); }
  void script(const std::string& name, const std::string& body) const {
    const fs::path p = path / name;
    std::ofstream(p) << "#!/bin/sh\n" << body << "\n";
    ::chmod(p.c_str(), 0755);
  }
  fs::path path;
};

TEST(Check, ExecutableDescribeProvider) {
  TempDir dir;
  const FakeBin fake(dir);
  const fs::path& bin = fake.path;
  const auto script = [&](const std::string& name, const std::string& body) { fake.script(name, body); };
  script("test_listener", std::string("[ \"$1\" = --describe ] || exit 3\ncat <<'EOF'\n") + kListener + "\nEOF");
  script("broken", "echo 'cannot construct: bad default' >&2\nexit 2");
  script("garbage", "echo 'not json'");
  std::ofstream(bin / "not_executable") << "{}";

  ExecutableDescribeProvider provider({(dir.path() / "empty").string(), bin.string()});
  const DescribeResult ok = provider.describe("test_listener");
  ASSERT_TRUE(ok.description) << ok.error;
  EXPECT_EQ(ok.description->type, "test_listener");
  ASSERT_EQ(ok.description->ports.size(), 1u);
  EXPECT_TRUE(ok.description->ports[0].input);
  EXPECT_EQ(ok.description->ports[0].topic, "chatter");

  const DescribeResult broken = provider.describe("broken");
  EXPECT_FALSE(broken.description);
  EXPECT_FALSE(broken.unknown_type);
  EXPECT_NE(broken.error.find("exited with 2: cannot construct: bad default"), std::string::npos) << broken.error;

  const DescribeResult garbage = provider.describe("garbage");
  EXPECT_NE(garbage.error.find("printed an invalid description: not JSON"), std::string::npos) << garbage.error;

  const DescribeResult missing = provider.describe("not_executable");
  EXPECT_TRUE(missing.unknown_type);
  EXPECT_NE(missing.error.find("no executable 'not_executable'"), std::string::npos) << missing.error;

  const auto types = provider.known_types();
  EXPECT_NE(std::find(types.begin(), types.end(), "test_listener"), types.end());
  EXPECT_EQ(std::find(types.begin(), types.end(), "not_executable"), types.end());

  ExecutableDescribeProvider slow_provider({bin.string()}, 0.3);
  script("slow", "exec sleep 5");
  const DescribeResult slow = slow_provider.describe("slow");
  EXPECT_NE(slow.error.find("did not finish"), std::string::npos) << slow.error;
}

// The launcher and `pliant check` prefetch the describes of a deployment's types at once, with
// the same results as one at a time (errors and unknown types included), each type run once.
// Each fake type logs its start, sleeps 0.3 s and logs its end: run at the same time, several
// starts come before the first end (one after the other: start, end, start, end, ...), which
// holds on a loaded machine too, where a wall-time bound would not.
TEST(Check, ExecutableDescribeProviderPrefetchesInParallel) {
  TempDir dir;
  const FakeBin fake(dir);
  const std::string runs = (dir.path() / "runs").string();
  for (const char* t : {"a", "b", "c"}) {
    fake.script(t, std::string("echo start >> ") + runs + "\nsleep 0.3\necho end >> " + runs + "\ncat <<'EOF'\n" +
                       kListener + "\nEOF");
  }
  fake.script("broken", "sleep 0.3\nexit 2");
  ExecutableDescribeProvider provider({fake.path.string()});
  provider.prefetch({"a", "b", "a", "c", "broken", "missing"});
  for (const char* t : {"a", "b", "c"}) {
    const DescribeResult r = provider.describe(t);
    ASSERT_TRUE(r.description) << t << ": " << r.error;
    EXPECT_EQ(r.description->type, "test_listener");
  }
  EXPECT_NE(provider.describe("broken").error.find("exited with 2"), std::string::npos);
  EXPECT_TRUE(provider.describe("missing").unknown_type);
  std::ifstream in(runs);
  int starts = 0, starts_before_first_end = 0;
  bool ended = false;
  for (std::string l; std::getline(in, l);) {
    if (l == "start") {
      ++starts;
      if (!ended) ++starts_before_first_end;
    } else if (l == "end") {
      ended = true;
    }
  }
  EXPECT_EQ(starts, 3) << "a prefetched type ran again (or a duplicate twice)";
  EXPECT_GE(starts_before_first_end, 2) << "the describes ran one after the other";
}

TEST(Check, DescriptionContract) {
  std::string error;
  EXPECT_TRUE(parse_description(kTalker, &error)) << error;
  EXPECT_FALSE(parse_description(R"({"type":"x","ports":[{"name":"p","direction":"sideways","type":"T"}]})", &error));
  EXPECT_NE(error.find("direction 'sideways'"), std::string::npos) << error;
  EXPECT_FALSE(parse_description(R"({"type":"x","parameters":[{"name":"p","type":"complex","default":1}]})", &error));
  EXPECT_NE(error.find("parameters[0]"), std::string::npos) << error;
}

// ---------------------------------------------------------------------------------------
// The `pliant check` command line, end to end with a fake component executable.

struct CommandResult {
  int status = -1;
  std::string output;  ///< stdout and stderr
};

CommandResult run(const std::string& command) {
  CommandResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(CheckCommand, ExitStatusAndDiagnostics) {
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  const fs::path pliant = fs::path(build ? build : "build") / "bin" / "pliant";
  if (!fs::exists(pliant)) GTEST_SKIP() << pliant << " not built";
  TempDir dir;
  const fs::path bin = dir.path() / "components";
  fs::create_directories(bin);
  // Fake types under names that no build directory contains: the pliant binary's own
  // directory (build/bin, with the real test components) is searched first.
  auto rename = [](std::string json, const std::string& from, const std::string& to) {
    for (auto pos = json.find(from); pos != std::string::npos; pos = json.find(from, pos + to.size()))
      json.replace(pos, from.size(), to);
    return json;
  };
  for (const auto& [type, json] : std::map<std::string, std::string>{
           {"fake_talker", rename(kTalker, "test_talker", "fake_talker")},
           {"fake_listener", rename(kListener, "test_listener", "fake_listener")}}) {
    const fs::path p = bin / type;
    std::ofstream(p) << "#!/bin/sh\ncat <<'EOF'\n" << json << "\nEOF\n";
    ::chmod(p.c_str(), 0755);
  }
  dir.write("q.xml", kQos);
  const std::string good = dir.write("good.xml", R"~(<deployment name="good" qos_file="q.xml">
  <arg name="rate" default="10"/>
  <component name="talker" type="fake_talker"><param name="rate" value="$(arg rate)"/></component>
  <component name="listener" type="fake_listener"/>
</deployment>
)~");
  const std::string env = "PLIANT_COMPONENT_PATH='" + bin.string() + "' ";
  const std::string cmd = env + "'" + pliant.string() + "' check ";

  const CommandResult ok = run(cmd + "'" + good + "' rate:=20");
  EXPECT_EQ(ok.status, 0) << ok.output;
  EXPECT_NE(ok.output.find("OK: deployment 'good'"), std::string::npos) << ok.output;

  const CommandResult range = run(cmd + "'" + good + "' rate:=5000 nope:=1");
  EXPECT_EQ(range.status, 1) << range.output;
  EXPECT_NE(range.output.find("good.xml:3: <param name=\"rate\"> of talker"), std::string::npos) << range.output;
  EXPECT_NE(range.output.find("good.xml:1: arg nope:=1 given on the command line"), std::string::npos) << range.output;
  EXPECT_NE(range.output.find("2 errors"), std::string::npos) << range.output;

  // Usage errors: 64, as in every subcommand.
  EXPECT_EQ(run(cmd).status, 64);
  EXPECT_EQ(run(cmd + "--bogus '" + good + "'").status, 64);
  EXPECT_NE(run("'" + pliant.string() + "' frobnicate").status, 0);

  // --json: one object with the verdict, the errors (file, line, element) and the components.
  const CommandResult json_ok = run(cmd + "--json '" + good + "' rate:=20");
  EXPECT_EQ(json_ok.status, 0) << json_ok.output;
  EXPECT_EQ(json_ok.output.rfind("{", 0), 0u) << json_ok.output;
  EXPECT_NE(json_ok.output.find("\"valid\": true"), std::string::npos) << json_ok.output;
  EXPECT_NE(json_ok.output.find("\"rate\": \"20\""), std::string::npos) << json_ok.output;
  const CommandResult json_bad = run(cmd + "--json '" + good + "' rate:=5000");
  EXPECT_EQ(json_bad.status, 1) << json_bad.output;
  EXPECT_NE(json_bad.output.find("\"valid\": false"), std::string::npos) << json_bad.output;
  EXPECT_NE(json_bad.output.find("\"line\": 3"), std::string::npos) << json_bad.output;
  EXPECT_NE(json_bad.output.find("\"element\": \"<param name=\\\"rate\\\"> of talker"), std::string::npos)
      << json_bad.output;

  // --args: the settable args with defaults, docs and where they are declared; as JSON too.
  const std::string documented = dir.write("documented.xml", R"~(<deployment name="doc">
  <arg name="rate" default="10" doc="talker rate, Hz"/>
  <arg name="needed" doc="no default"/>
</deployment>
)~");
  const CommandResult args = run(cmd + "--args '" + documented + "'");
  EXPECT_EQ(args.status, 0) << args.output;
  EXPECT_NE(args.output.find("rate (default: \"10\")\n    talker rate, Hz\n    declared at "), std::string::npos)
      << args.output;
  EXPECT_NE(args.output.find("needed (required)\n    no default\n"), std::string::npos) << args.output;
  const CommandResult args_j = run(cmd + "--args --json '" + documented + "'");
  EXPECT_EQ(args_j.status, 0) << args_j.output;
  EXPECT_NE(args_j.output.find("\"default\": null"), std::string::npos) << args_j.output;
  EXPECT_NE(args_j.output.find("\"doc\": \"talker rate, Hz\""), std::string::npos) << args_j.output;
  EXPECT_EQ(run(cmd + "--args '" + (dir.path() / "absent.xml").string() + "'").status, 1);
}

// ---------------------------------------------------------------------------------------
// deployment.xsd accepts what the parser accepts and rejects structural errors alike.

int xmllint(const std::string& file) {
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  const std::string xsd = (fs::path(src ? src : ".") / "deployments/deployment.xsd").string();
  const std::string cmd = "xmllint --noout --schema '" + xsd + "' '" + file + "' >/dev/null 2>&1";
  return std::system(cmd.c_str());
}

TEST(Schema, AgreesWithParser) {
  if (std::system("command -v xmllint >/dev/null 2>&1") != 0) GTEST_SKIP() << "xmllint not installed";
  TempDir dir;
  const std::string valid = dir.write("valid.xml", R"~(<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="deployment.xsd"
    name="v" domain="$(arg domain)" clock="sim" real_time_factor="20" sim_step=".005" clock_master="bench"
    qos_file="$(dirname)/q.xml">
  <arg name="domain" default="42" doc="DDS domain"/>
  <arg name="rate" default="5"/>
  <arg name="on" default="true"/>
  <component name="bench" type="t" respawn="yes" respawn_delay="0" max_retries="0">
    <param name="rate" value="$(arg rate)"/>
    <port name="out" topic="/abs/x" qos="reliable"/>
    <port name="in" topic="" external="true"/>
    <env name="FOO" value="bar"/>
  </component>
  <group ns="a/b" if="$(arg on)">
    <component name="c" type="t" host="robot-1.local" after="/bench d" heartbeat_timeout="2"/>
    <component name="d" type="t" respawn="true" respawn_delay="0.1" respawn_max_delay="2" max_retries="unlimited">
      <param name="rate" value="1" unless="0"/>
    </component>
  </group>
  <include file="$(dirname)/inc.xml" pass_all_args="true" if="true"/>
</deployment>
)~");
  dir.write("inc.xml", "<deployment name=\"inc\"><arg name=\"rate\"/></deployment>\n");
  const ParseResult parsed = load_deployment(valid, {});
  ASSERT_TRUE(parsed.ok()) << all(parsed.errors);
  EXPECT_EQ(xmllint(valid), 0);

  const std::vector<std::pair<std::string, std::string>> invalid = {
      {"unknown_attribute", R"(<deployment name="x"><component name="a" type="t" rspawn="1"/></deployment>)"},
      {"unknown_element", R"(<deployment name="x"><component name="a" type="t"><parm name="p" value="1"/></component></deployment>)"},
      {"missing_type", R"(<deployment name="x"><component name="a"/></deployment>)"},
      {"bad_clock", R"(<deployment name="x" clock="steady"/>)"},
      {"bad_domain", R"(<deployment name="x" domain="233"/>)"},
      {"bad_rtf", R"(<deployment name="x" real_time_factor="0"/>)"},
      {"negative_delay", R"(<deployment name="x"><component name="a" type="t" respawn_delay="-1"/></deployment>)"},
      {"negative_retries", R"(<deployment name="x"><component name="a" type="t" max_retries="-1"/></deployment>)"},
      {"arg_in_group", R"(<deployment name="x"><group ns="g"><arg name="a" default="1"/></group></deployment>)"},
      {"bad_topic", R"(<deployment name="x"><component name="a" type="t"><port name="p" topic="a b"/></component></deployment>)"},
      {"group_absolute", R"(<deployment name="x"><group ns="/g"/></deployment>)"},
      {"no_name", R"(<deployment/>)"},
      {"text", R"(<deployment name="x">hello</deployment>)"},
      {"inf", R"(<deployment name="x" sim_step="INF"/>)"},
      {"bad_if", R"(<deployment name="x"><component name="a" type="t" if="maybe"/></deployment>)"},
      {"bad_unless", R"(<deployment name="x"><group ns="g" unless="yes"/></deployment>)"},
      {"bad_pass_all", R"(<deployment name="x"><include file="y.xml" pass_all_args="all"/></deployment>)"},
      {"zero_heartbeat", R"(<deployment name="x" heartbeat_timeout="0"/>)"},
      {"bad_retries_word", R"(<deployment name="x"><component name="a" type="t" max_retries="forever"/></deployment>)"},
      {"if_on_port", R"(<deployment name="x"><component name="a" type="t"><port name="p" if="1"/></component></deployment>)"},
  };
  for (const auto& [name, text] : invalid) {
    const std::string file = dir.write(name + ".xml", text + std::string("\n"));
    EXPECT_NE(xmllint(file), 0) << name << ": the schema accepts what the parser rejects";
    EXPECT_FALSE(load_deployment(file, {}).ok()) << name << ": the parser accepts what the schema rejects";
  }
}

// ---------------------------------------------------------------------------------------
// <repeat>: replicated components (deployments/README.md, "<repeat>").

std::vector<std::string> names_of(const Deployment& d) {
  std::vector<std::string> out;
  for (const auto& c : d.components) out.push_back(c.name);
  return out;
}

TEST(Repeat, ExpandsNamesTopicsParamsEnvAfterAndIncludeArgs) {
  TempDir dir;
  dir.write("arm.xml", R"~(<deployment name="arm">
  <arg name="k"/>
  <component name="driver_$(arg k)" type="test_listener">
    <port name="in" topic="/arm$(arg k)/cmd"/>
  </component>
</deployment>
)~");
  const std::string text = R"~(<deployment name="r">
  <arg name="n" default="2"/>
  <component name="clock" type="test_talker"/>
  <repeat count="$(arg n)" index="i">
    <group ns="arm$(index i)">
      <component name="controller" type="test_talker" after="/clock">
        <param name="count" value="$(index i)"/>
        <port name="out" topic="/arm$(index i)/cmd"/>
        <env name="ARM" value="arm $(index i)"/>
      </component>
    </group>
    <include file="$(dirname)/arm.xml"><arg name="k" value="$(index i)"/></include>
    <component name="monitor_$(index i)" type="test_listener" after="arm$(index i)/controller">
      <port name="in" topic="arm$(index i)/cmd"/>
    </component>
  </repeat>
</deployment>
)~";
  const std::string path = dir.write("r.xml", text);
  const ParseResult r = load_deployment(path, {{"n", "3"}});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  // The whole body once per iteration, in document order.
  EXPECT_EQ(names_of(r.deployment),
            (std::vector<std::string>{"clock", "arm0/controller", "driver_0", "monitor_0", "arm1/controller", "driver_1",
                                      "monitor_1", "arm2/controller", "driver_2", "monitor_2"}));
  for (int i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i);
    const ComponentSpec* c = r.deployment.find_component("arm" + n + "/controller");
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->ns, "arm" + n + "/");
    EXPECT_EQ(c->find_param("count")->value, n);
    EXPECT_EQ(c->find_port("out")->topic, "arm" + n + "/cmd");
    EXPECT_EQ(c->env.at(0).value, "arm " + n);
    EXPECT_EQ(c->after, std::vector<std::string>{"clock"});
    ASSERT_EQ(c->repeat.size(), 1u);
    EXPECT_EQ(c->repeat[0].name, "i");
    EXPECT_EQ(c->repeat[0].value, i);
    EXPECT_EQ(c->repeat[0].line, line_of(text, "<repeat"));
    EXPECT_EQ(c->location.line, line_of(text, "<component name=\"controller\""));

    const ComponentSpec* m = r.deployment.find_component("monitor_" + n);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->after, std::vector<std::string>{"arm" + n + "/controller"});
    EXPECT_EQ(m->find_port("in")->topic, "arm" + n + "/cmd");

    // The included file got the index as an arg; its instances record the includer's iteration.
    const ComponentSpec* drv = r.deployment.find_component("driver_" + n);
    ASSERT_NE(drv, nullptr);
    EXPECT_EQ(drv->find_port("in")->topic, "arm" + n + "/cmd");
    ASSERT_EQ(drv->repeat.size(), 1u);
    EXPECT_EQ(drv->repeat[0].value, i);
    EXPECT_EQ(repeat_text(drv->repeat), "i=" + n);
  }
  EXPECT_TRUE(r.deployment.find_component("clock")->repeat.empty());
  // The default count.
  EXPECT_EQ(load_deployment(path, {}).deployment.components.size(), 7u);
}

TEST(Repeat, NestingSeesOuterIndicesAndCountZeroInstantiatesNothing) {
  TempDir dir;
  const std::string grid = dir.write("grid.xml", R"~(<deployment name="g">
  <repeat count="2" index="row">
    <repeat count="3" index="col">
      <component name="cell_$(index row)_$(index col)" type="t"/>
    </repeat>
  </repeat>
</deployment>
)~");
  const ParseResult g = load_deployment(grid, {});
  ASSERT_TRUE(g.ok()) << all(g.errors);
  EXPECT_EQ(names_of(g.deployment), (std::vector<std::string>{"cell_0_0", "cell_0_1", "cell_0_2", "cell_1_0",
                                                              "cell_1_1", "cell_1_2"}));
  const ComponentSpec& last = g.deployment.components.back();
  ASSERT_EQ(last.repeat.size(), 2u);
  EXPECT_EQ(repeat_text(last.repeat), "row=1, col=2");

  // An inner count may use the outer index: 0 + 1 + 2 + 3 instances.
  const std::string triangle = dir.write("triangle.xml", R"~(<deployment name="t">
  <repeat count="4" index="i">
    <repeat count="$(index i)" index="j">
      <component name="p_$(index i)_$(index j)" type="t"/>
    </repeat>
  </repeat>
</deployment>
)~");
  const ParseResult t = load_deployment(triangle, {});
  ASSERT_TRUE(t.ok()) << all(t.errors);
  EXPECT_EQ(names_of(t.deployment),
            (std::vector<std::string>{"p_1_0", "p_2_0", "p_2_1", "p_3_0", "p_3_1", "p_3_2"}));

  // count 0 (here from an arg): nothing below is instantiated nor parsed, as with if="false".
  const std::string zero = dir.write("zero.xml", R"~(<deployment name="z">
  <arg name="n" default="0"/>
  <component name="only" type="t"/>
  <repeat count="$(arg n)" index="i">
    <component name="x_$(index i)" type="t" bogus="1"/>
    <include file="$(dirname)/missing.xml"/>
  </repeat>
</deployment>
)~");
  const ParseResult z = load_deployment(zero, {});
  ASSERT_TRUE(z.ok()) << all(z.errors);
  EXPECT_EQ(names_of(z.deployment), std::vector<std::string>{"only"});
  // The same file with n:=2 does parse the body (and reports what is wrong in it).
  const ParseResult z2 = load_deployment(zero, {{"n", "2"}});
  EXPECT_FALSE(z2.ok());

  // if/unless on the repeat decide once, before the expansion.
  const std::string cond = dir.write("cond.xml", R"~(<deployment name="c">
  <arg name="on" default="false"/>
  <repeat count="2" index="i" if="$(arg on)"><component name="a_$(index i)" type="t"/></repeat>
  <repeat count="2" index="i" unless="$(arg on)"><component name="b_$(index i)" type="t"/></repeat>
</deployment>
)~");
  EXPECT_EQ(names_of(load_deployment(cond, {}).deployment), (std::vector<std::string>{"b_0", "b_1"}));
  EXPECT_EQ(names_of(load_deployment(cond, {{"on", "true"}}).deployment), (std::vector<std::string>{"a_0", "a_1"}));
}

TEST(Repeat, BadCountIsAnErrorAtTheRepeat) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"count=\"-1\"", "count=\"-1\": negative; a repeat count is 0..1000"},
      {"count=\"2.5\"", "count=\"2.5\": not an integer (expected a count 0..1000)"},
      {"count=\"two\"", "count=\"two\": not an integer"},
      {"count=\"\"", "count=\"\": not an integer"},
      {"count=\"1001\"", "count=\"1001\": too large; a repeat count is 0..1000"},
      {"", "<repeat index=\"i\">: missing required attribute 'count'"},
      {"count=\"$(arg n)\"", "count=\"-3\": negative"},  // from an arg: the value is named
  };
  for (const auto& [attr, message] : cases) {
    const std::string text = "<deployment name=\"b\">\n  <arg name=\"n\" default=\"-3\"/>\n  <repeat " + attr +
                             " index=\"i\">\n    <component name=\"a_$(index i)\" type=\"t\"/>\n  </repeat>\n</deployment>\n";
    const ParseResult r = load_deployment(dir.write("b.xml", text), {});
    EXPECT_ERROR(r.errors, "b.xml", 3, message);
    EXPECT_EQ(r.errors.size(), 1u) << attr << ":\n" << all(r.errors);
    EXPECT_TRUE(r.deployment.components.empty()) << attr;
  }
  // Surrounding whitespace is fine, as for every number.
  const ParseResult ws = load_deployment(
      dir.write("ws.xml", "<deployment name=\"w\"><repeat count=\" 2 \" index=\"i\"><component name=\"a_$(index i)\" "
                          "type=\"t\"/></repeat></deployment>\n"),
      {});
  EXPECT_TRUE(ws.ok()) << all(ws.errors);
  EXPECT_EQ(ws.deployment.components.size(), 2u);
}

TEST(Repeat, IndexNameMustBeGivenValidAndNotReused) {
  TempDir dir;
  const std::string text = R"~(<deployment name="x">
  <repeat count="2">
    <component name="a" type="t"/>
  </repeat>
  <repeat count="2" index="2i"><component name="b" type="t"/></repeat>
  <repeat count="2" index="i">
    <repeat count="2" index="i"><component name="c_$(index i)" type="t"/></repeat>
  </repeat>
  <repeat count="1" index="k" limit="3"><component name="d" type="t"/></repeat>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("x.xml", text), {});
  EXPECT_ERROR(r.errors, "x.xml", 2, "<repeat>: missing required attribute 'index'");
  EXPECT_ERROR(r.errors, "x.xml", 5, "bad index name '2i'");
  EXPECT_ERROR(r.errors, "x.xml", line_of(text, "<repeat count=\"2\" index=\"i\"><comp"),
               "index 'i' is already the index of the enclosing <repeat> at line " +
                   std::to_string(line_of(text, "<repeat count=\"2\" index=\"i\">\n")) + "; give the inner repeat");
  EXPECT_ERROR(r.errors, "x.xml", line_of(text, "limit="), "<repeat index=\"k\">: unknown attribute 'limit'");
}

TEST(Repeat, IndexOutsideItsRepeatIsAnErrorWithFileAndLine) {
  TempDir dir;
  dir.write("inc.xml", R"~(<deployment name="inc">
  <component name="x_$(index i)" type="t"/>
</deployment>
)~");
  const std::string text = R"~(<deployment name="o">
  <component name="top_$(index i)" type="t"/>
  <repeat count="$(index i)" index="i"><component name="a_$(index i)" type="t"/></repeat>
  <repeat count="2" index="i">
    <component name="b_$(index j)" type="t"/>
    <component name="c_$(index ii)" type="t"/>
    <include file="$(dirname)/inc.xml"/>
  </repeat>
  <component name="after_$(index i)" type="t"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("o.xml", text), {});
  EXPECT_ERROR(r.errors, "o.xml", 2, "<component name=\"top_$(index i)\"> name=\"top_$(index i)\": $(index i) outside a <repeat index=\"i\">");
  // A repeat's own count is read outside its iterations.
  EXPECT_ERROR(r.errors, "o.xml", 3, "count=\"$(index i)\": $(index i) outside a <repeat index=\"i\">");
  EXPECT_ERROR(r.errors, "o.xml", 5, "$(index j) outside a <repeat index=\"j\"> (did you mean 'i'?); indices of the enclosing repeats: i");
  EXPECT_ERROR(r.errors, "o.xml", 6, "$(index ii) outside a <repeat index=\"ii\"> (did you mean 'i'?)");
  // An included file sees only its own names: the message says how to pass the index.
  const Diagnostic* inc = find_error(r.errors, "inc.xml", 2, "$(index i) outside a <repeat index=\"i\">; an included file");
  ASSERT_NE(inc, nullptr) << all(r.errors);
  EXPECT_NE(inc->message.find("<arg name=\"i\" value=\"$(index i)\"/>"), std::string::npos) << inc->message;
  EXPECT_NE(inc->str().find("(included from "), std::string::npos) << inc->str();
  EXPECT_ERROR(r.errors, "o.xml", 9, "$(index i) outside a <repeat index=\"i\">");
  // Each is reported once, not once per iteration.
  EXPECT_EQ(r.errors.size(), 6u) << all(r.errors);
}

TEST(Repeat, NameCollisionsAfterExpansionAreErrors) {
  TempDir dir;
  const std::string text = R"~(<deployment name="c">
  <component name="arm_1" type="t"/>
  <repeat count="3" index="i">
    <component name="controller" type="t"/>
    <component name="arm_$(index i)" type="t"/>
  </repeat>
  <repeat count="2" index="i">
    <group ns="g"><component name="x" type="t"/></group>
  </repeat>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("c.xml", text), {});
  const std::string at = (dir.path() / "c.xml").string() + ":";
  // The second iteration collides with the first; the third is the same error, reported once.
  EXPECT_ERROR(r.errors, "c.xml", 4,
               "<component name=\"controller\">: duplicate instance name 'controller' (first defined at " + at + "4, "
               "repeat iteration i=0); inside a <repeat> an instance needs the index in its name or in an enclosing "
               "group's ns, e.g. name=\"controller_$(index i)\" (in <repeat> iteration i=1)");
  EXPECT_ERROR(r.errors, "c.xml", 5, "duplicate instance name 'arm_1' (first defined at " + at + "2)");
  EXPECT_ERROR(r.errors, "c.xml", 8, "duplicate instance name 'g/x'");
  EXPECT_EQ(r.errors.size(), 3u) << all(r.errors);
}

TEST(Repeat, AnErrorInTheBodyIsReportedOnceWithItsIteration) {
  TempDir dir;
  const std::string text = R"~(<deployment name="e">
  <arg name="n" default="40"/>
  <repeat count="$(arg n)" index="i">
    <component name="a_$(index i)" type="t" respwn="true"/>
    <component name="b_$(index i)" type="t" respawn_delay="$(index i)"/>
  </repeat>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("e.xml", text), {});
  EXPECT_ERROR(r.errors, "e.xml", 4, "unknown attribute 'respwn' (did you mean 'respawn'?)");
  EXPECT_ERROR(r.errors, "e.xml", 4, "(in <repeat> iteration i=0)");
  EXPECT_EQ(r.errors.size(), 1u) << all(r.errors);
  EXPECT_EQ(r.deployment.components.size(), 80u);
}

TEST(Repeat, ExpansionIsBounded) {
  TempDir dir;
  const std::string text = R"~(<deployment name="big">
  <repeat count="1000" index="i">
    <repeat count="1000" index="j"><component name="c_$(index i)_$(index j)" type="t"/></repeat>
  </repeat>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("big.xml", text), {});
  EXPECT_ERROR(r.errors, "big.xml", 2, "the deployment expands to more than 10000 instances; expansion stopped here");
  EXPECT_EQ(r.errors.size(), 1u) << all(r.errors).substr(0, 2000);
  EXPECT_EQ(r.deployment.components.size(), kMaxInstances);
}

TEST(Repeat, CheckValidatesEveryInstanceAndJsonListsThem) {
  TempDir dir;
  auto provider = test_types();
  const std::string text = R"~(<deployment name="pairs">
  <repeat count="3" index="i">
    <component name="talker_$(index i)" type="test_talker">
      <param name="count" value="$(index i)"/>
      <port name="out" topic="c$(index i)"/>
    </component>
    <component name="listener_$(index i)" type="test_listener"><port name="in" topic="c$(index i)"/></component>
  </repeat>
</deployment>
)~";
  const std::string qos = dir.write("q.xml", kQos);
  const CheckReport ok = check_text(dir, text, provider, qos);
  ASSERT_TRUE(ok.ok()) << all(ok.errors);
  ASSERT_EQ(ok.topics.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const TopicInfo& t = ok.topics[static_cast<std::size_t>(i)];
    EXPECT_EQ(t.name, "c" + std::to_string(i));
    ASSERT_EQ(t.endpoints.size(), 2u);
    EXPECT_EQ(t.endpoints[0].instance, "talker_" + std::to_string(i));
    EXPECT_EQ(t.endpoints[1].instance, "listener_" + std::to_string(i));
  }
  const ParseResult parsed = load_deployment((dir.path() / "d.xml").string(), {});
  const auto json = nlohmann::json::parse(report_json("d.xml", parsed, ok));
  ASSERT_EQ(json["components"].size(), 6u);
  EXPECT_EQ(json["components"][4]["name"], "talker_2");
  EXPECT_EQ(json["components"][4]["repeat"], nlohmann::json({{"i", 2}}));
  EXPECT_EQ(json["components"][4]["params"]["count"], "2");
  EXPECT_EQ(json["components"][4]["ports"][0]["topic"], "c2");

  // A value that is fine for one iteration and not another fails for that instance only.
  const std::string bad = R"~(<deployment name="pairs">
  <repeat count="3" index="i">
    <component name="talker_$(index i)" type="test_talker"><param name="rate" value="$(index i)"/></component>
  </repeat>
</deployment>
)~";
  const CheckReport r = check_text(dir, bad, provider, qos);
  EXPECT_ERROR(r.errors, "d.xml", 3, "talker_0");
  EXPECT_EQ(r.errors.size(), 1u) << all(r.errors);
}

TEST(Repeat, CheckCommandExpandsFromTheCommandLine) {
  const char* build = std::getenv("PLIANT_BUILD_DIR");
  const fs::path pliant = fs::path(build ? build : "build") / "bin" / "pliant";
  if (!fs::exists(pliant)) GTEST_SKIP() << pliant << " not built";
  TempDir dir;
  const fs::path bin = dir.path() / "components";
  fs::create_directories(bin);
  std::string talker = kTalker;
  talker.replace(talker.find("test_talker"), 11, "fake_talker");
  std::ofstream(bin / "fake_talker") << "#!/bin/sh\ncat <<'EOF'\n" << talker << "\nEOF\n";
  ::chmod((bin / "fake_talker").c_str(), 0755);
  dir.write("q.xml", kQos);
  const std::string file = dir.write("n.xml", R"~(<deployment name="n" qos_file="q.xml">
  <arg name="n" default="2"/>
  <repeat count="$(arg n)" index="i">
    <component name="t_$(index i)" type="fake_talker"><port name="out" topic="c$(index i)"/></component>
  </repeat>
</deployment>
)~");
  const std::string cmd = "PLIANT_COMPONENT_PATH='" + bin.string() + "' '" + pliant.string() + "' check '" + file + "' ";
  const CommandResult j = run(cmd + "n:=4 --json");
  ASSERT_EQ(j.status, 0) << j.output;
  const auto json = nlohmann::json::parse(j.output.substr(j.output.find('{')));
  ASSERT_EQ(json["components"].size(), 4u);
  EXPECT_EQ(json["components"][3]["name"], "t_3");
  EXPECT_EQ(json["components"][3]["repeat"]["i"], 3);
  EXPECT_EQ(json["topics"].size(), 4u);
  const CommandResult v = run(cmd + "n:=3 -v");
  EXPECT_EQ(v.status, 0) << v.output;
  EXPECT_NE(v.output.find("3 instances"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("repeat: i=2"), std::string::npos) << v.output;
  const CommandResult neg = run(cmd + "n:=-2");
  EXPECT_EQ(neg.status, 1) << neg.output;
  EXPECT_NE(neg.output.find(file + ":3: <repeat index=\"i\"> count=\"-2\": negative"), std::string::npos) << neg.output;
}

TEST(Schema, AcceptsRepeatAsTheParserDoes) {
  if (std::system("command -v xmllint >/dev/null 2>&1") != 0) GTEST_SKIP() << "xmllint not installed";
  TempDir dir;
  const std::string valid = dir.write("valid.xml", R"~(<deployment name="v">
  <arg name="n" default="2"/>
  <repeat count="$(arg n)" index="i" if="true">
    <group ns="g$(index i)">
      <repeat count="2" index="j">
        <component name="c_$(index j)" type="t"><param name="k" value="$(index i)"/></component>
      </repeat>
    </group>
    <component name="d_$(index i)" type="t" after="g$(index i)/c_0"/>
  </repeat>
  <repeat count="0" index="z"/>
</deployment>
)~");
  ASSERT_TRUE(load_deployment(valid, {}).ok()) << all(load_deployment(valid, {}).errors);
  EXPECT_EQ(xmllint(valid), 0);
  const std::vector<std::pair<std::string, std::string>> invalid = {
      {"negative", R"(<deployment name="x"><repeat count="-1" index="i"/></deployment>)"},
      {"real", R"(<deployment name="x"><repeat count="1.5" index="i"/></deployment>)"},
      {"too_many", R"(<deployment name="x"><repeat count="1001" index="i"/></deployment>)"},
      {"no_count", R"(<deployment name="x"><repeat index="i"/></deployment>)"},
      {"no_index", R"(<deployment name="x"><repeat count="1"/></deployment>)"},
      {"bad_index", R"~(<deployment name="x"><repeat count="1" index="$(arg i)"/></deployment>)~"},
      {"arg_inside", R"(<deployment name="x"><repeat count="1" index="i"><arg name="a"/></repeat></deployment>)"},
      {"param_inside", R"(<deployment name="x"><repeat count="1" index="i"><param name="a" value="1"/></repeat></deployment>)"},
  };
  for (const auto& [name, text] : invalid) {
    const std::string file = dir.write(name + ".xml", text + std::string("\n"));
    EXPECT_NE(xmllint(file), 0) << name << ": the schema accepts what the parser rejects";
    EXPECT_FALSE(load_deployment(file, {}).ok()) << name << ": the parser accepts what the schema rejects";
  }
}

// ---------------------------------------------------------------------------------------
// <container>: components sharing one process (deployments/README.md, "<container>").

TEST(Container, MembersByNestingProcessAttributeAndRepeat) {
  TempDir dir;
  const std::string text = R"~(<deployment name="c">
  <container name="pair" respawn="true" respawn_delay="0.5" max_retries="4" host="robot">
    <component name="talker" type="test_talker"/>
    <group ns="g">
      <component name="listener" type="test_listener"/>
    </group>
  </container>
  <repeat count="2" index="i">
    <container name="arm_$(index i)">
      <repeat count="3" index="j">
        <component name="ctl_$(index i)_$(index j)" type="test_listener"/>
      </repeat>
    </container>
  </repeat>
  <component name="solo" type="test_talker"/>
  <component name="late" type="test_listener" process="pair"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("c.xml", text), {});
  ASSERT_TRUE(r.ok()) << all(r.errors);
  const Deployment& d = r.deployment;
  ASSERT_EQ(d.containers.size(), 3u);
  const ContainerSpec* pair = d.find_container("pair");
  ASSERT_NE(pair, nullptr);
  EXPECT_EQ(pair->members, (std::vector<std::string>{"talker", "g/listener", "late"}));
  EXPECT_TRUE(pair->respawn.enabled);
  EXPECT_EQ(pair->respawn.max_retries, 4);
  EXPECT_EQ(pair->host, "robot");
  EXPECT_EQ(d.find_component("late")->host, "robot") << "a member runs on its container's host";
  EXPECT_EQ(d.find_component("g/listener")->container, "pair");
  EXPECT_EQ(d.find_container("arm_1")->members,
            (std::vector<std::string>{"ctl_1_0", "ctl_1_1", "ctl_1_2"}));
  EXPECT_EQ(d.find_container("arm_0")->location.line, line_of(text, "<container name=\"arm_"));
  EXPECT_TRUE(d.find_component("solo")->container.empty());
}

TEST(Container, ErrorsNameFileLineAndElement) {
  TempDir dir;
  const std::string text = R"~(<deployment name="c">
  <container name="a">
    <component name="x" type="test_talker" process="b"/>
    <component name="y" type="test_talker" respawn="true"/>
    <component name="z" type="test_talker" host="elsewhere"/>
    <container name="inner"/>
    <component name="w" type="test_listener" scheduling="nice:5"/>
  </container>
  <container name="b">
    <component name="e1" type="test_talker"><env name="V" value="1"/></component>
    <component name="e2" type="test_listener"><env name="V" value="2"/></component>
  </container>
  <container name="empty"/>
  <container name="a"/>
  <component name="p" type="test_talker" process="nowhere"/>
  <repeat count="2" index="i">
    <container name="same"><component name="r_$(index i)" type="test_talker"/></container>
  </repeat>
</deployment>
)~";
  const std::string file = dir.write("c.xml", text);
  const ParseResult r = load_deployment(file, {});
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"x\""), "a component runs in one container");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"y\""), "<component name=\"y\"> respawn=\"true\": the component runs in container 'a'");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"z\""), "a container's components run on its host");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"inner\""), "<container name=\"inner\">: inside <container name=\"a\"> (line 2); containers do not nest");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"w\""), "scheduling is not supported in a container");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"V\" value=\"2\""), "share one environment");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"empty\""), "<container name=\"empty\">: no components");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "<container name=\"a\"/>"), "duplicate container name 'a' (first defined at");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"p\""), "<component name=\"p\"> process=\"nowhere\": unknown container 'nowhere'");
  EXPECT_ERROR(r.errors, "c.xml", line_of(text, "name=\"same\""), "a container needs the index in its name");
  for (const auto& e : r.errors) {
    EXPECT_FALSE(diagnostic_element(e).empty()) << "every error names its element: " << e.str();
  }
}

TEST(Container, CheckWantsAModuleForEveryMemberTypeAndJsonListsContainers) {
  TempDir dir;
  const std::string text = R"~(<deployment name="c">
  <container name="pair">
    <component name="talker" type="test_talker"/>
  </container>
  <component name="listener" type="test_listener"/>
</deployment>
)~";
  const std::string file = dir.write("c.xml", text);
  dir.write("q.xml", kQos);
  const ParseResult parsed = load_deployment(file, {});
  ASSERT_TRUE(parsed.ok()) << all(parsed.errors);
  MapDescribeProvider provider = test_types();
  CheckOptions options;
  options.default_qos_file = (dir.path() / "q.xml").string();
  options.module_dirs = container_module_dirs({(dir.path() / "bin").string()});
  CheckReport report = check_deployment(parsed, provider, options);
  EXPECT_ERROR(report.errors, "c.xml", line_of(text, "name=\"talker\""),
               "component type 'test_talker' has no container module 'test_talker.component.so'");
  EXPECT_EQ(report.errors.size(), 1u) << all(report.errors) << "(the listener runs as a process: no module needed)";
  dir.write("lib/pliant/components/test_talker.component.so", "");
  report = check_deployment(parsed, provider, options);
  EXPECT_TRUE(report.ok()) << all(report.errors);
  const auto j = nlohmann::json::parse(report_json(file, parsed, report));
  ASSERT_EQ(j["containers"].size(), 1u);
  EXPECT_EQ(j["containers"][0]["components"], nlohmann::json::array({"talker"}));
  EXPECT_EQ(j["components"][0]["container"], "pair");
  EXPECT_EQ(j["components"][1]["container"], "");
}

// A container starts when its members' `after` gates outside it are open; its members wait
// for each other inside it. A chain that leaves the container and comes back would hold it
// forever (the launcher waited 20 s and reported "waiting for  to be configured").
TEST(Container, AStartOrderThatLeavesAContainerAndComesBackIsRefused) {
  TempDir dir;
  const std::string looped = R"~(<deployment name="c">
  <container name="c"/>
  <component name="bench" type="test_talker" process="c"/>
  <component name="contours" type="test_listener" after="bench"/>
  <component name="features" type="test_listener" after="contours"/>
  <component name="servo" type="test_listener" after="features" process="c"/>
</deployment>
)~";
  const ParseResult r = load_deployment(dir.write("c.xml", looped), {});
  EXPECT_ERROR(r.errors, "c.xml", line_of(looped, "<container name=\"c\"/>"),
               "<container name=\"c\">: cannot start: its start waits for itself: servo (in c) after features, "
               "features after contours, contours after bench (in c)");
  EXPECT_EQ(r.errors.size(), 1u) << all(r.errors);

  const std::string inside = R"~(<deployment name="c">
  <container name="c">
    <component name="bench" type="test_talker"/>
    <component name="servo" type="test_listener" after="bench"/>
  </container>
  <component name="contours" type="test_listener" after="servo"/>
</deployment>
)~";
  const ParseResult ok = load_deployment(dir.write("d.xml", inside), {});
  EXPECT_TRUE(ok.ok()) << all(ok.errors) << "a member after a fellow member: ordered inside the container";
}

TEST(Schema, AcceptsContainersAsTheParserDoes) {
  if (std::system("command -v xmllint >/dev/null 2>&1") != 0) GTEST_SKIP() << "xmllint not installed";
  TempDir dir;
  const std::string valid = dir.write("valid.xml", R"~(<deployment name="v">
  <container name="c" respawn="true" respawn_delay="1" max_retries="unlimited" host="h1">
    <component name="a" type="t"/>
    <repeat count="2" index="i"><component name="r_$(index i)" type="t"/></repeat>
  </container>
  <group ns="g"><container name="d"><component name="b" type="t"/></container></group>
  <component name="e" type="t" process="c"/>
</deployment>
)~");
  ASSERT_TRUE(load_deployment(valid, {}).ok()) << all(load_deployment(valid, {}).errors);
  EXPECT_EQ(xmllint(valid), 0);
  const std::vector<std::pair<std::string, std::string>> invalid = {
      {"no_name", R"(<deployment name="x"><container><component name="a" type="t"/></container></deployment>)"},
      {"bad_attr", R"(<deployment name="x"><container name="c" type="t"><component name="a" type="t"/></container></deployment>)"},
      {"nested", R"(<deployment name="x"><container name="c"><container name="d"><component name="a" type="t"/></container></container></deployment>)"},
      {"param_inside", R"(<deployment name="x"><container name="c"><param name="a" value="1"/></container></deployment>)"},
  };
  for (const auto& [name, text] : invalid) {
    const std::string file = dir.write(name + ".xml", text + std::string("\n"));
    EXPECT_NE(xmllint(file), 0) << name << ": the schema accepts what the parser rejects";
    EXPECT_FALSE(load_deployment(file, {}).ok()) << name << ": the parser accepts what the schema rejects";
  }
}

}  // namespace
