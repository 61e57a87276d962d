# ---- pliant_ndi: NDI Combined API (Aurora) protocol, serial line and driver; no DDS ----
pliant_add_library(pliant_ndi
  SOURCES ndi_protocol.cpp serial_port.cpp ndi_driver.cpp
  DEPS Threads::Threads)

pliant_add_gtest(test_ndi_protocol
  SOURCES tests/test_ndi_protocol.cpp
  DEPS pliant_ndi
  LABELS unit TIMEOUT 30)

pliant_add_gtest(test_ndi_serial
  SOURCES tests/test_serial_port.cpp
  DEPS pliant_ndi
  LABELS unit TIMEOUT 30)

# Driver <-> emulator end-to-end tests live with the emulator in hwsim/needle_bench/.
# ---- magnetic_tracker component (DDS wiring) goes below this line ----
pliant_add_component(magnetic_tracker
  SOURCES magnetic_tracker_component.cpp
  DEPS pliant_ndi pliant_needle_registration_record Eigen3::Eigen)

pliant_add_gtest(test_tracker_conversion
  SOURCES tests/test_tracker_conversion.cpp
  DEPS pliant_ndi Eigen3::Eigen
  LABELS unit TIMEOUT 30)
