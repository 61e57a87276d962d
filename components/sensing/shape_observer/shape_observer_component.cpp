// The shape_observer component's factory (the class: shape_observer_component.hpp).
#include "sensing/shape_observer/shape_observer_component.hpp"

namespace pliant::shape_observer {

std::unique_ptr<runtime::Component> make_shape_observer() { return std::make_unique<ShapeObserverComponent>(); }

}  // namespace pliant::shape_observer
