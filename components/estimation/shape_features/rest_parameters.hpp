#pragma once
// The rest detector's parameters (settle time, no-motion bands), declared alike by every
// DLO component that pairs rest frames with gripper motion (shape_features,
// interaction_matrix), so that one deployment value means the same in both.
#include <string>
#include <utility>

#include "estimation/interaction_matrix/rest_pairs.hpp"
#include "pliant/runtime/component.hpp"

namespace pliant::dlo {

struct RestParameters {
  runtime::Param<double> settle, translation_tolerance, rotation_tolerance;

  /// Declares the three parameters through `declare_parameter`, the owning component's own
  /// (protected) member passed as a forwarding lambda.
  template <class Declare>
  void declare(Declare&& declare_parameter) {
    const RestOptions d;
    settle = declare_parameter("settle", d.settle_s, "rest: stationary time before a frame counts as rest")
                 .range(0.0, 10.0)
                 .unit("s");
    translation_tolerance =
        declare_parameter("rest_translation_tolerance", d.translation_tolerance_m, "rest: no-motion band")
            .range(1e-9, 0.1)
            .unit("m");
    rotation_tolerance = declare_parameter("rest_rotation_tolerance", d.rotation_tolerance_rad, "rest: no-motion band")
                             .range(1e-9, 0.5)
                             .unit("rad");
  }

  /// RestOptions from the configured values (other fields at their defaults).
  RestOptions options() const {
    RestOptions o;
    o.settle_s = *settle;
    o.translation_tolerance_m = *translation_tolerance;
    o.rotation_tolerance_rad = *rotation_tolerance;
    return o;
  }
};

}  // namespace pliant::dlo
