// isa.cpp — the run-time choice of the render kernels' instruction set.
#include "phongrt/isa.h"

#include <cstdlib>
#include <cstring>

namespace phongrt {

bool isa_supported(Isa isa) {
  switch (isa) {
    case Isa::baseline:
      return true;
    case Isa::avx512:
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw");
#else
      return false;
#endif
  }
  return false;
}

Isa best_isa() {
  static const Isa isa = [] {
    const char* forced = std::getenv("PHONGRT_ISA");
    if (forced && std::strcmp(forced, "baseline") == 0) return Isa::baseline;
    return isa_supported(Isa::avx512) ? Isa::avx512 : Isa::baseline;
  }();
  return isa;
}

const char* isa_name(Isa isa) { return isa == Isa::avx512 ? "avx512" : "baseline"; }

}  // namespace phongrt
