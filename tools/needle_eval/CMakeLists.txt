# needle_eval: runs the needle insertion deployment for the targets of seed 000 Tables 6.1 /
# 6.2 through `pliant launch`, prints the table and draws the traces (OpenCV PNG).
add_executable(needle_eval needle_eval.cpp)
target_compile_options(needle_eval PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(needle_eval PRIVATE pliant_deployment_process fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(needle_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_include_directories(needle_eval PRIVATE ${CMAKE_SOURCE_DIR}/components)
