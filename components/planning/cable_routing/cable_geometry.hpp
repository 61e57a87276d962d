#pragma once
// pliant::planning::routing — the planner's own geometric cable model (NOT the bench's
// elastica), the angular contact mobility index and the homotopy check. README.md here
// defines each and its cases; docs/cable_routing.md cites it.
//
// Taut-cable model. The cable is a curve of zero thickness at the cable's axis; a pin of
// radius r is, to that axis, a disc of radius r + cable_radius (callers pass inflated pins).
// Held by F at a point f and by M at a point m, with an ordered list of contacts (pin, side),
// the taut cable is the shortest curve from f around each contact on its side to m: straight
// tangent segments and arcs, f -> tangent -> arc on contact 1 -> common tangent -> ... -> arc
// on the last contact -> tangent -> m. The wrap psi of a contact is the arc's angle, in
// [0, 2 pi): for a given m it is known modulo 2 pi only, so callers keep the wrap of a made
// contact in a band [min_wrap, max_wrap] and check motions finely enough to see it leave it.
//
// Signed radius: a circle the cable passes with the circle on its LEFT (ccw side, +1) has
// signed radius +r, on its right (cw, -1) -r, a point 0. The line leaving circle a and
// touching circle b, both on their sides, has the direction phi solving
//   (b - a) . n(phi) = rho_b - rho_a,  n(phi) = (-sin phi, cos phi),  (b - a) . u(phi) > 0,
// and touches them at a - rho_a n(phi) and b - rho_b n(phi).
#include <Eigen/Core>

#include <string>
#include <vector>

namespace pliant::planning::routing {

using Vec2 = Eigen::Vector2d;

/// A circular pin in the bench plane (m).
struct Pin {
  Vec2 center = Vec2::Zero();
  double radius = 0.0;
};

/// A planar pose (m, m, rad), as RoutingPlan's PlanarPose; theta of a gripper = the cable's
/// tangent at the clamp in the direction F -> M (the cable bench's convention).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
  Vec2 p() const { return {x, y}; }
};

/// A contact of the model: index into the pin vector (0-based) and side (+1 ccw, -1 cw).
struct Wrap {
  int pin = 0;
  int side = +1;
};

/// Angle normalised to (-pi, pi].
double wrap_pi(double a);
/// Angle normalised to [0, 2 pi).
double wrap_2pi(double a);
Vec2 unit(double phi);
/// Left normal of direction phi.
Vec2 normal(double phi);

/// Direction of the common tangent leaving circle (a, rho_a) and touching (b, rho_b), signed
/// radii as above. False (phi untouched) if the circles are too close for that tangent
/// (|rho_b - rho_a| >= |b - a|).
bool tangent_direction(const Vec2& a, double rho_a, const Vec2& b, double rho_b, double* phi);

/// The taut cable of the model, with its parts.
struct TautCable {
  bool ok = false;
  std::string why;                  ///< when !ok: e.g. "m is inside pin 2"
  std::vector<double> phi_in;       ///< rad, per contact: direction arriving at the contact
  std::vector<double> phi_out;      ///< rad, per contact: direction leaving it
  std::vector<double> wrap;         ///< rad, per contact, in [0, 2 pi)
  std::vector<Vec2> touch_in;       ///< per contact: where the arc starts
  std::vector<Vec2> touch_out;      ///< per contact: where it ends
  Vec2 free_start = Vec2::Zero();   ///< start of the last straight segment (f or the last touch_out)
  double free_phi = 0.0;            ///< rad, its direction (the cable's tangent at m)
  double free_length = 0.0;         ///< m, its length
  double length = 0.0;              ///< m, f to m
  /// The curve as a polyline from f to m, arcs sampled every `max_angle` rad.
  std::vector<Vec2> polyline(const std::vector<Pin>& pins, double max_angle = 0.05) const;
  // Kept for polyline(): the contacts and the ends.
  std::vector<Wrap> contacts;
  Vec2 f = Vec2::Zero(), m = Vec2::Zero();
};

/// The taut cable from f around `contacts` (pins inflated by the caller) to m.
TautCable taut_cable(const Vec2& f, const std::vector<Pin>& pins, const std::vector<Wrap>& contacts, const Vec2& m);

/// Distance from point p to segment [a, b].
double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b);

/// A gripper's footprint: a box along the gripper's theta from -back to length - back (the
/// cable end's side is -back: the jaw holds the last `back` of cable, M's body extends past the
/// cable end), width across. F's box is the mirror image (from -(length - back) to back).
struct Footprint {
  double length = 0.06;  ///< m
  double width = 0.04;   ///< m
  double back = 0.015;   ///< m, cable held inside the jaw
  bool IsValid(std::string* why = nullptr) const;
};

/// The 4 corners of the footprint at pose g, anticlockwise; mirrored = F's box.
std::vector<Vec2> footprint_corners(const Footprint& fp, const Pose2& g, bool mirrored = false);
/// Distance from a convex polygon (anticlockwise) to a disc: <= 0 when they overlap.
double polygon_disc_distance(const std::vector<Vec2>& poly, const Vec2& c, double r);
/// Distance between two convex polygons: 0 when they overlap.
double polygon_distance(const std::vector<Vec2>& a, const std::vector<Vec2>& b);

// ---- Angular contact mobility index (README.md "ACMI") -------------------------------------

/// The four cases of seed Fig. 6.4.
enum class AcmiCase {
  kNoContact,        ///< (a) the cable does not touch the pin
  kPoint,            ///< (b) it touches at one point (wrap <= point_wrap)
  kCurved,           ///< (c) along an arc, 0 < psi <= pi
  kCurvedBeyondPi,   ///< (d) along an arc, pi < psi <= 2 pi
};
const char* to_string(AcmiCase c);

/// Wraps up to this are a point contact (the localiser's wrap of a touching cable is never 0).
constexpr double kDefaultPointWrap = 2.0 * 3.14159265358979323846 / 180.0;

AcmiCase acmi_case(bool touching, double wrap, double point_wrap = kDefaultPointWrap);

/// ACMI (rad) of a contact: the angular size of the set of directions in which the cable can
/// move relative to the pin without penetrating it (README.md):
///   (a) no contact 2 pi;  (b) point contact pi;  (c) pi - psi (in [0, pi));
///   (d) pi - psi (in [-pi, 0)): no translation is free; |ACMI| is how far the cable must
///       unwrap before one is. Decreasing in psi, continuous from (b) through (d).
/// wrap is clamped to [0, 2 pi]; non-finite wrap -> NaN.
double acmi(bool touching, double wrap, double point_wrap = kDefaultPointWrap);

// ---- Homotopy ------------------------------------------------------------------------------

/// Signed crossings of a polyline with the rays cast from every pin centre in the direction
/// kRayDirection (nearly +y, tilted so that pins at equal x have disjoint rays): +(i+1) when
/// the polyline crosses pin i's ray anticlockwise about the pin (right to left seen along the
/// ray), -(i+1) clockwise; freely reduced (a crossing followed by its inverse cancels). Two
/// curves with the same ends are homotopic in the plane minus the pin centres iff their
/// reduced words are equal.
std::vector<int> crossing_word(const std::vector<Vec2>& polyline, const std::vector<Pin>& pins);
extern const Vec2 kRayDirection;

struct HomotopyResult {
  bool same_class = false;
  std::string why;                   ///< when !same_class (or the check failed), in words
  std::vector<int> cable_word;       ///< crossing_word of the cable
  std::vector<int> reference_word;   ///< crossing_word of the taut reference
  std::vector<double> wraps;         ///< rad, the reference's wrap per contact
};

/// Is the cable polyline (F end first) in the homotopy class of "around `contacts`, each on
/// its side" (pins inflated)? The reference is the taut cable between the polyline's own ends
/// around the contacts; same class iff the crossing words agree and every contact's reference
/// wrap is in [min_wrap, max_wrap] (a wrap near 2 pi means the cable no longer goes around
/// that pin as the side says but loops back: contact lost). A polyline with < 2 points, or an
/// end inside a pin, is not in the class (why says which).
HomotopyResult check_homotopy(const std::vector<Vec2>& cable, const std::vector<Pin>& pins,
                              const std::vector<Wrap>& contacts, double min_wrap, double max_wrap);

}  // namespace pliant::planning::routing
