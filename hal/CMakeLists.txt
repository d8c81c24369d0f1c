# Implementations of the firmware's HAL: SocketCAN and the Linux controller program. (The
# Cortex-M7 port lives in hal/cortex_m7.)

# The programs' shared command-line conventions (linux/cli.hpp): host_sim's and the tests' programs use it too.
add_library(cfk_cli INTERFACE)
target_include_directories(cfk_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(cfk_cli INTERFACE CFK_VERSION="${PROJECT_VERSION}")

add_library(cfk_socketcan STATIC linux/socketcan.cpp)
target_include_directories(cfk_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_socketcan PUBLIC cfk_firmware)
target_compile_options(cfk_socketcan PRIVATE ${CFK_STRICT_WARNINGS})

add_executable(cfk-controller linux/cfk_controller.cpp)
target_link_libraries(cfk-controller PRIVATE cfk_socketcan cfk_scenario cfk_cycle_log cfk_json cfk_motion cfk_cli)

add_executable(cfk-busload linux/cfk_busload.cpp)
target_link_libraries(cfk-busload PRIVATE cfk_firmware cfk_json cfk_cli)
