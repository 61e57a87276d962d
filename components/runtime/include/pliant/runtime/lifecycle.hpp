#pragma once
// Lifecycle names as users read them (logs, `pliant ps`, launcher messages).

#include "system.h"

namespace pliant::runtime {

/// "unconfigured", "inactive", "active", "finalized", "failed" ("unknown" otherwise).
inline const char* to_string(pliant::system::LifecycleState state) {
  using pliant::system::LifecycleState;
  switch (state) {
    case LifecycleState::UNCONFIGURED: return "unconfigured";
    case LifecycleState::INACTIVE: return "inactive";
    case LifecycleState::ACTIVE: return "active";
    case LifecycleState::FINALIZED: return "finalized";
    case LifecycleState::FAILED: return "failed";
  }
  return "unknown";
}

}  // namespace pliant::runtime
