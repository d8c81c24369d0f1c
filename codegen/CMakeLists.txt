# Host tool: URDF -> constexpr tables in firmware/generated/ (checked in, so cross builds need
# no urdfdom). `regenerate` rewrites them; the codegen tests fail when they are out of date.
find_package(urdfdom REQUIRED)

add_library(cfk_codegen_lib STATIC src/extract.cpp src/spheres.cpp src/emit.cpp src/sha256.cpp)
target_include_directories(cfk_codegen_lib PUBLIC src ${PROJECT_SOURCE_DIR}/firmware)
target_link_libraries(cfk_codegen_lib PUBLIC Eigen3::Eigen urdfdom::urdfdom_model)
target_compile_options(cfk_codegen_lib PRIVATE ${CFK_STRICT_WARNINGS})

add_executable(cfk-codegen src/main.cpp)
target_link_libraries(cfk-codegen PRIVATE cfk_codegen_lib cfk_cli)
target_compile_options(cfk-codegen PRIVATE ${CFK_STRICT_WARNINGS})

# The robot types cfk is built with, and one definition of each generated model's command line,
# used by `regenerate` and by the tests (firmware/generated/<type>_model.hpp).
set(CFK_ROBOT_TYPES baxter panda iiwa14 CACHE INTERNAL "")
set(CFK_CODEGEN_ARGS_baxter
  --urdf codegen/models/baxter.urdf --robot baxter
  --arm left=base:left_gripper --arm right=base:right_gripper
  --neutral left=0,-0.55,0,0.75,0,1.26,0 --neutral right=0,-0.55,0,0.75,0,1.26,0
  --spheres codegen/models/baxter.spheres
  CACHE INTERNAL "")
# Franka's "ready" posture.
set(CFK_CODEGEN_ARGS_panda
  --urdf codegen/models/panda.urdf --robot panda --arm arm=panda_link0:panda_hand_tcp
  --neutral arm=0,-0.7853981633974483,0,-2.356194490192345,0,1.5707963267948966,0.7853981633974483
  --spheres codegen/models/panda.spheres
  CACHE INTERNAL "")
# A2 30 deg, A4 -90 deg, A6 60 deg: the tool points down 0.56 m in front of the base.
set(CFK_CODEGEN_ARGS_iiwa14
  --urdf codegen/models/iiwa14.urdf --robot iiwa14 --arm arm=iiwa14_link0:iiwa14_tcp
  --neutral arm=0,0.5235987755982988,0,-1.5707963267948966,0,1.0471975511965976,0
  --spheres codegen/models/iiwa14.spheres
  CACHE INTERNAL "")

# The DBC of the CAN protocol, from the codec's layout (firmware/proto/layout.hpp).
add_executable(cfk-dbc src/dbc.cpp)
target_include_directories(cfk-dbc PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
target_link_libraries(cfk-dbc PRIVATE cfk_cli)
target_compile_options(cfk-dbc PRIVATE ${CFK_STRICT_WARNINGS})

set(regenerate_commands)
foreach(type IN LISTS CFK_ROBOT_TYPES)
  list(APPEND regenerate_commands COMMAND cfk-codegen ${CFK_CODEGEN_ARGS_${type}} --out firmware/generated/${type}_model.hpp)
endforeach()
add_custom_target(regenerate
  ${regenerate_commands}
  COMMAND cfk-dbc --out codegen/cfk.dbc
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  COMMENT "Regenerating firmware/generated/*_model.hpp and codegen/cfk.dbc"
  VERBATIM)
