#pragma once
// pliant_plot: the project's one plotting library (PLplot underneath), used by `pliant plot`
// and the evaluation tools (needle_eval, dlo_eval, internal_point_eval).
//
// A Figure is a grid of Axes; an Axes holds line/scatter Series and box plots, a title, axis
// labels with units and a legend. Nothing is drawn until Figure::save(), which validates the
// whole figure first and then renders it in one go:
//   - .png: PLplot's pngcairo driver (antialiased, the figure's size in pixels);
//   - .svg: PLplot's svg driver, which keeps every text as an SVG <text> element (titles,
//     labels and legends stay searchable and selectable; cairo's SVG turns them into paths).
//
// Contract of save():
//   - it throws PlotError naming the figure element (axes title or position, series label or
//     index, point index) for: an empty series, x and y of different lengths, a non-finite
//     point in a series whose `missing` policy is kError (kGap breaks the line there
//     instead), a non-positive value on a log axis (same policy), an empty box group or a
//     non-finite value in one, an empty or inverted explicit range, an unknown extension;
//   - it throws PlotError with the OS's reason when the file cannot be written. The figure is
//     rendered into a temporary file beside the target and renamed into place, so a failed
//     save never leaves a partial file and PLplot never sees a path it cannot open (PLplot
//     exits the process on a file it cannot open; this library never lets it get there);
//   - axes without any series are drawn empty (frame, labels) when they have explicit
//     ranges, and are an error otherwise (nothing to scale them by).
// Rendering takes a process-wide lock: PLplot's state is global.
//
// Text: UTF-8 (θ, °, µ render in both formats). PLplot's escape character '#' is escaped by
// the library, so labels print as written.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::plot {

/// A figure that cannot be drawn or written; what() names the element and the reason.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};

/// A qualitative palette of 10 distinguishable colours (matplotlib's tab10 order); wraps.
Rgb palette(std::size_t i);
inline constexpr Rgb kBlack{0, 0, 0};
inline constexpr Rgb kGrey{140, 140, 140};
inline constexpr Rgb kLightGrey{190, 190, 190};

enum class LineStyle { kSolid, kDashed, kDotted, kNone };
enum class Marker { kNone, kPlus, kCross, kCircle, kDot, kSquare, kTriangle };
/// What a non-finite point (or a non-positive one on a log axis) does to its series.
enum class Missing { kError, kGap };
enum class Scale { kLinear, kLog };
enum class LegendAt { kTopRight, kTopLeft, kBottomRight, kBottomLeft, kOutsideRight, kNone };

/// One line and/or scatter series.
struct Series {
  std::string label;  ///< legend entry; empty: not listed
  std::vector<double> x, y;
  Rgb colour = palette(0);
  double width = 1.5;  ///< line width (px at 100 dpi)
  LineStyle line = LineStyle::kSolid;
  Marker marker = Marker::kNone;  ///< drawn at every point
  double marker_size = 1.0;       ///< relative to the text height
  Missing missing = Missing::kError;
};

/// One box of a box plot: the values of one category.
struct BoxGroup {
  std::string label;  ///< the category's name under the axis
  std::vector<double> values;
  Rgb colour = palette(0);
};

/// Tukey's box: quartiles by linear interpolation between order statistics (R type 7),
/// whiskers at the most extreme values within 1.5 IQR of the box, the rest outliers.
struct BoxStats {
  double q1 = 0, median = 0, q3 = 0, whisker_lo = 0, whisker_hi = 0;
  std::vector<double> outliers;
};
/// Throws PlotError on an empty input or a non-finite value.
BoxStats box_stats(std::vector<double> values);

/// "name (unit)", or the name alone when the unit is empty.
std::string label_with_unit(const std::string& name, const std::string& unit);

class Axes {
 public:
  Axes& title(std::string t);
  Axes& x_label(const std::string& name, const std::string& unit = "");
  Axes& y_label(const std::string& name, const std::string& unit = "");
  /// Explicit ranges (default: the data's, with a 4 % margin).
  Axes& x_range(double lo, double hi);
  Axes& y_range(double lo, double hi);
  Axes& y_scale(Scale s);
  /// y grows downwards (image coordinates).
  Axes& y_down(bool down = true);
  /// One data unit has the same length on both axes (the frame shrinks to fit its cell).
  Axes& equal_aspect(bool equal = true);
  Axes& legend(LegendAt where);
  /// Adds a series; returns *this.
  Axes& add(Series s);
  /// Shorthands for add(): a line, or markers only.
  Axes& line(std::string label, std::vector<double> x, std::vector<double> y, Rgb colour,
             LineStyle style = LineStyle::kSolid, double width = 1.5);
  Axes& scatter(std::string label, std::vector<double> x, std::vector<double> y, Rgb colour,
                Marker marker = Marker::kCircle);
  /// A box plot, one box per group at x = 1, 2, ...; its groups' labels name the x ticks.
  /// An axes holds either series or a box plot.
  Axes& boxes(std::vector<BoxGroup> groups);
  /// A horizontal reference line across the whole axes (e.g. a threshold).
  Axes& hline(double y, Rgb colour, LineStyle style = LineStyle::kDashed, std::string label = "");

  const std::vector<Series>& series() const { return series_; }
  const std::vector<BoxGroup>& box_groups() const { return boxes_; }
  const std::string& title_text() const { return title_; }

 private:
  friend class Figure;
  friend struct Renderer;
  struct HLine {
    double y;
    Rgb colour;
    LineStyle style;
    std::string label;
  };
  std::string title_, x_label_, y_label_;
  std::optional<std::pair<double, double>> x_range_, y_range_;
  Scale y_scale_ = Scale::kLinear;
  bool y_down_ = false, equal_aspect_ = false;
  LegendAt legend_ = LegendAt::kTopRight;
  std::vector<Series> series_;
  std::vector<BoxGroup> boxes_;
  std::vector<HLine> hlines_;
};

class Figure {
 public:
  /// A width x height px figure (at 100 dpi; SVG: the same size in user units) holding a
  /// rows x cols grid of axes. Throws PlotError on sizes outside [100, 10000] px or a grid
  /// outside 1..16 in either direction.
  Figure(int width_px, int height_px, int rows = 1, int cols = 1);
  /// The figure's title line, above every axes.
  Figure& title(std::string t);
  /// A line of small text under the axes (notes on what the styles mean, sources, ...).
  Figure& caption(std::string c);
  /// The axes at (row, col), row-major from the top left. Throws PlotError out of the grid.
  Axes& axes(int row = 0, int col = 0);
  /// Validates and writes the figure; the format follows the extension (.png or .svg, any
  /// case). See the header comment for the errors.
  void save(const std::string& path) const;

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  friend struct Renderer;
  int width_, height_, rows_, cols_;
  std::string title_, caption_;
  std::vector<Axes> axes_;
};

}  // namespace pliant::plot
