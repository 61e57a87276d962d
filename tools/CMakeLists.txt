# The `pliant` command and its libraries.
add_subdirectory(cli)  # pliant_cli: --flag value parsing of the eval tools and benchmarks
add_subdirectory(plotlib)  # pliant_plot: figures (PLplot) and CSV traces, for `pliant plot` and the eval tools
add_subdirectory(pliant)
add_subdirectory(needle_eval)
add_subdirectory(needle_mc)
add_subdirectory(internal_point_eval)
add_subdirectory(dlo_eval)
add_subdirectory(foam_eval)
add_subdirectory(dlo_latency)
add_subdirectory(routing_eval)  # the cable-routing bundle (docs/cable_routing.md)
