# Unit tests (gtest), one section per area; keep each section self-contained.

# --- deployment format, parser/resolver and `pliant check` (tools/pliant) -----------------
pliant_add_gtest(deployment_test
  SOURCES deployment_test.cpp
  DEPS pliant_deployment
  LABELS unit tools
  TIMEOUT 30)
# CheckCommand.* runs the real `pliant check`.
add_dependencies(deployment_test pliant)

# --- process spawning of `pliant launch` (tools/pliant/launch) -----------------------------
pliant_add_gtest(process_test
  SOURCES process_test.cpp
  DEPS pliant_launch
  LABELS unit tools
  TIMEOUT 30)

# --- the launcher's clean-up of a dead component's shared memory (tools/pliant/launch) -----
# On files the test creates in its own directory (never /dev/shm's real ones).
pliant_add_gtest(arg_reader_test
  SOURCES arg_reader_test.cpp
  DEPS pliant_cli
  LABELS unit tools
  TIMEOUT 30)

pliant_add_gtest(host_launch_lock_test
  SOURCES host_launch_lock_test.cpp
  DEPS pliant_launch
  LABELS unit tools
  TIMEOUT 30)

pliant_add_gtest(shm_cleanup_test
  SOURCES shm_cleanup_test.cpp
  DEPS pliant_launch
  LABELS unit tools
  TIMEOUT 30)

# --- the shipped QoS profiles as Fast DDS reads them (deployments/profiles) ----------------
pliant_add_gtest(qos_profile_test
  SOURCES qos_profile_test.cpp
  DEPS pliant_runtime
  LABELS unit runtime
  TIMEOUT 30)
target_include_directories(qos_profile_test PRIVATE ${CMAKE_SOURCE_DIR}/components/runtime/src)  # dds_env.hpp

# --- one participant's endpoints created from many threads (components/runtime/src/dds.cpp) -
pliant_add_gtest(dds_context_test
  SOURCES dds_context_test.cpp
  DEPS pliant_runtime
  LABELS unit runtime
  TIMEOUT 60)

# --- input ports against a real participant (components/runtime) --------------------------
pliant_add_gtest(input_port_test
  SOURCES input_port_test.cpp
  DEPS pliant_runtime
  LABELS unit runtime
  TIMEOUT 30
  SERIAL)  # every case on domain 232

# --- output ports against a real participant: the shared-memory segment's fit (ports.hpp) --
pliant_add_gtest(output_port_test
  SOURCES output_port_test.cpp
  DEPS pliant_runtime
  LABELS unit runtime
  TIMEOUT 30)

# --- the in-process component harness (components/runtime/include/pliant/runtime/testing.hpp)
pliant_add_gtest(component_harness_test
  SOURCES component_harness_test.cpp
  DEPS pliant_runtime_testing
  LABELS unit runtime
  TIMEOUT 30)

# --- component runtime (components/runtime) ------------------------------------------------
pliant_add_gtest(runtime_test
  SOURCES runtime_test.cpp
  DEPS pliant_parameters
  LABELS unit runtime
  TIMEOUT 60
  SERIAL)  # its component processes share domain 229
add_dependencies(runtime_test test_talker test_listener)

# --- the component runner in-process: faults, heartbeat, run id, stop, lifecycle, parameters -
pliant_add_gtest(runner_test
  SOURCES runner_test.cpp
  DEPS pliant_runtime
  LABELS unit runtime
  TIMEOUT 120
  SERIAL)  # four cases share domain 159; two cases crashed at start while another case ran (README Known issues)
target_include_directories(runner_test PRIVATE ${CMAKE_SOURCE_DIR}/components/runtime/src)

# --- sim clock building blocks (clock.hpp, src/execution.hpp), no DDS -----------------------
pliant_add_gtest(sim_clock_test
  SOURCES sim_clock_test.cpp
  DEPS pliant_runtime
  LABELS unit runtime
  TIMEOUT 30)
target_include_directories(sim_clock_test PRIVATE ${CMAKE_SOURCE_DIR}/components/runtime/src)

pliant_add_gtest(deployment_process_test
  SOURCES deployment_process_test.cpp
  DEPS pliant_deployment_process
  LABELS unit tools
  TIMEOUT 30)

# --- discovery server mode (runtime DdsOptions::discovery, pliant launch --discovery-server) -
# Domain 41, server port 11941 (tests/README.md).
pliant_add_gtest(discovery_server_test
  SOURCES discovery_server_test.cpp
  DEPS pliant_runtime pliant_launch
  LABELS unit runtime launch
  TIMEOUT 60)
