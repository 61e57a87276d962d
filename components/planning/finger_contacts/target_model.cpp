#include "planning/finger_contacts/target_model.hpp"

#include <stdexcept>

namespace pliant::finger_contacts {

Eigen::Vector2d required_resultant(const mass_spring::Network& model, const mass_spring::MaterialPoint& target,
                                   const Eigen::Vector2d& displacement) {
  if (!displacement.allFinite()) throw std::invalid_argument("required_resultant: displacement is not finite");
  return model.point_stiffness(target) * displacement;
}

}  // namespace pliant::finger_contacts
