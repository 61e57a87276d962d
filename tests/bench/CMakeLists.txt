# Runtime benchmarks (not part of the pass/fail suite): build/bench/runtime_rtt_bench.
pliant_add_benchmark(runtime_rtt_bench SOURCES rtt_bench.cpp DEPS pliant_runtime pliant_test_idl)
add_dependencies(runtime_rtt_bench test_pinger test_relay)
pliant_add_benchmark(launch_bench SOURCES launch_bench.cpp)
add_dependencies(launch_bench test_talker test_listener pliant)
