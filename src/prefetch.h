// prefetch.h — a software prefetch that the compiler keeps (internal to the library). g++ 12 removes
// __builtin_prefetch from some loops: it vectorises a loop around the prefetch and leaves the prefetch out, or folds
// a loop of them away: in the twenty-ninth session's build the film's rows and the hit records' vertices had no
// prefetch instruction left, though the source asked for them. An asm statement is not vectorised and not removed.
#pragma once

namespace phongrt {

// Asks for the cache line holding `address` (no fault if it is not mapped), into every cache level (kLevel 0,
// prefetcht0) or into L2 and below (kLevel 1, prefetcht1: lines that will be written a little later).
template <int kLevel = 0>
inline void prefetch(const void* address) {
  static_assert(kLevel == 0 || kLevel == 1);
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (kLevel == 0) {
    asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(address)));
  } else {
    asm volatile("prefetcht1 %0" : : "m"(*static_cast<const char*>(address)));
  }
#else
  __builtin_prefetch(address, 0, kLevel == 0 ? 3 : 2);
#endif
}

}  // namespace phongrt
