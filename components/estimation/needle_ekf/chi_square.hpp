#pragma once
// Normal and chi-square quantiles for innovation gates and filter-consistency bounds.
// Self-contained on purpose: the filter library stays Eigen-only (no Boost/GSL).

namespace pliant::estimation {

/// Inverse CDF of N(0, 1): the z with P(Z <= z) = p, for p in (0, 1).
/// Acklam's rational approximation (|rel. error| < 1.2e-9) polished by one Halley step
/// on std::erfc, which brings it to about double precision. NaN outside (0, 1).
double normal_quantile(double p);

/// P(X <= x) for X ~ chi2(dof): the regularised lower incomplete gamma P(dof/2, x/2),
/// by its power series below x/2 < dof/2 + 1 and Lentz's continued fraction above.
/// 0 for x <= 0, 1 for x = +inf, NaN for dof < 1 or NaN x.
double chi_square_cdf(double x, int dof);

/// Chi-square quantile: x with chi_square_cdf(x, dof) = p, p in (0, 1); NaN otherwise.
/// Starts from the Wilson-Hilferty cube-root approximation
///   x0 = k (1 - 2/(9k) + z_p sqrt(2/(9k)))^3,  z_p = normal_quantile(p),
/// and refines it by bracketed Newton iterations on the exact CDF. Wilson-Hilferty alone
/// is good to 1e-5 relative at the hundreds of DOF of ensemble NEES bounds, but off by
/// 2 % at chi2(5) p = 0.9999 (a gate) and by 30 % at p = 0.001, hence the refinement;
/// the result is accurate to ~1e-10 relative.
double chi_square_quantile(double p, int dof);

/// The Wilson-Hilferty approximation alone (the starting point above), for comparison.
double chi_square_quantile_wilson_hilferty(double p, int dof);

}  // namespace pliant::estimation
