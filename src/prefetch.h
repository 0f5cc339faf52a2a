// prefetch.h — a software prefetch that the compiler keeps (internal to the library). g++ 12 removes
// __builtin_prefetch from some loops: it vectorises a loop around the prefetch and leaves the prefetch out, or folds
// a loop of them away: in the twenty-ninth session's build the film's rows and the hit records' vertices had no
// prefetch instruction left, though the source asked for them. An asm statement is not vectorised and not removed.
#pragma once

namespace phongrt {

enum class PrefetchHint {
  all_levels,    ///< prefetcht0: data to be read, kept in every cache level
  non_temporal,  ///< prefetchnta: lines to be written once soon, kept out of the outer cache levels where the CPU
                 ///< allows, so that they do not evict what is read again
};

// Asks for the cache line holding `address` (no fault if it is not mapped).
template <PrefetchHint kHint = PrefetchHint::all_levels>
inline void prefetch(const void* address) {
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (kHint == PrefetchHint::all_levels) {
    asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(address)));
  } else {
    asm volatile("prefetchnta %0" : : "m"(*static_cast<const char*>(address)));
  }
#else
  __builtin_prefetch(address, 0, kHint == PrefetchHint::all_levels ? 3 : 0);
#endif
}

}  // namespace phongrt
