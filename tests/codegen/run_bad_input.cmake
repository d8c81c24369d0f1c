# Runs cfk-codegen on a deliberately broken input derived from the project's URDF and checks that
# it exits non-zero, says what is wrong (EXPECT, a regex), and writes no output.
#   cmake -DCODEGEN=<exe> -DURDF=<good urdf> -DWORK=<dir> -DCASE=<name> -DEXPECT=<regex> -P ...
file(MAKE_DIRECTORY "${WORK}")
set(input "${WORK}/${CASE}.urdf")
set(out "${WORK}/${CASE}.hpp")
file(REMOVE "${out}")
file(READ "${URDF}" text)
set(left_tip left_gripper)

if(CASE STREQUAL "missing_file")
  set(input "${WORK}/does-not-exist.urdf")
elseif(CASE STREQUAL "malformed_xml")
  string(LENGTH "${text}" n)
  math(EXPR half "${n} / 2")
  string(SUBSTRING "${text}" 0 ${half} text)
  file(WRITE "${input}" "${text}")
elseif(CASE STREQUAL "unknown_link")
  file(WRITE "${input}" "${text}")
  set(left_tip left_claw)
elseif(CASE STREQUAL "short_chain")
  file(WRITE "${input}" "${text}")
  set(left_tip left_lower_forearm)
elseif(CASE STREQUAL "prismatic_joint")
  string(REPLACE "name=\"left_w1\" type=\"revolute\"" "name=\"left_w1\" type=\"prismatic\"" broken "${text}")
  if(broken STREQUAL text)
    message(FATAL_ERROR "test fixture: left_w1 not found in ${URDF}")
  endif()
  file(WRITE "${input}" "${broken}")
elseif(CASE STREQUAL "joint_without_limits")
  string(REGEX REPLACE "<limit lower=\"-0.05\"[^>]*/>" "" broken "${text}")
  if(broken STREQUAL text)
    message(FATAL_ERROR "test fixture: e1 limit not found in ${URDF}")
  endif()
  file(WRITE "${input}" "${broken}")
elseif(CASE STREQUAL "joint_is_its_own_child")
  # Found by fuzzing (tests/fuzz, urdf): a joint whose child is its parent makes a loop in the tree.
  string(REPLACE "<parent link=\"left_upper_shoulder\"/><child link=\"left_lower_shoulder\"/>"
                 "<parent link=\"left_upper_shoulder\"/><child link=\"left_upper_shoulder\"/>" broken "${text}")
  if(broken STREQUAL text)
    message(FATAL_ERROR "test fixture: left_s1's parent/child not found in ${URDF}")
  endif()
  file(WRITE "${input}" "${broken}")
elseif(CASE STREQUAL "joint_loop_above_tip")
  # Found by fuzzing (tests/fuzz, urdf): two links that are each other's parent, away from the
  # root; urdfdom accepts the file and the walk from the tip went round for ever.
  set(loop "<link name=\"loop_a\"/><link name=\"loop_b\"/>"
           "<joint name=\"loop_ab\" type=\"fixed\"><parent link=\"loop_a\"/><child link=\"loop_b\"/></joint>"
           "<joint name=\"loop_ba\" type=\"fixed\"><parent link=\"loop_b\"/><child link=\"loop_a\"/></joint></robot>")
  string(REPLACE "</robot>" "${loop}" broken "${text}")
  file(WRITE "${input}" "${broken}")
  set(left_tip loop_a)
else()
  message(FATAL_ERROR "unknown case ${CASE}")
endif()

execute_process(
  COMMAND "${CODEGEN}" --urdf "${input}" --robot baxter --arm left=base:${left_tip}
          --arm right=base:right_gripper --out "${out}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
message(STATUS "exit ${rc}; stderr:\n${stderr}")
if(rc EQUAL 0)
  message(FATAL_ERROR "cfk-codegen accepted the broken input '${CASE}'")
endif()
if(NOT stderr MATCHES "${EXPECT}")
  message(FATAL_ERROR "message does not match '${EXPECT}'")
endif()
if(EXISTS "${out}")
  message(FATAL_ERROR "cfk-codegen wrote ${out} despite the error")
endif()
