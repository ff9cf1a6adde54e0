// HBVS_WIDE_LOOPS: marks a function whose whole-row loops are written for the vectoriser. On
// x86-64 with GCC it is also compiled for AVX2 and the CPU picks the version when the library is
// loaded (function multi-versioning), so the package stays portable (no -march) and still uses the
// wider registers where they exist. Use it only where both versions give the same bits: integer
// and plain float arithmetic (AVX2 alone does not enable FMA contraction).
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define HBVS_WIDE_LOOPS __attribute__((target_clones("avx2", "default")))
#else
#define HBVS_WIDE_LOOPS
#endif
