#pragma once
// The `pose_servo` component (pose_servo_component.cpp; README.md). A factory so the executable
// and in-process tests construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::pose_servo {

std::unique_ptr<runtime::Component> make_pose_servo();

}  // namespace pliant::pose_servo
