/*
 * engine/isa.c -- the choice of the contact pass's instruction-set level
 * (engine/isa.h).
 */
#include "engine/isa.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

extern const kernels_table kernels_table_baseline;
extern const particle_range_fn kernels_particles_baseline;
#if defined(DUST_KERNELS_X86)
extern const kernels_table kernels_table_avx2, kernels_table_avx512;
extern const particle_range_fn kernels_particles_avx2, kernels_particles_avx512;
#endif

const char *kernels_isa_name(kernels_isa isa)
{
    switch (isa) {
    case KERNELS_REFERENCE:
        return "reference";
    case KERNELS_BASELINE:
#if defined(__x86_64__)
        return "sse2";
#else
        return "baseline";
#endif
    case KERNELS_AVX2:
        return "avx2";
    case KERNELS_AVX512:
        return "avx512";
    default:
        return "?";
    }
}

int kernels_isa_supported(kernels_isa isa)
{
    switch (isa) {
    case KERNELS_REFERENCE:
    case KERNELS_BASELINE:
        return 1;
#if defined(DUST_KERNELS_X86)
#if defined(__clang__)
    /* clang 14 knows no "x86-64-vN" here: the features of the levels that it
     * can test (every CPU with them also has the level's f16c, movbe, lzcnt) */
    case KERNELS_AVX2:
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
               __builtin_cpu_supports("bmi2");
    case KERNELS_AVX512:
        return kernels_isa_supported(KERNELS_AVX2) && __builtin_cpu_supports("avx512f") &&
               __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq") &&
               __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512cd");
#else
    case KERNELS_AVX2:
        return __builtin_cpu_supports("x86-64-v3") != 0;
    case KERNELS_AVX512:
        return __builtin_cpu_supports("x86-64-v4") != 0;
#endif
#endif
    default:
        return 0;
    }
}

int kernels_isa_choose(kernels_isa *out, char *err, size_t errlen)
{
    const char *want = getenv("DUST_SIMD");
    if (want && *want) {
        for (int k = 0; k < KERNELS_ISA_COUNT; k++) {
            kernels_isa isa = (kernels_isa)k;
            if (strcmp(want, kernels_isa_name(isa)) != 0 && !(isa == KERNELS_BASELINE && !strcmp(want, "baseline")))
                continue;
            if (!kernels_isa_supported(isa)) {
                if (err && errlen)
                    snprintf(err, errlen, "DUST_SIMD=%s: this build or this CPU does not have that level", want);
                return -1;
            }
            *out = isa;
            return 0;
        }
        if (err && errlen)
            snprintf(err, errlen, "DUST_SIMD must be reference, baseline (sse2), avx2 or avx512, got '%s'", want);
        return -1;
    }
    *out = KERNELS_BASELINE;
    for (int k = KERNELS_ISA_COUNT - 1; k > KERNELS_BASELINE; k--)
        if (kernels_isa_supported((kernels_isa)k)) {
            *out = (kernels_isa)k;
            break;
        }
    return 0;
}

contact_pass_fn kernels_select(kernels_isa isa, int normal, int damping, int sliding, int rolling, int twisting)
{
    const kernels_table *t = &kernels_table_baseline; /* also the reference: contact_block checks s->isa */
#if defined(DUST_KERNELS_X86)
    if (isa == KERNELS_AVX2)
        t = &kernels_table_avx2;
    if (isa == KERNELS_AVX512)
        t = &kernels_table_avx512;
#endif
    contact_pass_fn f = (*t)[normal][damping][sliding][rolling][twisting];
    return f ? f : kernels_table_baseline[normal][damping][sliding][rolling][twisting];
}

particle_range_fn kernels_select_particles(kernels_isa isa)
{
#if defined(DUST_KERNELS_X86)
    if (isa == KERNELS_AVX2)
        return kernels_particles_avx2;
    if (isa == KERNELS_AVX512)
        return kernels_particles_avx512;
#endif
    (void)isa;
    return kernels_particles_baseline;
}
