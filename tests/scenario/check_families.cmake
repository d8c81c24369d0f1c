# The first episodes of every scenario family (issue 19) for the cfk planner and the baseline, the
# avoidability oracle judging each of cfk's exact-contact episodes:
#   - the baseline is struck in most of them (the family is a real test);
#   - cfk has no exact contact the oracle calls avoidable, except in the families named in SHORT
#     (known to fall short, README "Known limits"), where at most SHORT_MAX such episodes are allowed.
#   cmake -DSUITE=<cfk-suite> -DEPISODES=20 -DJSON=<file> -DSHORT=near_torso|person -DSHORT_MAX=1 [-DROBOT=panda]
#         -P check_families.cmake
cmake_policy(SET CMP0057 NEW)  # if(IN_LIST)
string(REPLACE "|" ";" SHORT "${SHORT}")
if(NOT ROBOT)
  set(ROBOT baxter)
endif()
execute_process(COMMAND "${SUITE}" --family all --episodes ${EPISODES} --planners cfk,none --oracle cfk --json "${JSON}"
                        --quiet --robot ${ROBOT}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cfk-suite failed (${rc})")
endif()
file(READ "${JSON}" json)
string(JSON families LENGTH "${json}" families)
math(EXPR last "${families} - 1")
set(failed "")
foreach(i RANGE ${last})
  string(JSON family GET "${json}" families ${i} family)
  string(JSON cfk_contacts GET "${json}" families ${i} planners 0 contact_episodes)
  string(JSON avoidable GET "${json}" families ${i} planners 0 oracle avoidable_contact_episodes)
  string(JSON none_contacts GET "${json}" families ${i} planners 1 contact_episodes)
  message(STATUS "${family}: cfk ${cfk_contacts} exact-contact episodes of ${EPISODES}, ${avoidable} of them avoidable; "
                 "the baseline ${none_contacts}")
  if(family STREQUAL "crossing")
    math(EXPR least "${EPISODES} / 10")  # the crossing suite's objects miss the arms more often
  else()
    math(EXPR least "${EPISODES} * 3 / 4")
  endif()
  if(none_contacts LESS least)
    list(APPEND failed "${family}: the baseline was struck in only ${none_contacts} episodes (< ${least})")
  endif()
  set(allowed 0)
  if(family IN_LIST SHORT)
    set(allowed ${SHORT_MAX})
  endif()
  if(avoidable GREATER allowed)
    list(APPEND failed "${family}: ${avoidable} exact-contact episodes the oracle calls avoidable (allowed ${allowed})")
  endif()
endforeach()
if(failed)
  string(REPLACE ";" "\n  " failed "${failed}")
  message(FATAL_ERROR "families:\n  ${failed}")
endif()
