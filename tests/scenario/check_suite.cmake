# The short randomised suite: zero episodes with exact contact for the cfk planner, while the
# baseline without avoidance collides in a substantial share of the same episodes.
#   cmake -DSUITE=<cfk-suite> -DEPISODES=50 -DJSON=<file> -P check_suite.cmake
execute_process(COMMAND "${SUITE}" --episodes ${EPISODES} --planners cfk,none --json "${JSON}" --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cfk-suite failed (${rc})")
endif()
file(READ "${JSON}" json)
string(JSON cfk_contacts GET "${json}" families 0 planners 0 contact_episodes)
string(JSON none_contacts GET "${json}" families 0 planners 1 contact_episodes)
if(NOT cfk_contacts EQUAL 0)
  message(FATAL_ERROR "cfk planner: ${cfk_contacts} of ${EPISODES} episodes with exact contact")
endif()
math(EXPR tenth "${EPISODES} / 10")
if(none_contacts LESS tenth)
  message(FATAL_ERROR "the baseline collided in only ${none_contacts} episodes: the suite is not a real test")
endif()
