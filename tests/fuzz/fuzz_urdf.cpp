// libFuzzer target: any text as the codegen's URDF input (urdfdom, then cfk's extraction of the
// two arms). It either yields a robot or an InputError; nothing else escapes, nothing crashes.
#include <cstdint>
#include <string>

#include "extract.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  static const std::vector<cfk::codegen::ArmSpec> arms{{"left", "base", "left_gripper"},
                                                       {"right", "base", "right_gripper"}};
  try {
    (void)cfk::codegen::extract_robot_text(text, "fuzz.urdf", "baxter", arms);
  } catch (const cfk::codegen::InputError&) {
  }
  return 0;
}
