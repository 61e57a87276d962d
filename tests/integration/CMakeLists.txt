# Multi-process integration tests: real launcher, real component processes, real DDS.

# --- pliant launch (tools/pliant/launch) ---------------------------------------------------
# Hangs its executor once, for the hang-detection test.
pliant_add_component(test_hanger SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_hanger.cpp)
pliant_add_gtest(launch_integration_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/launch_test.cpp
  DEPS pliant_launch
  TIMEOUT 300
  LABELS integration)
target_compile_definitions(launch_integration_test PRIVATE
  "PLIANT_LAUNCHER_PATH=\"$<TARGET_FILE:pliant>\""
  "PLIANT_LAUNCHER_SUBCOMMAND=\"launch\""
  "PLIANT_BIN_DIR=\"$<TARGET_FILE_DIR:test_talker>\"")
add_dependencies(launch_integration_test pliant test_talker test_listener test_hanger)

# --- pliant topic / pliant ps (tools/pliant/topic) -----------------------------------------
# A bare writer for what components cannot do: image-sized samples, any QoS profile, and a
# type the tool does not link.
add_executable(topic_test_publisher ${CMAKE_CURRENT_LIST_DIR}/topic_test_publisher.cpp)
target_compile_options(topic_test_publisher PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(topic_test_publisher PRIVATE pliant_runtime pliant_test_idl)
set_target_properties(topic_test_publisher PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
pliant_add_gtest(topic_integration_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/topic_test.cpp
  DEPS nlohmann_json::nlohmann_json
  TIMEOUT 120
  LABELS integration)
target_compile_definitions(topic_integration_test PRIVATE
  "PLIANT_TOPIC_TOOL_PATH=\"$<TARGET_FILE:pliant>\""
  "PLIANT_TOPIC_TEST_PUBLISHER=\"$<TARGET_FILE:topic_test_publisher>\""
  "PLIANT_BIN_DIR=\"$<TARGET_FILE_DIR:test_talker>\"")
add_dependencies(topic_integration_test pliant topic_test_publisher test_talker test_listener)

# --- pliant stop / lifecycle / param / topic pub (tools/pliant/control) --------------------
# Publishes at a rate `pliant param set` changes while it runs. Domains 160-169.
pliant_add_component(control_test_pacer SOURCES ${CMAKE_CURRENT_LIST_DIR}/control_test_pacer.cpp)
pliant_add_gtest(control_integration_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/control_test.cpp
  DEPS pliant_deployment_process pliant_runtime pliant_idl nlohmann_json::nlohmann_json
  TIMEOUT 300
  LABELS integration)
target_compile_definitions(control_integration_test PRIVATE
  "PLIANT_TOOL_PATH=\"$<TARGET_FILE:pliant>\""
  "PLIANT_COMPLETION_SCRIPT=\"${CMAKE_SOURCE_DIR}/tools/completion/pliant.bash\"")
add_dependencies(control_integration_test pliant test_talker test_listener control_test_pacer)
# Bash completion (tools/completion/pliant.bash): static cases and graceful degradation on an
# empty domain (169); live names are checked by control_integration_test.
add_test(NAME pliant_completion_test
  COMMAND bash ${CMAKE_SOURCE_DIR}/tools/completion/pliant_completion_test.sh $<TARGET_FILE:pliant> 169)
set_tests_properties(pliant_completion_test PROPERTIES LABELS "unit;tools" TIMEOUT 60)

# A bundle's deployment test: launches the real deployments with build/bin/pliant launch
# (tests/support), so it depends on the launcher and on every component type it starts.
# DEPS: more libraries (pliant_test_probe for a test that reads the deployment's topics).
function(pliant_add_deployment_test name)
  cmake_parse_arguments(A "" "SOURCE;TIMEOUT;LABEL" "COMPONENTS;DEPS" ${ARGN})
  pliant_add_gtest(${name}
    SOURCES ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/${A_SOURCE}
    DEPS pliant_test_deployment ${A_DEPS}
    TIMEOUT ${A_TIMEOUT}
    LABELS integration ${A_LABEL})
  add_dependencies(${name} pliant ${A_COMPONENTS})
endfunction()

# --- needle insertion bundle (deployments/needle_*.xml) ------------------------------------
pliant_add_deployment_test(needle_integration_test SOURCE needle_test.cpp TIMEOUT 600 LABEL needle
  DEPS pliant_test_probe
  COMPONENTS needle_bench needle_metrics magnetic_tracker needle_ekf needle_steering curvature_fit
             insertion_sequencer needle_registration)

# --- internal target point bundle (deployments/internal_point.xml) ---------------------------
pliant_add_deployment_test(internal_point_integration_test SOURCE internal_point_test.cpp TIMEOUT 180
  LABEL internal_point
  COMPONENTS soft_object_bench soft_object_metrics finger_contacts finger_control)

# --- cable shape servoing bundle (deployments/dlo_shape_servo*.xml) -------------------------
# Domains 75-83; the bench renders 1936x1456 frames, so it runs at rtf 1 (~150 s for 7 runs).
pliant_add_deployment_test(dlo_shape_servo_integration_test SOURCE dlo_shape_servo_test.cpp TIMEOUT 1800
  LABEL dlo
  DEPS pliant_test_probe
  COMPONENTS cable_bench camera_contours shape_features interaction_matrix shape_servo dlo_metrics
             contour_file)

# --- sim clock protocols (components/runtime clock.hpp; domains 2-8) -------------------------
pliant_add_component(clock_test_node SOURCES ${CMAKE_CURRENT_LIST_DIR}/clock_test_node.cpp)
pliant_add_deployment_test(clock_integration_test SOURCE clock_test.cpp TIMEOUT 300 LABEL clock
  DEPS pliant_test_probe
  COMPONENTS clock_test_node)

# --- pliant launch --discovery-server (the launcher hosts the server, its processes are clients;
# tools as super clients): domain 88, server port 11988 -------------------------------------
pliant_add_deployment_test(discovery_server_integration_test SOURCE discovery_server_test.cpp TIMEOUT 150
  LABEL launch
  DEPS pliant_test_child
  COMPONENTS clock_test_node pliant_container)
target_compile_definitions(discovery_server_integration_test PRIVATE "PLIANT_TOOL_PATH=\"$<TARGET_FILE:pliant>\"")

# --- <repeat> in a launched deployment (tools/pliant/deployment.cpp): domain 22 --------------
pliant_add_deployment_test(repeat_integration_test SOURCE repeat_test.cpp TIMEOUT 120 LABEL tools
  DEPS pliant_test_probe
  COMPONENTS test_talker test_listener)

# --- component containers (pliant_container, tools/pliant/launch): domains 36-37 -----------
pliant_add_deployment_test(container_integration_test SOURCE container_test.cpp TIMEOUT 120 LABEL tools
  DEPS pliant_test_probe
  COMPONENTS pliant_container test_talker test_listener test_relay test_pinger)
# Members of a container are dlopen()ed modules, each with its own copy of the static runtime:
# the process-wide DDS locks (components/runtime/src/dds.cpp) and the clock hub are one per
# process only because pliant_container exports them and every copy looks them up there.
add_test(NAME pliant_container_exports_its_process_wide_symbols
         COMMAND sh -c "nm -D --defined-only '$<TARGET_FILE:pliant_container>' > exports.txt && grep -q ' pliant_process_locks_v1$' exports.txt && grep -q ' pliant_container_clock_hub_v1$' exports.txt")

# A module built against another runtime (build_id.hpp) is refused at load, naming both ids:
# exit 2 before any participant exists.
add_library(stale_runtime_module MODULE ${CMAKE_CURRENT_LIST_DIR}/stale_runtime_module.cpp)
target_link_libraries(stale_runtime_module PRIVATE pliant_runtime)
set_target_properties(stale_runtime_module PROPERTIES PREFIX "" SUFFIX ".component.so"
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/stale_module)
add_test(NAME pliant_container_refuses_a_module_of_another_runtime
         COMMAND sh -c "'$<TARGET_FILE:pliant_container>' --container stale --domain 231 --module-dir '${CMAKE_BINARY_DIR}/tests/stale_module' --component stale_runtime_module 0 > stale.txt 2>&1; rc=$?; cat stale.txt; [ $rc -eq 2 ] && grep -q 'built with pliant runtime 0000000000000000, this container is runtime [0-9a-f]' stale.txt")

# --- pliant record / play / bag (tools/pliant/bag) -----------------------------------------
# Writers with known content for the recorder (also used by tests/bench/record_bench).
# Domains 180-186.
add_executable(record_test_publisher ${CMAKE_CURRENT_LIST_DIR}/record_test_publisher.cpp)
target_compile_options(record_test_publisher PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(record_test_publisher PRIVATE pliant_runtime pliant_idl)
set_target_properties(record_test_publisher PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
pliant_add_gtest(record_integration_test
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/record_test.cpp
  DEPS pliant_mcap pliant_idl nlohmann_json::nlohmann_json pliant_test_child
  TIMEOUT 60
  LABELS integration)
target_compile_definitions(record_integration_test PRIVATE
  "PLIANT_TOOL_PATH=\"$<TARGET_FILE:pliant>\""
  "PLIANT_RECORD_TEST_PUBLISHER=\"$<TARGET_FILE:record_test_publisher>\""
  "PLIANT_BIN_DIR=\"$<TARGET_FILE_DIR:test_listener>\"")
add_dependencies(record_integration_test pliant record_test_publisher test_listener test_talker)

# --- replay regression (issue 18): a lockstep needle insertion recorded, its tracker and
# encoder replayed by `pliant play --clock lockstep` into a fresh needle_ekf. Domains 58-59.
pliant_add_deployment_test(replay_regression_integration_test SOURCE replay_regression_test.cpp TIMEOUT 180
  LABEL needle
  DEPS pliant_mcap pliant_idl pliant_test_child
  COMPONENTS needle_bench needle_metrics magnetic_tracker needle_ekf needle_steering)

# --- cable routing bundle (deployments/cable_routing.xml), domain 74: scenarios 1 and 5 -------
pliant_add_deployment_test(cable_routing_integration_test SOURCE cable_routing_test.cpp TIMEOUT 240
  LABEL routing
  COMPONENTS cable_bench fixture_localizer cable_routing routing_executor routing_metrics)

# --- dough shape-control bundle (deployments/dough_shape_control.xml), domains 201-209 -------
pliant_add_deployment_test(dough_integration_test SOURCE dough_test.cpp TIMEOUT 180
  LABEL dough
  DEPS pliant_test_probe
  COMPONENTS dough_bench dough_metrics contact_planner shape_controller shape_observer pliant_container)

# --- blind FEM bundle, bench and sensor side (deployments/foam_force_observer.xml): domain 94 --
pliant_add_deployment_test(foam_force_observer_integration_test SOURCE foam_force_observer_test.cpp TIMEOUT 180
  LABEL blind_fem
  COMPONENTS foam_bench force_observer foam_motion foam_force_metrics)

# --- blind FEM bundle: calibration, sensing, pose control (deployments/foam_*.xml): domains 95-97
pliant_add_deployment_test(foam_calibration_integration_test SOURCE foam_calibration_test.cpp TIMEOUT 240
  LABEL blind_fem
  DEPS pliant_fem_mesh
  COMPONENTS foam_bench force_observer foam_motion material_fit foam_calibration_metrics)
pliant_add_deployment_test(foam_sensing_integration_test SOURCE foam_sensing_test.cpp TIMEOUT 240
  LABEL blind_fem
  COMPONENTS foam_bench force_observer foam_motion fem_deformation foam_sensing_metrics)
pliant_add_deployment_test(foam_pose_control_integration_test SOURCE foam_pose_control_test.cpp TIMEOUT 300
  LABEL blind_fem
  DEPS pliant_plot
  COMPONENTS foam_bench force_observer foam_motion fem_deformation pose_servo foam_pose_metrics)
