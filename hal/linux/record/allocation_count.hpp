#pragma once

#include <cstddef>

/// A counting replacement of the global allocator: every operator new (and, without sanitizers,
/// malloc/calloc/realloc) on the thread that made a CountingScope is counted while it is alive.
/// Linked into the programs that run a cycle loop (their summaries say what the loop allocated
/// after its first cycles) and into the firmware's no-allocation test. A library the loop calls
/// that allocates inside (Cyclone DDS's dds_write) is called within a LibraryScope: its
/// allocations are counted apart, as are those of other threads (Cyclone's receive threads).
/// Host code; the replacement forwards to glibc's allocator.
namespace cfk::record {

std::size_t allocations_counted();
/// Allocations within LibraryScopes on the counting thread, and on every other thread.
std::size_t allocations_in_libraries();
std::size_t allocations_on_other_threads();

class LibraryScope {
 public:
  LibraryScope();
  ~LibraryScope();
  LibraryScope(const LibraryScope&) = delete;
  LibraryScope& operator=(const LibraryScope&) = delete;
};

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
