#pragma once

#include <string>

#include "extract.hpp"
#include "spheres.hpp"

namespace cfk::codegen {

/// The generated C++ header for `robot`: constexpr tables of firmware/model/tables.hpp in
/// namespace cfk::generated. Deterministic: the same input gives the same bytes.
/// `spheres_name`/`spheres_sha256` describe the .spheres file the sets came from (empty: none).
std::string emit_header(const Robot& robot, const std::string& input_name, const std::string& input_sha256,
                        const std::vector<SphereSet>& sets, const std::string& spheres_name,
                        const std::string& spheres_sha256);

}  // namespace cfk::codegen
