#pragma once

#include <array>
#include <cstdint>

#include "config.hpp"
#include "model/tables.hpp"

/// The robot types this firmware is built with: one generated model each (codegen/models/*.urdf
/// through cfk-codegen into firmware/generated/<type>_model.hpp). A set-up names a type per robot;
/// a name the firmware does not know is refused where it is read (config, scenario), not here.

namespace cfk {

enum class RobotType : std::uint8_t { kBaxter, kPanda, kIiwa14 };

inline constexpr int kNumRobotTypes = 3;

/// Every generated table of one robot type: its robot (arms, base-fixed primitives) and its two
/// sphere sets (the paper's one sphere per body, and the tight per-cylinder slices).
struct RobotModelTables {
  const RobotTable* robot;
  const SphereSetTable* paper_spheres;
  const SphereSetTable* tight_spheres;
  const char* source_sha256;  ///< of the URDF the tables came from
};

/// The tables of `type` (an out-of-range value gives Baxter's, the first type).
[[nodiscard]] const RobotModelTables& robot_model(RobotType type) noexcept;

/// The type's name as configs and scenarios write it ("baxter", "panda", "iiwa14").
[[nodiscard]] const char* to_string(RobotType type) noexcept;

/// The type named `name` (nul-terminated); false when the firmware is built with no such type.
[[nodiscard]] bool robot_type_named(const char* name, RobotType& out) noexcept;

/// The type of index i (0..kNumRobotTypes-1), to list the types in a message.
[[nodiscard]] RobotType robot_type_at(int i) noexcept;

/// How a cell's arms are numbered: robot by robot, each robot's arms in its table's order (a
/// Baxter left then right, a Panda its one arm). The CAN node of cell arm a is a + 1
/// (proto::node_of_arm), whatever the robots are.
struct CellLayout {
  int num_robots = 0;
  int num_arms = 0;
  std::array<int, kMaxRobots + 1> first_arm{};  ///< robot r's arms: first_arm[r] .. first_arm[r + 1] - 1
  std::array<int, kMaxArms> robot_of{};         ///< per cell arm: its robot
  std::array<int, kMaxArms> side_of{};          ///< per cell arm: its index among its robot's arms

  [[nodiscard]] int arms_of(int robot) const noexcept {
    return robot >= 0 && robot < num_robots
               ? first_arm[static_cast<unsigned>(robot) + 1U] - first_arm[static_cast<unsigned>(robot)]
               : 0;
  }
  /// Arm `side` of robot `robot` as a cell arm, or -1 when there is none.
  [[nodiscard]] int arm(int robot, int side) const noexcept {
    return side >= 0 && side < arms_of(robot) ? first_arm[static_cast<unsigned>(robot)] + side : -1;
  }
};

/// The layout of `num_robots` robots of `types` (1..kMaxRobots; every type's arms fit kMaxArms
/// together, as kMaxArms = kMaxRobots x kMaxArmsPerRobot). False for a robot count out of range.
[[nodiscard]] bool make_cell_layout(const std::array<RobotType, kMaxRobots>& types, int num_robots,
                                    CellLayout& out) noexcept;

}  // namespace cfk
