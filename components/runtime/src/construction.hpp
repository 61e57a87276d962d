#pragma once
// The runner sets the instance name and clock before constructing a component, so that the
// Component base (and its logger) knows them while the derived constructor declares ports.
#include <string>

#include "pliant/runtime/clock.hpp"

namespace pliant::runtime::detail {

struct ConstructionContext {
  std::string name;
  const Clock* clock = nullptr;
};

ConstructionContext& construction_context();

}  // namespace pliant::runtime::detail
