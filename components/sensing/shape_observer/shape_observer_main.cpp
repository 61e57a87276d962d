// The `shape_observer` executable and container module (the class: shape_observer_component.hpp).
#include "pliant/runtime/main.hpp"
#include "sensing/shape_observer/shape_observer_component.hpp"

PLIANT_REGISTER_COMPONENT(pliant::shape_observer::ShapeObserverComponent, "shape_observer",
                          "Dough boundary, area and dissimilarity (eq. 4.41) from the overhead camera")
