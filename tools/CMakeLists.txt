# The `pliant` command and its libraries.
add_subdirectory(pliant)
