#include "estimation/needle_registration/registration_record.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "estimation/curvature_fit/calibration_record.hpp"

namespace pliant::needle_registration {
namespace {
constexpr const char* kPoseKeys[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
constexpr const char* kTseKeys[3] = {"se_x", "se_y", "se_z"};
constexpr const char* kRseKeys[3] = {"se_rx", "se_ry", "se_rz"};
}  // namespace

bool write_registration_record(const std::string& path, const RegistrationRecord& r, std::string* why) {
  for (double v : r.pose)
    if (!std::isfinite(v)) {
      if (why) *why = path + ": the registration pose holds a non-finite value";
      return false;
    }
  std::string text = "# pliant needle tracker registration (needle_registration; needle_registration.xml)\n";
  char buf[128];
  for (int i = 0; i < 6; ++i) {
    std::snprintf(buf, sizeof buf, "%s %.9g\n", kPoseKeys[i], r.pose[i]);
    text += buf;
  }
  for (int i = 0; i < 3; ++i) {
    std::snprintf(buf, sizeof buf, "%s %.6g\n", kTseKeys[i], r.translation_se_mm[i]);
    text += buf;
  }
  for (int i = 0; i < 3; ++i) {
    std::snprintf(buf, sizeof buf, "%s %.6g\n", kRseKeys[i], r.rotation_se_deg[i]);
    text += buf;
  }
  std::snprintf(buf, sizeof buf, "position_rms_mm %.6g\naxis_rms_deg %.6g\nstations %d\n", r.position_rms_mm,
                r.axis_rms_deg, r.stations);
  text += buf;
  return curvature_fit::write_record_file(path, text, why);
}

std::optional<RegistrationRecord> read_registration_record(const std::string& path, std::string* why) {
  auto values = curvature_fit::read_record_values(path, "run deployments/needle_registration.xml first", why);
  if (!values) return std::nullopt;
  RegistrationRecord r;
  for (int i = 0; i < 6; ++i) {
    auto it = values->find(kPoseKeys[i]);
    if (it == values->end()) {
      if (why) *why = path + ": no '" + kPoseKeys[i] + "' line";
      return std::nullopt;
    }
    if (!std::isfinite(it->second)) {
      if (why) *why = path + ": " + kPoseKeys[i] + " is not finite";
      return std::nullopt;
    }
    r.pose[i] = it->second;
  }
  auto opt = [&](const char* k) {
    auto it = values->find(k);
    return it == values->end() ? std::nan("") : it->second;
  };
  for (int i = 0; i < 3; ++i) {
    r.translation_se_mm[i] = opt(kTseKeys[i]);
    r.rotation_se_deg[i] = opt(kRseKeys[i]);
  }
  r.position_rms_mm = opt("position_rms_mm");
  r.axis_rms_deg = opt("axis_rms_deg");
  const double st = opt("stations");
  r.stations = std::isfinite(st) ? static_cast<int>(st) : 0;
  return r;
}

LoadedRegistrationRecord load_registration_record(const std::string& path) {
  std::string why;
  auto rec = read_registration_record(path, &why);
  if (!rec) throw std::invalid_argument("registration_file: " + why);
  LoadedRegistrationRecord out;
  out.record = *rec;
  char text[384];
  const auto& p = rec->pose;
  std::snprintf(text, sizeof text,
                "registration from %s: %.3f %.3f %.3f mm, %.3f %.3f %.3f deg (%d stations, residual %.3f mm / "
                "%.3f deg RMS)",
                path.c_str(), p[0], p[1], p[2], p[3], p[4], p[5], rec->stations, rec->position_rms_mm,
                rec->axis_rms_deg);
  out.summary = text;
  return out;
}

}  // namespace pliant::needle_registration
