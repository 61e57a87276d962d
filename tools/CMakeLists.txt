# The `pliant` command and its libraries.
add_subdirectory(pliant)
add_subdirectory(needle_eval)
add_subdirectory(needle_mc)
add_subdirectory(internal_point_eval)
add_subdirectory(dlo_eval)
add_subdirectory(dlo_latency)
