# Pure state machine (no DDS): the calibration insertion protocol.
pliant_add_library(pliant_insertion_sequencer
  SOURCES sequencer.cpp
  DEPS fmt::fmt)

pliant_add_component(insertion_sequencer
  SOURCES insertion_sequencer_component.cpp
  DEPS pliant_insertion_sequencer)

pliant_add_gtest(test_insertion_sequencer
  SOURCES sequencer_test.cpp
  DEPS pliant_insertion_sequencer
  LABELS unit needle TIMEOUT 30)
