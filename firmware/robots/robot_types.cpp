#include "robots/robot_types.hpp"

#include "generated/baxter_model.hpp"
#include "generated/iiwa14_model.hpp"
#include "generated/panda_model.hpp"

namespace cfk {
namespace {

constexpr RobotModelTables kTables[kNumRobotTypes] = {
    {&generated::kBaxter, &generated::kBaxterSpheresPaper, &generated::kBaxterSpheresTight,
     generated::kBaxterSourceSha256},
    {&generated::kPanda, &generated::kPandaSpheresPaper, &generated::kPandaSpheresTight, generated::kPandaSourceSha256},
    {&generated::kIiwa14, &generated::kIiwa14SpheresPaper, &generated::kIiwa14SpheresTight,
     generated::kIiwa14SourceSha256},
};

unsigned index_of(RobotType type) {
  const auto i = static_cast<unsigned>(type);
  return i < static_cast<unsigned>(kNumRobotTypes) ? i : 0U;
}

bool same(const char* a, const char* b) {
  for (int i = 0; i < 64; ++i) {  // type names are short; a longer name matches none
    if (a[i] != b[i]) return false;
    if (a[i] == '\0') return true;
  }
  return false;
}

}  // namespace

const RobotModelTables& robot_model(RobotType type) noexcept { return kTables[index_of(type)]; }

const char* to_string(RobotType type) noexcept { return kTables[index_of(type)].robot->name; }

bool robot_type_named(const char* name, RobotType& out) noexcept {
  if (name == nullptr) return false;
  for (int i = 0; i < kNumRobotTypes; ++i) {
    if (same(name, kTables[i].robot->name)) {
      out = static_cast<RobotType>(i);
      return true;
    }
  }
  return false;
}

bool make_cell_layout(const std::array<RobotType, kMaxRobots>& types, int num_robots, CellLayout& out) noexcept {
  out = CellLayout{};
  if (num_robots < 1 || num_robots > kMaxRobots) return false;
  out.num_robots = num_robots;
  for (int r = 0; r < num_robots; ++r) {
    const int arms = robot_model(types[static_cast<unsigned>(r)]).robot->num_arms;
    out.first_arm[static_cast<unsigned>(r)] = out.num_arms;
    for (int side = 0; side < arms && out.num_arms < kMaxArms; ++side) {
      out.robot_of[static_cast<unsigned>(out.num_arms)] = r;
      out.side_of[static_cast<unsigned>(out.num_arms)] = side;
      ++out.num_arms;
    }
  }
  out.first_arm[static_cast<unsigned>(num_robots)] = out.num_arms;
  return true;
}

RobotType robot_type_at(int i) noexcept {
  return i >= 0 && i < kNumRobotTypes ? static_cast<RobotType>(i) : RobotType::kBaxter;
}

}  // namespace cfk
