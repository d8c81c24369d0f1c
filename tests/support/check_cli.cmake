# Every program keeps the command-line conventions of hal/linux/cli.hpp:
#   cmake -DPROGRAM=<path> -DNAME=<program name> [-DPOSITIONAL=<a first argument>] -P check_cli.cmake
# --help: usage on stdout, exit 0; --version: "NAME VERSION", exit 0; an unknown option: the
# reason and the usage on stderr, exit 2.
execute_process(COMMAND "${PROGRAM}" --help RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^usage: ${NAME}")
  message(FATAL_ERROR "${NAME} --help: exit ${rc}, stdout '${out}', stderr '${err}' (want usage on stdout, exit 0)")
endif()
execute_process(COMMAND "${PROGRAM}" --version RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^${NAME} [0-9]+\\.[0-9]+\\.[0-9]+")
  message(FATAL_ERROR "${NAME} --version: exit ${rc}, stdout '${out}' (want '${NAME} VERSION', exit 0)")
endif()
execute_process(COMMAND "${PROGRAM}" ${POSITIONAL} --no-such-option RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "unknown option '--no-such-option'" OR NOT err MATCHES "usage: ${NAME}")
  message(FATAL_ERROR "${NAME} --no-such-option: exit ${rc}, stderr '${err}' (want the reason and the usage, exit 2)")
endif()
execute_process(COMMAND "${PROGRAM}" --no-such-option RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "${NAME} with an option first: exit ${rc}, stderr '${err}' (want exit 2)")
endif()
message(STATUS "${NAME}: --help, --version and an unknown option as cli.hpp says")
