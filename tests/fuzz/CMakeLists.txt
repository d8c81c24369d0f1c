# libFuzzer targets (the `fuzz` preset: clang 14, ASan + UBSan on everything). Each ctest runs its
# target for CFK_FUZZ_SECONDS on a scratch corpus seeded from the checked-in corpus (and, for the
# parsers, from the project's own scenario and URDF files); tools/fuzz TARGET SECONDS runs longer.
set(CFK_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs in ctest")

function(cfk_fuzz_target name)
  cmake_parse_arguments(F "" "LEAKS" "SOURCES;LIBS;SEEDS" ${ARGN})
  if(NOT DEFINED F_LEAKS)
    set(F_LEAKS 1)
  endif()
  add_executable(cfk-fuzz-${name} ${F_SOURCES})
  target_link_libraries(cfk-fuzz-${name} PRIVATE ${F_LIBS})
  target_link_options(cfk-fuzz-${name} PRIVATE -fsanitize=fuzzer)
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  set(full "${CFK_PRESET}/fuzz.${name}")
  add_test(NAME ${full}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=${F_LEAKS} UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
            ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:cfk-fuzz-${name}> ${CFK_FUZZ_SECONDS} ${scratch} ${F_SEEDS})
  set_tests_properties(${full} PROPERTIES LABELS "fuzz;${CFK_PRESET}" TIMEOUT 600)
endfunction()

cfk_fuzz_target(frames SOURCES fuzz_frames.cpp LIBS cfk_firmware SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/frames)
cfk_fuzz_target(drive SOURCES fuzz_drive.cpp LIBS cfk_firmware SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/drive)
cfk_fuzz_target(peer SOURCES fuzz_peer.cpp LIBS cfk_firmware SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/peer)
cfk_fuzz_target(tracker SOURCES fuzz_tracker.cpp LIBS cfk_firmware SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/tracker)
# The controller targets link their own build of the firmware, instrumented for edge coverage but
# without comparison tracing: trace-cmp took 60 % of the time (perf: the neighbour loops' integer
# compares), and at 10 executions/s no campaign reaches 10^6. Same sources, flags and sanitizers,
# and two more things for speed (perf, controller_cfk on a grown corpus of two-Baxter, eight-obstacle,
# four-cycle inputs: 181 executions/s): no coverage counters in Eigen's functions
# (coverage_ignore.txt; libFuzzer's bookkeeping of their features took 22 %: 332/s), and a higher
# inline threshold, because under ASan + UBSan clang kept Eigen's 3-vector arithmetic out of line
# (the pair loop of gather_neighbours spent most of its time in calls: 689/s). ASan still checks
# every access of the inlined code.
get_target_property(cfk_fw_sources cfk_firmware SOURCES)
get_target_property(cfk_fw_dir cfk_firmware SOURCE_DIR)
list(TRANSFORM cfk_fw_sources PREPEND ${cfk_fw_dir}/)
add_library(cfk_firmware_edges STATIC ${cfk_fw_sources})
target_include_directories(cfk_firmware_edges PUBLIC ${cfk_fw_dir})
target_link_libraries(cfk_firmware_edges PUBLIC Eigen3::Eigen)
set(cfk_edges_flags -fno-sanitize-coverage=trace-cmp
  -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt -mllvm -inline-threshold=1000)
target_compile_options(cfk_firmware_edges PRIVATE -fno-exceptions -fno-rtti -fno-threadsafe-statics
  ${cfk_edges_flags} ${CFK_STRICT_WARNINGS})
# One target per planner (the same source): the paper planner's cycle costs ~20 cfk cycles, and
# mixed in one target it took most of the time and the corpus.
foreach(planner cfk paper)
  cfk_fuzz_target(controller_${planner} SOURCES fuzz_controller.cpp LIBS cfk_firmware_edges
    SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/controller_${planner})
  string(COMPARE EQUAL ${planner} paper paper)
  # (the driver too: it instantiates the same Eigen templates, and the linker may keep its copies)
  target_compile_options(cfk-fuzz-controller_${planner} PRIVATE ${cfk_edges_flags})
  target_compile_definitions(cfk-fuzz-controller_${planner} PRIVATE CFK_FUZZ_PAPER=$<BOOL:${paper}>)
endforeach()
cfk_fuzz_target(scenario SOURCES fuzz_scenario.cpp LIBS cfk_scenario
  SEEDS ${PROJECT_SOURCE_DIR}/host_sim/scenarios ${CMAKE_CURRENT_SOURCE_DIR}/corpus/scenario)
# urdfdom 3.0 (Debian 12) leaks the model it built when a joint makes a loop (a link its own
# child; found by this target, kept as codegen.rejects_joint_is_its_own_child): its shared_ptr
# tree holds itself. cfk-codegen refuses such a file and exits; the leak is upstream's, so this
# target runs without leak detection.
cfk_fuzz_target(urdf LEAKS 0 SOURCES fuzz_urdf.cpp LIBS cfk_codegen_lib
  SEEDS ${PROJECT_SOURCE_DIR}/codegen/models ${CMAKE_CURRENT_SOURCE_DIR}/corpus/urdf)
