# ---- pliant_aurora_emulator: NDI Aurora on a pseudo-terminal ------------------------
pliant_add_library(pliant_aurora_emulator
  SOURCES aurora_emulator.cpp
  DEPS pliant_ndi Eigen3::Eigen Threads::Threads)

pliant_add_gtest(test_aurora_emulator
  SOURCES tests/test_aurora_emulator.cpp
  DEPS pliant_aurora_emulator
  LABELS unit TIMEOUT 60)

pliant_add_gtest(test_ndi_driver_emulator
  SOURCES tests/test_ndi_driver_emulator.cpp
  DEPS pliant_aurora_emulator pliant_ndi
  LABELS integration TIMEOUT 60)
# ---- end of the Aurora emulator section ----

# ---- needle bench (physics truth + device emulators) goes below this line ----

# pliant_needle_tissue: needle in tissue + insertion unit (pure model, no DDS).
pliant_add_library(pliant_needle_tissue
  SOURCES needle_tissue.cpp
  DEPS pliant_needle_model Eigen3::Eigen)

pliant_add_gtest(test_needle_tissue
  SOURCES tests/test_needle_tissue.cpp
  DEPS pliant_needle_tissue
  LABELS unit needle TIMEOUT 60)

# needle_bench: the tissue model at a fixed sim-time step + the Aurora emulator on a pty.
pliant_add_component(needle_bench
  SOURCES needle_bench_component.cpp
  DEPS pliant_needle_tissue pliant_aurora_emulator)

# needle_metrics: scores insertions / calibrations from truth and estimates.
pliant_add_component(needle_metrics
  SOURCES needle_metrics_component.cpp
  DEPS pliant_needle_model Eigen3::Eigen)

pliant_add_gtest(test_nees_scorer
  SOURCES tests/test_nees_scorer.cpp
  DEPS pliant_needle_model Eigen3::Eigen
  LABELS unit needle TIMEOUT 30)
