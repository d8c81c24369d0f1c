#pragma once

#include <cstddef>

/// A counting replacement of the global allocator for tests. Link counting_allocator.cpp into a
/// test binary; every operator new/delete (and, without sanitizers, malloc/calloc/realloc/free) is
/// counted while a CountingScope is alive.
namespace cfk::test {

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

}  // namespace cfk::test
