#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/types.hpp"
#include "proto/frames.hpp"

/// The JSON summaries of cfk-sim, cfk-controller and cfk-bench-cell: rejection counts by decode
/// status, sample statistics, and where the summary goes. Host code (header-only; the user links cfk_json).

namespace cfk::record {

/// {"bad_crc": 3, ...} for every non-zero count (kOk left out).
inline nlohmann::json status_counts(const std::array<std::uint32_t, proto::kNumDecodeStatus>& c) {
  nlohmann::json j = nlohmann::json::object();
  for (int i = 1; i < proto::kNumDecodeStatus; ++i) {
    if (c[static_cast<std::size_t>(i)] != 0)
      j[proto::to_string(static_cast<proto::DecodeStatus>(i))] = c[static_cast<std::size_t>(i)];
  }
  return j;
}

/// {"tracking": n, "avoiding": n, ...}: arm-cycles by status, every status present.
inline nlohmann::json arm_status_counts(const control::ArmStatusCounts& c) {
  nlohmann::json j = nlohmann::json::object();
  for (int i = 0; i < control::kNumArmStatus; ++i)
    j[control::to_string(static_cast<control::ArmStatus>(i))] = c[static_cast<std::size_t>(i)];
  return j;
}

/// Writes the summary to `path`, or to stdout when `path` is empty.
inline void write_summary(const nlohmann::json& summary, const std::string& path) {
  const std::string text = summary.dump(2);
  if (!path.empty()) {
    std::ofstream(path) << text << "\n";
  } else {
    std::printf("%s\n", text.c_str());
  }
}

}  // namespace cfk::record
