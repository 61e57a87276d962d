#pragma once
// The resultant w (eq. 5.3) for a requested target displacement, from the planner's own
// object model. The digest is silent on how w is computed ("the force needed to move the
// target"); eq. 5.2 defines the force on a mesh point as w_i = -dU/dp_i. Here: the internal
// force at the target when it is displaced by d with the rest of the (table-supported)
// network in static equilibrium, i.e. the condensed stiffness of the model at the target
// times d: w = K_t d, K_t = (W K^-1 W^T)^-1 (mass_spring::Network::point_stiffness). The
// model is linearised at its current (reference) configuration. Pure, no DDS.

#include <Eigen/Core>

#include "models/mass_spring/network.hpp"

namespace pliant::finger_contacts {

/// w = K_t d (N) for a displacement d (m) of the target material point. Throws
/// std::runtime_error when the model is not supported (see point_stiffness) and
/// std::invalid_argument for a non-finite d.
Eigen::Vector2d required_resultant(const mass_spring::Network& model, const mass_spring::MaterialPoint& target,
                                   const Eigen::Vector2d& displacement);

}  // namespace pliant::finger_contacts
