# cmake -DIDL=<file.idl> -DOUT=<dir> -DSCRATCH=<dir> -DLIB=<target> -DFASTDDSGEN=<exe>
#       "-DINCLUDE_DIRS=<dir;...>" -DDEPFILE=<file.d> -P pliant_idl_generate.cmake
#
# The build-time half of pliant_add_idl_library (cmake/pliant.cmake), run once per IDL file:
#   1. fastddsgen -typeobject on this one file, into a scratch directory;
#   2. strips the per-constructor type-object registration (strip_constructor_type_registration.cmake);
#   3. copies <base>{,PubSubTypes,TypeObject}.{h,cxx} into OUT only where their content changed;
#   4. reads the file's structs and writes pliant/idl/<base>_traits.hpp (TypeTraits<T> for
#      each) and <base>_types.inc (the run-time registry's entries), again only if changed;
#   5. writes DEPFILE: the IDL files this one includes, transitively, so that an edit to an
#      included file regenerates this one (its type object lists the included types).
# Everything is derived from the IDL when the build runs, so adding a struct needs no cmake
# re-run, and files whose content did not change keep their time stamps: an edit to one IDL
# file recompiles only what includes its headers (Ninja's restat on custom commands).
cmake_minimum_required(VERSION 3.22)

foreach(v IDL OUT SCRATCH LIB FASTDDSGEN DEPFILE)
  if(NOT DEFINED ${v} OR "${${v}}" STREQUAL "")
    message(FATAL_ERROR "pliant_idl_generate.cmake: -D${v}= is required")
  endif()
endforeach()
get_filename_component(base "${IDL}" NAME_WE)
get_filename_component(idl_dir "${IDL}" DIRECTORY)

# Only this IDL's outputs are kept: fastddsgen also generates every included file, which
# that file's own rule owns.
set(gen "${SCRATCH}/${base}")
file(REMOVE_RECURSE "${gen}")
file(MAKE_DIRECTORY "${gen}/tmp" "${OUT}/pliant/idl")
set(include_args "")
list(REMOVE_DUPLICATES INCLUDE_DIRS)
foreach(d IN LISTS INCLUDE_DIRS)
  list(APPEND include_args -I "${d}")
endforeach()
# fastddsgen 2.3 spins forever when -t lacks its trailing slash.
execute_process(
  COMMAND "${FASTDDSGEN}" -typeobject -replace -cs -t "${gen}/tmp/" ${include_args} -d "${gen}" "${IDL}"
  OUTPUT_FILE "${gen}/fastddsgen.log"
  ERROR_FILE "${gen}/fastddsgen.log"
  RESULT_VARIABLE rc)
set(generated "")
foreach(suffix .h .cxx PubSubTypes.h PubSubTypes.cxx TypeObject.h TypeObject.cxx)
  list(APPEND generated "${base}${suffix}")
endforeach()
set(missing "")
foreach(f IN LISTS generated)
  if(NOT EXISTS "${gen}/${f}")
    list(APPEND missing "${f}")
  endif()
endforeach()
if(NOT rc EQUAL 0 OR missing)
  file(READ "${gen}/fastddsgen.log" log)
  message(FATAL_ERROR "fastddsgen failed on ${IDL} (exit ${rc}; missing: ${missing}):\n${log}")
endif()

set(FILES "${gen}/${base}.cxx")
include("${CMAKE_CURRENT_LIST_DIR}/strip_constructor_type_registration.cmake")
# fastddsgen 2.3 writes Java object hashes into comments of <base>.cxx
# ("// m_header com.eprosima...StructTypeCode@50b472aa"), different on every run: drop them,
# or each regeneration would recompile the file and relink every program.
file(READ "${gen}/${base}.cxx" text)
string(REGEX REPLACE "(com\\.eprosima\\.[A-Za-z0-9_.]+)@[0-9a-f]+" "\\1" text "${text}")
file(WRITE "${gen}/${base}.cxx" "${text}")

foreach(f IN LISTS generated)
  file(COPY_FILE "${gen}/${f}" "${OUT}/${f}" ONLY_IF_DIFFERENT)
endforeach()

# Parse the IDL: one declaration per line (the project's IDL style). Brackets and semicolons
# are CMake list syntax: an unbalanced "[" in a comment (e.g. "in [0, 2 pi)") would glue the
# following lines into one list element and silently drop structs, so neutralise them before
# splitting into lines.
file(READ "${IDL}" idl_text)
string(REPLACE "[" "(" idl_text "${idl_text}")
string(REPLACE "]" ")" idl_text "${idl_text}")
string(REPLACE ";" "," idl_text "${idl_text}")
string(REPLACE "\\" "/" idl_text "${idl_text}")
string(REPLACE "\n" ";" lines "${idl_text}")
set(stack "")
set(in_struct FALSE)
set(traits_body "")
set(registry_entries "")
set(direct_includes "")
foreach(line IN LISTS lines)
  if(line MATCHES "^[ \t]*#[ \t]*include[ \t]*[\"<]([^\">]+)[\">]")
    list(APPEND direct_includes "${CMAKE_MATCH_1}")
  elseif(line MATCHES "^[ \t]*module[ \t]+([A-Za-z_0-9]+)")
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

# An included IDL's traits come with this one's: a user of dlo types gets the common ones.
set(include_traits "")
foreach(inc IN LISTS direct_includes)
  get_filename_component(inc_base "${inc}" NAME_WE)
  string(APPEND include_traits "#include \"pliant/idl/${inc_base}_traits.hpp\"\n")
endforeach()

macro(_write_if_changed path content)
  file(WRITE "${path}.tmp" "${content}")
  file(COPY_FILE "${path}.tmp" "${path}" ONLY_IF_DIFFERENT)
  file(REMOVE "${path}.tmp")
endmacro()

_write_if_changed("${OUT}/pliant/idl/${base}_traits.hpp"
"// Generated by cmake/pliant_idl_generate.cmake from ${base}.idl. Do not edit.
// pliant::idl::TypeTraits<T> of every struct in ${base}.idl (and, through the includes, of the
// IDL files it includes). Include this, not ${LIB}_traits.hpp, so that an edit to another IDL
// file does not recompile this user.
#pragma once
#include \"${base}PubSubTypes.h\"
${include_traits}#include <mutex>
#include \"pliant/idl/${LIB}_link.hpp\"
#include \"pliant/idl/type_traits.hpp\"
// Declared here rather than by including ${base}TypeObject.h: that header puts
// 'using namespace eprosima::fastrtps::types' at global scope, which breaks Eigen.
void register${base}Types();
namespace pliant::idl {
inline void ensure_${base}_type_objects() {
  static std::once_flag once;
  std::call_once(once, [] { ::register${base}Types(); });
}
${traits_body}}  // namespace pliant::idl
")
_write_if_changed("${OUT}/${base}_types.inc"
"// Generated by cmake/pliant_idl_generate.cmake from ${base}.idl. Do not edit.
${registry_entries}")

# Resolve includes as fastddsgen's preprocessor does: the including file's directory first,
# then the -I directories in order.
set(deps "${IDL}")
set(queue "${IDL}")
while(queue)
  list(POP_FRONT queue current)
  get_filename_component(current_dir "${current}" DIRECTORY)
  file(STRINGS "${current}" inc_lines REGEX "^[ \t]*#[ \t]*include")
  foreach(l IN LISTS inc_lines)
    if(NOT l MATCHES "[\"<]([^\">]+)[\">]")
      continue()
    endif()
    set(name "${CMAKE_MATCH_1}")
    set(found "")
    foreach(d "${current_dir}" ${INCLUDE_DIRS})
      if(EXISTS "${d}/${name}")
        get_filename_component(found "${d}/${name}" ABSOLUTE)
        break()
      endif()
    endforeach()
    if(found STREQUAL "")
      message(FATAL_ERROR "${current}: #include \"${name}\" is in none of: ${current_dir} ${INCLUDE_DIRS}")
    endif()
    if(NOT found IN_LIST deps)
      list(APPEND deps "${found}")
      list(APPEND queue "${found}")
    endif()
  endforeach()
endwhile()
set(dep_text "")
foreach(d IN LISTS deps)
  string(REPLACE " " "\\ " d "${d}")
  string(APPEND dep_text " ${d}")
endforeach()
string(REPLACE " " "\\ " first_output "${OUT}/${base}.cxx")
_write_if_changed("${DEPFILE}" "${first_output}:${dep_text}\n")
