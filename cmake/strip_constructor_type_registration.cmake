# cmake "-DFILES=a.cxx;b.cxx" -P strip_constructor_type_registration.cmake
#
# fastddsgen 2.3 (-typeobject) makes every constructor of every generated struct call
# register<file>Types(): two dozen TypeObjectFactory insertions and map searches each time a
# sample, or any element of a sequence of structs, is constructed (a 100-point contour:
# 100 calls on each resize or deserialisation). It cost the cable bench 15 % of its CPU time,
# and TypeObjectFactory is not thread-safe, so those calls also race Fast DDS's discovery
# threads. pliant registers every type object once at static initialisation (the generated
# <target>_registry.cpp), so the constructors' calls are removed here.
foreach(f IN LISTS FILES)
  file(READ "${f}" text)
  get_filename_component(base "${f}" NAME_WE)
  set(call "\n    // Just to register all known types\n    register${base}Types();\n")
  string(FIND "${text}" "${call}" at)
  if(at EQUAL -1)
    # Only a file without structs (no destructors) may lack the call; otherwise fastddsgen
    # changed its output and this script must be revisited.
    string(FIND "${text}" "::~" destructor_at)
    if(NOT destructor_at EQUAL -1)
      message(FATAL_ERROR "${f}: the constructors no longer call register${base}Types() as fastddsgen 2.3 "
                          "wrote it; revisit cmake/strip_constructor_type_registration.cmake")
    endif()
    continue()
  endif()
  string(REPLACE "${call}" "\n" text "${text}")
  file(WRITE "${f}" "${text}")
endforeach()
