#pragma once
// Contour conventions shared by the shape-servoing libraries (seed 001 ch. 4-5). Pure Eigen.
//
// A contour is K ordered image points (px), one per row: C(i, 0) = u (x right), C(i, 1) = v
// (y down), i = 0..K-1 from the tracked first end to the other, equally spaced in arc length
// (what components/sensing/camera_contours publishes). The stacked form of eq. 4.6 interleaves
// the coordinates: c = [u_0 v_0 u_1 v_1 ... u_{K-1} v_{K-1}]^T in R^{2K}.

#include <Eigen/Core>

#include <string>

namespace pliant::dlo {

using Contour = Eigen::Matrix<double, Eigen::Dynamic, 2>;

/// Stacked (interleaved) form c in R^{2K} of a K x 2 contour.
Eigen::VectorXd stack(const Contour& contour);
/// Inverse of stack(); throws std::invalid_argument if c has odd size.
Contour unstack(const Eigen::VectorXd& c);

/// Average shape error (ASE, px): (1/K) sum_i |C_i - T_i|, the mean point-to-point distance of
/// two contours with the same K and ordering (the termination metric of Fig. 5.18).
/// Throws std::invalid_argument on different sizes, K = 0 or non-finite points.
double average_shape_error(const Contour& contour, const Contour& target);

/// The same polyline resampled to K >= 2 points equally spaced in arc length (px) from the
/// first point to the last. Every contour is brought to this parametrisation before features
/// or errors are computed: contours sampled equally in *world* arc length and projected
/// (the bench's target and truth topics, perspective camera) are spaced unequally in the
/// image, and a point-to-point error between differently parametrised samples of the same
/// curve is not zero (measured: 6 px mean, 9 px max, on identical curves). Throws
/// std::invalid_argument on fewer than 2 points, K < 2 or non-finite points.
Contour resample_arc_length(const Contour& contour, int K);

/// Contour files (a target shape for the servo, a recorded shape): plain text, one point per
/// line, "u v" or "u,v" in px (image x right, y down), in order from the first end; blank
/// lines and lines starting with '#' are ignored; a first line whose fields are not numbers
/// is taken as a header. At least 2 points. Throws std::runtime_error naming the path (and the
/// line) when the file cannot be read, a line does not hold exactly two finite numbers, or it
/// has fewer than 2 points.
Contour read_contour_file(const std::string& path);
/// Writes a contour in that format (with a "# u_px v_px" header line); throws
/// std::runtime_error naming the path when it cannot be written.
void write_contour_file(const std::string& path, const Contour& contour);

/// RMS point distance (px) between two contours of equal size (reconstruction error).
/// Throws like average_shape_error.
double rms_point_distance(const Contour& a, const Contour& b);

}  // namespace pliant::dlo
