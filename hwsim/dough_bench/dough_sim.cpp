#include "hwsim/dough_bench/dough_sim.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace pliant::hwsim {

namespace {
bool fail(std::string* why, const std::string& msg) {
  if (why) *why = msg;
  return false;
}
}  // namespace

bool DoughSimOptions::IsValid(std::string* why) const {
  if (!(radius > 0) || !std::isfinite(radius)) return fail(why, "radius must be finite and > 0");
  if (rings.empty()) return fail(why, "rings must not be empty");
  const auto& m = material;
  for (double v : {m.node_mass, m.k1, m.c1, m.c2})
    if (!(v > 0) || !std::isfinite(v)) return fail(why, "material node_mass, k1, c1, c2 must be finite and > 0");
  if (!(m.alpha > 0 && m.alpha < 1)) return fail(why, "material alpha must lie in (0, 1)");
  if (arms < 1) return fail(why, "arms must be >= 1");
  if (rings.back() % arms != 0)
    return fail(why, "arms (" + std::to_string(arms) + ") must divide the boundary node count (" +
                         std::to_string(rings.back()) + ") so that every contact is a node");
  std::string w;
  if (!link.IsValid(&w)) return fail(why, "link: " + w);
  if (!(reach > std::abs(link.l1 - link.l2) && reach < link.l1 + link.l2))
    return fail(why, "reach must lie strictly inside the arm's annulus (|l1 - l2|, l1 + l2)");
  if (elbow != 1 && elbow != -1) return fail(why, "elbow must be +1 or -1");
  if (!(max_torque > 0)) return fail(why, "max_torque must be > 0");
  if (!(velocity_tolerance > 0) || max_newton_iterations < 1) return fail(why, "bad Newton settings");
  for (double v : {gripper.closing_force, gripper.rail_stiffness, gripper.rail_damping})
    if (!(v >= 0) || !std::isfinite(v)) return fail(why, "gripper closing_force, rail_stiffness, rail_damping must be finite and >= 0");
  return true;
}

double shape_distortion(const std::vector<Eigen::Vector2d>& b0, const std::vector<Eigen::Vector2d>& b) {
  if (b.size() != b0.size() || b.empty()) return std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector2d c0 = Eigen::Vector2d::Zero(), c = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < b.size(); ++k) c0 += b0[k], c += b[k];
  c0 /= static_cast<double>(b.size());
  c /= static_cast<double>(b.size());
  double sd = 0.0, sc = 0.0;  // the rotation aligning b to b0: atan2(sum p x q, sum p . q)
  for (std::size_t k = 0; k < b.size(); ++k) {
    const Eigen::Vector2d p = b[k] - c, q = b0[k] - c0;
    sd += p.dot(q);
    sc += p.x() * q.y() - p.y() * q.x();
  }
  const double th = std::atan2(sc, sd), ct = std::cos(th), st = std::sin(th);
  double e2 = 0.0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    const Eigen::Vector2d p = b[k] - c, q = b0[k] - c0;
    e2 += (Eigen::Vector2d(ct * p.x() - st * p.y(), st * p.x() + ct * p.y()) - q).squaredNorm();
  }
  return std::sqrt(e2 / static_cast<double>(b.size()));
}

mass_spring::Network make_dough_network(const DoughSimOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("DoughSimOptions: " + why);
  mass_spring::ElementParams e;
  e.law = mass_spring::ElementLaw::kThreeElement;
  e.k = o.material.k1;
  e.c = o.material.c1;
  e.c2 = o.material.c2;
  e.alpha = o.material.alpha;
  mass_spring::NetworkOptions no;
  no.integrator = mass_spring::Integrator::kBackwardEuler;
  no.velocity_tolerance = o.velocity_tolerance;
  no.max_newton_iterations = o.max_newton_iterations;
  no.chord_newton = o.chord_newton;
  return mass_spring::Network(mass_spring::make_ring_mesh(mass_spring::Boundary::Circle(o.radius), o.rings, o.triangulation),
                              {o.material.node_mass}, {e}, no);
}

DoughSim::DoughSim(const DoughSimOptions& options) : options_(options), net_(make_dough_network(options)) {
  const auto& boundary = net_.mesh().boundary_nodes;
  const int stride = static_cast<int>(boundary.size()) / options_.arms;
  arms_.resize(options_.arms);
  for (int i = 0; i < options_.arms; ++i) {
    Arm& a = arms_[i];
    a.node = boundary[i * stride];
    const Eigen::Vector2d p = net_.node_position(a.node);
    const double angle = std::atan2(p.y(), p.x());
    a.link = planar_arm::ring_mounted(options_.link, angle, p.norm(), options_.reach, options_.elbow, &a.q);
    a.rail_origin = p;
  }
}

void DoughSim::set_torque(int i, const Eigen::Vector2d& tau) {
  Arm& a = arms_.at(i);
  Eigen::Vector2d t = tau;
  bool sat = false, bad = false;
  for (int k = 0; k < 2; ++k) {
    if (!std::isfinite(t[k])) {
      t[k] = 0.0;
      bad = true;
    } else if (std::abs(t[k]) > options_.max_torque) {
      t[k] = std::copysign(options_.max_torque, t[k]);
      sat = true;
    }
  }
  counters_.non_finite_commands += bad;
  counters_.saturated_commands += sat;
  a.tau = t;
}

void DoughSim::scale_link_masses(const std::vector<double>& f) {
  if (f.size() != 2 * arms_.size()) throw std::invalid_argument("scale_link_masses: needs 2 factors per arm");
  for (double x : f)
    if (!(x > 0) || !std::isfinite(x)) throw std::invalid_argument("scale_link_masses: factors must be finite and > 0");
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    arms_[i].link.m1 *= f[2 * i];
    arms_[i].link.m2 *= f[2 * i + 1];
  }
}

void DoughSim::zero_torques() {
  for (auto& a : arms_) a.tau.setZero();
}

mass_spring::StepReport DoughSim::step(double h) {
  std::vector<planar_arm::CartesianDynamics> cart(arms_.size());
  std::vector<Eigen::Vector2d> drive(arms_.size()), v0(arms_.size());
  net_.clear_external_forces();
  const GripperOptions& g = options_.gripper;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  if (g.closing_force > 0) {
    for (const auto& a : arms_) centre += net_.node_position(a.node);
    centre /= static_cast<double>(arms_.size());
  }
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    cart[i] = planar_arm::cartesian(a.link, a.q, a.qd);
    drive[i] = cart[i].jacobian.transpose().inverse() * a.tau - cart[i].bias;
    if (g.closing_force > 0) {  // the gripper's closing force and rail (set 2)
      const Eigen::Vector2d p = net_.node_position(a.node), d = centre - p, v = net_.velocities().segment<2>(2 * a.node);
      if (d.norm() > 1e-9) drive[i] += g.closing_force * d.normalized();
      const Eigen::Vector2d t = Eigen::Vector2d(-a.rail_origin.y(), a.rail_origin.x()).normalized();
      drive[i] -= (g.rail_stiffness * t.dot(p - a.rail_origin) + g.rail_damping * t.dot(v)) * t;
    }
    net_.set_added_mass(a.node, cart[i].mass);
    net_.external_forces().segment<2>(2 * a.node) += drive[i];
    v0[i] = net_.velocities().segment<2>(2 * a.node);
  }
  const auto rep = net_.step(h);
  ++counters_.steps;
  if (!rep.converged) ++counters_.newton_failures;
  for (std::size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    const Eigen::Vector2d p = net_.node_position(a.node), v = net_.velocities().segment<2>(2 * a.node);
    // The tip equation M_x p'' = J^-T tau - h_x - F gives the force F the arm puts on the node.
    a.force = drive[i] - cart[i].mass * (v - v0[i]) / h;
    Eigen::Vector2d q;
    if (planar_arm::inverse(a.link, p, options_.elbow, &q)) {
      // Keep the joint angle continuous (no 2 pi jumps of q1).
      q[0] = a.q[0] + std::remainder(q[0] - a.q[0], 2.0 * M_PI);
      a.q = q;
      a.qd = planar_arm::jacobian(a.link, a.q).inverse() * v;
    } else {
      ++counters_.ik_failures;
    }
  }
  return rep;
}

std::vector<Eigen::Vector2d> DoughSim::boundary() const {
  std::vector<Eigen::Vector2d> b;
  b.reserve(net_.mesh().boundary_nodes.size());
  for (int n : net_.mesh().boundary_nodes) b.push_back(net_.node_position(n));
  return b;
}

double DoughSim::area() const {
  const auto b = boundary();
  double a = 0.0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    const auto& p = b[k];
    const auto& q = b[(k + 1) % b.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

double DoughSim::kinetic_energy() const {
  double t = net_.kinetic_energy();
  for (const auto& a : arms_) t += planar_arm::kinetic_energy(a.link, a.q, a.qd);
  return t;
}

}  // namespace pliant::hwsim
