# ---- pliant_netft: ATI Net F/T wire formats (RDT over UDP, calibration over TCP); no DDS ----
# Shared by this component's client and hwsim/foam_bench's emulator.
pliant_add_library(pliant_netft
  SOURCES netft/netft_protocol.cpp)

pliant_add_library(pliant_netft_client
  SOURCES netft/netft_client.cpp
  DEPS pliant_netft)

pliant_add_gtest(test_netft_protocol
  SOURCES tests/test_netft_protocol.cpp
  DEPS pliant_netft
  LABELS unit TIMEOUT 30)

# ---- pliant_force_observer: payload identification, compensation, filters; no DDS ----
pliant_add_library(pliant_force_observer
  SOURCES wrench_observer.cpp
  DEPS Eigen3::Eigen)

pliant_add_gtest(test_payload_identification
  SOURCES tests/test_payload_identification.cpp
  DEPS pliant_force_observer
  LABELS unit TIMEOUT 30)

# ---- force_observer component (DDS wiring) ----
pliant_add_component(force_observer
  SOURCES force_observer_component.cpp
  DEPS pliant_force_observer pliant_netft_client pliant_fem_mesh pliant::idl)
