# Runtime benchmarks (not part of the pass/fail suite): build/bench/runtime_rtt_bench.
# Hop latency (issue 19): component hop, raw Fast DDS (project profiles, defaults) and Cyclone
# DDS (C API, idlc types of tests/idl/test_types.idl; linked into this benchmark only), in one
# run. Domains 53-54 (Fast DDS) and 57 (Cyclone). docs/performance.md.
find_package(CycloneDDS REQUIRED)
enable_language(C)
# Under its own name: fastddsgen's output of the same file is test_types.h too.
configure_file(${CMAKE_SOURCE_DIR}/tests/idl/test_types.idl ${CMAKE_CURRENT_BINARY_DIR}/cyclone_idl/test_types_cyclone.idl COPYONLY)
idlc_generate(TARGET rtt_bench_idl_cyclone FILES ${CMAKE_CURRENT_BINARY_DIR}/cyclone_idl/test_types_cyclone.idl)
pliant_add_benchmark(runtime_rtt_bench SOURCES rtt_bench.cpp
  DEPS pliant_runtime pliant_idl pliant_test_idl rtt_bench_idl_cyclone CycloneDDS::ddsc)
add_dependencies(runtime_rtt_bench test_pinger test_relay)
# Smoke: the default modes but ddsperf (a 2 s batch), and cyclone_kl1, run a few hundred 16 B round
# trips each, so the benchmark cannot rot (< 5 s).
add_test(NAME runtime_rtt_bench_smoke
  COMMAND runtime_rtt_bench --smoke --count 300 --warmup 50 --repeats 1 --sizes 16
          --modes comp,raw,raw_default,cyclone,cyclone_kl1)
set_tests_properties(runtime_rtt_bench_smoke PROPERTIES LABELS "unit;bench" TIMEOUT 30)
pliant_add_benchmark(launch_bench SOURCES launch_bench.cpp)
add_dependencies(launch_bench test_talker test_listener test_talker_container_module test_listener_container_module
                 pliant pliant_container)  # the containers mode loads the modules
# Sim clock: traffic per follower and the needle insertion at rtf 20, lockstep/free vs legacy ticks.
pliant_add_benchmark(clock_bench SOURCES clock_bench.cpp DEPS pliant_deployment_process pliant_cli)
target_include_directories(clock_bench PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(clock_bench PRIVATE "PLIANT_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")
add_dependencies(clock_bench pliant clock_test_node)
# CPU of the needle deployment per transport mode (shm, Fast DDS's shm+udp, the default).
pliant_add_benchmark(transport_cpu_bench SOURCES transport_cpu_bench.cpp DEPS pliant_cli)
add_dependencies(transport_cpu_bench pliant needle_bench needle_metrics magnetic_tracker needle_ekf needle_steering)
# Containers (issue 13 §2): hop latency in-container / between processes / raw Fast DDS, and
# the pixel-buffer copies of a camera frame on the in-container path. Domains 38-40.
pliant_add_benchmark(container_bench SOURCES container_bench.cpp DEPS pliant_runtime pliant_test_idl)
add_dependencies(container_bench pliant_container test_pinger test_relay)
# pliant record under load (issue 18): 10 topics x 1 kHz x 256 B, camera frames at 30 Hz vs dd.
# Domains 187-188.
pliant_add_benchmark(record_bench SOURCES record_bench.cpp DEPS pliant_mcap)
target_include_directories(record_bench PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(record_bench PRIVATE
  "PLIANT_TOOL_PATH=\"$<TARGET_FILE:pliant>\""
  "PLIANT_RECORD_TEST_PUBLISHER=\"$<TARGET_FILE:record_test_publisher>\"")
add_dependencies(record_bench pliant record_test_publisher)
