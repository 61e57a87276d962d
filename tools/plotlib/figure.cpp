#include "tools/plotlib/figure.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <plplot.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>

#include <fmt/format.h>

namespace pliant::plot {

Rgb palette(std::size_t i) {
  static const Rgb k[] = {{31, 119, 180}, {255, 127, 14},  {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
                          {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return k[i % 10];
}

std::string label_with_unit(const std::string& name, const std::string& unit) {
  if (unit.empty()) return name;
  if (name.empty()) return "(" + unit + ")";
  return name + " (" + unit + ")";
}

BoxStats box_stats(std::vector<double> v) {
  if (v.empty()) throw PlotError("box plot: no values");
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw PlotError(fmt::format("box plot: value {} is {}", i, v[i]));
  std::sort(v.begin(), v.end());
  auto quantile = [&](double p) {
    const double h = p * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  BoxStats s;
  s.q1 = quantile(0.25);
  s.median = quantile(0.5);
  s.q3 = quantile(0.75);
  const double iqr = s.q3 - s.q1, lo_fence = s.q1 - 1.5 * iqr, hi_fence = s.q3 + 1.5 * iqr;
  s.whisker_lo = s.q1;
  s.whisker_hi = s.q3;
  for (double x : v) {
    if (x < lo_fence || x > hi_fence) {
      s.outliers.push_back(x);
    } else {
      s.whisker_lo = std::min(s.whisker_lo, x);
      s.whisker_hi = std::max(s.whisker_hi, x);
    }
  }
  return s;
}

// ------------------------------------------------------------------------------------ Axes
Axes& Axes::title(std::string t) {
  title_ = std::move(t);
  return *this;
}
Axes& Axes::x_label(const std::string& name, const std::string& unit) {
  x_label_ = label_with_unit(name, unit);
  return *this;
}
Axes& Axes::y_label(const std::string& name, const std::string& unit) {
  y_label_ = label_with_unit(name, unit);
  return *this;
}
Axes& Axes::x_range(double lo, double hi) {
  x_range_ = {lo, hi};
  return *this;
}
Axes& Axes::y_range(double lo, double hi) {
  y_range_ = {lo, hi};
  return *this;
}
Axes& Axes::y_scale(Scale s) {
  y_scale_ = s;
  return *this;
}
Axes& Axes::y_down(bool down) {
  y_down_ = down;
  return *this;
}
Axes& Axes::equal_aspect(bool equal) {
  equal_aspect_ = equal;
  return *this;
}
Axes& Axes::legend(LegendAt where) {
  legend_ = where;
  return *this;
}
Axes& Axes::add(Series s) {
  series_.push_back(std::move(s));
  return *this;
}
Axes& Axes::line(std::string label, std::vector<double> x, std::vector<double> y, Rgb colour, LineStyle style,
                 double width) {
  Series s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  s.colour = colour;
  s.line = style;
  s.width = width;
  return add(std::move(s));
}
Axes& Axes::scatter(std::string label, std::vector<double> x, std::vector<double> y, Rgb colour, Marker marker) {
  Series s;
  s.label = std::move(label);
  s.x = std::move(x);
  s.y = std::move(y);
  s.colour = colour;
  s.line = LineStyle::kNone;
  s.marker = marker;
  return add(std::move(s));
}
Axes& Axes::boxes(std::vector<BoxGroup> groups) {
  boxes_ = std::move(groups);
  return *this;
}
Axes& Axes::hline(double y, Rgb colour, LineStyle style, std::string label) {
  hlines_.push_back({y, colour, style, std::move(label)});
  return *this;
}

// ---------------------------------------------------------------------------------- Figure
Figure::Figure(int width_px, int height_px, int rows, int cols)
    : width_(width_px), height_(height_px), rows_(rows), cols_(cols) {
  if (width_px < 100 || width_px > 10000 || height_px < 100 || height_px > 10000)
    throw PlotError(fmt::format("figure size {}x{} px: each side must be in [100, 10000]", width_px, height_px));
  if (rows < 1 || rows > 16 || cols < 1 || cols > 16)
    throw PlotError(fmt::format("figure grid {}x{}: rows and columns must be in [1, 16]", rows, cols));
  axes_.resize(static_cast<std::size_t>(rows * cols));
}
Figure& Figure::title(std::string t) {
  title_ = std::move(t);
  return *this;
}
Figure& Figure::caption(std::string c) {
  caption_ = std::move(c);
  return *this;
}
Axes& Figure::axes(int row, int col) {
  if (row < 0 || row >= rows_ || col < 0 || col >= cols_)
    throw PlotError(fmt::format("axes ({}, {}) is outside the figure's {}x{} grid", row, col, rows_, cols_));
  return axes_[static_cast<std::size_t>(row * cols_ + col)];
}

// -------------------------------------------------------------------------------- Renderer
namespace {

constexpr double kDpi = 100.0;
// PLplot scales its default character height with the page size (4 mm at a 200 mm page);
// a figure's text keeps one size in px instead: kCharMm * kTextScale = 3.7 mm = 14 px.
constexpr double kCharMm = 4.3;
constexpr double kTextScale = 0.85;  // ticks and labels
constexpr PLINT kBackground = 0, kInk = 1, kGrid = 2, kFirstColour = 16;

/// PLplot reads '#' as its escape character; labels print as written.
std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

const char* glyph(Marker m) {
  switch (m) {
    case Marker::kPlus: return "+";
    case Marker::kCross: return "×";
    case Marker::kCircle: return "○";
    case Marker::kDot: return "•";
    case Marker::kSquare: return "□";
    case Marker::kTriangle: return "△";
    case Marker::kNone: break;
  }
  return "";
}

PLINT line_style(LineStyle s) {
  switch (s) {
    case LineStyle::kDashed: return 3;  // long dashes
    case LineStyle::kDotted: return 2;  // short dashes
    default: return 1;
  }
}

std::string lower_extension(const std::string& path) {
  const auto slash = path.rfind('/');
  const auto dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string e = path.substr(dot + 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

std::mutex& plplot_mutex() {
  static std::mutex m;
  return m;
}
std::string* g_abort_messages = nullptr;
void on_plplot_abort(PLCHAR_VECTOR message) {
  if (g_abort_messages) *g_abort_messages += (g_abort_messages->empty() ? "" : "; ") + std::string(message);
}
int on_plplot_exit(PLCHAR_VECTOR) {
  // Unreachable by construction (the library validates before PLplot runs, and PLplot only
  // ever sees a file it can write); PLplot exits the process after this returns.
  return 1;
}

struct Range {
  double lo = 0, hi = 0;
};

}  // namespace

struct Renderer {
  const Figure& fig;
  std::map<std::tuple<int, int, int>, PLINT> colour_index;

  struct Plan {  // one axes, resolved
    const Axes* axes;
    std::string name;
    Range x, y;  // window (y in log10 on a log axis)
    double vx0, vx1, vy0, vy1;  // viewport, normalized device coordinates
  };

  static std::string axes_name(const Axes& a, std::size_t i, int cols) {
    if (!a.title_.empty()) return fmt::format("axes '{}'", a.title_);
    return fmt::format("axes ({}, {})", i / static_cast<std::size_t>(cols), i % static_cast<std::size_t>(cols));
  }
  static std::string series_name(const Series& s, std::size_t j) {
    return s.label.empty() ? fmt::format("series {}", j) : fmt::format("series '{}'", s.label);
  }

  bool usable(const Axes& a, double x, double y) const {
    return std::isfinite(x) && std::isfinite(y) && (a.y_scale_ != Scale::kLog || y > 0);
  }
  double ty(const Axes& a, double y) const { return a.y_scale_ == Scale::kLog ? std::log10(y) : y; }

  /// Throws PlotError on the first element that cannot be drawn.
  void validate() const {
    for (std::size_t i = 0; i < fig.axes_.size(); ++i) {
      const Axes& a = fig.axes_[i];
      const std::string an = axes_name(a, i, fig.cols_);
      auto check_range = [&](const std::optional<std::pair<double, double>>& r, const char* which) {
        if (r && !(std::isfinite(r->first) && std::isfinite(r->second) && r->first < r->second))
          throw PlotError(fmt::format("{}: {} range [{}, {}] is empty, inverted or not finite", an, which, r->first,
                                      r->second));
      };
      check_range(a.x_range_, "x");
      check_range(a.y_range_, "y");
      if (a.y_scale_ == Scale::kLog && a.y_range_ && a.y_range_->first <= 0)
        throw PlotError(fmt::format("{}: log y range must be positive, got [{}, {}]", an, a.y_range_->first,
                                    a.y_range_->second));
      if (!a.boxes_.empty() && !a.series_.empty())
        throw PlotError(fmt::format("{}: holds both series and a box plot", an));
      for (std::size_t j = 0; j < a.series_.size(); ++j) {
        const Series& s = a.series_[j];
        const std::string sn = an + ", " + series_name(s, j);
        if (s.x.empty() && s.y.empty()) throw PlotError(sn + ": no points");
        if (s.x.size() != s.y.size())
          throw PlotError(fmt::format("{}: {} x values but {} y values", sn, s.x.size(), s.y.size()));
        if (s.line == LineStyle::kNone && s.marker == Marker::kNone)
          throw PlotError(sn + ": neither a line nor a marker to draw");
        if (!(s.width > 0 && s.width < 100) || !(s.marker_size > 0 && s.marker_size < 100))
          throw PlotError(fmt::format("{}: width {} / marker size {} outside (0, 100)", sn, s.width, s.marker_size));
        std::size_t good = 0;
        for (std::size_t k = 0; k < s.x.size(); ++k) {
          if (usable(a, s.x[k], s.y[k])) {
            ++good;
          } else if (s.missing == Missing::kError) {
            throw PlotError(fmt::format("{}: point {} (x = {}, y = {}) is {}", sn, k, s.x[k], s.y[k],
                                        std::isfinite(s.x[k]) && std::isfinite(s.y[k])
                                            ? "not positive on a log axis"
                                            : "not finite (set Series::missing = Missing::kGap to break the line)"));
          }
        }
        if (good == 0) throw PlotError(sn + ": no drawable point (every point is missing)");
      }
      for (std::size_t j = 0; j < a.boxes_.size(); ++j) {
        const BoxGroup& g = a.boxes_[j];
        const std::string gn = fmt::format("{}, box '{}'", an, g.label.empty() ? std::to_string(j) : g.label);
        if (g.values.empty()) throw PlotError(gn + ": no values");
        for (std::size_t k = 0; k < g.values.size(); ++k)
          if (!usable(a, 1.0, g.values[k]))
            throw PlotError(fmt::format("{}: value {} is {} ", gn, k, g.values[k]) +
                            (std::isfinite(g.values[k]) ? "(not positive on a log axis)" : "(not finite)"));
      }
      for (const auto& h : a.hlines_)
        if (!usable(a, 0.0, h.y)) throw PlotError(fmt::format("{}: reference line at y = {} cannot be drawn", an, h.y));
      const bool has_data = !a.series_.empty() || !a.boxes_.empty();
      if (!has_data && !(a.x_range_ && a.y_range_) && !(a.hlines_.size() > 0 && a.x_range_))
        throw PlotError(an + ": nothing to draw and no explicit x and y ranges");
    }
  }

  static Range pad(Range r, double frac) {
    if (!(r.hi > r.lo)) {
      const double d = r.lo == 0 ? 0.5 : std::abs(r.lo) * 0.05;
      return {r.lo - d, r.hi + d};
    }
    const double d = (r.hi - r.lo) * frac;
    return {r.lo - d, r.hi + d};
  }

  Plan plan(std::size_t i) const {
    const Axes& a = fig.axes_[i];
    Plan p{&a, axes_name(a, i, fig.cols_), {}, {}, 0, 0, 0, 0};
    Range x{INFINITY, -INFINITY}, y{INFINITY, -INFINITY};
    for (const auto& s : a.series_)
      for (std::size_t k = 0; k < s.x.size(); ++k)
        if (usable(a, s.x[k], s.y[k])) {
          x.lo = std::min(x.lo, s.x[k]);
          x.hi = std::max(x.hi, s.x[k]);
          y.lo = std::min(y.lo, ty(a, s.y[k]));
          y.hi = std::max(y.hi, ty(a, s.y[k]));
        }
    if (!a.boxes_.empty()) {
      x = {0.5, static_cast<double>(a.boxes_.size()) + 0.5};
      for (const auto& g : a.boxes_)
        for (double v : g.values) {
          y.lo = std::min(y.lo, ty(a, v));
          y.hi = std::max(y.hi, ty(a, v));
        }
    }
    for (const auto& h : a.hlines_) {
      y.lo = std::min(y.lo, ty(a, h.y));
      y.hi = std::max(y.hi, ty(a, h.y));
    }
    p.x = a.x_range_ ? Range{a.x_range_->first, a.x_range_->second} : a.boxes_.empty() ? pad(x, 0.04) : x;
    p.y = a.y_range_ ? Range{ty(a, a.y_range_->first), ty(a, a.y_range_->second)} : pad(y, 0.04);

    // Cell and margins, in px, then normalized device coordinates.
    const double title_band = fig.title_.empty() ? 8.0 : 40.0, caption_band = fig.caption_.empty() ? 0.0 : 28.0;
    const double cell_w = fig.width_ / static_cast<double>(fig.cols_);
    const double cell_h = (fig.height_ - title_band - caption_band) / static_cast<double>(fig.rows_);
    const int r = static_cast<int>(i) / fig.cols_, c = static_cast<int>(i) % fig.cols_;
    // Room for the y tick labels and, left of them, the y label (see draw_axes: ~15 px per
    // character height at 100 dpi, a label character up to 0.7 of one).
    const double left = (a.y_label_.empty() ? 22.0 : 45.0) + 10.5 * static_cast<double>(tick_label_chars(p.y, a.y_scale_));
    double right = 18.0;
    if (a.legend_ == LegendAt::kOutsideRight) right += 40.0 + 7.5 * static_cast<double>(longest_legend_text(a));
    const double top = a.title_.empty() ? 12.0 : 30.0, bottom = a.x_label_.empty() ? 30.0 : 50.0;
    double x0 = c * cell_w + left, x1 = (c + 1) * cell_w - right;
    double y0 = title_band + r * cell_h + top, y1 = title_band + (r + 1) * cell_h - bottom;  // px from the top
    if (x1 - x0 < 20 || y1 - y0 < 20)
      throw PlotError(fmt::format("{}: its cell ({:.0f}x{:.0f} px) leaves no room for the frame", p.name, cell_w, cell_h));
    if (a.equal_aspect_) {
      // Grow the shorter data span so that one unit has the same length on both axes.
      const double w = x1 - x0, h = y1 - y0, sx = (p.x.hi - p.x.lo) / w, sy = (p.y.hi - p.y.lo) / h;
      if (sx > sy) {
        const double mid = 0.5 * (p.y.lo + p.y.hi), half = 0.5 * sx * h;
        p.y = {mid - half, mid + half};
      } else {
        const double mid = 0.5 * (p.x.lo + p.x.hi), half = 0.5 * sy * w;
        p.x = {mid - half, mid + half};
      }
    }
    p.vx0 = x0 / fig.width_;
    p.vx1 = x1 / fig.width_;
    p.vy0 = 1.0 - y1 / fig.height_;
    p.vy1 = 1.0 - y0 / fig.height_;
    return p;
  }

  /// A guess at the widest y tick label, in characters (PLplot picks the format itself).
  static std::size_t tick_label_chars(Range y, Scale s) {
    if (s == Scale::kLog) return 4;
    const double span = y.hi - y.lo;
    const double step = span > 0 ? std::pow(10.0, std::floor(std::log10(span / 5.0))) : 1.0;
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step))));
    std::size_t n = 1;
    for (double v : {y.lo, y.hi}) n = std::max(n, fmt::format("{:.{}f}", v, decimals).size());
    return std::min<std::size_t>(n, 9);
  }
  static std::size_t longest_legend_text(const Axes& a) {
    std::size_t n = 4;
    for (const auto& s : a.series_) n = std::max(n, s.label.size());
    for (const auto& h : a.hlines_) n = std::max(n, h.label.size());
    return std::min<std::size_t>(n, 40);
  }

  PLINT colour(Rgb c) const { return colour_index.at({c.r, c.g, c.b}); }

  void collect_colours() {
    auto add = [&](Rgb c) { colour_index.emplace(std::make_tuple(int(c.r), int(c.g), int(c.b)), 0); };
    for (const auto& a : fig.axes_) {
      for (const auto& s : a.series_) add(s.colour);
      for (const auto& g : a.boxes_) add(g.colour);
      for (const auto& h : a.hlines_) add(h.colour);
    }
    PLINT next = kFirstColour;
    for (auto& [rgb, index] : colour_index) index = next++;
    plscmap0n(next);
    plscol0(kBackground, 255, 255, 255);
    plscol0(kInk, 30, 30, 30);
    plscol0(kGrid, 225, 225, 225);
    for (const auto& [rgb, index] : colour_index)
      plscol0(index, std::get<0>(rgb), std::get<1>(rgb), std::get<2>(rgb));
  }

  void draw_polyline(const Axes& a, const Series& s) const {
    std::vector<PLFLT> xs, ys;
    auto flush = [&] {
      if (s.line != LineStyle::kNone && xs.size() >= 2) plline(static_cast<PLINT>(xs.size()), xs.data(), ys.data());
      if (s.marker != Marker::kNone && !xs.empty())
        plstring(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), glyph(s.marker));
      xs.clear();
      ys.clear();
    };
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!usable(a, s.x[k], s.y[k])) {
        flush();
        continue;
      }
      xs.push_back(s.x[k]);
      ys.push_back(ty(a, s.y[k]));
    }
    flush();
  }

  void draw_boxes(const Axes& a) const {
    const double half = 0.25;
    for (std::size_t j = 0; j < a.boxes_.size(); ++j) {
      const BoxGroup& g = a.boxes_[j];
      const BoxStats st = box_stats(g.values);
      const double xc = static_cast<double>(j) + 1.0;
      const PLFLT bx[5] = {xc - half, xc + half, xc + half, xc - half, xc - half};
      const PLFLT by[5] = {ty(a, st.q1), ty(a, st.q1), ty(a, st.q3), ty(a, st.q3), ty(a, st.q1)};
      const PLINT c = colour(g.colour);
      PLINT r, gg, b;
      PLFLT alpha;
      plgcol0a(c, &r, &gg, &b, &alpha);
      plscol0a(kGrid + 1, r, gg, b, 0.25);  // translucent fill of the box
      plcol0(kGrid + 1);
      plfill(4, bx, by);
      plcol0(c);
      pllsty(1);
      plwidth(1.5);
      plline(5, bx, by);
      plwidth(2.5);
      pljoin(xc - half, ty(a, st.median), xc + half, ty(a, st.median));
      plwidth(1.2);
      pljoin(xc, ty(a, st.q3), xc, ty(a, st.whisker_hi));
      pljoin(xc, ty(a, st.q1), xc, ty(a, st.whisker_lo));
      pljoin(xc - half / 2, ty(a, st.whisker_hi), xc + half / 2, ty(a, st.whisker_hi));
      pljoin(xc - half / 2, ty(a, st.whisker_lo), xc + half / 2, ty(a, st.whisker_lo));
      for (double o : st.outliers) {
        PLFLT ox = xc, oy = ty(a, o);
        plstring(1, &ox, &oy, glyph(Marker::kCircle));
      }
      plcol0(kInk);
      plschr(kCharMm, kTextScale);
      plmtex("b", 1.6, (static_cast<double>(j) + 0.5) / static_cast<double>(a.boxes_.size()), 0.5,
             escape(g.label).c_str());
    }
  }

  void draw_legend(const Axes& a) const {
    if (a.legend_ == LegendAt::kNone) return;
    std::vector<PLINT> opts, text_colours, line_colours, line_styles, symbol_colours, symbol_numbers;
    std::vector<PLFLT> line_widths, symbol_scales;
    std::vector<std::string> texts, symbols;
    auto entry = [&](const std::string& label, Rgb c, LineStyle ls, double width, Marker m) {
      PLINT o = 0;
      if (ls != LineStyle::kNone) o |= PL_LEGEND_LINE;
      if (m != Marker::kNone) o |= PL_LEGEND_SYMBOL;
      opts.push_back(o);
      texts.push_back(escape(label));
      text_colours.push_back(kInk);
      line_colours.push_back(colour(c));
      line_styles.push_back(line_style(ls));
      line_widths.push_back(width);
      symbol_colours.push_back(colour(c));
      symbol_scales.push_back(0.9);
      symbol_numbers.push_back(m != Marker::kNone && ls == LineStyle::kNone ? 1 : 2);
      symbols.push_back(glyph(m));
    };
    for (const auto& s : a.series_)
      if (!s.label.empty()) entry(s.label, s.colour, s.line, s.width, s.marker);
    for (const auto& h : a.hlines_)
      if (!h.label.empty()) entry(h.label, h.colour, h.style, 1.2, Marker::kNone);
    if (opts.empty()) return;
    std::vector<const char*> text_ptrs, symbol_ptrs;
    for (const auto& t : texts) text_ptrs.push_back(t.c_str());
    for (const auto& s : symbols) symbol_ptrs.push_back(s.c_str());
    PLINT position = PL_POSITION_INSIDE;
    PLFLT xoff = 0.02, yoff = 0.02;
    switch (a.legend_) {
      case LegendAt::kTopLeft: position |= PL_POSITION_TOP | PL_POSITION_LEFT; break;
      case LegendAt::kBottomRight: position |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT; break;
      case LegendAt::kBottomLeft: position |= PL_POSITION_BOTTOM | PL_POSITION_LEFT; break;
      case LegendAt::kOutsideRight:
        position = PL_POSITION_OUTSIDE | PL_POSITION_RIGHT | PL_POSITION_TOP;
        yoff = 0.0;
        break;
      default: position |= PL_POSITION_TOP | PL_POSITION_RIGHT; break;
    }
    PLFLT w = 0, h = 0;
    pllsty(1);
    plschr(kCharMm, kTextScale);
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, xoff, yoff, 0.06, kBackground, kInk, 1,
             0, 0, static_cast<PLINT>(opts.size()), opts.data(), 1.0, 0.9, 2.0, 0.0, text_colours.data(),
             text_ptrs.data(), nullptr, nullptr, nullptr, nullptr, line_colours.data(), line_styles.data(),
             line_widths.data(), symbol_colours.data(), symbol_scales.data(), symbol_numbers.data(),
             symbol_ptrs.data());
  }

  void draw_axes(const Plan& p) const {
    const Axes& a = *p.axes;
    plvpor(p.vx0, p.vx1, p.vy0, p.vy1);
    if (a.y_down_) plwind(p.x.lo, p.x.hi, p.y.hi, p.y.lo);
    else plwind(p.x.lo, p.x.hi, p.y.lo, p.y.hi);
    const bool log = a.y_scale_ == Scale::kLog, boxes = !a.boxes_.empty();
    plschr(kCharMm, kTextScale);
    pllsty(1);
    plwidth(1.0);
    plcol0(kGrid);
    plbox(boxes ? "" : "g", 0, 0, log ? "gl" : "g", 0, 0);
    plcol0(kInk);
    // "f": fixed-point tick labels; PLplot's default moves a common factor into a "(x10^-3)"
    // note above the frame, where it collides with titles.
    plbox(boxes ? "bc" : "bcfnst", 0, 0, log ? "bcnstvl" : "bcfnstv", 0, 0);
    // Reference lines first, data over them.
    for (const auto& h : a.hlines_) {
      plcol0(colour(h.colour));
      pllsty(line_style(h.style));
      plwidth(1.2);
      pljoin(p.x.lo, ty(a, h.y), p.x.hi, ty(a, h.y));
    }
    for (const auto& s : a.series_) {
      plcol0(colour(s.colour));
      pllsty(line_style(s.line));
      plwidth(s.width);
      plschr(kCharMm, kTextScale * s.marker_size);
      draw_polyline(a, s);
    }
    if (boxes) draw_boxes(a);
    pllsty(1);
    plwidth(1.0);
    plcol0(kInk);
    plschr(kCharMm, kTextScale);
    if (!a.x_label_.empty()) plmtex("b", boxes ? 3.4 : 3.0, 0.5, 0.5, escape(a.x_label_).c_str());
    if (!a.y_label_.empty()) {
      // Left of the widest tick label (PLplot's disp is in character heights; a label character is
      // up to 0.7 of one).
      const double disp = 1.6 + 0.7 * static_cast<double>(tick_label_chars(p.y, a.y_scale_));
      plmtex("l", disp, 0.5, 0.5, escape(a.y_label_).c_str());
    }
    if (!a.title_.empty()) {
      plschr(kCharMm, kTextScale * 1.1);
      plmtex("t", 1.0, 0.5, 0.5, escape(a.title_).c_str());
    }
    draw_legend(a);
  }

  void render() {
    collect_colours();
    plinit();
    pladv(0);
    plsmaj(2.2, 1.0);  // tick lengths in mm, independent of the page size too
    plsmin(1.1, 1.0);
    for (std::size_t i = 0; i < fig.axes_.size(); ++i) {
      const Axes& a = fig.axes_[i];
      if (a.series_.empty() && a.boxes_.empty() && a.hlines_.empty() && !(a.x_range_ && a.y_range_)) continue;
      draw_axes(plan(i));
    }
    plvpor(0, 1, 0, 1);
    plwind(0, 1, 0, 1);
    plcol0(kInk);
    if (!fig.title_.empty()) {
      plschr(kCharMm, 1.05);
      plptex(0.5, 1.0 - 26.0 / fig.height_, 1, 0, 0.5, escape(fig.title_).c_str());
    }
    if (!fig.caption_.empty()) {
      plschr(kCharMm, kTextScale * 0.95);
      plptex(0.5, 10.0 / fig.height_, 1, 0, 0.5, escape(fig.caption_).c_str());
    }
  }
};

void Figure::save(const std::string& path) const {
  const std::string ext = lower_extension(path);
  const char* device = ext == "png" ? "pngcairo" : ext == "svg" ? "svg" : nullptr;
  if (!device) throw PlotError(fmt::format("{}: unknown figure format '.{}' (use .png or .svg)", path, ext));
  Renderer r{*this, {}};
  r.validate();
  // Every axes' layout is resolved before PLplot starts (it throws on a cell too small).
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const Axes& a = axes_[i];
    if (!a.series_.empty() || !a.boxes_.empty() || !a.hlines_.empty() || (a.x_range_ && a.y_range_)) r.plan(i);
  }

  const auto slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  std::string tmp = dir + "/.pliant_plot_XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) throw PlotError(fmt::format("cannot write {}: {} (directory {})", path, std::strerror(errno), dir));
  ::fchmod(fd, 0644);
  ::close(fd);

  std::string aborts;
  {
    std::lock_guard<std::mutex> lock(plplot_mutex());
    g_abort_messages = &aborts;
    plsabort(on_plplot_abort);
    plsexit(on_plplot_exit);
    PLINT previous = 0, stream = 0;
    plgstrm(&previous);
    plmkstrm(&stream);
    plsdev(device);
    plsfnam(tmp.c_str());
    plspage(kDpi, kDpi, width_, height_, 0, 0);
    plscolbg(255, 255, 255);
    try {
      r.render();
    } catch (...) {
      plend1();
      plsstrm(previous);
      g_abort_messages = nullptr;
      ::unlink(tmp.c_str());
      throw;
    }
    plend1();
    plsstrm(previous);
    g_abort_messages = nullptr;
  }
  struct stat st {};
  if (!aborts.empty() || ::stat(tmp.c_str(), &st) != 0 || st.st_size == 0) {
    ::unlink(tmp.c_str());
    throw PlotError(fmt::format("{}: PLplot did not render the figure{}", path, aborts.empty() ? "" : ": " + aborts));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw PlotError(fmt::format("cannot write {}: {}", path, std::strerror(e)));
  }
}

}  // namespace pliant::plot
