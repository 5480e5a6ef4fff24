# Runs EXE with ARGS (a ;-list) and checks: exit code 2, output matching REGEX, and nothing
# written at OUT (the --out folder or file the command was given).
file(REMOVE_RECURSE "${OUT}")
execute_process(COMMAND ${EXE} ${ARGS} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT "${rc}" STREQUAL "2")
  message(FATAL_ERROR "exit code ${rc}, expected 2")
endif()
if(REGEX AND NOT "${out}${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "output does not match '${REGEX}'")
endif()
if(EXISTS "${OUT}")
  message(FATAL_ERROR "bad input wrote ${OUT}")
endif()
