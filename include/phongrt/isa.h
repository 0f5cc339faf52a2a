// phongrt/isa.h — which vector instruction set the render kernels run, chosen once at run time from the CPU
// (as Embree chooses its own kernels). Every kernel computes the same IEEE operations in the same order in each
// form (no FMA contraction anywhere in the library), so the choice changes the speed, never a bit of a result.
#pragma once

namespace phongrt {

enum class Isa {
  baseline,  ///< x86-64's SSE2 (or plain C++ elsewhere)
  avx512,    ///< AVX-512 F, VL, DQ and BW: 16 lanes per instruction
};

/// The best form this CPU runs: avx512 where the CPU has it, unless the environment variable PHONGRT_ISA is
/// `baseline` (for side-by-side measurements and tests). Decided on the first call.
Isa best_isa();

/// True when `isa` can run on this CPU.
bool isa_supported(Isa isa);

/// "baseline" or "avx512".
const char* isa_name(Isa isa);

}  // namespace phongrt
