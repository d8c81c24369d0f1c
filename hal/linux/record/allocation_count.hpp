#pragma once

#include <cstddef>

/// A counting replacement of the global allocator: every operator new (and, without sanitizers,
/// malloc/calloc/realloc) is counted while a CountingScope is alive. Linked into the programs that
/// run a cycle loop (their summaries say what the loop allocated after its first cycles) and into
/// the firmware's no-allocation test. Host code; the replacement forwards to glibc's allocator.
namespace cfk::record {

std::size_t allocations_counted();

class CountingScope {
 public:
  CountingScope();
  ~CountingScope();
  CountingScope(const CountingScope&) = delete;
  CountingScope& operator=(const CountingScope&) = delete;
};

/// Whether malloc itself is interposed (false under ASan, which owns malloc).
bool counts_malloc();

}  // namespace cfk::record
