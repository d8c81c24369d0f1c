// libFuzzer target: any text as a scenario file. It either loads or is refused with a
// ScenarioError; nothing else escapes, nothing crashes.
#include <cstdint>
#include <string>

#include "scenario/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const cfk::sim::Scenario s = cfk::sim::parse_scenario(text, "fuzz.json");
    (void)s;
  } catch (const cfk::sim::ScenarioError&) {
  }
  return 0;
}
