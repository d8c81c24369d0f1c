# The firmware core: no heap, no exceptions, no RTTI, no OS calls. Identical on every target.
add_library(cfk_firmware STATIC
  model/model.cpp
  robots/robot_types.cpp
  kinematics/kinematics.cpp
  math/trig.cpp
  ik/pose_error.cpp
  ik/box_qp.cpp
  ik/ik_problem.cpp
  ik/dls.cpp
  ik/sqp.cpp
  ik/ik.cpp
  collision/rvo.cpp
  qp/dual_qp.cpp
  pso/pso.cpp
  control/parameter_check.cpp
  control/cell_model.cpp
  control/input_checks.cpp
  control/neighbours.cpp
  control/paper_planner.cpp
  control/evasion.cpp
  control/cfk_planner.cpp
  control/controller.cpp
  proto/frames.cpp
  drive/drive_node.cpp
  node/arm_link.cpp
  node/peer_link.cpp
  node/target_link.cpp
  node/track_filter.cpp
  node/tracker_link.cpp
  node/controller_node.cpp
  node/lockstep.cpp
)
target_include_directories(cfk_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cfk_firmware PUBLIC Eigen3::Eigen)
target_compile_options(cfk_firmware PRIVATE
  -fno-exceptions -fno-rtti -fno-threadsafe-statics -ffunction-sections -fdata-sections
  ${CFK_STRICT_WARNINGS})
