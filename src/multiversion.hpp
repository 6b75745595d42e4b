#pragma once
// Internal to src/: not installed.

// HQP_MULTIVERSION: hot loops (the native solver's, the inverse dynamics'
// rewriting of rows) are compiled twice, for baseline
// x86-64 and for x86-64-v3 (AVX2, FMA), and the dynamic loader picks the
// one the CPU runs (GCC's target_clones, an ELF ifunc). Results differ
// between the two in the last bits only (fused multiply-adds). Off
// elsewhere, under the sanitizers (the test-sanitize build runs the
// baseline code) and with HQP_NO_MULTIVERSION defined.
//
// HQP_DISPATCH_V3: kernels that differ by more than the instruction set
// (wider vectors) are compiled twice by hand, one of them with
// HQP_TARGET_V3 (x86-64-v3 alone), and picked at run time by the CPU.
#if defined(__x86_64__) && defined(__ELF__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(HQP_NO_MULTIVERSION)
#define HQP_MULTIVERSION __attribute__((target_clones("default", "arch=x86-64-v3")))
#define HQP_DISPATCH_V3 1
#define HQP_TARGET_V3 __attribute__((target("arch=x86-64-v3")))
#else
#define HQP_MULTIVERSION
#define HQP_DISPATCH_V3 0
#endif
