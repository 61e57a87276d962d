#include "estimation/curvature_fit/calibration_record.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace pliant::curvature_fit {
namespace {

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

}  // namespace

bool write_curvature_record(const std::string& path, const CurvatureRecord& r, std::string* why) {
  if (path.empty()) return fail(why, "curvature record: empty path");
  if (!(std::isfinite(r.curvature) && r.curvature > 0.0))
    return fail(why, path + ": curvature must be finite and > 0");
  if (!(std::isfinite(r.curvature_se) && r.curvature_se >= 0.0))
    return fail(why, path + ": curvature_se must be finite and >= 0");
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "# pliant needle curvature calibration (curvature_fit; needle_calibration.xml)\n"
                "curvature %.9g\ncurvature_se %.9g\nradius %.9g\nradius_se %.9g\nradius_sd %.9g\ninsertions %d\n",
                r.curvature, r.curvature_se, r.radius, r.radius_se, r.radius_sd, r.insertions);
  return write_record_file(path, buf, why);
}

bool write_record_file(const std::string& path, const std::string& text, std::string* why) {
  if (path.empty()) return fail(why, "record: empty path");
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::trunc);
    if (!f) return fail(why, tmp + ": cannot create: " + std::strerror(errno));
    f << text;
    f.flush();
    if (!f) {
      ::unlink(tmp.c_str());
      return fail(why, tmp + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string e = std::strerror(errno);
    ::unlink(tmp.c_str());
    return fail(why, path + ": cannot replace: " + e);
  }
  return true;
}

std::optional<std::map<std::string, double>> read_record_values(const std::string& path,
                                                                const std::string& missing_hint,
                                                                std::string* why) {
  std::ifstream f(path);
  if (!f) {
    fail(why, path + ": cannot open (" + std::strerror(errno) + "): " + missing_hint);
    return std::nullopt;
  }
  std::map<std::string, double> values;
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    std::string key, value, extra;
    ss >> key >> value;
    if (value.empty() || (ss >> extra)) {
      fail(why, path + ":" + std::to_string(n) + ": expected 'key value', got '" + line + "'");
      return std::nullopt;
    }
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (end == value.c_str() || *end != '\0') {
      fail(why, path + ":" + std::to_string(n) + ": " + key + ": '" + value + "' is not a number");
      return std::nullopt;
    }
    if (!values.emplace(key, v).second) {
      fail(why, path + ":" + std::to_string(n) + ": " + key + " appears twice");
      return std::nullopt;
    }
  }
  return values;
}

std::optional<CurvatureRecord> read_curvature_record(const std::string& path, std::string* why) {
  auto read = read_record_values(path, "run deployments/needle_calibration.xml first", why);
  if (!read) return std::nullopt;
  std::map<std::string, double>& values = *read;
  for (const char* k : {"curvature", "curvature_se", "insertions"})
    if (!values.count(k)) {
      fail(why, path + ": no '" + std::string(k) + "' line");
      return std::nullopt;
    }
  CurvatureRecord r;
  r.curvature = values["curvature"];
  r.curvature_se = values["curvature_se"];
  r.insertions = static_cast<int>(values["insertions"]);
  auto opt = [&](const char* k) { return values.count(k) ? values[k] : std::nan(""); };
  r.radius = opt("radius");
  r.radius_se = opt("radius_se");
  r.radius_sd = opt("radius_sd");
  if (!(std::isfinite(r.curvature) && r.curvature > 0.0)) {
    fail(why, path + ": curvature " + std::to_string(r.curvature) + " must be finite and > 0");
    return std::nullopt;
  }
  return r;
}

LoadedCurvatureRecord load_curvature_record(const std::string& path) {
  std::string why;
  auto rec = read_curvature_record(path, &why);
  if (!rec) throw std::invalid_argument("curvature_file: " + why);
  LoadedCurvatureRecord out;
  out.record = *rec;
  char text[256];
  std::snprintf(text, sizeof text, "nominal curvature from %s: %.4f +- %.4f 1/m (r = %.2f mm, %d insertions)",
                path.c_str(), rec->curvature, rec->curvature_se, 1e3 / rec->curvature, rec->insertions);
  out.summary = text;
  if (rec->insertions < 3) {
    std::snprintf(text, sizeof text, "%s: only %d calibration insertions (the protocol uses 10)", path.c_str(),
                  rec->insertions);
    out.warning = text;
  }
  return out;
}

}  // namespace pliant::curvature_fit
