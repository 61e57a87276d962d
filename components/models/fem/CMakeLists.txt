# Tetrahedral meshes for the blind-FEM bundle (seed 002): mesh type, TetGen I/O, the structured
# bar / block mesher, clamped-face and grasp selections. Geometry only, shared by the foam bench
# (fine truth meshes) and the estimator (shipped coarse meshes in data/). README.md.
pliant_add_library(pliant_fem_mesh
  SOURCES tet_mesh.cpp material_record.cpp
  DEPS Eigen3::Eigen)
target_compile_definitions(pliant_fem_mesh PRIVATE PLIANT_FEM_MESH_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
install(FILES data/bar.node data/bar.ele data/block.node data/block.ele DESTINATION ${CMAKE_INSTALL_DATADIR}/pliant/fem)

add_executable(fem_mesh_gen mesh_gen.cpp)
target_compile_options(fem_mesh_gen PRIVATE ${PLIANT_WARNINGS})
target_link_libraries(fem_mesh_gen PRIVATE pliant_fem_mesh)

pliant_add_gtest(fem_mesh_test
  SOURCES tet_mesh_test.cpp material_record_test.cpp seed_protocol_test.cpp
  DEPS pliant_fem_mesh
  LABELS unit blind_fem
  TIMEOUT 30)
