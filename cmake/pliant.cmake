# Build conventions shared by every pliant folder.

set(PLIANT_WARNINGS -Wall -Wextra -Wno-unused-parameter)

# pliant_add_library(<name> SOURCES ... [DEPS ...])
#   An algorithm or runtime library. Headers live beside the sources; the folder's
#   parent of parents is the include root so code includes "estimation/needle_ekf/ekf.hpp".
function(pliant_add_library name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_compile_options(${name} PRIVATE ${PLIANT_WARNINGS})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/components ${CMAKE_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${A_DEPS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# pliant_add_component(<type> SOURCES ... [DEPS ...])
#   One executable per component type, named after the type, in build/bin.
function(pliant_add_component type)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${type} ${A_SOURCES})
  target_compile_options(${type} PRIVATE ${PLIANT_WARNINGS})
  target_link_libraries(${type} PRIVATE pliant_runtime ${A_DEPS})
  set_property(GLOBAL APPEND PROPERTY PLIANT_COMPONENT_TYPES ${type})
endfunction()

# pliant_add_gtest(<name> SOURCES ... [DEPS ...] [LABELS ...] [TIMEOUT s])
function(pliant_add_gtest name)
  if(NOT PLIANT_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_compile_options(${name} PRIVATE ${PLIANT_WARNINGS})
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 120)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${A_TIMEOUT}
    ENVIRONMENT "PLIANT_SOURCE_DIR=${CMAKE_SOURCE_DIR};PLIANT_BUILD_DIR=${CMAKE_BINARY_DIR}")
  if(A_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}")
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
#   Runs fastddsgen -typeobject at build time into build/idl/<target>/ and compiles
#   the result into one library. Also writes pliant/idl/<target>_traits.hpp, which maps
#   each IDL struct to its PubSubType and type name (pliant::idl::TypeTraits<T>), and
#   <target>_registry.cpp, which registers every type object and lists all types.
function(pliant_add_idl_library target)
  cmake_parse_arguments(A "" "IDL_DIR" "FILES" ${ARGN})
  set(out ${CMAKE_BINARY_DIR}/idl/${target})
  file(MAKE_DIRECTORY ${out}/pliant/idl)
  set(gen_sources "")
  set(traits_body "")
  set(registry_calls "")
  set(registry_entries "")
  set(includes "")
  set(ensure_fns "")
  set(registry_includes "")
  set(type_object_decls "")
  set(all_outs "")
  set(struct_sources "")
  foreach(idl ${A_FILES})
    get_filename_component(base ${idl} NAME_WE)
    list(APPEND all_outs ${out}/${base}.cxx ${out}/${base}PubSubTypes.cxx ${out}/${base}TypeObject.cxx
                         ${out}/${base}.h ${out}/${base}PubSubTypes.h ${out}/${base}TypeObject.h)
    list(APPEND gen_sources ${out}/${base}.cxx ${out}/${base}PubSubTypes.cxx ${out}/${base}TypeObject.cxx)
    list(APPEND struct_sources ${out}/${base}.cxx)
    string(APPEND includes "#include \"${base}PubSubTypes.h\"\n")
    string(APPEND registry_includes "#include \"${base}TypeObject.h\"\n")
    # Declared here rather than by including <base>TypeObject.h: that header puts
    # 'using namespace eprosima::fastrtps::types' at global scope, which breaks Eigen.
    string(APPEND type_object_decls "void register${base}Types();\n")
    string(APPEND ensure_fns "inline void ensure_${base}_type_objects() {\n  static std::once_flag once;\n  std::call_once(once, [] { ::register${base}Types(); });\n}\n")
    string(APPEND registry_calls "    ensure_${base}_type_objects();\n")
    # Parse the IDL: one declaration per line (the project's IDL style). Brackets and
    # semicolons are CMake list syntax: an unbalanced "[" in a comment (e.g. "in [0, 2 pi)")
    # would glue the following lines into one list element and silently drop structs, so
    # neutralise them before splitting into lines.
    file(READ ${idl} idl_text)
    string(REPLACE "[" "(" idl_text "${idl_text}")
    string(REPLACE "]" ")" idl_text "${idl_text}")
    string(REPLACE ";" "," idl_text "${idl_text}")
    string(REPLACE "\\" "/" idl_text "${idl_text}")
    string(REPLACE "\n" ";" lines "${idl_text}")
    set(stack "")
    set(in_struct FALSE)
    foreach(line IN LISTS lines)
      if(line MATCHES "^[ \t]*module[ \t]+([A-Za-z_0-9]+)")
        list(APPEND stack ${CMAKE_MATCH_1})
      elseif(line MATCHES "^[ \t]*struct[ \t]+([A-Za-z_0-9]+)")
        string(REPLACE ";" "::" ns "${stack}")
        set(cpp "${ns}::${CMAKE_MATCH_1}")
        string(APPEND traits_body
          "template <> struct TypeTraits<${cpp}> {\n  using PubSubType = ${cpp}PubSubType;\n  static constexpr const char* name = \"${cpp}\";\n  static void register_type_objects() { ensure_${base}_type_objects(); }\n};\n")
        string(APPEND registry_entries
          "    {\"${cpp}\", [] { return eprosima::fastdds::dds::TypeSupport(new ${cpp}PubSubType()); }},\n")
        set(in_struct TRUE)
      elseif(line MATCHES "^[ \t]*(enum|union|bitmask)[ \t]+([A-Za-z_0-9]+)")
        # Enum/union bodies also end with "};": track them so they do not pop a module.
        set(in_struct TRUE)
      elseif(line MATCHES "^[ \t]*}[,;]")
        if(in_struct)
          set(in_struct FALSE)
        else()
          list(LENGTH stack n)
          if(n GREATER 0)
            list(POP_BACK stack)
          endif()
        endif()
      endif()
    endforeach()
  endforeach()
  # One fastddsgen run per library, with its own temp dir (concurrent builds must not share
  # the default one). fastddsgen 2.3 spins forever (a) when -t lacks its trailing slash and
  # (b) when one include directory is given twice with several input files: keep both so.
  set(idl_includes -I ${CMAKE_SOURCE_DIR}/idl)
  get_filename_component(own_dir ${A_IDL_DIR} ABSOLUTE)
  if(NOT own_dir STREQUAL "${CMAKE_SOURCE_DIR}/idl")
    list(APPEND idl_includes -I ${own_dir})
  endif()
  add_custom_command(OUTPUT ${all_outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out}/tmp
    COMMAND ${FASTDDSGEN} -typeobject -replace -cs -t ${out}/tmp/ ${idl_includes} -d ${out} ${A_FILES} > ${out}/fastddsgen.log
    COMMAND ${CMAKE_COMMAND} "-DFILES=${struct_sources}" -P ${CMAKE_SOURCE_DIR}/cmake/strip_constructor_type_registration.cmake
    DEPENDS ${A_FILES} ${CMAKE_SOURCE_DIR}/cmake/strip_constructor_type_registration.cmake
    COMMENT "fastddsgen ${target}"
    VERBATIM)
  set(traits ${out}/pliant/idl/${target}_traits.hpp)
  file(CONFIGURE OUTPUT ${traits}.in CONTENT
"// Generated by cmake/pliant.cmake from the IDL files. Do not edit.
#pragma once
${includes}#include <mutex>
#include \"pliant/idl/type_traits.hpp\"
${type_object_decls}namespace pliant::idl {
// Referencing link_${target}() from every user of these types keeps the library's registry
// (which registers all its type objects during static initialisation, before any DDS
// participant exists) in the link. Registering type objects later races Fast DDS's type
// discovery threads: TypeObjectFactory is not thread-safe.
void link_${target}();
namespace {
[[maybe_unused]] const bool linked_${target} = (link_${target}(), true);
}  // namespace
${ensure_fns}${traits_body}}  // namespace pliant::idl
" @ONLY)
  file(CONFIGURE OUTPUT ${out}/${target}_registry.cpp.in CONTENT
"// Generated by cmake/pliant.cmake from the IDL files. Do not edit.
#include \"pliant/idl/${target}_traits.hpp\"
#include \"pliant/idl/registry.hpp\"
${registry_includes}
namespace pliant::idl {
namespace {
const bool registered_${target} = [] {
  auto& r = TypeRegistry::instance();
  r.add_type_objects([] {
${registry_calls}  });
  r.add_types({
${registry_entries}  });
${registry_calls}  return true;
}();
}  // namespace
void link_${target}() { (void)registered_${target}; }
}  // namespace pliant::idl
" @ONLY)
  # Only touch the real files when their content changes (keeps incremental builds incremental).
  configure_file(${traits}.in ${traits} COPYONLY)
  configure_file(${out}/${target}_registry.cpp.in ${out}/${target}_registry.cpp COPYONLY)
  add_library(${target} STATIC ${gen_sources} ${out}/${target}_registry.cpp)
  target_include_directories(${target} PUBLIC ${out} ${CMAKE_SOURCE_DIR}/components/runtime/include)
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # Generated code is not ours to fix: no warnings for it.
  target_compile_options(${target} PRIVATE -w)
endfunction()
