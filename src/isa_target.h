// isa_target.h — how a source file compiles one of its kernels for AVX-512 next to the baseline form
// (phongrt/isa.h chooses between them at run time).
#pragma once

#include "phongrt/isa.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
/// The kernels' AVX-512 forms exist in this build.
#define PHONGRT_AVX512_KERNELS 1
/// Compiles one function for AVX-512 F, VL, DQ and BW (call it only where isa_supported(Isa::avx512)).
#define PHONGRT_TARGET_AVX512 __attribute__((target("avx512f,avx512vl,avx512dq,avx512bw")))
/// Between these, every function defined is compiled for AVX-512 (a source file's second copy of its kernels, in
/// a namespace of their own). Include every header before: inline functions of headers must stay baseline code.
#if defined(__clang__)
#define PHONGRT_BEGIN_AVX512 \
  _Pragma("clang attribute push(__attribute__((target(\"avx512f,avx512vl,avx512dq,avx512bw\"))), apply_to = function)")
#define PHONGRT_END_AVX512 _Pragma("clang attribute pop")
#else
#define PHONGRT_BEGIN_AVX512 \
  _Pragma("GCC push_options") _Pragma("GCC target(\"avx512f,avx512vl,avx512dq,avx512bw\")")
#define PHONGRT_END_AVX512 _Pragma("GCC pop_options")
#endif
#else
#define PHONGRT_AVX512_KERNELS 0
#endif
