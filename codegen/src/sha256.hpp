#pragma once

#include <string>

namespace cfk::codegen {

/// SHA-256 of `bytes` (FIPS 180-4) as 64 lower-case hex digits.
std::string sha256_hex(const std::string& bytes);

}  // namespace cfk::codegen
