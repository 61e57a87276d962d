#include "models/mass_spring/object.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace pliant::mass_spring {

namespace {
bool fail(std::string* why, const std::string& m) {
  if (why) *why = m;
  return false;
}
}  // namespace

bool ObjectOptions::IsValid(std::string* why) const {
  if (shape != "circle" && shape != "ellipse") return fail(why, "shape must be circle or ellipse, got '" + shape + "'");
  if (shape == "circle" && !(radius > 0)) return fail(why, "radius must be > 0");
  if (shape == "ellipse" && !(semi_axes[0] > 0 && semi_axes[1] > 0)) return fail(why, "semi_axes must be > 0");
  if (rings.empty()) return fail(why, "rings must not be empty");
  if (!(node_mass > 0) || !(stiffness > 0) || !(damping >= 0)) return fail(why, "node_mass, stiffness > 0, damping >= 0");
  if (!(ground_stiffness >= 0) || !(ground_damping >= 0)) return fail(why, "ground_stiffness, ground_damping >= 0");
  if (!(parameter_scatter >= 0 && parameter_scatter < 1)) return fail(why, "parameter_scatter must be in [0, 1)");
  if (!(ground_scatter >= 0 && ground_scatter < 1)) return fail(why, "ground_scatter must be in [0, 1)");
  if (!(size_scatter >= 0 && size_scatter <= 0.2)) return fail(why, "size_scatter must be in [0, 0.2]");
  return true;
}

namespace {
// Mean-1 log-normal factor with relative SD `scatter`.
double lognormal(std::mt19937_64& rng, double scatter) {
  const double s = std::sqrt(std::log(1.0 + scatter * scatter));
  return std::exp(s * std::normal_distribution<double>(0.0, 1.0)(rng) - 0.5 * s * s);
}
// Separate streams per kind of scatter, so adding one leaves the others' draws unchanged.
std::mt19937_64 stream(std::uint64_t seed, std::uint64_t kind) {
  std::seed_seq q{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32), static_cast<std::uint32_t>(kind)};
  return std::mt19937_64(q);
}
}  // namespace

Boundary make_boundary(const ObjectOptions& o) {
  double a = o.semi_axes[0], b = o.semi_axes[1], r = o.radius;
  if (o.size_scatter > 0) {
    std::mt19937_64 rng = stream(o.seed, 2);
    const double fa = lognormal(rng, o.size_scatter), fb = lognormal(rng, o.size_scatter);
    a *= fa;
    b *= fb;
    r *= fa;
  }
  return o.shape == "ellipse" ? Boundary::Ellipse(a, b) : Boundary::Circle(r);
}

Network make_object(const ObjectOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("ObjectOptions: " + why);
  Mesh mesh = make_ring_mesh(make_boundary(o), o.rings);
  std::vector<ElementParams> params(mesh.element_count());
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double s = std::sqrt(std::log(1.0 + o.parameter_scatter * o.parameter_scatter));  // log-normal SD
  for (auto& p : params) {
    p.k = o.stiffness * std::exp(s * n01(rng) - 0.5 * s * s);
    p.c = o.damping * std::exp(s * n01(rng) - 0.5 * s * s);
  }
  NetworkOptions no;
  if (o.ground_scatter > 0) {
    std::mt19937_64 g = stream(o.seed, 1);
    for (int i = 0; i < mesh.node_count(); ++i) {
      no.ground_stiffness_scale.push_back(lognormal(g, o.ground_scatter));
      no.ground_damping_scale.push_back(lognormal(g, o.ground_scatter));
    }
  }
  no.ground_stiffness = o.ground_stiffness;
  no.ground_damping = o.ground_damping;
  no.integrator = o.integrator;
  return Network(std::move(mesh), {o.node_mass}, params, no);
}

}  // namespace pliant::mass_spring
