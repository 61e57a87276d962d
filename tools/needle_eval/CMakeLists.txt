# needle_eval: runs the needle insertion deployment for the targets of seed 000 Tables 6.1 /
# 6.2 through `pliant launch`, prints the table and draws the traces (pliant_plot PNG).
add_executable(needle_eval needle_eval.cpp)
target_compile_options(needle_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(needle_eval PRIVATE pliant_deployment_process pliant_plot pliant_cli fmt::fmt)
target_include_directories(needle_eval PRIVATE ${CMAKE_SOURCE_DIR}/components)
