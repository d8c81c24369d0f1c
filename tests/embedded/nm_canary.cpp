// Negative control for the symbol check: this library deliberately references the allocator and
// operator new, and the check must say so. It is never linked into anything.
#include <cstdlib>

namespace cfk_canary {

int* leak() { return new int(3); }
void* grab(std::size_t n) { return std::malloc(n); }

}  // namespace cfk_canary
