// `pliant plot`: field paths and values, units from the IDL, and the file variant end to end
// on an MCAP file written here (real CDR payloads of pliant::common::PoseStamped), with its
// bad inputs (unknown topic, a field that is no number, a truncated file, usage).
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tools/pliant/bag/idl_schema.hpp"
#include "tools/pliant/bag/mcap_writer.hpp"
#include "tools/pliant/commands.hpp"
#include "tools/pliant/plot/plot_fields.hpp"
#include "tools/pliant/topic/sample_json.hpp"

namespace {

using namespace pliant::plotcmd;
using json = nlohmann::ordered_json;

TEST(PlotFields, PathsAndTopics) {
  const auto steps = parse_path("a.b[2].c");
  ASSERT_EQ(steps.size(), 4u);
  EXPECT_EQ(steps[0].member, "a");
  EXPECT_EQ(steps[1].member, "b");
  EXPECT_EQ(*steps[2].index, 2u);
  EXPECT_EQ(steps[3].member, "c");
  for (const char* bad : {"", "a..b", "a[x]", "a[", "a.", ".a", "a]b"}) EXPECT_THROW(parse_path(bad), FieldError) << bad;
  // The longest topic wins: "a/b.c" is a topic of its own next to "a/b".
  const auto f = resolve_field("a/b.c.x", {"a/b", "a/b.c", "z"});
  EXPECT_EQ(f.topic, "a/b.c");
  EXPECT_EQ(f.path, "x");
  try {
    resolve_field("nope.x", {"a/b"});
    FAIL();
  } catch (const FieldError& e) {
    EXPECT_NE(std::string(e.what()).find("topics: a/b"), std::string::npos) << e.what();
  }
}

TEST(PlotFields, ValuesAndWhatIsNotANumber) {
  const json s = json::parse(R"({"header":{"stamp_ns":1500000000,"frame_id":"w"},"v":[1,2.5],"ok":true,"bad":"nan"})");
  EXPECT_DOUBLE_EQ(field_value(s, parse_path("v[1]"), "f"), 2.5);
  EXPECT_DOUBLE_EQ(field_value(s, parse_path("ok"), "f"), 1.0);
  EXPECT_TRUE(std::isnan(field_value(s, parse_path("bad"), "f")));
  EXPECT_DOUBLE_EQ(*header_stamp_s(s), 1.5);
  auto message = [&](const std::string& p) {
    try {
      field_value(s, parse_path(p), "t.f");
    } catch (const FieldError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("header").find("a struct with members stamp_ns, frame_id"), std::string::npos);
  EXPECT_NE(message("v").find("a sequence/array of 2 (pick an element with [i])"), std::string::npos);
  EXPECT_NE(message("v[2]").find("index [2] past the end of 'v' (2 elements)"), std::string::npos);
  EXPECT_NE(message("header.frame_id").find("a string"), std::string::npos);
  EXPECT_NE(message("header.nope").find("no member 'nope' at 'header'"), std::string::npos);
}

TEST(PlotFields, UnitsComeFromTheIdlComments) {
  const auto& schemas = pliant::bag::generated_idl_schemas();
  const auto it = schemas.find("pliant::common::PoseStamped");
  ASSERT_NE(it, schemas.end());
  EXPECT_EQ(unit_from_schema(it->second, it->first, parse_path("pose.position.x")), "m");  // Pose.position: m
  EXPECT_EQ(unit_from_schema(it->second, it->first, parse_path("header.stamp_ns")), "ns");
  EXPECT_EQ(unit_from_schema(it->second, it->first, parse_path("pose.orientation.w")), "");  // "unit quaternion"
  const std::string text = "struct T {\n  sequence<double, 4> q;  // rad, joint angles\n  double u; // unit given by x\n};\n";
  EXPECT_EQ(unit_from_schema(text, "m::T", parse_path("q[1]")), "rad");
  EXPECT_EQ(unit_from_schema(text, "m::T", parse_path("u")), "");
}

class PlotFile : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/pliant_plot_cmd_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    file_ = dir_ + "/run.mcap";
    const std::string type = "pliant::common::PoseStamped";
    pliant::topic::SampleCodec codec(pliant::topic::dynamic_type_for(type));
    const std::string& schema = pliant::bag::generated_idl_schemas().at(type);
    pliant::bag::McapWriter w(file_);
    const auto sid = w.add_schema(type, "omgidl", std::vector<std::uint8_t>(schema.begin(), schema.end()));
    const auto ch = w.add_channel(sid, "arm/pose", "cdr");
    for (int i = 0; i < 50; ++i) {
      // A ramp in x, a parabola in y; stamped every 0.1 s from 2 s on.
      json s = {{"header", {{"stamp_ns", 2'000'000'000LL + i * 100'000'000LL}, {"frame_id", "world"}, {"seq", i}}},
                {"pose", {{"position", {{"x", 0.01 * i}, {"y", 0.001 * i * i}, {"z", 0.0}}},
                          {"orientation", {{"w", 1.0}, {"x", 0.0}, {"y", 0.0}, {"z", 0.0}}}}}};
      const auto payload = codec.encode(s);
      w.write(ch, static_cast<std::uint32_t>(i), 1'000'000'000ULL + static_cast<std::uint64_t>(i) * 100'000'000ULL, 0,
              payload.data(), payload.size());
    }
    w.close();
  }
  void TearDown() override {
    for (const char* f : {"/run.mcap", "/cut.mcap", "/x.png", "/x.svg", "/xy.png"}) ::unlink((dir_ + f).c_str());
    ::rmdir(dir_.c_str());
  }
  int run(std::vector<std::string> words) {
    words.insert(words.begin(), "plot");
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    return pliant::cli::run_plot(static_cast<int>(argv.size()), argv.data());
  }
  std::string dir_, file_;
};

std::string svg_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string svg = ss.str();
  std::string out;
  for (std::size_t i = 0; i < svg.size(); ++i) {
    if (svg.compare(i, 3, "&#x") == 0) {
      const auto semi = svg.find(';', i);
      const long c = std::strtol(svg.substr(i + 3, semi - i - 3).c_str(), nullptr, 16);
      out += c < 128 ? static_cast<char>(c) : '?';
      i = semi;
    } else {
      out += svg[i];
    }
  }
  return out;
}

TEST_F(PlotFile, TimeSeriesFromTheRecordedSamples) {
  ASSERT_EQ(run({file_, "arm/pose.pose.position.x", "-o", dir_ + "/x.png"}), 0);
  const cv::Mat img = cv::imread(dir_ + "/x.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1200);
  // The ramp: the series colour (palette 0) rises from left to right.
  const auto c = pliant::plot::palette(0);
  double left_rows = 0, right_rows = 0;
  int nl = 0, nr = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int col = 0; col < img.cols; ++col) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, col);
      if (std::abs(p[2] - c.r) < 30 && std::abs(p[1] - c.g) < 30 && std::abs(p[0] - c.b) < 30) {
        if (col < img.cols / 3) left_rows += r, ++nl;
        else if (col > 2 * img.cols / 3 && col < img.cols - 250) right_rows += r, ++nr;  // the legend is top right
      }
    }
  ASSERT_GT(nl, 50);
  ASSERT_GT(nr, 50);
  EXPECT_GT(left_rows / nl, right_rows / nr + 100);  // image rows grow downwards
  // Labels: the field with the IDL's unit, the time axis says what time it is.
  ASSERT_EQ(run({file_, "arm/pose.pose.position.x", "arm/pose.pose.position.y", "-o", dir_ + "/x.svg", "--title",
                 "two fields"}),
            0);
  const std::string text = svg_text(dir_ + "/x.svg");
  for (const char* s : {"two fields", "header stamp (s)", "value (m)", "arm/pose.pose.position.x", "arm/pose.pose.position.y"})
    EXPECT_NE(text.find(s), std::string::npos) << s;
  ASSERT_EQ(run({file_, "arm/pose.pose.position.y", "--x", "arm/pose.pose.position.x", "-o", dir_ + "/x.svg"}), 0);
  const std::string xy = svg_text(dir_ + "/x.svg");
  EXPECT_NE(xy.find("arm/pose.pose.position.x (m)"), std::string::npos);
  ASSERT_EQ(run({file_, "arm/pose.pose.position.x", "--time", "log", "--start", "1", "-o", dir_ + "/x.svg"}), 0);
  EXPECT_NE(svg_text(dir_ + "/x.svg").find("log time (s)"), std::string::npos);
}

TEST_F(PlotFile, BadInputIsRefusedWithItsReason) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(run({file_, "nope/topic.x", "-o", dir_ + "/x.png"}), pliant::cli::kExitNotFound);
  EXPECT_EQ(run({file_, "arm/pose.pose.position", "-o", dir_ + "/x.png"}), pliant::cli::kExitDataError);
  EXPECT_EQ(run({file_, "arm/pose.pose.position.x"}), pliant::cli::kExitUsage);  // no -o
  EXPECT_EQ(run({file_, "arm/pose.pose.position.x", "-o", "/nonexistent-pliant-dir/x.png"}), pliant::cli::kExitDataError);
  EXPECT_EQ(run({file_, "arm/pose.pose.position.x", "-o", dir_ + "/x.png", "--duration", "1"}), pliant::cli::kExitUsage);
  // A truncated file: refused by the reader, with the offset.
  {
    std::ifstream in(file_, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(dir_ + "/cut.mcap", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  EXPECT_EQ(run({dir_ + "/cut.mcap", "arm/pose.pose.position.x", "-o", dir_ + "/x.png"}), pliant::cli::kExitDataError);
  // A recording of a type this build does not know (another framework's, a renamed struct).
  {
    pliant::bag::McapWriter w(dir_ + "/cut.mcap");
    const std::string idl = "module other { struct Thing { double v; }; };";
    const auto ch = w.add_channel(w.add_schema("other::Thing", "omgidl", {idl.begin(), idl.end()}), "other/thing", "cdr");
    const std::uint8_t payload[12] = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0xf0, 0x3f};
    w.write(ch, 0, 1, 1, payload, sizeof payload);
    w.close();
  }
  EXPECT_EQ(run({dir_ + "/cut.mcap", "other/thing.v", "-o", dir_ + "/x.png"}), pliant::cli::kExitDataError);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("'nope/topic.x' names no field of a known topic (expected TOPIC.FIELD; topics: arm/pose)"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("'pose.position' is not a number but a struct with members x, y, z"), std::string::npos) << err;
  EXPECT_NE(err.find("cannot write /nonexistent-pliant-dir/x.png"), std::string::npos) << err;
  EXPECT_NE(err.find("--duration applies to --live only"), std::string::npos) << err;
  EXPECT_NE(err.find("offset"), std::string::npos) << err;  // the truncated file
  EXPECT_NE(err.find("topic 'other/thing': cannot decode type other::Thing"), std::string::npos) << err;
  EXPECT_NE(err.find("WARN: other/thing was recorded with an IDL of other::Thing that differs"), std::string::npos) << err;
  struct stat st {};
  EXPECT_NE(::stat((dir_ + "/x.png").c_str(), &st), 0);  // no figure from any of these
}

}  // namespace
