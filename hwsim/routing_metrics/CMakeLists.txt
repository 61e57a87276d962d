# routing_metrics: the scorer of the cable-routing task (reads truth/routing/state; only
# scorers do). docs/cable_routing.md "Result".
pliant_add_library(pliant_routing_score
  SOURCES routing_score.cpp
  DEPS fmt::fmt)

pliant_add_gtest(routing_score_test
  SOURCES routing_score_test.cpp
  DEPS pliant_routing_score
  LABELS unit routing
  TIMEOUT 30)
