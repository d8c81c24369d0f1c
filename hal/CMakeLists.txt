# Implementations of the firmware's HAL: SocketCAN and the Linux controller program. (The
# Cortex-M7 port lives in hal/cortex_m7.)

# Host-side records of a run, for every Linux program (the controller, the simulator, the runners):
# the cycle CSV, the motion metrics, the JSON summaries' parts.
add_library(cfk_cycle_log STATIC linux/record/cycle_log.cpp)
target_include_directories(cfk_cycle_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_cycle_log PUBLIC cfk_firmware)
target_compile_options(cfk_cycle_log PRIVATE ${CFK_STRICT_WARNINGS})
add_library(cfk_motion STATIC linux/record/motion.cpp)
target_include_directories(cfk_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_motion PUBLIC cfk_firmware cfk_json)
target_compile_options(cfk_motion PRIVATE ${CFK_STRICT_WARNINGS})

# The counting allocator: the programs' summaries count what their loops allocate after warm-up,
# and the firmware's no-allocation test counts what a cycle does.
add_library(cfk_allocation_count STATIC linux/record/allocation_count.cpp)
target_include_directories(cfk_allocation_count PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(cfk_allocation_count PRIVATE ${CFK_STRICT_WARNINGS})

add_library(cfk_socketcan STATIC linux/socketcan.cpp)
target_include_directories(cfk_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_socketcan PUBLIC cfk_firmware)
target_compile_options(cfk_socketcan PRIVATE ${CFK_STRICT_WARNINGS})

add_executable(cfk-controller linux/cfk_controller.cpp)
target_link_libraries(cfk-controller PRIVATE cfk_socketcan cfk_config cfk_cycle_log cfk_json cfk_motion cfk_cli
                                             cfk_allocation_count)

add_executable(cfk-busload linux/cfk_busload.cpp)
target_link_libraries(cfk-busload PRIVATE cfk_firmware cfk_json cfk_cli)

add_executable(cfk-send linux/cfk_send.cpp)
target_link_libraries(cfk-send PRIVATE cfk_socketcan cfk_config cfk_cli)
