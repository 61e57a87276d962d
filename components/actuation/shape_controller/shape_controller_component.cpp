// The shape_controller component's factory (the class: shape_controller_component.hpp).
#include "actuation/shape_controller/shape_controller_component.hpp"

namespace pliant::shape_controller {

std::unique_ptr<runtime::Component> make_shape_controller() { return std::make_unique<ShapeControllerComponent>(); }

}  // namespace pliant::shape_controller
