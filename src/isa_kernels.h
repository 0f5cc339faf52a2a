// isa_kernels.h — compiles a source file's kernels once per instruction set: includes the file named by
// PHONGRT_KERNELS_FILE inside namespace PHONGRT_KERNELS = baseline_kernels, and again as avx512_kernels with every
// function in it compiled for AVX-512 (isa_target.h). PHONGRT_KERNELS_AVX512 is 1 in the second, for code written
// in AVX-512 intrinsics. Include it after every other header of the source file,
// outside any namespace; it has no include guard on purpose (each source file includes it once, for its own file).
#include "isa_target.h"

#define PHONGRT_KERNELS baseline_kernels
#define PHONGRT_KERNELS_AVX512 0
#include PHONGRT_KERNELS_FILE
#undef PHONGRT_KERNELS_AVX512
#undef PHONGRT_KERNELS
#if PHONGRT_AVX512_KERNELS
PHONGRT_BEGIN_AVX512
#define PHONGRT_KERNELS avx512_kernels
#define PHONGRT_KERNELS_AVX512 1
#include PHONGRT_KERNELS_FILE
#undef PHONGRT_KERNELS_AVX512
#undef PHONGRT_KERNELS
PHONGRT_END_AVX512
#endif
#undef PHONGRT_KERNELS_FILE
