# Writes COUNT random QPs of the planner's shape with cfk's answers, then checks them against cvxopt.
#   cmake -DPROBLEMS=<cfk-qp-problems> -DCOUNT=N -DSEED=S -DCHECK=<check_qp_cvxopt.py> -DOUT=<file> -P check_qp_cvxopt.cmake
execute_process(COMMAND "${PROBLEMS}" ${COUNT} ${SEED} OUTPUT_FILE "${OUT}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cfk-qp-problems failed (${rc})")
endif()
execute_process(COMMAND /usr/bin/python3 "${CHECK}" "${OUT}" --min ${COUNT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the QP solver disagrees with cvxopt (see above)")
endif()
