#pragma once

#include <cstdlib>

/// A fuzz target's invariant: abort (a finding libFuzzer keeps) when it does not hold.
inline void require(bool ok) {
  if (!ok) std::abort();
}
