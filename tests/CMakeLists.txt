# Test groups (ctest labels): unit, oracle, codegen, embedded, lint (clang-tidy), ...; every test also carries its
# preset's name as a label and a name prefix ("host/unit.test_kinematics"). Run one group with
#   ctest --preset host -L oracle

# cfk_add_test(<group> <name> COMMAND ...): registers "<preset>/<group>.<name>"; the full name is
# left in CFK_LAST_TEST for further properties.
function(cfk_add_test group name)
  set(full "${CFK_PRESET}/${group}.${name}")
  add_test(NAME ${full} ${ARGN})
  set_tests_properties(${full} PROPERTIES LABELS "${group};${CFK_PRESET}")
  set(CFK_LAST_TEST ${full} PARENT_SCOPE)
endfunction()

# --- Embedded discipline on every target: the firmware library references no allocator ----------
add_library(cfk_nm_canary STATIC embedded/nm_canary.cpp)
function(cfk_add_symbol_check name library)
  cfk_add_test(embedded ${name}
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:${library}>
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embedded/check_no_alloc_symbols.cmake)
  if(ARGN)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES ${ARGN})
  endif()
endfunction()
cfk_add_symbol_check(firmware_links_no_allocator cfk_firmware)
cfk_add_symbol_check(symbol_check_catches_canary cfk_nm_canary
  PASS_REGULAR_EXPRESSION "forbidden symbol.*malloc")

# --- The golden workload on the Cortex-M7 image, under QEMU with -icount (deterministic) --------
# The workload is recorded by the host preset (cfk-record-workload); build that first (tools/test does).
set(CFK_HOST_BUILD_DIR "${PROJECT_SOURCE_DIR}/build/host" CACHE PATH "The host preset's build, for parity tests")
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  # cfk_m7_workload_image(<target> <workload.bin>): the golden-workload program with <workload.bin>
  # linked into flash.
  function(cfk_m7_workload_image target workload_file)
    add_executable(${target} ${ARGN} target/golden_workload.cpp ${CFK_M7_WORKLOAD_ASM})
    target_compile_definitions(${target} PRIVATE CFK_TARGET_M7 "CFK_WORKLOAD_FILE=\"${workload_file}\"")
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>)
    target_link_libraries(${target} PRIVATE cfk_firmware)
    cfk_m7_image(${target})
  endfunction()
  set(qemu qemu-system-arm -machine mps2-an500 -cpu cortex-m7 -nographic -icount shift=0
           -semihosting-config enable=on,target=native -kernel)
  string(REPLACE ";" "|" qemu "${qemu}")

  set(workload "${CFK_HOST_BUILD_DIR}/tests/golden_workload.bin")
  if(NOT EXISTS "${workload}" AND CFK_REQUIRE_HOST_BUILD)
    message(FATAL_ERROR "${workload} is missing: build the host preset first (CFK_REQUIRE_HOST_BUILD is ON, "
                        "so the golden workload's tests may not be left out)")
  endif()
  if(EXISTS "${workload}")
    # Issue 12's bound on the costliest cycle (2 M instructions); the ratio to the cheapest is issue 19's
    # 3.0 (anticipation widens the neighbour region of what moves fast: more rows in some cycles).
    cfk_m7_workload_image(cfk-golden-m7 "${workload}")
    set_source_files_properties(${CFK_M7_WORKLOAD_ASM} PROPERTIES OBJECT_DEPENDS "${workload}")
    cfk_add_test(target golden_workload_m7
      COMMAND ${CMAKE_COMMAND} "-DQEMU=${qemu}" -DIMAGE=$<TARGET_FILE:cfk-golden-m7>
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/golden_m7.txt -DMAX_INSTRUCTIONS=2000000 -DMAX_RATIO_X100=300
              -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_golden_m7.cmake)
    cfk_add_test(target golden_parity_with_host
      COMMAND ${CMAKE_COMMAND} -DHOST_PROGRAM=${CFK_HOST_BUILD_DIR}/tests/cfk-golden-host -DWORKLOAD=${workload}
              -DREQUIRE_HOST=${CFK_REQUIRE_HOST_BUILD}
              -DTARGET_OUTPUT=${CMAKE_CURRENT_BINARY_DIR}/golden_m7.txt
              -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_golden_parity.cmake)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES DEPENDS cortex-m7/target.golden_workload_m7 SKIP_REGULAR_EXPRESSION "SKIPPED:")
    # Issue 19's targets on the workload where the rows cannot always hold and the evasion search runs
    # (hard_walk_in_and_throws, both arms + 3 obstacles, the paper sphere set as Table I): the costliest
    # cycle at most 0.35 M instructions and 3.0 x the cheapest, within the formula's budget, deterministic.
    set(evasion_workload "${CFK_HOST_BUILD_DIR}/tests/workloads/evasion_2arms_3obstacles-cfk.bin")
    if(EXISTS "${evasion_workload}")
      cfk_m7_workload_image(cfk-evasion-m7 "${evasion_workload}")
      target_compile_definitions(cfk-evasion-m7 PRIVATE CFK_QUIET_SETPOINTS)
      cfk_add_test(target evasion_workload_m7
        COMMAND ${CMAKE_COMMAND} "-DQEMU=${qemu}" -DIMAGE=$<TARGET_FILE:cfk-evasion-m7>
                -DOUT=${CMAKE_CURRENT_BINARY_DIR}/evasion_m7.txt -DMAX_INSTRUCTIONS=350000 -DMAX_RATIO_X100=300
                -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_golden_m7.cmake)
    elseif(CFK_REQUIRE_HOST_BUILD)
      message(FATAL_ERROR "${evasion_workload} is missing: build the host preset first")
    endif()
    # Per robot type (issue 20): a Panda controller's costliest cycle at most 0.15 M instructions (the
    # iiwa's the same bound), deterministic, within the formula's budget, and bit-identical to the host.
    foreach(typed panda iiwa14)
      set(model_workload "${CFK_HOST_BUILD_DIR}/tests/workloads/model_${typed}-cfk.bin")
      if(EXISTS "${model_workload}")
        cfk_m7_workload_image(cfk-${typed}-m7 "${model_workload}")
        cfk_add_test(target ${typed}_workload_m7
          COMMAND ${CMAKE_COMMAND} "-DQEMU=${qemu}" -DIMAGE=$<TARGET_FILE:cfk-${typed}-m7>
                  -DOUT=${CMAKE_CURRENT_BINARY_DIR}/${typed}_m7.txt -DMAX_INSTRUCTIONS=150000
                  -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_golden_m7.cmake)
        cfk_add_test(target ${typed}_parity_with_host
          COMMAND ${CMAKE_COMMAND} -DHOST_PROGRAM=${CFK_HOST_BUILD_DIR}/tests/cfk-golden-host -DWORKLOAD=${model_workload}
                  -DREQUIRE_HOST=${CFK_REQUIRE_HOST_BUILD} -DTARGET_OUTPUT=${CMAKE_CURRENT_BINARY_DIR}/${typed}_m7.txt
                  -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_golden_parity.cmake)
        set_tests_properties(${CFK_LAST_TEST} PROPERTIES DEPENDS cortex-m7/target.${typed}_workload_m7
                             SKIP_REGULAR_EXPRESSION "SKIPPED:")
        cfk_add_test(target ${typed}_memory_budget
          COMMAND ${PROJECT_SOURCE_DIR}/tools/size-report $<TARGET_FILE:cfk-${typed}-m7>
                  --stack-from ${CMAKE_CURRENT_BINARY_DIR}/${typed}_m7.txt --check)
        set_tests_properties(${CFK_LAST_TEST} PROPERTIES DEPENDS cortex-m7/target.${typed}_workload_m7)
      elseif(CFK_REQUIRE_HOST_BUILD)
        message(FATAL_ERROR "${model_workload} is missing: build the host preset first")
      endif()
    endforeach()
    cfk_add_test(target memory_budget
      COMMAND ${PROJECT_SOURCE_DIR}/tools/size-report $<TARGET_FILE:cfk-golden-m7> --stack-from ${CMAKE_CURRENT_BINARY_DIR}/golden_m7.txt
              --check)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES DEPENDS cortex-m7/target.golden_workload_m7)
  else()
    cfk_add_test(target golden_workload_m7 COMMAND ${CMAKE_COMMAND} -E echo
                 "skipped: no ${workload}; build the host preset first (tools/test does)")
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  endif()
  # tools/bench cycles: one image per recorded Table I workload, built only on request.
  file(GLOB bench_workloads "${CFK_HOST_BUILD_DIR}/tests/workloads/*.bin")
  set(bench_images "")
  foreach(w IN LISTS bench_workloads)
    get_filename_component(name "${w}" NAME_WE)
    cfk_m7_workload_image(cfk-cycles-${name}-m7 "${w}" EXCLUDE_FROM_ALL)
    target_compile_definitions(cfk-cycles-${name}-m7 PRIVATE CFK_QUIET_SETPOINTS)
    list(APPEND bench_images cfk-cycles-${name}-m7)
  endforeach()
  if(bench_images)
    add_custom_target(bench_images DEPENDS ${bench_images})
  endif()
endif()

if(CFK_FIRMWARE_ONLY)
  return()
endif()

# --- GoogleTest programs (host and aarch64-linux; the latter through qemu-aarch64) -------------
find_package(GTest REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_library(CFK_KDL_PARSER_LIBRARY kdl_parser)

add_library(cfk_test_support STATIC support/fixtures.cpp support/kdl_oracle.cpp)
target_include_directories(cfk_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_compile_definitions(cfk_test_support PUBLIC CFK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(cfk_test_support PUBLIC cfk_firmware GTest::gtest_main ${orocos_kdl_LIBRARIES}
                      urdfdom::urdfdom_model)

# cfk_gtest(<name> LABEL <label> SOURCES <src...> [LIBS <lib...>])
function(cfk_gtest name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE cfk_test_support ${T_LIBS})
  cfk_add_test(${T_LABEL} ${name} COMMAND ${name})
  set(CFK_LAST_TEST ${CFK_LAST_TEST} PARENT_SCOPE)
endfunction()

cfk_gtest(test_kinematics LABEL unit SOURCES unit/test_kinematics.cpp)
cfk_gtest(test_trig LABEL unit SOURCES unit/test_trig.cpp)
cfk_gtest(test_fixed_vector LABEL unit SOURCES unit/test_fixed_vector.cpp)
cfk_gtest(test_ik LABEL unit SOURCES unit/test_ik.cpp)
cfk_gtest(test_rvo LABEL unit SOURCES unit/test_rvo.cpp)
cfk_gtest(test_qp LABEL unit SOURCES unit/test_qp.cpp)
cfk_gtest(test_spheres LABEL unit SOURCES unit/test_spheres.cpp)
cfk_gtest(test_controller LABEL unit SOURCES unit/test_controller.cpp)
cfk_gtest(test_cfk_planner LABEL unit SOURCES unit/test_cfk_planner.cpp)
cfk_gtest(test_proto LABEL unit SOURCES unit/test_proto.cpp)
cfk_gtest(test_time LABEL unit SOURCES unit/test_time.cpp)
cfk_gtest(test_bus_inputs LABEL unit SOURCES unit/test_bus_inputs.cpp)
cfk_gtest(test_cycle_follower LABEL unit SOURCES unit/test_cycle_follower.cpp LIBS cfk_scenario)
cfk_gtest(test_cell LABEL unit SOURCES unit/test_cell.cpp)
cfk_gtest(test_no_allocation LABEL embedded SOURCES embedded/test_no_allocation.cpp LIBS cfk_allocation_count)
cfk_gtest(test_fk_kdl LABEL oracle SOURCES oracle/test_fk_kdl.cpp)
if(CFK_KDL_PARSER_LIBRARY AND NOT CMAKE_CROSSCOMPILING)
  target_compile_definitions(test_fk_kdl PRIVATE CFK_HAVE_KDL_PARSER)
  target_link_libraries(test_fk_kdl PRIVATE ${CFK_KDL_PARSER_LIBRARY})
endif()
cfk_gtest(test_reference_urdf LABEL oracle SOURCES oracle/test_reference_urdf.cpp)
set_tests_properties(${CFK_LAST_TEST} PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# --- Cross-target parity: the same IK results, bit for bit, as the host build -------------------
add_executable(cfk-ik-digest target/ik_digest.cpp)
target_link_libraries(cfk-ik-digest PRIVATE cfk_test_support)
add_executable(cfk-golden-host target/golden_workload.cpp)
target_link_libraries(cfk-golden-host PRIVATE cfk_firmware)
if(TARGET cfk_episode)
  add_executable(cfk-record-workload target/record_workload.cpp)
  target_link_libraries(cfk-record-workload PRIVATE cfk_episode)
  # 300 cycles of the two-arm pick and place from cycle 510, where the arms avoid the sphere.
  add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/golden_workload.bin
    COMMAND cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/pick_and_place_two_arms.json
            ${CMAKE_CURRENT_BINARY_DIR}/golden_workload.bin --from 510 --cycles 300
    DEPENDS cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/pick_and_place_two_arms.json VERBATIM)
  add_custom_target(golden_workload ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/golden_workload.bin)
  # tools/bench cycles: every Table I environment recorded whole, and the replay under callgrind.
  set(bench_workloads "")
  foreach(name 1arm_1obstacle 2arms 2arms_1obstacle 2arms_2obstacles 2arms_3obstacles 2baxters 3baxters)
    foreach(planner paper cfk)
      set(out ${CMAKE_CURRENT_BINARY_DIR}/workloads/table1_${name}-${planner}.bin)
      add_custom_command(OUTPUT ${out}
        COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/workloads
        COMMAND cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/table1_${name}.json ${out} --from 0 --cycles 0
                --planner ${planner}
        DEPENDS cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/table1_${name}.json VERBATIM)
      list(APPEND bench_workloads ${out})
    endforeach()
  endforeach()
  # ... and the evasion row: both arms + 3 obstacles where the rows cannot always hold (the paper sphere set), the cfk planner.
  set(out ${CMAKE_CURRENT_BINARY_DIR}/workloads/evasion_2arms_3obstacles-cfk.bin)
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/workloads
    COMMAND cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/hard_walk_in_and_throws.json ${out} --from 0 --cycles 0
            --planner cfk
    DEPENDS cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/hard_walk_in_and_throws.json VERBATIM)
  list(APPEND bench_workloads ${out})
  add_custom_target(evasion_workload ALL DEPENDS ${out})  # the cortex-m7 preset's target.evasion_workload_m7 replays it
  # ... and one workload per other robot type: its pick and place whole, one arm, the cfk planner
  # (the cortex-m7 preset's target.<type>_workload_m7 and target.<type>_parity_with_host).
  set(model_workloads "")
  foreach(typed panda iiwa14)
    set(out ${CMAKE_CURRENT_BINARY_DIR}/workloads/model_${typed}-cfk.bin)
    add_custom_command(OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/workloads
      COMMAND cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/${typed}_pick_and_place.json ${out} --from 0
              --cycles 0 --planner cfk
      DEPENDS cfk-record-workload ${PROJECT_SOURCE_DIR}/host_sim/scenarios/${typed}_pick_and_place.json VERBATIM)
    list(APPEND bench_workloads ${out})
    list(APPEND model_workloads ${out})
  endforeach()
  add_custom_target(model_workloads ALL DEPENDS ${model_workloads})
  add_custom_target(bench_workloads DEPENDS ${bench_workloads})
  find_path(CFK_CALLGRIND_INCLUDE valgrind/callgrind.h)
  if(CFK_CALLGRIND_INCLUDE)
    add_executable(cfk-cycle-count EXCLUDE_FROM_ALL target/golden_workload.cpp)
    target_compile_definitions(cfk-cycle-count PRIVATE CFK_CALLGRIND CFK_QUIET_SETPOINTS)
    target_link_libraries(cfk-cycle-count PRIVATE cfk_firmware)
  endif()
endif()
if(CMAKE_CROSSCOMPILING)
  string(REPLACE ";" "|" emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
  cfk_add_test(target ik_parity_with_host
    COMMAND ${CMAKE_COMMAND} -DHOST_PROGRAM=${CFK_HOST_BUILD_DIR}/tests/cfk-ik-digest -DREQUIRE_HOST=${CFK_REQUIRE_HOST_BUILD}
            "-DTARGET_COMMAND=${emulator}|$<TARGET_FILE:cfk-ik-digest>"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_parity.cmake)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES SKIP_RETURN_CODE 77 SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# --- The planner's QP solver against cvxopt (host only: Debian's python3-cvxopt) -----------------
if(TARGET cfk_json AND NOT CMAKE_CROSSCOMPILING)
  add_executable(cfk-qp-problems oracle/qp_problems.cpp)
  target_link_libraries(cfk-qp-problems PRIVATE cfk_firmware cfk_json)
  cfk_add_test(oracle qp_against_cvxopt
    COMMAND ${CMAKE_COMMAND} -DPROBLEMS=$<TARGET_FILE:cfk-qp-problems> -DCOUNT=12000 -DSEED=2026
            -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/oracle/check_qp_cvxopt.py -DOUT=${CMAKE_CURRENT_BINARY_DIR}/qp_problems.jsonl
            -P ${CMAKE_CURRENT_SOURCE_DIR}/oracle/check_qp_cvxopt.cmake)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 900)
endif()

# --- Motion-quality metrics of every runner's summary ---------------------------------------------
if(TARGET cfk_motion)
  cfk_gtest(test_motion LABEL unit SOURCES unit/test_motion.cpp LIBS cfk_motion)
  cfk_gtest(test_histogram LABEL unit SOURCES unit/test_histogram.cpp LIBS cfk_motion)
endif()

# --- Scenarios and the kinematic runner (host only) -------------------------------------------
if(TARGET cfk-run)
  cfk_gtest(test_scenario LABEL scenario SOURCES scenario/test_scenario.cpp LIBS cfk_scenario)
  cfk_gtest(test_hand_over LABEL scenario SOURCES scenario/test_hand_over.cpp LIBS cfk_episode)
  target_compile_definitions(test_hand_over PRIVATE CFK_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/host_sim/scenarios")
  # cfk_add_run_check(<name> <scenario> [VAR=VALUE ...]): cfk-run's summary against expectations.
  function(cfk_add_run_check name scenario)
    set(defs "")
    foreach(d IN LISTS ARGN)
      list(APPEND defs "-D${d}")
    endforeach()
    cfk_add_test(scenario ${name}
      COMMAND ${CMAKE_COMMAND} -DRUN=$<TARGET_FILE:cfk-run> -DSCENARIO=${PROJECT_SOURCE_DIR}/host_sim/scenarios/${scenario}.json
              -DSUMMARY=${CMAKE_CURRENT_BINARY_DIR}/${name}.summary.json ${defs} -P ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_run.cmake)
  endfunction()
  cfk_add_run_check(pick_and_place_right pick_and_place_right EXPECT_CONTACTS=0 EXPECT_COLLISIONS=0 EXPECT_GOAL=true MAX_REVERSALS=0.5)
  cfk_add_run_check(pick_and_place_two_arms pick_and_place_two_arms EXPECT_CONTACTS=0 EXPECT_COLLISIONS=0 EXPECT_GOAL=true MAX_REVERSALS=0.5)
  # Holding still avoids (issue 12): an untasked arm, and an arm whose target is refused, each struck at by a sphere.
  cfk_add_run_check(hold_untasked_arm hold_untasked_arm EXPECT_CONTACTS=0 EXPECT_GOAL=true HELD_ARM=1)
  cfk_add_run_check(hold_refused_target hold_refused_target EXPECT_CONTACTS=0 HELD_ARM=1 EXPECT_EXIT=1
                    "EXPECT_STDERR=arm 1 \\(robot 0 right\\): target refused from t = 0.00 s.*target_out_of_reach")
  # The project's own hard cases (README "Hard cases"): no contact, every goal, smooth, each time.
  foreach(hard arms_crossing close_pass fast_obstacle three_at_once wall_in_the_way two_baxters_facing thrown_2mps
               head_on_pass walk_in_and_throws)
    cfk_add_run_check(hard_${hard} hard_${hard} EXPECT_CONTACTS=0 EXPECT_GOAL=true MAX_REVERSALS=0.5)
  endforeach()
  # Three objects at 2.5 m/s at both grippers: dodging them reverses joints (0.58 per joint and s, the
  # baseline 0.39); contacts and goals are asserted, the reversals reported (README "Hard cases").
  cfk_add_run_check(hard_thrown_both_arms hard_thrown_both_arms EXPECT_CONTACTS=0 EXPECT_GOAL=true)
  cfk_add_run_check(hard_held_arms_struck hard_held_arms_struck EXPECT_CONTACTS=0 HELD_ARM=0 MAX_REVERSALS=0.5)
  # The other robot types (issue 20): one arm each, a mixed cell, a hand-over.
  foreach(typed panda_pick_and_place iiwa14_pick_and_place cell_baxter_two_pandas hand_over_iiwa_panda)
    cfk_add_run_check(${typed} ${typed} EXPECT_CONTACTS=0 EXPECT_COLLISIONS=0 EXPECT_GOAL=true MAX_REVERSALS=0.5)
    cfk_add_run_check(${typed}_baseline_collides ${typed} PLANNER=none MIN_CONTACTS=10)
  endforeach()
  cfk_add_run_check(pick_and_place_right_baseline_collides pick_and_place_right PLANNER=none MIN_CONTACTS=10)
  cfk_add_run_check(pick_and_place_two_arms_baseline_collides pick_and_place_two_arms PLANNER=none MIN_CONTACTS=10)
  if(NOT CFK_SANITIZE)  # 20 s here, minutes under the sanitizers; the plain build is the one that counts
    cfk_add_test(scenario suite_50_episodes
      COMMAND ${CMAKE_COMMAND} -DSUITE=$<TARGET_FILE:cfk-suite> -DEPISODES=50 -DJSON=${CMAKE_CURRENT_BINARY_DIR}/suite50.json
              -P ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_suite.cmake)
  endif()
  # The avoidability oracle on cases whose answer is known (issue 19).
  cfk_gtest(test_avoidability LABEL oracle SOURCES oracle/test_avoidability.cpp LIBS cfk_oracle cfk_exact_clearance)
  if(NOT CFK_SANITIZE)  # about 2 minutes plain
    # Issue 19: the first 20 episodes of every family, the oracle on cfk's contacts. near_torso and
    # person fall short of "none avoidable" (README "Known limits"): at most one each.
    cfk_add_test(scenario families_20_episodes
      COMMAND ${CMAKE_COMMAND} -DSUITE=$<TARGET_FILE:cfk-suite> -DEPISODES=20 -DJSON=${CMAKE_CURRENT_BINARY_DIR}/families20.json
              "-DSHORT=near_torso|person" -DSHORT_MAX=1 -P ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_families.cmake)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 900)
    # The same families per robot type (issue 20; pass_on needs two arms): the Panda falls short in
    # near_torso and person as Baxter does (README "Known limits"), the iiwa in none.
    cfk_add_test(scenario families_20_episodes_panda
      COMMAND ${CMAKE_COMMAND} -DSUITE=$<TARGET_FILE:cfk-suite> -DEPISODES=20 -DROBOT=panda
              -DJSON=${CMAKE_CURRENT_BINARY_DIR}/families20_panda.json "-DSHORT=near_torso|person" -DSHORT_MAX=1
              -P ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_families.cmake)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 900)
    cfk_add_test(scenario families_20_episodes_iiwa14
      COMMAND ${CMAKE_COMMAND} -DSUITE=$<TARGET_FILE:cfk-suite> -DEPISODES=20 -DROBOT=iiwa14
              -DJSON=${CMAKE_CURRENT_BINARY_DIR}/families20_iiwa14.json -P ${CMAKE_CURRENT_SOURCE_DIR}/scenario/check_families.cmake)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 900)
  endif()
  cfk_add_test(scenario cfk_run_refuses_an_unknown_robot_type
    COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:cfk-run>|${CMAKE_CURRENT_SOURCE_DIR}/hal/unknown_robot_type_scenario.json"
            "-DEXPECT=field 'robots.0..type': 'ur5e' is not a robot type this build has"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/expect_refusal.cmake)
  # Six robots cannot share one bus: cfk-config refuses to write that cell on CAN, and says how.
  cfk_add_test(scenario cfk_config_refuses_six_robots_on_one_bus
    COMMAND ${CMAKE_COMMAND}
            "-DCOMMAND=$<TARGET_FILE:cfk-config>|${PROJECT_SOURCE_DIR}/host_sim/scenarios/cell_six_baxters.json|--transport|can"
            "-DEXPECT=a cell on one CAN bus holds at most 3 robots .*transport.*dds"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/expect_refusal.cmake)
  cfk_add_test(scenario cfk_run_rejects_a_bad_file COMMAND cfk-run ${CMAKE_CURRENT_SOURCE_DIR}/scenario/does-not-exist.json)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "cfk-run: error: .*cannot open file")
endif()

# --- The benchmark scripts: a run that failed is no figure -----------------------------------------
if(NOT CMAKE_CROSSCOMPILING)
  # The format check tools/test runs first finds a badly formatted file (written into the build tree,
  # under the repository's .clang-format).
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/format_canary.cpp "int  main( ){return 0;}\n")
  cfk_add_test(unit format_check_catches_a_finding
    COMMAND ${PROJECT_SOURCE_DIR}/tools/check-format ${CMAKE_CURRENT_BINARY_DIR}/format_canary.cpp)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "format_canary.cpp:.*clang-format-violations")
  # clang-tidy over the firmware with .clang-tidy's short list (compile commands of this build); and
  # the same check finds a known finding in a canary.
  # (The host preset only: about four minutes of two cores, and the sources are the same in every preset.)
  if(CFK_PRESET STREQUAL "host")
    cfk_add_test(lint clang_tidy_firmware COMMAND ${PROJECT_SOURCE_DIR}/tools/check-tidy ${CMAKE_BINARY_DIR})
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES PROCESSORS 2)  # it runs nproc clang-tidy at once
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tidy_canary.cpp "int rounded(double x) { return static_cast<int>(x + 0.5); }\n")
    cfk_add_test(unit tidy_check_catches_a_finding
      COMMAND ${PROJECT_SOURCE_DIR}/tools/check-tidy ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tidy_canary.cpp)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES
      PASS_REGULAR_EXPRESSION "tidy_canary.cpp:.*bugprone-incorrect-roundings")
  endif()
  # Every section reference resolves inside the repository (tools/check-references), and the check
  # finds a dangling one in a canary tree.
  cfk_add_test(lint references COMMAND ${PROJECT_SOURCE_DIR}/tools/check-references)
  string(ASCII 194 167 section_sign)  # U+00A7 in UTF-8, spelt so that this file holds no dangling reference
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/references_canary/a.cpp "// see firmware/DESIGN.md ${section_sign}9\n")
  cfk_add_test(unit references_check_catches_a_finding
    COMMAND ${PROJECT_SOURCE_DIR}/tools/check-references ${CMAKE_CURRENT_BINARY_DIR}/references_canary)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "a.cpp:1: firmware/DESIGN.md .+9: no file")
  # No firmware function over 80 lines (tools/check-function-size), and the check finds one.
  cfk_add_test(lint function_size COMMAND ${PROJECT_SOURCE_DIR}/tools/check-function-size)
  string(REPEAT "  x += 1;\n" 90 long_body)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/function_size_canary/firmware/x/long.cpp "int f(int x) {\n${long_body}  return x;\n}\n")
  cfk_add_test(unit function_size_check_catches_a_finding
    COMMAND ${PROJECT_SOURCE_DIR}/tools/check-function-size ${CMAKE_CURRENT_BINARY_DIR}/function_size_canary)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "long.cpp:1: 93 lines")
  # The include order (tools/check-layers), and that it finds an include that points up.
  cfk_add_test(lint layers COMMAND ${PROJECT_SOURCE_DIR}/tools/check-layers)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/layers_canary/firmware/model/up.hpp "#include \"node/controller_node.hpp\"\n")
  cfk_add_test(unit layers_check_catches_a_finding
    COMMAND ${PROJECT_SOURCE_DIR}/tools/check-layers ${CMAKE_CURRENT_BINARY_DIR}/layers_canary)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "up.hpp:1: firmware/model/ includes node/")
  # The parity check skips without a host build, and fails instead when tools/test requires one.
  cfk_add_test(target parity_check_skips_without_a_host_build
    COMMAND ${CMAKE_COMMAND} -DHOST_PROGRAM=/nonexistent/cfk-ik-digest -DTARGET_COMMAND=true
            -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_parity.cmake)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "SKIPPED:")
  cfk_add_test(target parity_check_fails_without_a_required_host_build
    COMMAND ${CMAKE_COMMAND} -DHOST_PROGRAM=/nonexistent/cfk-ik-digest -DTARGET_COMMAND=true -DREQUIRE_HOST=ON
            -P ${CMAKE_CURRENT_SOURCE_DIR}/target/check_parity.cmake)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "\\(CFK_REQUIRE_HOST_BUILD\\)")
  cfk_add_test(unit bench_realtime_checks_exit_status
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/test_bench_realtime_status.sh ${PROJECT_SOURCE_DIR})
endif()

# --- cfk-controller's start-up errors (host and aarch64, the latter through qemu-aarch64) --------
if(TARGET cfk-controller)
  set(example_config ${PROJECT_SOURCE_DIR}/hal/linux/config/one_baxter.json)
  cfk_add_test(hal controller_rejects_a_missing_config COMMAND cfk-controller ${CMAKE_CURRENT_SOURCE_DIR}/scenario/does-not-exist.json)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "cfk-controller: error: .*cannot open file")
  # A robot type the firmware is not built with: named, exit non-zero, nothing started. (The script
  # runs the program itself, so a cross build's emulator goes in front, as ctest puts it before a
  # target's own COMMAND.)
  set(emulator_prefix "")
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    string(REPLACE ";" "|" emulator_prefix "${CMAKE_CROSSCOMPILING_EMULATOR}|")
  endif()
  cfk_add_test(hal controller_refuses_an_unknown_robot_type
    COMMAND ${CMAKE_COMMAND}
            "-DCOMMAND=${emulator_prefix}$<TARGET_FILE:cfk-controller>|${CMAKE_CURRENT_SOURCE_DIR}/hal/unknown_robot_type.json"
            "-DEXPECT=field 'robots.0..type': 'ur5e' is not a robot type this build has .baxter, panda, iiwa14."
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/expect_refusal.cmake)
  # A cell over DDS has one controller per robot: without --robot it says so, exit 1, no bus opened.
  cfk_add_test(hal controller_of_a_dds_cell_needs_its_robot
    COMMAND ${CMAKE_COMMAND}
            "-DCOMMAND=${emulator_prefix}$<TARGET_FILE:cfk-controller>|${PROJECT_SOURCE_DIR}/hal/linux/config/six_baxters_dds.json"
            "-DEXPECT=a cell over DDS has one controller per robot: give --robot K"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/expect_refusal.cmake)
  # It knows no scenario: given one, it says what it is and how to make its config (exit 1).
  cfk_add_test(hal controller_refuses_a_scenario
    COMMAND cfk-controller ${PROJECT_SOURCE_DIR}/host_sim/scenarios/pick_and_place_right.json)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES
    PASS_REGULAR_EXPRESSION "this is a scenario .*not a controller config.*cfk-config")
  cfk_add_test(hal controller_names_a_missing_bus COMMAND cfk-controller ${example_config} --iface nosuchcan0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES
    PASS_REGULAR_EXPRESSION "cfk-controller: error: (socket\\(PF_CAN\\): .*tools/vcan-run|no CAN interface 'nosuchcan0')")
  # --start-timeout is a span in (0, 3600] s: 0 would give up on the drives and peers at once.
  cfk_add_test(hal controller_refuses_a_bad_start_timeout COMMAND cfk-controller ${example_config} --start-timeout 0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES
    PASS_REGULAR_EXPRESSION "--start-timeout must be more than 0 s and at most 3600 s")
  # --rate changes the period: the config's timings are checked again at the new rate.
  cfk_add_test(hal controller_checks_its_timings_at_the_rate_given COMMAND cfk-controller ${example_config} --rate 1000)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "tracker_silent': must be shorter than 120 control periods")
  cfk_gtest(test_controller_config LABEL unit SOURCES unit/test_controller_config.cpp LIBS cfk_config)
  # Cyclone DDS on the host only: under qemu-aarch64 its domain start spins at 100 % CPU after
  # opening its sockets (measured 2026-12-18; the aarch64 controller links it, README Known limits).
  if(NOT CMAKE_CROSSCOMPILING)
    cfk_gtest(test_sphere_exchange LABEL unit SOURCES unit/test_sphere_exchange.cpp LIBS cfk_dds cfk_msgs)
    cfk_gtest(test_plant_port LABEL unit SOURCES unit/test_plant_port.cpp LIBS cfk_dds cfk_msgs)
  endif()
  target_compile_definitions(test_controller_config PRIVATE CFK_EXAMPLE_CONFIG="${example_config}"
                             CFK_MIXED_CONFIG="${PROJECT_SOURCE_DIR}/hal/linux/config/baxter_two_pandas.json")
endif()
if(TARGET cfk-send)
  # A bad pose is refused before the bus is even opened.
  cfk_add_test(hal send_refuses_a_bad_number COMMAND cfk-send target left 0.5 abc 0.2 0 0 0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "Y 'abc' is not a finite number")
  cfk_add_test(hal send_refuses_a_pose_beyond_the_frame COMMAND cfk-send target right 12 0 0 0 0 0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "X = 12 m is beyond the target frame's 10 m")
  cfk_add_test(hal send_refuses_an_unknown_arm COMMAND cfk-send hold middle)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "robot 0 \\(a baxter\\) has no arm 'middle'")
  # In a mixed cell the arm is named as its model names it, and its node comes from the config.
  set(mixed_config ${PROJECT_SOURCE_DIR}/hal/linux/config/baxter_two_pandas.json)
  cfk_add_test(hal send_refuses_a_baxter_arm_on_a_panda COMMAND cfk-send hold left --robot 1 --config ${mixed_config})
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES
    PASS_REGULAR_EXPRESSION "robot 1 \\(a panda\\) has no arm 'left': its arms are 'arm'")
  cfk_add_test(hal send_finds_a_panda_arm COMMAND cfk-send hold arm --robot 2 --config ${mixed_config} --iface nosuchcan0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES
    PASS_REGULAR_EXPRESSION "cfk-send: error: (socket\\(PF_CAN\\): .*tools/vcan-run|no CAN interface 'nosuchcan0')")
  cfk_add_test(hal send_names_a_missing_bus COMMAND cfk-send hold left --iface nosuchcan0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES
    PASS_REGULAR_EXPRESSION "cfk-send: error: (socket\\(PF_CAN\\): .*tools/vcan-run|no CAN interface 'nosuchcan0')")
endif()

# --- The ODE simulator and hardware-in-the-loop over vcan (host only) ---------------------------
if(TARGET cfk-sim)
  cfk_gtest(test_ode_world LABEL sim SOURCES sim/test_ode_world.cpp LIBS cfk_ode_world)
  # Each HIL case boots its own vcan0 (User-Mode Linux where the kernel has no CAN) and runs
  # cfk-controller and cfk-sim as separate processes. Not under the sanitizers: the plain build is
  # the one that meets the bus in lockstep, and ASan's shadow memory does not fit a UML guest.
  if(NOT CFK_SANITIZE)
    foreach(hil_case one_arm two_arms kill flood flood_full_speed baseline_collides busload cell cell_peer_killed hold
                     tracker_latency tracker_killed task_killed cfk_send busload_tracker
                     realtime_late_start thrown head_on_pass counters_wrap mixed_cell hand_over)
      cfk_add_test(hil ${hil_case}
        COMMAND ${PROJECT_SOURCE_DIR}/tools/vcan-run /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hil/hil.py ${hil_case}
                --build ${PROJECT_BINARY_DIR} --scenarios ${PROJECT_SOURCE_DIR}/host_sim/scenarios
                --out ${CMAKE_CURRENT_BINARY_DIR}/hil)
      set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 900)
      # The bus-level fault cases (a controller killed, a flood, a peer killed) are also `faults`.
      if(hil_case MATCHES "^(kill|flood|flood_full_speed|cell_peer_killed|tracker_killed|task_killed)$")
        set_tests_properties(${CFK_LAST_TEST} PROPERTIES LABELS "hil;faults;${CFK_PRESET}")
      endif()
    endforeach()
    # A cell beyond one bus (issue 21): a bus per robot, the controllers meeting over DDS on the
    # guest's loopback.
    foreach(hil_case dds_cell:3 dds_six_robots:6 dds_peer_killed:3 dds_ros2:3 dds_secure:3 dds_partition:3)
      string(REPLACE ":" ";" parts ${hil_case})
      list(GET parts 0 name)
      list(GET parts 1 buses)
      cfk_add_test(hil ${name}
        COMMAND ${CMAKE_COMMAND} -E env CFK_VCAN_BUSES=${buses}
                ${PROJECT_SOURCE_DIR}/tools/vcan-run /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hil/hil.py ${name}
                --build ${PROJECT_BINARY_DIR} --scenarios ${PROJECT_SOURCE_DIR}/host_sim/scenarios
                --out ${CMAKE_CURRENT_BINARY_DIR}/hil)
      set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 900)
      if(name MATCHES "^(dds_peer_killed|dds_secure|dds_partition)$")
        set_tests_properties(${CFK_LAST_TEST} PROPERTIES LABELS "hil;faults;${CFK_PRESET}")
      endif()
      # Fourteen processes on the guest's one CPU: beside the other tests (a fresh clone's ctest -j2)
      # its lockstep cycles stalled past the peers' 3 s wait, the controllers stopped for "silent"
      # peers and obstacles struck the stopped arms (README, Known limits). It runs alone.
      if(name STREQUAL "dds_six_robots")
        set_tests_properties(${CFK_LAST_TEST} PROPERTIES RUN_SERIAL TRUE)
      endif()
    endforeach()
  endif()
endif()

# --- Codegen (host only) ------------------------------------------------------------------------
if(TARGET cfk-codegen)
  cfk_gtest(test_sha256 LABEL codegen SOURCES codegen/test_sha256.cpp LIBS cfk_codegen_lib)

  foreach(type IN LISTS CFK_ROBOT_TYPES)
    string(REPLACE ";" "|" codegen_args "${CFK_CODEGEN_ARGS_${type}}")  # a list cannot cross add_test
    cfk_add_test(codegen ${type}_model_up_to_date
      COMMAND ${CMAKE_COMMAND} -DCODEGEN=$<TARGET_FILE:cfk-codegen> -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
              -DOUT=${CMAKE_CURRENT_BINARY_DIR}/regenerated/${type}_model.hpp
              "-DARGS=${codegen_args}" -DCHECKED_IN=firmware/generated/${type}_model.hpp
              -P ${CMAKE_CURRENT_SOURCE_DIR}/codegen/check_up_to_date.cmake)
  endforeach()

  cfk_add_test(codegen cfk_dbc_up_to_date
    COMMAND ${CMAKE_COMMAND} -DCODEGEN=$<TARGET_FILE:cfk-dbc> -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/regenerated/cfk.dbc -DARGS= -DCHECKED_IN=codegen/cfk.dbc
            -P ${CMAKE_CURRENT_SOURCE_DIR}/codegen/check_up_to_date.cmake)
  cfk_gtest(test_dbc LABEL codegen SOURCES codegen/test_dbc.cpp)

  set(bad_inputs
    "missing_file|cannot open file"
    "malformed_xml|not a valid URDF"
    "unknown_link|no link named 'left_claw'"
    "short_chain|has 6 movable joints.*cfk needs exactly 7 revolute joints"
    "prismatic_joint|left_w1 \\(prismatic\\).*cfk needs exactly 7 revolute joints"
    "joint_without_limits|does not specify limits"
    "mimic_joint|joint 'left_w1' mimics joint 'left_w0'. cfk needs 7 independent revolute joints"
    "continuous_joint|left_w2 \\(continuous\\).*cfk needs exactly 7 revolute joints"
    "neutral_beyond_limits|neutral -1.000000 rad of joint 'left_e1' is outside its limits"
    "neutral_too_short|the neutral posture has 3 values. the arm has 7 joints"
    "three_arms|need 1 to 2 --arm specifications, got 3"
    "limit_beyond_frame|joint 'left_w2': its limits \\[-4.100000, 4.100000\\] rad.*pass what the CAN frames carry"
    "limit_beyond_turn|joint 'left_w2': its limits \\[5.000000, 6.500000\\] rad.*pass what the CAN frames carry"
    "velocity_beyond_frame|joint 'left_w2': .* 5.000000 rad/s.*pass what the CAN frames carry"
    "joint_is_its_own_child|not a valid URDF"
    "joint_loop_above_tip|form a loop")
  foreach(entry IN LISTS bad_inputs)
    string(REPLACE "|" ";" parts "${entry}")
    list(GET parts 0 case)
    list(GET parts 1 expect)
    cfk_add_test(codegen rejects_${case}
      COMMAND ${CMAKE_COMMAND} -DCODEGEN=$<TARGET_FILE:cfk-codegen> -DURDF=${PROJECT_SOURCE_DIR}/codegen/models/baxter.urdf
              -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bad_inputs -DCASE=${case} "-DEXPECT=${expect}"
              -P ${CMAKE_CURRENT_SOURCE_DIR}/codegen/run_bad_input.cmake)
    set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 60)  # a loop must not hang it
  endforeach()
endif()

# --- What tools/demo runs today -----------------------------------------------------------------
add_executable(cfk-model-report demo/model_report.cpp)
target_link_libraries(cfk-model-report PRIVATE cfk_test_support)

# --- Benchmarks (programs; tools/bench runs them) ----------------------------------------------
add_executable(cfk-bench-ik bench/bench_ik.cpp)
target_link_libraries(cfk-bench-ik PRIVATE cfk_test_support cfk_cli)

# --- Fault injection (issue 7): the controller and drive nodes on an in-memory bus with a fault hook
cfk_gtest(test_faults LABEL faults SOURCES faults/test_faults.cpp LIBS cfk_virtual_cell)
# About 18 s plain, 6 min under ASan, 8 min under qemu-aarch64: start it early.
set_tests_properties(${CFK_LAST_TEST} PROPERTIES TIMEOUT 1500 COST 1000)
target_compile_definitions(test_faults PRIVATE CFK_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/host_sim/scenarios")
add_library(cfk_virtual_cell STATIC faults/virtual_cell.cpp)
target_link_libraries(cfk_virtual_cell PUBLIC cfk_scenario cfk_motion)
target_include_directories(cfk_virtual_cell PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(NOT CMAKE_CROSSCOMPILING)
  add_executable(cfk-bench-cell bench/bench_cell.cpp)
  target_link_libraries(cfk-bench-cell PRIVATE cfk_virtual_cell cfk_json cfk_cli)
  add_executable(cfk-bench-dds bench/bench_dds.cpp)
  target_link_libraries(cfk-bench-dds PRIVATE cfk_dds cfk_json cfk_cli)
  target_compile_options(cfk-bench-dds PRIVATE ${CFK_STRICT_WARNINGS})
  # Three robots at 100 Hz for 2 s: the benchmark's own run, asserted only for what it must show
  # (no set lost, p99 under a period); tools/bench dds runs 8 robots at 1 kHz with ddsperf beside.
  cfk_add_test(bench dds_broadcast_small COMMAND cfk-bench-dds --robots 3 --rate 100 --duration 2 --domain 43)
  # The plant's side of a DDS cell: a ROS 2 client built from ROS 2's message definitions
  # (ros2_client/msg, its own transcription), cfk's published cfk_msgs/ArmStatus and Cyclone's
  # idlc and C API — none of cfk's code (README, "A cell over DDS").
  set(client_msg ${CMAKE_CURRENT_SOURCE_DIR}/ros2_client/msg)
  set(client_out ${CMAKE_CURRENT_BINARY_DIR}/ros2-client-msg)
  set(client_sources "")
  foreach(msg builtin_interfaces/msg/Time std_msgs/msg/Header geometry_msgs/msg/Point geometry_msgs/msg/Quaternion
              geometry_msgs/msg/Pose geometry_msgs/msg/PoseStamped sensor_msgs/msg/JointState cfk_msgs/msg/ArmStatus)
    set(dir ${client_msg})
    if(msg MATCHES "^cfk_msgs/")
      set(dir ${PROJECT_SOURCE_DIR}/hal/linux/dds/msg)
    endif()
    add_custom_command(
      OUTPUT ${client_out}/${msg}.c ${client_out}/${msg}.h
      COMMAND ${CMAKE_COMMAND} -E make_directory ${client_out}
      COMMAND ${CFK_IDLC} -x final -I ${client_msg} -b ${dir} -o ${client_out} ${dir}/${msg}.idl
      DEPENDS ${dir}/${msg}.idl
      COMMENT "idlc ${msg}.idl (the ROS 2 client's)"
      VERBATIM)
    list(APPEND client_sources ${client_out}/${msg}.c)
  endforeach()
  add_executable(cfk-ros2-client ros2_client/cfk_ros2_client.c ${client_sources})
  target_include_directories(cfk-ros2-client PRIVATE ${client_out})
  target_link_libraries(cfk-ros2-client PRIVATE cfk_ddsc m)
  set_target_properties(cfk-ros2-client PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
  # A participant that says it is robot K (hil.dds_secure): Cyclone's security, or none, from CYCLONEDDS_URI.
  add_executable(cfk-dds-rogue faults/dds_rogue.cpp)
  target_link_libraries(cfk-dds-rogue PRIVATE cfk_msgs cfk_dds)
  target_compile_options(cfk-dds-rogue PRIVATE ${CFK_STRICT_WARNINGS})
  # The one link between a robot's controller and the rest of its cell, which hil.dds_partition cuts.
  add_executable(cfk-dds-relay faults/dds_relay.cpp)
  target_link_libraries(cfk-dds-relay PRIVATE cfk_msgs cfk_dds)
  target_compile_options(cfk-dds-relay PRIVATE ${CFK_STRICT_WARNINGS})
  # A slow peer (the relay holds robot 1's sets 100 ms, in real time) and the participants DDS
  # Security refuses (the rogue, with no certificate or another CA's permissions), on the host's loopback.
  cfk_gtest(test_dds_faults LABEL faults SOURCES faults/test_dds_faults.cpp LIBS cfk_dds)
  target_compile_definitions(test_dds_faults PRIVATE CFK_DDS_RELAY="$<TARGET_FILE:cfk-dds-relay>"
                             CFK_DDS_ROGUE="$<TARGET_FILE:cfk-dds-rogue>"
                             CFK_CELL_CERTS="${PROJECT_SOURCE_DIR}/tools/cell-certs")
  add_dependencies(test_dds_faults cfk-dds-relay cfk-dds-rogue)
  cfk_add_test(hal ros2_client_needs_a_target COMMAND cfk-ros2-client --robot 0)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES WILL_FAIL FALSE PASS_REGULAR_EXPRESSION "give at least one --target")
  cfk_add_test(hal ros2_client_refuses_a_bad_pose COMMAND cfk-ros2-client --target left 0.5 nan 0.2 0 0 0 1)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "a pose value is not a finite number")
  add_executable(cfk-bench-soak bench/bench_soak.cpp)
  target_link_libraries(cfk-bench-soak PRIVATE cfk_virtual_cell cfk_json cfk_cli cfk_motion)
  # A short soak (4 x 10^4 cycles, 4 windows) across TIME's 2^32 wrap: memory flat after the first
  # window, no contact, every arm at its goal at each window's end, the sources' clock the cell's
  # (tools/bench soak runs 10^7). Not under the sanitizers: ASan keeps freed memory in quarantine
  # (up to 256 MB), so resident memory there says nothing about the program's.
  if(NOT CFK_SANITIZE)
    cfk_add_test(scenario soak_short
      COMMAND cfk-bench-soak ${PROJECT_SOURCE_DIR}/host_sim/scenarios/soak_circling.json --cycles 40000 --window 10000
              --first-cycle 4294947296)
  endif()
endif()

# --- Every program's command line: --help, --version, an unknown option (hal/linux/cli.hpp) --------
if(NOT CMAKE_CROSSCOMPILING)
  set(scenario ${PROJECT_SOURCE_DIR}/host_sim/scenarios/pick_and_place_right.json)
  foreach(entry cfk-controller:scenario cfk-busload:log cfk-run:scenario cfk-suite: cfk-sim:scenario
                cfk-codegen: cfk-dbc: cfk-bench-ik: cfk-bench-cell:scenario cfk-tracker:scenario cfk-task:scenario
                cfk-config:scenario cfk-send: cfk-oracle:scenario)
    string(REPLACE ":" ";" parts "${entry}")
    list(GET parts 0 program)
    list(LENGTH parts n)
    set(positional "")
    if(entry MATCHES ":scenario$")
      set(positional ${scenario})
    elseif(entry MATCHES ":log$")
      set(positional ${PROJECT_SOURCE_DIR}/README.md)
    endif()
    if(TARGET ${program})
      cfk_add_test(unit cli_${program}
        COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:${program}> -DNAME=${program} -DPOSITIONAL=${positional}
                -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_cli.cmake)
    endif()
  endforeach()
  # A value that is not a number is a usage error naming the option (cli::Options), not 0.
  cfk_add_test(unit cli_bad_number COMMAND cfk-sim ${scenario} --rate abc)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "option '--rate': 'abc' is not a number")
  # ... and an integer option too (cfk-bench-ik read --samples with atoi: 'abc' ran 0 samples).
  cfk_add_test(unit cli_bad_integer COMMAND cfk-bench-ik --samples abc)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "option '--samples': 'abc' is not an integer")
  cfk_add_test(unit cli_suite_refuses_pass_on_for_one_arm COMMAND cfk-suite --family pass_on --robot panda)
  set_tests_properties(${CFK_LAST_TEST} PROPERTIES PASS_REGULAR_EXPRESSION "pass_on needs two arms. a panda has one")
endif()
