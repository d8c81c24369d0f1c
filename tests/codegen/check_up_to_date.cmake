# Regenerates a generated file into the build tree and fails if it differs from the checked-in one.
#   cmake -DCODEGEN=<exe> -DSOURCE_DIR=<repo> -DOUT=<file> -DARGS=<|-separated> -DCHECKED_IN=<rel path> -P ...
# When ARGS has --urdf, the header must also carry that input's SHA-256.
string(REPLACE "|" ";" ARGS "${ARGS}")
get_filename_component(out_dir "${OUT}" DIRECTORY)
file(MAKE_DIRECTORY "${out_dir}")
execute_process(COMMAND "${CODEGEN}" ${ARGS} --out "${OUT}" WORKING_DIRECTORY "${SOURCE_DIR}"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cfk-codegen failed (${rc}): ${err}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" -E compare_files "${OUT}" "${SOURCE_DIR}/${CHECKED_IN}"
                RESULT_VARIABLE differs)
if(differs)
  message(FATAL_ERROR "${CHECKED_IN} is out of date with its source: run "
                      "`cmake --build --preset host --target regenerate` and commit the result")
endif()

# The hash in the header is the input's SHA-256, computed independently by CMake.
list(FIND ARGS --urdf i)
if(i EQUAL -1)
  message(STATUS "${CHECKED_IN} is up to date")
  return()
endif()
math(EXPR i "${i} + 1")
list(GET ARGS ${i} urdf)
file(SHA256 "${SOURCE_DIR}/${urdf}" expected)
file(READ "${OUT}" header)
if(NOT header MATCHES "Input SHA-256: ${expected}")
  message(FATAL_ERROR "header does not carry the input's SHA-256 ${expected}")
endif()
message(STATUS "${CHECKED_IN} is up to date (input SHA-256 ${expected})")
