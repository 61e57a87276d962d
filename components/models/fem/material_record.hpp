#pragma once
// The foam calibration's record (issue 15): what deployments/foam_calibration.xml identified
// (material_fit) and what foam_sensing.xml / foam_pose_control.xml load by default
// (fem_deformation's `material_file`), so the estimator never runs on a catalogue or true E
// unless asked to. Text, one `key value` per line, '#' comments:
//   youngs_modulus_pa 7012.3      (required, > 0)
//   youngs_modulus_se_pa 41.2
//   poisson_ratio 0.15            (required, in [0, 0.5))
//   density 26                    (kg/m^3, required, > 0)
//   residual_n 0.0123
//   probes 4
//   object bar                    (the object it was identified on; a mismatch is refused)
//   material_youngs_modulus_pa 8932  (the material's modulus through the physical model; the
//                                 estimator uses youngs_modulus_pa, its effective E)
//   estimator_gravity 0 0 -9.81   (m/s^2, object frame: the gravity youngs_modulus_pa was
//                                 fitted with on the estimator's mesh; absent: none)
//   pad_force_correction c00 c01 ... c22  (9 numbers, row-major: the estimator maps the
//                                 measured force F to C F, the force its mesh needs for the
//                                 displacement the physical model gives F; absent: none)
// Unknown keys are ignored (forward compatible). Pure std, no DDS.
#include <array>
#include <string>

namespace pliant::fem {

struct MaterialRecord {
  double youngs_modulus = 0.0;     // Pa
  double youngs_modulus_se = 0.0;  // Pa
  double poisson_ratio = 0.0;
  double density = 0.0;            // kg/m^3
  double residual = 0.0;           // N, RMS of the fit
  int probes = 0;
  std::string object;              // "bar" | "block" | "" (unknown)
  double material_youngs_modulus = 0.0;  // Pa, 0: not given
  std::array<double, 3> estimator_gravity{0.0, 0.0, 0.0};  // m/s^2, object frame
  bool has_pad_force_correction = false;
  std::array<double, 9> pad_force_correction{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
};

/// Writes the record (creating nothing but the file). Throws std::runtime_error naming the
/// path when it cannot be written.
void write_material_record(const std::string& path, const MaterialRecord& r);
/// Reads a record. Throws std::runtime_error naming path:line for a malformed value, a missing
/// required key, or an out-of-range E, nu or density; naming the path if it cannot be opened.
MaterialRecord read_material_record(const std::string& path);

}  // namespace pliant::fem
