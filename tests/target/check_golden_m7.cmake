# Runs the Cortex-M7 golden-workload image twice under QEMU with -icount shift=0 and checks:
# both runs print exactly the same (setpoints and every cycle's SysTick cost: deterministic), the
# run completed, and the most expensive cycle stays within the budget the image derives from
# worst_case_work() and its measured unit costs. Leaves the first run's output in OUT.
#   cmake -DQEMU=<|-separated command> -DIMAGE=<elf> -DOUT=<file> -P check_golden_m7.cmake
string(REPLACE "|" ";" QEMU "${QEMU}")
foreach(run 1 2)
  execute_process(COMMAND ${QEMU} ${IMAGE} RESULT_VARIABLE rc OUTPUT_VARIABLE out${run} ERROR_VARIABLE err TIMEOUT 900)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "run ${run}: qemu exited ${rc}: ${err}\n${out${run}}")
  endif()
endforeach()
file(WRITE "${OUT}" "${out1}")
if(NOT out1 STREQUAL out2)
  message(FATAL_ERROR "two runs under -icount differ: the cycle costs are not deterministic")
endif()
if(NOT out1 MATCHES "summary cycles ([0-9]+) max ([0-9]+) min ([0-9]+) stack ([0-9]+)")
  message(FATAL_ERROR "no summary line: the workload did not complete\n${out1}")
endif()
set(cycles ${CMAKE_MATCH_1})
set(max ${CMAKE_MATCH_2})
set(min ${CMAKE_MATCH_3})
set(stack ${CMAKE_MATCH_4})
string(REGEX MATCH "budget ([0-9]+)" _ "${out1}")
set(budget ${CMAKE_MATCH_1})
string(REGEX MATCH "calibrate ([0-9]+) ([0-9]+)" _ "${out1}")
set(calibrate_instructions ${CMAKE_MATCH_1})
set(calibrate_ticks ${CMAKE_MATCH_2})
math(EXPR per_tick_x100 "100 * ${calibrate_instructions} / ${calibrate_ticks}")
if(cycles LESS 200)
  message(FATAL_ERROR "the workload has ${cycles} cycles, fewer than 200")
endif()
if(max GREATER budget)
  message(FATAL_ERROR "the costliest cycle, ${max} ticks, exceeds the worst-case budget ${budget} ticks")
endif()
math(EXPR ratio_x100 "100 * ${max} / ${min}")
# The cfk planner's targets on this workload (issue 12; the counts are deterministic, so they are
# budgets, not timings): the costliest cycle at most MAX_INSTRUCTIONS, at most MAX_RATIO_X100 / 100
# times the cheapest.
math(EXPR max_instructions "${max} * ${calibrate_instructions} / ${calibrate_ticks}")
if(DEFINED MAX_INSTRUCTIONS AND max_instructions GREATER MAX_INSTRUCTIONS)
  message(FATAL_ERROR "the costliest cycle is ${max_instructions} instructions, over the budget of ${MAX_INSTRUCTIONS}")
endif()
if(DEFINED MAX_RATIO_X100 AND ratio_x100 GREATER MAX_RATIO_X100)
  message(FATAL_ERROR "the costliest cycle is ${ratio_x100}/100 times the cheapest, over ${MAX_RATIO_X100}/100")
endif()
message(STATUS "${cycles} cycles, identical in two runs; cost per cycle max ${max} / min ${min} ticks (max ${max_instructions} instructions) "
               "(max/min ${ratio_x100}/100), budget ${budget} ticks; ${per_tick_x100}/100 instructions a tick; "
               "stack ${stack} bytes")
