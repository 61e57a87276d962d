#include "estimation/shape_features/contour.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pliant::dlo {

namespace {
void check_pair(const Contour& a, const Contour& b, const char* what) {
  if (a.rows() == 0 || a.rows() != b.rows())
    throw std::invalid_argument(std::string(what) + ": contours must have the same, non-zero number of points (got " +
                                std::to_string(a.rows()) + " and " + std::to_string(b.rows()) + ")");
  if (!a.allFinite() || !b.allFinite()) throw std::invalid_argument(std::string(what) + ": non-finite contour point");
}
}  // namespace

Eigen::VectorXd stack(const Contour& contour) {
  Eigen::VectorXd c(2 * contour.rows());
  for (Eigen::Index i = 0; i < contour.rows(); ++i) {
    c[2 * i] = contour(i, 0);
    c[2 * i + 1] = contour(i, 1);
  }
  return c;
}

Contour unstack(const Eigen::VectorXd& c) {
  if (c.size() % 2 != 0)
    throw std::invalid_argument("unstack: stacked contour has odd size " + std::to_string(c.size()));
  Contour out(c.size() / 2, 2);
  for (Eigen::Index i = 0; i < out.rows(); ++i) {
    out(i, 0) = c[2 * i];
    out(i, 1) = c[2 * i + 1];
  }
  return out;
}

double average_shape_error(const Contour& contour, const Contour& target) {
  check_pair(contour, target, "average_shape_error");
  return (contour - target).rowwise().norm().mean();
}

Contour resample_arc_length(const Contour& c, int K) {
  if (c.rows() < 2 || K < 2) throw std::invalid_argument("resample_arc_length: need >= 2 points and K >= 2");
  if (!c.allFinite()) throw std::invalid_argument("resample_arc_length: non-finite contour point");
  const Eigen::Index n = c.rows();
  Eigen::VectorXd s(n);
  s(0) = 0.0;
  for (Eigen::Index i = 1; i < n; ++i) s(i) = s(i - 1) + (c.row(i) - c.row(i - 1)).norm();
  const double total = s(n - 1);
  Contour out(K, 2);
  if (!(total > 0.0)) {
    for (int k = 0; k < K; ++k) out.row(k) = c.row(0);
    return out;
  }
  Eigen::Index j = 0;
  for (int k = 0; k < K; ++k) {
    const double target = total * static_cast<double>(k) / static_cast<double>(K - 1);
    while (j + 2 < n && s(j + 1) < target) ++j;
    const double seg = s(j + 1) - s(j);
    const double a = seg > 0.0 ? std::clamp((target - s(j)) / seg, 0.0, 1.0) : 0.0;
    out.row(k) = (1.0 - a) * c.row(j) + a * c.row(j + 1);
  }
  return out;
}

double rms_point_distance(const Contour& a, const Contour& b) {
  check_pair(a, b, "rms_point_distance");
  return std::sqrt((a - b).rowwise().squaredNorm().mean());
}

Contour read_contour_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("contour file '" + path + "': cannot open it");
  std::vector<Eigen::Vector2d> points;
  std::string line;
  int line_no = 0;
  bool seen_data_line = false;
  while (std::getline(in, line)) {
    ++line_no;
    for (char& c : line)
      if (c == ',' || c == '\t' || c == ';' || c == '\r') c = ' ';
    std::istringstream fields(line);
    std::vector<std::string> words;
    for (std::string w; fields >> w;) words.push_back(w);
    if (words.empty() || words[0][0] == '#') continue;
    std::vector<double> values;
    bool numeric = true;
    for (const auto& w : words) {
      char* end = nullptr;
      const double v = std::strtod(w.c_str(), &end);
      if (end == w.c_str() || *end != '\0') {
        numeric = false;
        break;
      }
      values.push_back(v);
    }
    const bool first = !seen_data_line;
    seen_data_line = true;
    if (!numeric && first) continue;  // a header such as "u_px,v_px"
    const std::string where = "contour file '" + path + "', line " + std::to_string(line_no);
    if (!numeric) throw std::runtime_error(where + ": not a number in '" + line + "'");
    if (values.size() != 2)
      throw std::runtime_error(where + ": expected 2 values (u v, px), got " + std::to_string(values.size()));
    if (!std::isfinite(values[0]) || !std::isfinite(values[1]))
      throw std::runtime_error(where + ": non-finite coordinate");
    points.emplace_back(values[0], values[1]);
  }
  if (points.size() < 2)
    throw std::runtime_error("contour file '" + path + "': " + std::to_string(points.size()) +
                             " point(s), needs at least 2");
  Contour c(static_cast<Eigen::Index>(points.size()), 2);
  for (std::size_t i = 0; i < points.size(); ++i) c.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return c;
}

void write_contour_file(const std::string& path, const Contour& contour) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("contour file '" + path + "': cannot write it");
  std::fprintf(f, "# u_px v_px\n");
  for (Eigen::Index i = 0; i < contour.rows(); ++i) std::fprintf(f, "%.6f %.6f\n", contour(i, 0), contour(i, 1));
  const bool ok = std::fclose(f) == 0;
  if (!ok) throw std::runtime_error("contour file '" + path + "': write failed");
}

}  // namespace pliant::dlo

