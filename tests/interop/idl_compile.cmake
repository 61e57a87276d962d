# cmake -DIDL_DIR=<dir> -DIDLC=<idlc> -DFASTDDSGEN=<fastddsgen> -DWORK_DIR=<dir> -P idl_compile.cmake
#
# Compiles every IDL file of IDL_DIR with Eclipse Cyclone DDS's idlc (one file per run, as
# idlc takes them) and with eProsima's fastddsgen (all files in one run), into WORK_DIR. Fails
# with the tool's own message naming the file and line, so "other vendors' tools read the
# topics" is checked, not asserted. The files are globbed when the test runs: a new IDL file is
# checked without re-configuring.
foreach(v IDL_DIR IDLC FASTDDSGEN WORK_DIR)
  if(NOT ${v})
    message(FATAL_ERROR "idl_compile.cmake: -D${v}=... is required")
  endif()
endforeach()

file(GLOB idl_files ${IDL_DIR}/*.idl)
list(SORT idl_files)
if(NOT idl_files)
  message(FATAL_ERROR "no IDL files in ${IDL_DIR}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/cyclone ${WORK_DIR}/fastdds/tmp)

set(failures "")
foreach(idl ${idl_files})
  execute_process(COMMAND ${IDLC} -I ${IDL_DIR} -o ${WORK_DIR}/cyclone ${idl}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(APPEND failures "idlc (Cyclone DDS) rejects ${idl} (exit ${rc}):\n${err}${out}\n")
  endif()
endforeach()

# fastddsgen 2.3 spins forever when -t lacks its trailing slash or an include directory is
# given twice (cmake/pliant.cmake); the timeout turns another such hang into a failure.
execute_process(COMMAND ${FASTDDSGEN} -typeobject -replace -cs -t ${WORK_DIR}/fastdds/tmp/ -I ${IDL_DIR}
                        -d ${WORK_DIR}/fastdds ${idl_files}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
# fastddsgen 2.3 exits 0 on some errors: its ERROR lines count too.
if(NOT rc EQUAL 0 OR out MATCHES "ERROR" OR err MATCHES "ERROR")
  string(APPEND failures "fastddsgen rejects ${IDL_DIR} (exit ${rc}):\n${err}${out}\n")
endif()

list(LENGTH idl_files n)
if(failures)
  message(FATAL_ERROR "${failures}")
endif()
message(STATUS "${n} IDL files of ${IDL_DIR} compile with idlc and fastddsgen")
file(REMOVE_RECURSE ${WORK_DIR})
