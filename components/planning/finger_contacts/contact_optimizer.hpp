#pragma once
// Optimal contact angles and forces of n push-only fingers (seed 000 ch. V, eqs. 5.3-5.6):
//
//   min over theta, f of  f^T f   s.t.  sum_i f_i n_i(theta_i) = w,  f_i >= 0,
//   min_separation <= gap_i <= max_separation  (gap_i: angle from finger i to its anticlockwise
//                                               neighbour, the fingers sorted on the circle),
//   theta_low <= theta_i <= theta_high,
//
// n_i(theta) the unit inner normal of the object's boundary at polar angle theta, w (N) the
// resultant the fingers must apply. Pure Eigen, no DDS.
//
// Inner problem (angles fixed): a convex QP solved exactly by enumerating the active sets
// (every support S of f: the minimum-norm solution of N_S f_S = w, kept when f_S >= 0; the
// optimum is the cheapest kept one). Outer problem (angles): exhaustive grid over sorted
// angle tuples (fingers are interchangeable) at grid_step, then pattern (compass) search from
// the best `starts` grid points down to refine_tolerance. The cost is flat in the angle of an
// unloaded finger; ties are broken deterministically by a tiny penalty on the largest gap
// between neighbours (spread_weight |w|^2 per rad): of cost-equal sets the most evenly spread
// one, i.e. the largest force-closure margin, wins.
// The digest infers min_separation = 40 deg and max_separation ~ 175 deg (the text does not
// print the bounds); they are the defaults. Eq. 5.5 is read on the gaps between circular
// neighbours: that reading satisfies all 12 optima reported in Figs. 5.6-5.8 (each has its
// gaps in [40, 175] deg, e.g. 5.6(a): 144.9, 40, 175.1), whereas the all-pairs circular
// reading would make them suboptimal; and gap < 180 deg is exactly force closure of the
// normals (eq. 5.1), which push-only fingers need (README.md).
//
// Thread-safety: free functions, no shared state.

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace pliant::finger_contacts {

struct ContactOptions {
  int fingers = 3;                               // 2..8
  double min_separation = 40.0 * M_PI / 180.0;   // rad, lower bound of every neighbour gap
  double max_separation = 175.0 * M_PI / 180.0;  // rad, upper bound (< pi: force closure)
  double theta_low = 0.0;                        // rad, allowed contact angles [low, high]
  double theta_high = 2.0 * M_PI;
  double grid_step = 2.0 * M_PI / 180.0;         // rad, global grid
  int starts = 8;                                // grid points refined by pattern search
  double refine_tolerance = 1e-7;                // rad, final pattern step
  double spread_weight = 1e-7;                   // tie-break penalty per rad of largest gap, x |w|^2
  bool IsValid(std::string* why = nullptr) const;
};

/// Minimum-norm non-negative forces for fixed normals: min f^T f s.t. N f = w, f >= 0.
struct ForceSolution {
  Eigen::VectorXd forces;  // N
  double cost = 0.0;       // N^2
  bool feasible = false;
};
/// Exact for up to 8 normals (active-set enumeration). Throws std::invalid_argument for an
/// empty or oversized normal set or non-finite input.
ForceSolution min_norm_forces(const std::vector<Eigen::Vector2d>& normals, const Eigen::Vector2d& w);

struct ContactPlan {
  std::vector<double> angles;           // rad, sorted, in [0, 2 pi)
  std::vector<double> forces;           // N, >= 0
  std::vector<Eigen::Vector2d> normals; // unit inner normals
  Eigen::Vector2d wrench = Eigen::Vector2d::Zero();
  double cost = 0.0;                    // f^T f, N^2
  bool feasible = false;                // some admissible contact set reaches w
  bool global = false;                  // the whole grid was searched
  long evaluations = 0;                 // inner solves
};

/// Unit inner normal of the boundary at polar angle theta (e.g. mass_spring::Boundary).
using NormalFunction = std::function<Eigen::Vector2d(double theta)>;

/// Whether an angle tuple satisfies the separation and range constraints.
bool admissible(const std::vector<double>& angles, const ContactOptions& options);
/// The smallest / largest circular gap between consecutive sorted angles (rad).
double smallest_gap(std::vector<double> angles);
double largest_gap(std::vector<double> angles);

/// Solves eqs. 5.3-5.6. w = 0 gives zero forces (cost 0) at the most spread admissible
/// angles. Throws std::invalid_argument for invalid options or non-finite w.
ContactPlan optimise_contacts(const NormalFunction& normal, const Eigen::Vector2d& w, const ContactOptions& options = {});

/// Exhaustive search over the sorted angle grid at `step` (no refinement): the brute-force
/// reference of the tests. Same constraints and tie-break as optimise_contacts.
ContactPlan brute_force_contacts(const NormalFunction& normal, const Eigen::Vector2d& w, const ContactOptions& options,
                                 double step);

}  // namespace pliant::finger_contacts
