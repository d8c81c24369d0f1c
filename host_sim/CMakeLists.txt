# Host-side simulation: scenario files, the kinematic runner, and cfk-sim (ODE arms as CAN nodes). Host code: STL, exceptions and nlohmann-json are fine here.
add_library(cfk_scenario STATIC scenario/scenario.cpp)
target_include_directories(cfk_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_scenario PUBLIC cfk_firmware cfk_config PRIVATE cfk_json)
target_compile_options(cfk_scenario PRIVATE ${CFK_STRICT_WARNINGS})

if(CMAKE_CROSSCOMPILING OR CFK_FUZZ)
  return()  # cross builds: the scenario reader, for cfk-controller; fuzzing: the reader
endif()

find_package(fcl REQUIRED)
# Exact (FCL) clearance of the URDF geometry: the kinematic runner's and the simulator's ground truth.
add_library(cfk_exact_clearance STATIC run/exact_clearance.cpp)
target_include_directories(cfk_exact_clearance PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_exact_clearance PUBLIC cfk_scenario PRIVATE fcl)
add_library(cfk_episode STATIC run/episode.cpp run/families.cpp)
target_include_directories(cfk_episode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_episode PUBLIC cfk_scenario cfk_motion cfk_exact_clearance PRIVATE cfk_cycle_log)

add_executable(cfk-run run/cfk_run.cpp)
target_link_libraries(cfk-run PRIVATE cfk_episode cfk_cli)

add_executable(cfk-suite run/cfk_suite.cpp)
target_link_libraries(cfk-suite PRIVATE cfk_episode cfk_oracle cfk_json cfk_cli)

find_package(PkgConfig REQUIRED)
# The avoidability oracle: trajectory optimisation over the sphere model with IPOPT (coinor-libipopt-dev).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
add_library(cfk_oracle STATIC oracle/sphere_world.cpp oracle/collocation.cpp oracle/avoidability.cpp)
target_include_directories(cfk_oracle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_oracle PUBLIC cfk_scenario cfk_json PRIVATE PkgConfig::IPOPT)
target_compile_options(cfk_oracle PRIVATE ${CFK_STRICT_WARNINGS})
add_executable(cfk-oracle oracle/cfk_oracle.cpp)
target_link_libraries(cfk-oracle PRIVATE cfk_oracle cfk_episode cfk_cli)

pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
add_library(cfk_ode_world STATIC ode/world.cpp)
target_include_directories(cfk_ode_world PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cfk_ode_world PUBLIC dDOUBLE)
target_link_libraries(cfk_ode_world PUBLIC cfk_scenario PkgConfig::ODE)

add_executable(cfk-sim sim/cfk_sim.cpp)
target_link_libraries(cfk-sim PRIVATE cfk_ode_world cfk_socketcan cfk_json cfk_motion cfk_exact_clearance cfk_cli)

# The world's other side on the bus, as separate processes: the tracker (obstacles as measured),
# the task source (the scenario's targets), and the controller config of a scenario's cell.
add_executable(cfk-tracker sources/cfk_tracker.cpp)
target_link_libraries(cfk-tracker PRIVATE cfk_scenario cfk_socketcan cfk_json cfk_cli)
add_executable(cfk-task sources/cfk_task.cpp)
target_link_libraries(cfk-task PRIVATE cfk_scenario cfk_socketcan cfk_json cfk_cli)
add_executable(cfk-config sources/cfk_config.cpp)
target_link_libraries(cfk-config PRIVATE cfk_scenario cfk_config cfk_json cfk_cli)
