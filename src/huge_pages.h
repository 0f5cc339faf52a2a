// huge_pages.h — large buffers on transparent huge pages (internal to the library). A frame's film, hit records
// and a study's caches are tens of MB touched once, right after they are sized: in 4 KiB pages the first-touch
// faults cost more than filling them (the 80 MB of surface records of a 960×540 image took 0.25 s on the shared
// VM, 0.04 s in 2 MiB pages). Linux's default THP mode gives huge pages only where asked with madvise.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace phongrt {

// Reserves v's storage for n elements and asks for huge pages for the whole 2 MiB pages inside it: on fresh
// memory (a block this large is its own mmap), before the first touch, those faults then come in 2 MiB pages
// (the block's unaligned head and tail stay in 4 KiB pages). Then storage of 256 KiB or more is populated in one
// call, not a fault at a time: the head and tail, up to 4 MiB of 4 KiB pages, had cost about 6 ms a buffer on the
// VM (a 960×540 film's 12 layers took 75-80 ms to allocate, 42 ms populated; a 100 MB buffer 130 ms, 10 ms).
// Each step is a no-op where the kernel lacks it (THP off; MADV_POPULATE_WRITE is Linux 5.14), and harmless on
// memory already touched.
template <typename T, typename A>
void reserve_on_huge_pages(std::vector<T, A>& v, size_t n) {
  constexpr uintptr_t kHugePage = uintptr_t(2) << 20, kPage = uintptr_t(4) << 10;
  v.reserve(n);
  const uintptr_t start = reinterpret_cast<uintptr_t>(v.data()), end = start + n * sizeof(T);
  const uintptr_t first = (start + kHugePage - 1) & ~(kHugePage - 1);
  const uintptr_t last = end & ~(kHugePage - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#ifdef MADV_POPULATE_WRITE
  const uintptr_t page = start & ~(kPage - 1);
  if (n * sizeof(T) >= kHugePage / 8) madvise(reinterpret_cast<void*>(page), end - page, MADV_POPULATE_WRITE);
#endif
}

// v.resize(n), the new storage on huge pages.
template <typename T, typename A>
void resize_on_huge_pages(std::vector<T, A>& v, size_t n) {
  reserve_on_huge_pages(v, n);
  v.resize(n);
}

// v.assign(n, value), the new storage on huge pages.
template <typename T, typename A>
void assign_on_huge_pages(std::vector<T, A>& v, size_t n, const std::type_identity_t<T>& value) {
  reserve_on_huge_pages(v, n);
  v.assign(n, value);
}

// Gives v storage for at least `capacity` elements (or its own capacity, if more), keeping its elements: where that
// storage is 4 MiB or more (so that it holds at least one whole aligned 2 MiB page), fresh storage on huge pages (the
// elements copied over), else a reserve. A scene's large vertex and index arrays are read at random by the hit
// records; moving them gained about 1% of a 1M-triangle terrain's frame at one sample, nothing measurable at four
// (docs/performance.md, twenty-first session; the cause, fewer TLB misses, is likely but unmeasured: no PMU here).
template <typename T>
void move_to_huge_pages(std::vector<T>& v, size_t capacity = 0) {
  capacity = std::max(capacity, v.capacity());
  if (capacity * sizeof(T) < (size_t(4) << 20)) {
    v.reserve(capacity);
    return;
  }
  std::vector<T> moved;
  reserve_on_huge_pages(moved, capacity);
  moved.assign(v.begin(), v.end());
  v.swap(moved);
}

}  // namespace phongrt
