#pragma once

#include <cstdio>

#include <fcntl.h>
#include <unistd.h>

/// This process's resident memory, for the programs that report it over a long run (cfk-controller's
/// --progress lines and summary, cfk-bench-soak's windows). Read from /proc/self/statm with
/// open/read into a fixed buffer, so a loop may call it without allocating. Host code.
namespace cfk::record {

struct ResidentMemory {
  long total_kib = -1;  ///< every resident page (-1: /proc/self/statm could not be read)
  /// The anonymous pages only (resident less statm's "shared": file-backed and shared memory) —
  /// heap, stacks, static data: what a leak grows. A program's code is file-backed and paged in
  /// when a path first runs, and the kernel maps up to 16 pages around each such fault when they
  /// are in the page cache: the total grows by that much once, whether or not anything leaks.
  long anonymous_kib = -1;
};

inline ResidentMemory resident_memory() noexcept {
  ResidentMemory m;
  const int fd = open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return m;
  char text[128] = {};
  const ssize_t n = read(fd, text, sizeof text - 1);
  close(fd);
  long size = 0, resident = 0, shared = 0;
  if (n <= 0 || std::sscanf(text, "%ld %ld %ld", &size, &resident, &shared) != 3) return m;
  const long page_kib = sysconf(_SC_PAGESIZE) / 1024;
  m.total_kib = resident * page_kib;
  m.anonymous_kib = (resident - shared) * page_kib;
  return m;
}

}  // namespace cfk::record
