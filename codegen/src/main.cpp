// cfk-codegen: URDF -> constexpr model tables for the firmware.
//
//   cfk-codegen --urdf FILE --robot NAME --arm NAME=BASE:TIP [--arm ...] [--neutral NAME=Q1,...,Q7 ...]
//               [--spheres FILE] --out HEADER
//
// One or two arms per robot; an arm without --neutral rests at its joint limits' midpoint.
// Paths are written into the output as given, so run it from the repository root with relative
// paths to keep the output independent of where the checkout lives.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "emit.hpp"
#include "extract.hpp"
#include "linux/cli.hpp"
#include "sha256.hpp"

namespace {

constexpr const char* kUsage =
    "usage: cfk-codegen --urdf FILE --robot NAME --arm NAME=BASE_LINK:TIP_LINK [--arm ...] "
    "[--neutral NAME=Q1,...,Q7 ...] [--spheres FILE] --out HEADER [--help] [--version]\n";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

/// "NAME=Q1,...,Q7" into `arms`' matching spec; false (and `error`) when it is not that.
bool parse_neutral(const std::string& value, std::vector<cfk::codegen::ArmSpec>& arms, std::string& error) {
  const auto eq = value.find('=');
  if (eq == std::string::npos || eq == 0) {
    error = "--neutral '" + value + "' is not NAME=Q1,...,Q7";
    return false;
  }
  cfk::codegen::ArmSpec* arm = nullptr;
  for (auto& a : arms) {
    if (a.name == value.substr(0, eq)) arm = &a;
  }
  if (arm == nullptr) {
    error = "--neutral '" + value + "' names no --arm";
    return false;
  }
  std::stringstream list(value.substr(eq + 1));
  for (std::string item; std::getline(list, item, ',');) {
    char* end = nullptr;
    const double q = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(q)) {
      error = "--neutral '" + value + "': '" + item + "' is not a number";
      return false;
    }
    arm->neutral_rad.push_back(q);
  }
  return true;
}

int fail(const std::string& message) {
  std::cerr << "cfk-codegen: error: " << message << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (const int rc = cfk::cli::standard_options(argc, argv, "cfk-codegen", kUsage); rc >= 0) return rc;
  std::string urdf_path, robot_name, out_path, spheres_path;
  std::vector<std::string> arm_texts, neutral_texts;
  cfk::cli::Options options(argc, argv, 1, "cfk-codegen", kUsage);
  options.text("--urdf", urdf_path).text("--robot", robot_name).text("--spheres", spheres_path);
  options.text("--out", out_path).texts("--arm", arm_texts).texts("--neutral", neutral_texts);
  if (const int rc = options.parse(); rc >= 0) return rc;
  std::vector<cfk::codegen::ArmSpec> arms;
  for (const std::string& value : arm_texts) {
    const auto eq = value.find('=');
    const auto colon = value.find(':', eq == std::string::npos ? 0 : eq);
    if (eq == std::string::npos || colon == std::string::npos || eq == 0 || colon == eq + 1 ||
        colon + 1 == value.size()) {
      return cfk::cli::usage_error("cfk-codegen", kUsage, "--arm '" + value + "' is not NAME=BASE_LINK:TIP_LINK");
    }
    arms.push_back({value.substr(0, eq), value.substr(eq + 1, colon - eq - 1), value.substr(colon + 1), {}});
  }
  if (urdf_path.empty() || robot_name.empty() || out_path.empty() || arms.empty()) {
    return cfk::cli::usage_error("cfk-codegen", kUsage, "missing --urdf, --robot, --arm or --out");
  }
  for (const std::string& value : neutral_texts) {
    if (std::string error; !parse_neutral(value, arms, error))
      return cfk::cli::usage_error("cfk-codegen", kUsage, error);
  }

  try {
    const cfk::codegen::Robot robot = cfk::codegen::extract_robot(urdf_path, robot_name, arms);
    for (const auto& w : robot.warnings) std::cerr << "cfk-codegen: warning: " << w << "\n";
    std::vector<cfk::codegen::SphereSet> sets;
    if (!spheres_path.empty()) sets = cfk::codegen::build_sphere_sets(spheres_path, robot);
    const std::string header =
        cfk::codegen::emit_header(robot, urdf_path, cfk::codegen::sha256_hex(read_file(urdf_path)), sets, spheres_path,
                                  spheres_path.empty() ? "" : cfk::codegen::sha256_hex(read_file(spheres_path)));
    std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
    if (!out || !(out << header) || !out.flush()) return fail(out_path + ": cannot write");
  } catch (const cfk::codegen::InputError& e) {
    return fail(e.what());
  }
  return 0;
}
