#pragma once

#include <string>

#include "extract.hpp"

namespace cfk::codegen {

/// The generated C++ header for `robot`: constexpr tables of firmware/model/tables.hpp in
/// namespace cfk::generated. Deterministic: the same input gives the same bytes.
std::string emit_header(const Robot& robot, const std::string& input_name,
                        const std::string& input_sha256);

}  // namespace cfk::codegen
