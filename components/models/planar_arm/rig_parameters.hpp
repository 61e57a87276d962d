#pragma once
// Header-only, for components (needs the runtime). The rig's specification as the dough components declare it (arm count, links, mounting):
// one declaration for the bench, the planner and the controllers, so a deployment passes the
// same values to all. The arms' true link masses are the bench's (scattered around these).
#include <string>

#include "models/planar_arm/two_link_arm.hpp"
#include "pliant/runtime/component.hpp"

namespace pliant::dough {

struct RigParameters {
  runtime::Param<std::int64_t> arms;
  runtime::Param<double> l1, l2, m1, m2, reach, radius;

  template <class Declarer>
  void declare(Declarer&& d) {
    arms = d("arms", 12, "number of arms (contacts), equidistant on the disc's boundary").min(1).max(72);
    l1 = d("link1_length", 0.1, "arm link 1 length (specification)").range(0.01, 1.0).unit("m");
    l2 = d("link2_length", 0.1, "arm link 2 length (specification)").range(0.01, 1.0).unit("m");
    m1 = d("link1_mass", 0.5, "arm link 1 mass (specification)").range(1e-3, 100.0).unit("kg");
    m2 = d("link2_mass", 0.5, "arm link 2 mass (specification)").range(1e-3, 100.0).unit("kg");
    reach = d("reach", 0.14, "base to tip distance at the start, radially outward").range(0.01, 2.0).unit("m");
    radius = d("disc_radius", 0.04, "radius of the undeformed disc the arms are mounted around (drawing)")
                 .range(0.005, 1.0)
                 .unit("m");
  }
  planar_arm::TwoLinkParams link() const {
    planar_arm::TwoLinkParams p;
    p.l1 = *l1;
    p.l2 = *l2;
    p.m1 = *m1;
    p.m2 = *m2;
    return p;
  }
  /// Arm i's specification with its mounting (contact at angle 2 pi i / n). Throws
  /// runtime::ConfigureError when the reach is outside the arm's workspace.
  planar_arm::TwoLinkParams arm(int i, Eigen::Vector2d* q0 = nullptr) const {
    try {
      return planar_arm::ring_mounted(link(), 2.0 * M_PI * i / *arms, *radius, *reach, +1, q0);
    } catch (const std::invalid_argument& e) {
      throw runtime::ConfigureError(e.what());
    }
  }
};

}  // namespace pliant::dough
