#pragma once

#include <algorithm>
#include <initializer_list>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "control/types.hpp"
#include "model/pose.hpp"

/// Checked reading of cfk's JSON files (scenarios, controller configs): every value is read through
/// a Field that knows its path, so an error names the field ("robots[0].base.xyz[2]: must be a
/// number"), and objects list their keys so a misspelt one is refused. The planner block, which
/// both files carry, is read (and written) here once. Host code: it throws FieldError.

namespace cfk::config {

using Json = nlohmann::json;

/// A bad file: the message names the file and the field.
struct FieldError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A JSON value with the path that leads to it, for messages that name the field.
class Field {
 public:
  Field(const Json& j, std::string path, const std::string& file) : j_(j), path_(std::move(path)), file_(file) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw FieldError(file_ + ": field '" + path_ + "': " + what);
  }
  /// Fails naming the field at `dotted` below this one ("cfk.tau"): as it is when the file has
  /// it, as "(its default)" when the value came from the defaults.
  [[noreturn]] void fail_at(const std::string& dotted, const std::string& what) const {
    const Json* j = &j_;
    for (std::size_t begin = 0; j != nullptr && begin <= dotted.size();) {
      const std::size_t end = std::min(dotted.find('.', begin), dotted.size());
      const std::string key = dotted.substr(begin, end - begin);
      j = j->is_object() && j->contains(key) ? &j->at(key) : nullptr;
      begin = end + 1;
    }
    const std::string path = path_.empty() ? dotted : path_ + "." + dotted;
    if (j != nullptr) Field(*j, path, file_).fail(what);
    throw FieldError(file_ + ": field '" + path + "' (its default): " + what);
  }
  const Json& json() const { return j_; }
  const std::string& path() const { return path_; }

  /// Only these keys may appear (catches misspelt fields); `hint` is added to the message.
  void keys(std::initializer_list<const char*> allowed) const {
    keys(std::vector<std::string>(allowed.begin(), allowed.end()));
  }
  void keys(const std::vector<std::string>& allowed, const std::string& hint = "") const {
    if (!j_.is_object()) fail("must be an object");
    const std::set<std::string> ok(allowed.begin(), allowed.end());
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!ok.count(it.key()))
        Field(*it, path_.empty() ? it.key() : path_ + "." + it.key(), file_).fail("unknown field" + hint);
    }
  }
  bool has(const char* key) const { return j_.is_object() && j_.contains(key); }
  Field at(const char* key) const {
    if (!has(key)) Field(Json(), path_.empty() ? key : path_ + "." + key, file_).fail("is missing");
    return Field(j_.at(key), path_.empty() ? key : path_ + "." + key, file_);
  }
  Field at(std::size_t i) const { return Field(j_.at(i), path_ + "[" + std::to_string(i) + "]", file_); }
  std::size_t size() const {
    if (!j_.is_array()) fail("must be an array");
    return j_.size();
  }

  double number() const {
    if (!j_.is_number()) fail("must be a number");
    const double v = j_.get<double>();
    if (!std::isfinite(v)) fail("must be finite");
    return v;
  }
  double positive() const {
    const double v = number();
    if (!(v > 0.0)) fail("must be positive");
    return v;
  }
  double non_negative() const {
    const double v = number();
    if (!(v >= 0.0)) fail("must not be negative");
    return v;
  }
  int integer(int lo, int hi) const {
    if (!j_.is_number_integer()) fail("must be an integer");
    const long long v = j_.get<long long>();
    if (v < lo || v > hi) fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  std::string text() const {
    if (!j_.is_string()) fail("must be a string");
    return j_.get<std::string>();
  }
  template <int N>
  Eigen::Matrix<double, N, 1> vector() const {
    if (!j_.is_array() || j_.size() != static_cast<std::size_t>(N))
      fail("must be an array of " + std::to_string(N) + " numbers");
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v(i) = at(static_cast<std::size_t>(i)).number();
    return v;
  }

 private:
  const Json& j_;
  std::string path_;
  const std::string& file_;
};

/// The JSON of `text`; a syntax error, or a number beyond double, names where (FieldError).
Json parse_json(const std::string& text, const std::string& file);

/// {"xyz": [x, y, z], "rpy": [r, p, y]} (rpy optional) as a pose.
Pose parse_pose(const Field& f);

/// The planner block ({"type": "cfk", "rate": 100, "cfk": {"tau": 0.8}, ...}) onto a planner
/// name and parameters.
void parse_planner(const Field& block, std::string& planner_name, control::Parameters& p);

/// A robot's "type" ("baxter", "panda", "iiwa14": the types the firmware is built with; absent:
/// "baxter"). Another name is refused, listing the types there are.
RobotType parse_robot_type(const Field& robot);

/// A robot's place in a cell: its type and its base.
struct RobotPlacement {
  RobotType type = RobotType::kBaxter;
  Pose base;
};

/// Robots whose base-fixed bodies would intersect at these bases (control::overlapping_robots,
/// with the planner's sphere set) are refused, naming the later robot's base. `robots` is the
/// file's robots array.
void check_robot_bases(const Field& robots, const std::vector<RobotPlacement>& placements,
                       control::SphereModel spheres);

/// Every parameter as a planner block, so that parse_planner gives them back exactly.
Json planner_json(const std::string& planner_name, const control::Parameters& p);

/// Planner parameters for "cfk", "paper" or "none" on top of `p`; false for another name.
bool apply_planner(const std::string& name, control::Parameters& p);

}  // namespace cfk::config
