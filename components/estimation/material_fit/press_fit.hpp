#pragma once
// The seed's compression protocol read back (seed 002 §4: a cube compressed to ~36 mm,
// released to ~4 mm, compressed to ~44 mm; "the curves gave only a range for E", which the
// authors then hand-tuned): from the press's force / travel curve and the cube's measured edge,
// the moduli the curve implies, as nominal stress over nominal strain (sigma = F / a^2,
// eps = d / a; linear elastic, uniaxial, the platens' friction ignored):
//   load     initial tangent of the first compression (least squares over eps <= window),
//   unload   initial tangent of the release (the first `window` of strain from its top),
//   reload   initial tangent of the second compression (the first `window` from its start),
//   secant   sigma / eps at the top of the first compression.
// The range [min, max] over them is the result: a rate-dependent, nonlinear foam has no single
// E, and the seed chose within such a range. Pure std, no DDS.
#include <string>
#include <vector>

namespace pliant::material_fit {

struct PressPoint {
  double displacement;  // m, plate travel from touching, compression > 0
  double force;         // N, compressive force, tared at touching
};

struct PressModuli {
  double load = 0, unload = 0, reload = 0, secant = 0;  // Pa (NaN when the branch is missing)
  double min = 0, max = 0;                              // Pa, over the finite ones
  int branches = 0;                                     // monotone travel branches found
  std::string report;                                   // one line
};

/// Splits the curve into monotone branches (travel reversals beyond 0.2 mm) and reads the
/// moduli above. Non-finite points are skipped. Throws std::invalid_argument if edge <= 0,
/// window outside (0, 0.5), or the first branch has fewer than 3 points within the window.
PressModuli press_moduli(const std::vector<PressPoint>& curve, double edge, double window = 0.05);

/// Reads a press export: CSV with a header line naming the columns, of which
/// `displacement_m` and `force_n` are used ('#' lines are comments). Throws
/// std::runtime_error naming path:line for a malformed line or a missing column.
std::vector<PressPoint> read_press_csv(const std::string& path);

}  // namespace pliant::material_fit
