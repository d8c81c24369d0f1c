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

# A cell beyond one bus (hal/linux/dds): Eclipse Cyclone DDS's C API (Debian's cyclonedds-dev
# 0.10; its arm64 package for the aarch64 build), the message types compiled from IDL by its idlc
# (cyclonedds-tools). A cross build sees Cyclone's headers through a folder of their own, as it
# sees nlohmann-json's, and links the target architecture's libddsc.
if(CMAKE_CROSSCOMPILING)
  find_library(CFK_DDSC_LIBRARY ddsc PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} NO_DEFAULT_PATH)
  if(NOT CFK_DDSC_LIBRARY OR NOT EXISTS /usr/include/dds/dds.h)
    message(FATAL_ERROR "Cyclone DDS for ${CMAKE_SYSTEM_PROCESSOR} is missing (tools/setup installs cyclonedds-dev:arm64)")
  endif()
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/dds-include)
  file(CREATE_LINK /usr/include/dds ${CMAKE_BINARY_DIR}/dds-include/dds SYMBOLIC)
  add_library(cfk_ddsc INTERFACE)
  target_include_directories(cfk_ddsc SYSTEM INTERFACE ${CMAKE_BINARY_DIR}/dds-include)
  target_link_libraries(cfk_ddsc INTERFACE ${CFK_DDSC_LIBRARY})
else()
  find_package(CycloneDDS 0.10 REQUIRED)
  add_library(cfk_ddsc INTERFACE)
  target_link_libraries(cfk_ddsc INTERFACE CycloneDDS::ddsc)
endif()
find_program(CFK_IDLC idlc NO_CMAKE_FIND_ROOT_PATH)
if(NOT CFK_IDLC)
  message(FATAL_ERROR "idlc is missing (tools/setup installs cyclonedds-tools)")
endif()

# The messages (ROS 2's DDS mapping: package::msg::dds_::Type_), one C file and header per IDL.
set(CFK_MSG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/linux/dds/msg)
set(CFK_MSG_OUT ${CMAKE_CURRENT_BINARY_DIR}/dds-msg)
set(CFK_MSGS builtin_interfaces/msg/Time std_msgs/msg/Header geometry_msgs/msg/Point
             geometry_msgs/msg/Quaternion geometry_msgs/msg/Pose geometry_msgs/msg/PoseStamped
             sensor_msgs/msg/JointState cfk_msgs/msg/SphereSet cfk_msgs/msg/ArmStatus)
set(CFK_MSG_SOURCES "")
foreach(msg ${CFK_MSGS})
  add_custom_command(
    OUTPUT ${CFK_MSG_OUT}/${msg}.c ${CFK_MSG_OUT}/${msg}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CFK_MSG_OUT}
    COMMAND ${CFK_IDLC} -x final -I ${CFK_MSG_DIR} -b ${CFK_MSG_DIR} -o ${CFK_MSG_OUT} ${CFK_MSG_DIR}/${msg}.idl
    DEPENDS ${CFK_MSG_DIR}/${msg}.idl
    COMMENT "idlc ${msg}.idl"
    VERBATIM)
  list(APPEND CFK_MSG_SOURCES ${CFK_MSG_OUT}/${msg}.c)
endforeach()
add_library(cfk_msgs STATIC ${CFK_MSG_SOURCES})
target_include_directories(cfk_msgs PUBLIC ${CFK_MSG_OUT})
target_link_libraries(cfk_msgs PUBLIC cfk_ddsc)

add_library(cfk_dds STATIC linux/dds/sphere_exchange.cpp linux/dds/plant_port.cpp)
target_include_directories(cfk_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_dds PUBLIC cfk_firmware cfk_socketcan cfk_json PRIVATE cfk_msgs cfk_allocation_count)
target_compile_options(cfk_dds PRIVATE ${CFK_STRICT_WARNINGS})
target_link_libraries(cfk-controller PRIVATE cfk_dds)
