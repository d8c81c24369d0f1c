# Host-side simulation: scenario files, the kinematic runner, and cfk-sim (ODE arms as CAN nodes). Host code: STL, exceptions and nlohmann-json are fine here.
# nlohmann-json is one architecture-independent header; a cross build must not put the host's
# /usr/include on its include path, so it sees the header through a folder of its own.
if(CMAKE_CROSSCOMPILING)
  if(NOT EXISTS /usr/include/nlohmann/json.hpp)
    message(FATAL_ERROR "nlohmann-json3-dev is missing (tools/setup installs it)")
  endif()
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/json-include)
  file(CREATE_LINK /usr/include/nlohmann ${CMAKE_BINARY_DIR}/json-include/nlohmann SYMBOLIC)
  add_library(cfk_json INTERFACE)
  target_include_directories(cfk_json SYSTEM INTERFACE ${CMAKE_BINARY_DIR}/json-include)
else()
  find_package(nlohmann_json 3 REQUIRED)
  add_library(cfk_json INTERFACE)
  target_link_libraries(cfk_json INTERFACE nlohmann_json::nlohmann_json)
endif()

add_library(cfk_scenario STATIC scenario/scenario.cpp)
target_include_directories(cfk_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_scenario PUBLIC cfk_firmware PRIVATE cfk_json)
target_compile_options(cfk_scenario PRIVATE ${CFK_STRICT_WARNINGS})

add_library(cfk_cycle_log STATIC run/cycle_log.cpp)
target_include_directories(cfk_cycle_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_cycle_log PUBLIC cfk_firmware)
target_compile_options(cfk_cycle_log PRIVATE ${CFK_STRICT_WARNINGS})

# Motion quality (reversals, acceleration, jerk, travel, time to goal) for every runner's summary.
add_library(cfk_motion STATIC run/motion.cpp)
target_include_directories(cfk_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_motion PUBLIC cfk_firmware cfk_json)
target_compile_options(cfk_motion PRIVATE ${CFK_STRICT_WARNINGS})

if(CMAKE_CROSSCOMPILING OR CFK_FUZZ)
  return()  # cross builds: the scenario reader and the CSV writers, for cfk-controller; fuzzing: the reader
endif()

find_package(fcl REQUIRED)
# Exact (FCL) clearance of the URDF geometry: the kinematic runner's and the simulator's ground truth.
add_library(cfk_exact_clearance STATIC run/exact_clearance.cpp)
target_include_directories(cfk_exact_clearance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_exact_clearance PUBLIC cfk_scenario PRIVATE fcl)
add_library(cfk_episode STATIC run/episode.cpp)
target_include_directories(cfk_episode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_episode PUBLIC cfk_scenario cfk_motion cfk_exact_clearance PRIVATE cfk_cycle_log)

add_executable(cfk-run run/cfk_run.cpp)
target_link_libraries(cfk-run PRIVATE cfk_episode cfk_cli)

add_executable(cfk-suite run/cfk_suite.cpp)
target_link_libraries(cfk-suite PRIVATE cfk_episode cfk_json cfk_cli)

find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
add_library(cfk_ode_world STATIC ode/world.cpp)
target_include_directories(cfk_ode_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cfk_ode_world PUBLIC dDOUBLE)
target_link_libraries(cfk_ode_world PUBLIC cfk_scenario PkgConfig::ODE)

add_executable(cfk-sim sim/cfk_sim.cpp)
target_link_libraries(cfk-sim PRIVATE cfk_ode_world cfk_socketcan cfk_json cfk_motion cfk_exact_clearance cfk_cli)
