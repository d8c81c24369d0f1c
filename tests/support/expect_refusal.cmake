# Runs a program that must refuse what it is given: a non-zero exit and a message matching EXPECT.
#   cmake "-DCOMMAND=<program>|<arg>|..." "-DEXPECT=<regex>" -P expect_refusal.cmake
string(REPLACE "|" ";" COMMAND "${COMMAND}")
execute_process(COMMAND ${COMMAND} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
message(STATUS "exit ${rc}\n${out}${err}")
if(rc EQUAL 0)
  message(FATAL_ERROR "the program accepted it (exit 0)")
endif()
if(NOT "${out}${err}" MATCHES "${EXPECT}")
  message(FATAL_ERROR "its message does not match '${EXPECT}'")
endif()
