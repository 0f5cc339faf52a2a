// prefetch.h — a software prefetch that the compiler keeps (internal to the library). g++ 12 removes
// __builtin_prefetch from some loops: it vectorises a loop around the prefetch and leaves the prefetch out, or folds
// a loop of them away: in the twenty-ninth session's build the film's rows and the hit records' vertices had no
// prefetch instruction left, though the source asked for them. An asm statement is not vectorised and not removed.
#pragma once

namespace phongrt {

// Asks for the cache line holding `address` into every cache level, to be read (prefetcht0; no fault if it is not
// mapped).
inline void prefetch(const void* address) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(address)));
#else
  __builtin_prefetch(address, 0, 3);
#endif
}

}  // namespace phongrt
