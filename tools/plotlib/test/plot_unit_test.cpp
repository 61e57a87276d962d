// pliant_plot: what is drawn is in the file (PNG decoded with OpenCV, SVG text read back),
// bad figures and bad paths give a PlotError naming the element, and the CSV trace
// reader/writer round-trips and counts what it cannot read.
#include <dirent.h>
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

#include "tools/plotlib/csv_trace.hpp"
#include "tools/plotlib/figure.hpp"

namespace {

using namespace pliant::plot;

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/pliant_plot_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    for (const auto& f : files()) ::unlink((dir_ + "/" + f).c_str());
    ::rmdir(dir_.c_str());
  }
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    if (DIR* d = ::opendir(dir_.c_str())) {
      while (dirent* e = ::readdir(d))
        if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") out.push_back(e->d_name);
      ::closedir(d);
    }
    return out;
  }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  std::string dir_;
};

const Rgb kRed{220, 20, 20}, kBlue{20, 20, 220}, kGreen{20, 180, 20};

/// Pixels (row, col) of roughly this colour (antialiased edges excluded).
std::vector<cv::Point> pixels_of(const cv::Mat& bgr, Rgb c) {
  std::vector<cv::Point> out;
  for (int r = 0; r < bgr.rows; ++r)
    for (int col = 0; col < bgr.cols; ++col) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(r, col);
      if (std::abs(p[2] - c.r) < 40 && std::abs(p[1] - c.g) < 40 && std::abs(p[0] - c.b) < 40) out.emplace_back(col, r);
    }
  return out;
}

double mean_row(const std::vector<cv::Point>& px) {
  double s = 0;
  for (const auto& p : px) s += p.y;
  return px.empty() ? NAN : s / static_cast<double>(px.size());
}

/// SVG text content with numeric character references (&#x74;) decoded (ASCII only).
std::string svg_text(const std::string& svg) {
  std::string out;
  for (std::size_t i = 0; i < svg.size(); ++i) {
    if (svg.compare(i, 3, "&#x") == 0) {
      const auto semi = svg.find(';', i);
      const long code = std::strtol(svg.substr(i + 3, semi - i - 3).c_str(), nullptr, 16);
      out += code < 128 ? static_cast<char>(code) : '?';
      i = semi;
    } else {
      out += svg[i];
    }
  }
  return out;
}

std::string read_file(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST_F(PlotTest, PngHasEachSeriesWhereItsDataLies) {
  Figure fig(600, 400);
  auto& ax = fig.axes().x_range(0, 10).y_range(0, 10).x_label("t", "s").y_label("x", "m");
  ax.line("high", {0, 10}, {7.5, 7.5}, kRed, LineStyle::kSolid, 2.0);
  ax.line("low", {0, 10}, {2.5, 2.5}, kBlue, LineStyle::kSolid, 2.0);
  ax.line("mid", {0, 10}, {5.0, 5.0}, kGreen, LineStyle::kSolid, 2.0);
  ax.legend(LegendAt::kNone);
  fig.save(path("lines.png"));
  const cv::Mat img = cv::imread(path("lines.png"), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 600);
  EXPECT_EQ(img.rows, 400);
  const auto red = pixels_of(img, kRed), blue = pixels_of(img, kBlue), green = pixels_of(img, kGreen);
  ASSERT_GT(red.size(), 300u);  // a 2 px line across most of 600 px
  ASSERT_GT(blue.size(), 300u);
  ASSERT_GT(green.size(), 300u);
  // Each line is one thin horizontal band; y up: the 7.5 line above the 2.5 line, and the
  // 5.0 line half way between them (a linear axis).
  for (const auto* px : {&red, &blue, &green}) {
    int lo = img.rows, hi = 0, left = img.cols, right = 0;
    for (const auto& p : *px) lo = std::min(lo, p.y), hi = std::max(hi, p.y), left = std::min(left, p.x), right = std::max(right, p.x);
    EXPECT_LE(hi - lo, 4);
    EXPECT_GT(right - left, 400);  // spans the frame
  }
  const double r_hi = mean_row(red), r_lo = mean_row(blue), r_mid = mean_row(green);
  EXPECT_LT(r_hi + 100, r_lo);
  EXPECT_NEAR(r_mid, 0.5 * (r_hi + r_lo), 1.5);
  // The background is white and the frame is drawn in dark ink.
  EXPECT_EQ(img.at<cv::Vec3b>(2, 2), cv::Vec3b(255, 255, 255));
  int dark = 0;
  for (int r = 0; r < img.rows; ++r)
    for (int c = 0; c < img.cols; ++c) {
      const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
      dark += p[0] < 200 && p[1] < 200 && p[2] < 200 && std::abs(p[0] - p[2]) < 30 && std::abs(p[0] - p[1]) < 30;  // grey, not a series
    }
  EXPECT_GT(dark, 1500);  // the frame (~1700 px of perimeter), ticks and labels
}

TEST_F(PlotTest, GapsBreakTheLineAndMarkersAreDrawn) {
  Figure fig(600, 300);
  std::vector<double> x, y;
  for (int i = 0; i <= 10; ++i) x.push_back(i), y.push_back(i >= 4 && i <= 6 ? NAN : 5.0);
  Series s;
  s.label = "with a gap";
  s.x = x;
  s.y = y;
  s.colour = kRed;
  s.width = 2.0;
  s.missing = Missing::kGap;
  auto& ax = fig.axes().x_range(0, 10).y_range(0, 10);
  ax.add(s).scatter("point", {8.0}, {8.0}, kGreen, Marker::kDot).legend(LegendAt::kNone);
  fig.save(path("gap.png"));
  const cv::Mat img = cv::imread(path("gap.png"), cv::IMREAD_COLOR);
  const auto red = pixels_of(img, kRed);
  ASSERT_FALSE(red.empty());
  int left = img.cols, right = 0;
  for (const auto& p : red) left = std::min(left, p.x), right = std::max(right, p.x);
  const double px_per_unit = (right - left) / 10.0;
  int in_gap = 0;
  for (const auto& p : red) in_gap += p.x > left + 3.3 * px_per_unit && p.x < left + 6.7 * px_per_unit;
  EXPECT_EQ(in_gap, 0);
  int near_three = 0;
  for (const auto& p : red) near_three += p.x > left + 2.5 * px_per_unit && p.x < left + 3.0 * px_per_unit;
  EXPECT_GT(near_three, 5);
  // The marker sits at (8, 8): right of the gap, above the line.
  const auto green = pixels_of(img, kGreen);
  ASSERT_FALSE(green.empty());
  for (const auto& p : green) {
    EXPECT_NEAR(p.x, left + 8 * px_per_unit, 12);
    EXPECT_LT(p.y, mean_row(red) - 20);
  }
}

TEST_F(PlotTest, SvgKeepsTitlesLabelsAndLegendAsText) {
  Figure fig(800, 500, 1, 2);
  fig.title("needle figure").caption("solid: true tip");
  fig.axes(0, 0).title("x-z projection").x_label("z", "mm").y_label("x", "mm").line("trial 1", {0, 1, 2}, {0, 1, 4}, kRed);
  fig.axes(0, 1).title("error").x_label("t", "s").y_label("error", "mm").y_scale(Scale::kLog)
      .line("trial 2", {0, 1, 2}, {0.1, 1, 10}, kBlue).hline(1.0, kGrey, LineStyle::kDashed, "1 mm");
  fig.save(path("f.svg"));
  const std::string svg = read_file(path("f.svg"));
  ASSERT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("viewBox=\"0 0 800 500\""), std::string::npos);
  const std::string text = svg_text(svg);
  for (const char* s : {"needle figure", "solid: true tip", "x-z projection", "z (mm)", "x (mm)", "t (s)", "error (mm)",
                        "trial 1", "trial 2", "1 mm"})
    EXPECT_NE(text.find(s), std::string::npos) << s;
  // The series colours are in the drawing.
  EXPECT_NE(svg.find("#DC1414"), std::string::npos);
  EXPECT_NE(svg.find("#1414DC"), std::string::npos);
}

TEST_F(PlotTest, HashInALabelPrintsAsWritten) {
  Figure fig(400, 300);
  fig.axes().title("run #3").line("a", {0, 1}, {0, 1}, kRed);
  fig.save(path("h.svg"));
  EXPECT_NE(svg_text(read_file(path("h.svg"))).find("run #3"), std::string::npos);
}

TEST_F(PlotTest, BoxStatsAreTukeys) {
  const BoxStats s = box_stats({9, 1, 2, 3, 4, 5, 6, 7, 8, 100});
  EXPECT_DOUBLE_EQ(s.median, 5.5);  // R type 7 over 1..9, 100
  EXPECT_DOUBLE_EQ(s.q1, 3.25);
  EXPECT_DOUBLE_EQ(s.q3, 7.75);
  EXPECT_DOUBLE_EQ(s.whisker_lo, 1);
  EXPECT_DOUBLE_EQ(s.whisker_hi, 9);
  ASSERT_EQ(s.outliers.size(), 1u);
  EXPECT_DOUBLE_EQ(s.outliers[0], 100);
  EXPECT_THROW(box_stats({}), PlotError);
  EXPECT_THROW(box_stats({1, NAN}), PlotError);
}

TEST_F(PlotTest, BoxPlotDrawsOneBoxPerGroupAtItsValues) {
  Figure fig(500, 400);
  fig.axes().y_range(0, 10).y_label("error", "mm").boxes({{"A", {1, 2, 3, 4}, kRed}, {"B", {6, 7, 8, 9}, kBlue}});
  fig.save(path("box.png"));
  const cv::Mat img = cv::imread(path("box.png"), cv::IMREAD_COLOR);
  const auto red = pixels_of(img, kRed), blue = pixels_of(img, kBlue);
  ASSERT_GT(red.size(), 50u);
  ASSERT_GT(blue.size(), 50u);
  double red_x = 0, blue_x = 0;
  for (const auto& p : red) red_x += p.x;
  for (const auto& p : blue) blue_x += p.x;
  EXPECT_LT(red_x / red.size() + 100, blue_x / blue.size());  // A left of B
  EXPECT_GT(mean_row(red), mean_row(blue) + 60);               // A's values lower
  fig.save(path("box.svg"));
  const std::string text = svg_text(read_file(path("box.svg")));
  EXPECT_NE(text.find(">A<"), std::string::npos);
  EXPECT_NE(text.find(">B<"), std::string::npos);
}

void expect_error(const Figure& fig, const std::string& where, const std::vector<std::string>& words) {
  try {
    fig.save(where);
    FAIL() << "no error for " << where;
  } catch (const PlotError& e) {
    for (const auto& w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what() << " / " << w;
  }
}

TEST_F(PlotTest, BadFiguresNameTheElement) {
  {
    Figure f(400, 300);
    f.axes().title("pos").add(Series{});
    expect_error(f, path("a.png"), {"axes 'pos'", "series 0", "no points"});
  }
  {
    Figure f(400, 300);
    f.axes().line("tip", {0, 1, 2, 3}, {0, 1, NAN, 3}, kRed);
    expect_error(f, path("a.png"), {"series 'tip'", "point 2", "not finite", "Missing::kGap"});
  }
  {
    Figure f(400, 300);
    f.axes().line("tip", {0, 1, 2}, {0, 1}, kRed);
    expect_error(f, path("a.png"), {"series 'tip'", "3 x values but 2 y values"});
  }
  {
    Figure f(400, 300);
    f.axes().y_scale(Scale::kLog).line("ase", {0, 1}, {1, 0}, kRed);
    expect_error(f, path("a.png"), {"series 'ase'", "point 1", "log axis"});
  }
  {
    Figure f(400, 300);
    f.axes().x_range(2, 1).line("a", {0, 1}, {0, 1}, kRed);
    expect_error(f, path("a.png"), {"x range [2, 1]"});
  }
  {
    Figure f(400, 300, 1, 2);
    f.axes(0, 0).line("a", {0, 1}, {0, 1}, kRed);
    expect_error(f, path("a.png"), {"axes (0, 1)", "nothing to draw"});
  }
  {
    Figure f(400, 300);
    f.axes().boxes({{"empty", {}, kRed}});
    expect_error(f, path("a.png"), {"box 'empty'", "no values"});
  }
  {
    Figure f(400, 300);
    f.axes().line("a", {0, 1}, {0, 1}, kRed);
    expect_error(f, path("a.jpg"), {"a.jpg", "unknown figure format"});
  }
  EXPECT_THROW(Figure(50, 300), PlotError);
  EXPECT_THROW(Figure(400, 300, 0, 1), PlotError);
  Figure f(400, 300);
  EXPECT_THROW(f.axes(1, 0), PlotError);
  EXPECT_TRUE(files().empty());  // nothing written, no temporary left behind
}

TEST_F(PlotTest, UnwritablePathIsAnErrorNotAnExit) {
  Figure f(400, 300);
  f.axes().line("a", {0, 1}, {0, 1}, kRed);
  expect_error(f, "/nonexistent-pliant-dir/x.png", {"cannot write /nonexistent-pliant-dir/x.png", "No such file"});
  ASSERT_EQ(::mkdir(path("sub.png").c_str(), 0755), 0);  // the target is a directory
  expect_error(f, path("sub.png"), {"cannot write", "sub.png"});
  ::rmdir(path("sub.png").c_str());
  EXPECT_TRUE(files().empty());
  f.save(path("ok.png"));  // PLplot is still usable afterwards
  EXPECT_FALSE(cv::imread(path("ok.png")).empty());
}

TEST_F(PlotTest, CsvTableRoundTripsAndCountsBadRows) {
  {
    CsvWriter w(path("t.csv"), {"t_s", "x_m", "y_m"});
    w.row({0.5, 1.25, NAN});
    w.row({1.0, -2.0, INFINITY});
    EXPECT_THROW(w.row({1.0}), CsvError);
    w.close();
    EXPECT_EQ(w.rows_written(), 2u);
  }
  {
    std::ofstream out(path("t.csv"), std::ios::app);
    out << "2.0,3.0\n"            // a short row
        << "2.5,abc,1\n"          // not a number
        << "3.0,4.0,,\n"          // too many cells
        << "3.5,5.0,\n";          // an empty cell: NaN
  }
  const CsvTable t = read_csv_table(path("t.csv"));
  ASSERT_EQ(t.columns, (std::vector<std::string>{"t_s", "x_m", "y_m"}));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(t.rows[0][1], 1.25);
  EXPECT_TRUE(std::isnan(t.rows[0][2]));
  EXPECT_TRUE(std::isinf(t.rows[1][2]));
  EXPECT_TRUE(std::isnan(t.rows[2][2]));
  EXPECT_EQ(t.dropped_rows, 3u);
  EXPECT_NE(t.first_drop.find("t.csv:4: 2 cells, the header has 3"), std::string::npos) << t.first_drop;
  EXPECT_EQ(t.values("x_m", 1e3), (std::vector<double>{1250, -2000, 5000}));
  EXPECT_EQ(t.column("nope"), -1);
  try {
    t.require("z_m");
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("no column 'z_m' (columns: t_s, x_m, y_m)"), std::string::npos);
  }
  try {
    read_csv_table(path("t.csv"), {true});
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("t.csv:4"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_csv_table(path("missing.csv")), CsvError);
  { std::ofstream(path("empty.csv")); }
  EXPECT_THROW(read_csv_table(path("empty.csv")), CsvError);
  EXPECT_THROW(CsvWriter(path("bad.csv"), {"a,b"}), CsvError);
  EXPECT_THROW(CsvWriter("/nonexistent-pliant-dir/x.csv", {"a"}), CsvError);
}

TEST_F(PlotTest, LabelledRowsReadContourFiles) {
  {
    std::ofstream out(path("c.csv"));
    out << "target,0,1.5,2.5,3.5,4.5\n"
        << "iteration,3,1,2\n"
        << ",1,2\n"          // no label
        << "final,4,x,1\n";  // not a number
  }
  const LabelledRows r = read_labelled_rows(path("c.csv"));
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].label, "target");
  EXPECT_EQ(r.rows[0].values, (std::vector<double>{0, 1.5, 2.5, 3.5, 4.5}));
  EXPECT_EQ(r.rows[1].label, "iteration");
  EXPECT_EQ(r.dropped_rows, 2u);
  EXPECT_NE(r.first_drop.find("c.csv:3"), std::string::npos);
}

}  // namespace
