# Build conventions shared by every pliant folder, and by projects built against an installed
# pliant (find_package(pliant) includes this file; pliantConfig.cmake sets PLIANT_IDL_DIR).

set(PLIANT_CMAKE_DIR ${CMAKE_CURRENT_LIST_DIR})
if(NOT DEFINED PLIANT_IDL_DIR)
  set(PLIANT_IDL_DIR ${CMAKE_CURRENT_LIST_DIR}/../idl)
endif()
get_filename_component(PLIANT_IDL_DIR ${PLIANT_IDL_DIR} ABSOLUTE)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(PLIANT_WARNINGS -Wall -Wextra -Wno-unused-parameter)
set(PLIANT_TEST_OPTIMIZATION "-O1" CACHE STRING
    "Optimisation flag of the gtest binaries' own sources in optimised builds (empty: the build type's)")
include(GNUInstallDirs)
include(GoogleTest)

# Precompiled headers, in pliant's own build only (a project built against an installed pliant
# compiles its few sources as written). Every component TU parses the runtime's headers (about
# 3 s of a 10 s compile: Fast DDS's TopicDataType, nlohmann/json, fmt) and every gtest TU parses
# gtest.h (about 1.5 s): two headers precompiled once and reused by every such target cut that
# from each TU. A TU whose flags or macros differ from the provider's (GCC's -Winvalid-pch says
# so) includes the headers as text, so the build stays correct either way.
if(PROJECT_NAME STREQUAL "pliant")
  option(PLIANT_PRECOMPILED_HEADERS "Precompile the runtime's and gtest's headers once for the whole build" ON)
endif()

# pliant_define_precompiled_headers(): the two providers of precompiled headers, OBJECT
# libraries with one empty source, defined once at the top of pliant's tree (no folder's
# directory properties reach them) with the flags of the targets that reuse them, since GCC
# uses a PCH only with the options and macros it was built with: pliant_pch_component (the
# runtime's component.hpp and ports.hpp, for every pliant_add_component) and pliant_pch_gtest
# (gtest.h at the tests' optimisation, for every pliant_add_gtest).
function(pliant_define_precompiled_headers)
  if(NOT PLIANT_PRECOMPILED_HEADERS)
    return()
  endif()
  set(dir ${CMAKE_BINARY_DIR}/pliant_pch)
  file(MAKE_DIRECTORY ${dir})
  foreach(provider pliant_pch_component pliant_pch_gtest)
    if(NOT EXISTS ${dir}/${provider}.cpp)
      file(WRITE ${dir}/${provider}.cpp "// Anchor of the precompiled headers of ${provider} (cmake/pliant.cmake).\n")
    endif()
  endforeach()
  add_library(pliant_pch_component OBJECT ${dir}/pliant_pch_component.cpp)
  target_compile_options(pliant_pch_component PRIVATE ${PLIANT_WARNINGS})
  target_link_libraries(pliant_pch_component PRIVATE pliant::runtime)
  set_target_properties(pliant_pch_component PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_precompile_headers(pliant_pch_component PRIVATE <pliant/runtime/component.hpp> <pliant/runtime/ports.hpp>)
  if(PLIANT_BUILD_TESTS)
    add_library(pliant_pch_gtest OBJECT ${dir}/pliant_pch_gtest.cpp)
    target_compile_options(pliant_pch_gtest PRIVATE ${PLIANT_WARNINGS})
    if(PLIANT_TEST_OPTIMIZATION)
      target_compile_options(pliant_pch_gtest PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:${PLIANT_TEST_OPTIMIZATION}>)
    endif()
    target_link_libraries(pliant_pch_gtest PRIVATE GTest::gtest)
    target_precompile_headers(pliant_pch_gtest PRIVATE <gtest/gtest.h>)
  endif()
endfunction()

# _pliant_reuse_pch(<target> <provider>): <target> reuses <provider>'s precompiled headers
# when pliant's build defined it (never in a project built against an installed pliant).
function(_pliant_reuse_pch target provider)
  if(TARGET ${provider})
    target_precompile_headers(${target} REUSE_FROM ${provider})
  endif()
endfunction()

# pliant_add_library(<name> SOURCES ... [DEPS ...])
#   An algorithm or runtime library. Headers live beside the sources; the folder's
#   parent of parents is the include root so code includes "estimation/needle_ekf/ekf.hpp".
function(pliant_add_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_compile_options(${name} PRIVATE ${PLIANT_WARNINGS})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/components>
                                            $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}>)
  target_link_libraries(${name} PUBLIC ${A_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# pliant_add_component(<type> SOURCES ... [DEPS ...])
#   One executable per component type, named after the type, in the runtime output directory
#   (pliant's build/bin), installed to <prefix>/bin where `pliant launch` finds it beside
#   itself (or through $PLIANT_COMPONENT_PATH). pliant's own test components (tests/) are
#   fixtures of its suite and are not installed.
#   The sources are compiled once, into the object library <type>_objects (set compile
#   properties of the component's sources, e.g. target_include_directories, on it), and linked
#   twice: into the executable <type> and into the container module <type>.component.so
#   (target <type>_container_module; pliant/runtime/container.hpp) that pliant_container loads
#   to run the type with others in one process. The module goes to the library output
#   directory's pliant/components (pliant's build/lib/pliant/components; else beside the
#   executable) and installs to <prefix>/lib/pliant/components. The module keeps its copy of
#   the runtime's static libraries to itself (-Wl,--exclude-libs,ALL). Building the target
#   <type> builds both.
function(pliant_add_component type)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${type}_objects OBJECT ${A_SOURCES})
  target_compile_options(${type}_objects PRIVATE ${PLIANT_WARNINGS})
  target_link_libraries(${type}_objects PUBLIC pliant::runtime ${A_DEPS})
  set_target_properties(${type}_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
  _pliant_reuse_pch(${type}_objects pliant_pch_component)
  add_executable(${type})
  target_link_libraries(${type} PRIVATE ${type}_objects)
  add_library(${type}_container_module MODULE)
  target_link_libraries(${type}_container_module PRIVATE ${type}_objects)
  target_link_options(${type}_container_module PRIVATE -Wl,--exclude-libs,ALL)
  if(CMAKE_LIBRARY_OUTPUT_DIRECTORY)
    set(module_dir ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/pliant/components)
  elseif(CMAKE_RUNTIME_OUTPUT_DIRECTORY)
    set(module_dir ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  else()
    set(module_dir ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  set_target_properties(${type}_container_module PROPERTIES
    PREFIX "" OUTPUT_NAME ${type} SUFFIX ".component.so" LIBRARY_OUTPUT_DIRECTORY ${module_dir})
  add_dependencies(${type} ${type}_container_module)
  set_property(GLOBAL APPEND PROPERTY PLIANT_COMPONENT_TYPES ${type})
  if(NOT (PROJECT_NAME STREQUAL "pliant" AND CMAKE_CURRENT_SOURCE_DIR MATCHES "^${pliant_SOURCE_DIR}/tests(/|$)"))
    install(TARGETS ${type} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    install(TARGETS ${type}_container_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/pliant/components)
  endif()
endfunction()

# pliant_add_gtest(<name> SOURCES ... [DEPS ...] [LABELS ...] [TIMEOUT s] [SERIAL])
#   A gtest binary in build/tests, registered as one ctest test per gtest case, named
#   <name>.<Suite>.<Case> (gtest_discover_tests; the cases are listed when ctest starts,
#   DISCOVERY_MODE PRE_TEST, so building does not run the binaries). Every case gets the
#   labels, the timeout (per case, default 120 s), the working directory (the source tree)
#   and PLIANT_SOURCE_DIR / PLIANT_BUILD_DIR in its environment. `ctest -R <name>` still runs
#   the whole binary. SERIAL: the cases of this binary never run at the same time (they share
#   a DDS domain or another resource; integration tests run one at a time anyway).
#   A DEPS entry named pliant_* that is no target at the end of the configure step (a renamed
#   or removed library) fails the configure: a test never disappears silently.
#   In optimised builds the binary's own sources compile with PLIANT_TEST_OPTIMIZATION (-O1).
function(pliant_add_gtest name)
  if(NOT PLIANT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "SERIAL" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_compile_options(${name} PRIVATE ${PLIANT_WARNINGS})
  # The test's own sources only (the libraries it tests keep their build type's flags): a test
  # body is assertions and fixtures, and -O1 compiles it in ~0.75x the time of -O2 (the test
  # TUs were 40 % of the CI build's compile time).
  if(PLIANT_TEST_OPTIMIZATION)
    target_compile_options(${name} PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:${PLIANT_TEST_OPTIMIZATION}>)
  endif()
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  _pliant_reuse_pch(${name} pliant_pch_gtest)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  gtest_discover_tests(${name}
    TEST_PREFIX "${name}."
    TEST_LIST ${name}_CASES
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60)
  # gtest_discover_tests(PROPERTIES) flattens list values (LABELS a;b, ENVIRONMENT x;y) in
  # CMake 3.25: set the properties from a script ctest runs after the discovery instead.
  set(props "TIMEOUT ${A_TIMEOUT} ENVIRONMENT [==[PLIANT_SOURCE_DIR=${CMAKE_SOURCE_DIR};PLIANT_BUILD_DIR=${CMAKE_BINARY_DIR}]==]")
  if(A_LABELS)
    string(APPEND props " LABELS [==[${A_LABELS}]==]")
  endif()
  if(A_SERIAL)
    string(APPEND props " RESOURCE_LOCK ${name}")
  endif()
  set(props_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_case_properties.cmake)
  file(CONFIGURE OUTPUT ${props_file} CONTENT
"# Generated by pliant_add_gtest (cmake/pliant.cmake). Do not edit.
if(${name}_CASES)
  set_tests_properties(\${${name}_CASES} PROPERTIES ${props})
else()
  # Not built: the placeholder test that fails keeps the labels, so -L still selects it.
  set_tests_properties(${name}_NOT_BUILT PROPERTIES ${props})
endif()
" @ONLY)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${props_file})
  foreach(dep ${A_DEPS})
    if(dep MATCHES "^pliant_")
      # A deferred call reads variables when it runs: pass the values literally.
      cmake_language(EVAL CODE
        "cmake_language(DEFER DIRECTORY [[${CMAKE_SOURCE_DIR}]] CALL _pliant_require_target [[${name}]] [[${dep}]])")
    endif()
  endforeach()
endfunction()

function(_pliant_require_target user dep)
  if(NOT TARGET ${dep})
    message(FATAL_ERROR "${user} depends on '${dep}', which is no target (renamed or removed library?): "
                        "fix the DEPS of ${user} rather than letting its tests disappear")
  endif()
endfunction()

# pliant_add_benchmark(<name> SOURCES ... [DEPS ...]) — not part of the pass/fail suite.
function(pliant_add_benchmark name)
  if(NOT PLIANT_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_compile_options(${name} PRIVATE ${PLIANT_WARNINGS})
  target_link_libraries(${name} PRIVATE ${A_DEPS} benchmark::benchmark)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
endfunction()

# pliant_add_idl_library(<target> IDL_DIR <dir> FILES <idl...>)
#   One library of generated IDL code: each file runs through fastddsgen -typeobject at build
#   time (cmake/pliant_idl_generate.cmake) into build/idl/<target>/, which also writes, per
#   IDL file <base>.idl, pliant/idl/<base>_traits.hpp: TypeTraits<T> (PubSubType, name, type
#   object registration) of each of its structs. Code includes the traits of the files whose
#   types it uses; pliant/idl/<target>_traits.hpp includes them all (for tools that handle
#   every type). <target>_registry.cpp registers every type object at static initialisation
#   and lists all types by name (pliant/idl/registry.hpp).
#   The struct list is read when the build runs, so adding a struct to an IDL file rebuilds
#   without a cmake re-run, and an edit to one file recompiles only the users of its headers
#   (and of files including it). IDL files may #include pliant's (common.idl, ...): they are
#   searched in IDL_DIR and ${PLIANT_IDL_DIR}. A library other than pliant's own links it.
#   File names must be unique across the libraries of a program ("common.idl" is pliant's).
function(pliant_add_idl_library target)
  cmake_parse_arguments(A "" "IDL_DIR" "FILES" ${ARGN})
  set(out ${CMAKE_BINARY_DIR}/idl/${target})
  set(scratch ${CMAKE_BINARY_DIR}/idl/${target}.scratch)
  file(MAKE_DIRECTORY ${out}/pliant/idl)
  get_filename_component(own_dir ${A_IDL_DIR} ABSOLUTE)
  set(idl_includes ${own_dir} ${PLIANT_IDL_DIR})
  list(REMOVE_DUPLICATES idl_includes)
  set(sources "")
  set(file_traits "")
  set(registry_inc "")
  set(registry_calls "")
  foreach(idl ${A_FILES})
    get_filename_component(idl ${idl} ABSOLUTE)
    get_filename_component(base ${idl} NAME_WE)
    if(base STREQUAL target OR base MATCHES "_link$")
      message(FATAL_ERROR "${idl}: an IDL file of library ${target} may not be named '${base}' "
                          "(its traits header would clash with the library's own)")
    endif()
    set(outs ${out}/${base}.cxx ${out}/${base}.h ${out}/${base}PubSubTypes.cxx ${out}/${base}PubSubTypes.h
             ${out}/${base}TypeObject.cxx ${out}/${base}TypeObject.h
             ${out}/pliant/idl/${base}_traits.hpp ${out}/${base}_types.inc)
    add_custom_command(OUTPUT ${outs}
      COMMAND ${CMAKE_COMMAND} -DIDL=${idl} -DOUT=${out} -DSCRATCH=${scratch} -DLIB=${target}
              -DFASTDDSGEN=${FASTDDSGEN} "-DINCLUDE_DIRS=${idl_includes}" -DDEPFILE=${out}/${base}.d
              -P ${PLIANT_CMAKE_DIR}/pliant_idl_generate.cmake
      DEPENDS ${idl} ${PLIANT_CMAKE_DIR}/pliant_idl_generate.cmake
              ${PLIANT_CMAKE_DIR}/strip_constructor_type_registration.cmake
      DEPFILE ${out}/${base}.d
      COMMENT "fastddsgen ${target}: ${base}.idl"
      VERBATIM)
    list(APPEND sources ${outs})
    string(APPEND file_traits "#include \"pliant/idl/${base}_traits.hpp\"\n")
    string(APPEND registry_inc "#include \"${base}_types.inc\"\n")
    string(APPEND registry_calls "    ensure_${base}_type_objects();\n")
  endforeach()
  # These depend on the file list only (a new IDL file re-runs cmake through the callers'
  # file(GLOB CONFIGURE_DEPENDS)); configure_file keeps their time stamps when unchanged.
  set(link_header ${out}/pliant/idl/${target}_link.hpp)
  file(CONFIGURE OUTPUT ${link_header}.in CONTENT
"// Generated by cmake/pliant.cmake. Do not edit.
#pragma once
namespace pliant::idl {
// Referencing link_${target}() from every user of these types keeps the library's registry
// (which registers all its type objects during static initialisation, before any DDS
// participant exists) in the link. Registering type objects later races Fast DDS's type
// discovery threads: TypeObjectFactory is not thread-safe.
void link_${target}();
namespace {
[[maybe_unused]] const bool linked_${target} = (link_${target}(), true);
}  // namespace
}  // namespace pliant::idl
" @ONLY)
  set(traits ${out}/pliant/idl/${target}_traits.hpp)
  file(CONFIGURE OUTPUT ${traits}.in CONTENT
"// Generated by cmake/pliant.cmake. Do not edit.
// Every type of ${target}. A component includes only the pliant/idl/<file>_traits.hpp it uses.
#pragma once
${file_traits}" @ONLY)
  file(CONFIGURE OUTPUT ${out}/${target}_registry.cpp.in CONTENT
"// Generated by cmake/pliant.cmake. Do not edit.
#include \"pliant/idl/${target}_traits.hpp\"
#include \"pliant/idl/registry.hpp\"

namespace pliant::idl {
namespace {
const bool registered_${target} = [] {
  auto& r = TypeRegistry::instance();
  r.add_type_objects([] {
${registry_calls}  });
  r.add_types({
${registry_inc}  });
${registry_calls}  return true;
}();
}  // namespace
void link_${target}() { (void)registered_${target}; }
}  // namespace pliant::idl
" @ONLY)
  configure_file(${link_header}.in ${link_header} COPYONLY)
  configure_file(${traits}.in ${traits} COPYONLY)
  configure_file(${out}/${target}_registry.cpp.in ${out}/${target}_registry.cpp COPYONLY)
  add_library(${target} STATIC ${sources} ${out}/${target}_registry.cpp)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${out}>)
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  if(NOT target STREQUAL "pliant_idl")
    # Its IDL may include pliant's; pliant::idl also carries pliant/idl/type_traits.hpp.
    target_link_libraries(${target} PUBLIC pliant::idl)
  endif()
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # Generated code is not ours to fix: no warnings for it.
  target_compile_options(${target} PRIVATE -w)
endfunction()
