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

# One definition of each generated file's command line, used by `regenerate` and by the test.
set(CFK_CODEGEN_BAXTER_ARGS
  --urdf codegen/models/baxter.urdf --robot baxter
  --arm left=base:left_gripper --arm right=base:right_gripper --spheres codegen/models/baxter.spheres
  CACHE INTERNAL "")

# The DBC of the CAN protocol, from the codec's layout (firmware/proto/layout.hpp).
add_executable(cfk-dbc src/dbc.cpp)
target_include_directories(cfk-dbc PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
target_link_libraries(cfk-dbc PRIVATE cfk_cli)
target_compile_options(cfk-dbc PRIVATE ${CFK_STRICT_WARNINGS})

add_custom_target(regenerate
  COMMAND cfk-codegen ${CFK_CODEGEN_BAXTER_ARGS} --out firmware/generated/baxter_model.hpp
  COMMAND cfk-dbc --out codegen/cfk.dbc
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  COMMENT "Regenerating firmware/generated/baxter_model.hpp and codegen/cfk.dbc"
  VERBATIM)
