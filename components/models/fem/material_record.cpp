#include "models/fem/material_record.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pliant::fem {

void write_material_record(const std::string& path, const MaterialRecord& r) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("material record: cannot write '" + path + "'");
  f.precision(10);
  f << "# foam material identified by material_fit (deployments/foam_calibration.xml)\n"
    << "youngs_modulus_pa " << r.youngs_modulus << "\nyoungs_modulus_se_pa " << r.youngs_modulus_se
    << "\npoisson_ratio " << r.poisson_ratio << "\ndensity " << r.density << "\nresidual_n " << r.residual
    << "\nprobes " << r.probes << "\n";
  if (!r.object.empty()) f << "object " << r.object << "\n";
  if (r.material_youngs_modulus > 0.0) f << "material_youngs_modulus_pa " << r.material_youngs_modulus << "\n";
  if (r.estimator_gravity != std::array<double, 3>{0.0, 0.0, 0.0})
    f << "estimator_gravity " << r.estimator_gravity[0] << " " << r.estimator_gravity[1] << " " << r.estimator_gravity[2]
      << "\n";
  if (r.has_pad_force_correction) {
    f << "pad_force_correction";
    for (double c : r.pad_force_correction) f << " " << c;
    f << "\n";
  }
  f.flush();
  if (!f) throw std::runtime_error("material record: write to '" + path + "' failed");
}

MaterialRecord read_material_record(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("material record: cannot open '" + path + "' (run deployments/foam_calibration.xml first)");
  MaterialRecord r;
  bool have_E = false, have_nu = false, have_rho = false;
  std::string line;
  int n = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error("material record " + path + ":" + std::to_string(n) + ": " + what);
  };
  while (std::getline(f, line)) {
    ++n;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream in(line);
    std::string key;
    if (!(in >> key)) continue;
    if (key == "object") {
      if (!(in >> r.object)) fail("object: missing value");
      continue;
    }
    if (key == "estimator_gravity") {
      for (double& g : r.estimator_gravity)
        if (!(in >> g) || !std::isfinite(g)) fail("estimator_gravity: needs 3 finite numbers (m/s^2)");
      std::string rest;
      if (in >> rest) fail("estimator_gravity: trailing '" + rest + "'");
      continue;
    }
    if (key == "pad_force_correction") {
      for (double& c : r.pad_force_correction)
        if (!(in >> c) || !std::isfinite(c)) fail("pad_force_correction: needs 9 finite numbers (row-major 3x3)");
      std::string rest;
      if (in >> rest) fail("pad_force_correction: trailing '" + rest + "'");
      for (int i = 0; i < 3; ++i)
        if (!(r.pad_force_correction[4 * i] > 0.0)) fail("pad_force_correction: diagonal entries must be > 0");
      r.has_pad_force_correction = true;
      continue;
    }
    double v = 0.0;
    if (!(in >> v) || !std::isfinite(v)) fail(key + ": not a finite number");
    std::string rest;
    if (in >> rest) fail(key + ": trailing '" + rest + "'");
    if (key == "youngs_modulus_pa") {
      if (!(v > 0.0)) fail("youngs_modulus_pa must be > 0");
      r.youngs_modulus = v;
      have_E = true;
    } else if (key == "youngs_modulus_se_pa") {
      r.youngs_modulus_se = v;
    } else if (key == "poisson_ratio") {
      if (!(v >= 0.0 && v < 0.5)) fail("poisson_ratio must be in [0, 0.5)");
      r.poisson_ratio = v;
      have_nu = true;
    } else if (key == "density") {
      if (!(v > 0.0)) fail("density must be > 0");
      r.density = v;
      have_rho = true;
    } else if (key == "residual_n") {
      r.residual = v;
    } else if (key == "material_youngs_modulus_pa") {
      r.material_youngs_modulus = v;
    } else if (key == "probes") {
      r.probes = static_cast<int>(v);
    }
  }
  if (!have_E || !have_nu || !have_rho)
    throw std::runtime_error("material record " + path + ": needs youngs_modulus_pa, poisson_ratio and density");
  return r;
}

}  // namespace pliant::fem
