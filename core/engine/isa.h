/*
 * engine/isa.h -- which compilation of the contact pass a simulation runs
 * (private to core/).
 *
 * engine/contact_pass.c is compiled once per instruction-set level: the x86-64
 * baseline (SSE2) everywhere, and on x86-64 also x86-64-v3 (AVX2) and
 * x86-64-v4 (AVX-512), each with -ffp-contract=off like the rest.  One
 * binary thus runs on any x86-64 and uses the widest vectors the CPU has,
 * without -march=native.  Every level does the same IEEE operations in the
 * same order on each slot (engine/contact_pass.c), so all levels give bitwise the
 * same results; tests/unit/test_kernels.c checks this on the machine it runs
 * on against the per-slot reference.  That is why a checkpoint does not
 * record the level: a resume may cross it.
 *
 * The level is the best the CPU supports, or the one named by the
 * environment variable DUST_SIMD (reference, sse2 or baseline, avx2,
 * avx512); a level the CPU lacks is refused when the simulation is created.
 */
#ifndef DUST_KERNELS_H
#define DUST_KERNELS_H
#include "effects/effect.h"

struct dust_sim;
struct block_acc;
/* The contact pass over the slot blocks [b0, b1) (SIM_BLOCK slots each),
 * block b's sums into acc[b], the slots' outputs by the modes out (CP_STORE,
 * CP_ADD: engine/layout.h); on the simulation's team, or inline without one. */
typedef void (*contact_pass_fn)(struct dust_sim *s, double dt_book, struct block_acc *acc, size_t b0, size_t b1,
                                int out);
/* A particle pass of the given mode over the particles [p0, p1)
 * (engine/layout.h); returns its flags (PART_*). */
typedef int (*particle_range_fn)(struct dust_sim *s, size_t p0, size_t p1, int mode);

typedef enum kernels_isa {
    KERNELS_REFERENCE, /* the per-slot path for every slot (no vector loops) */
    KERNELS_BASELINE,  /* x86-64 baseline (SSE2), or the target's default */
    KERNELS_AVX2,      /* x86-64-v3 */
    KERNELS_AVX512,    /* x86-64-v4 */
    KERNELS_ISA_COUNT
} kernels_isa;

typedef contact_pass_fn kernels_table[NORMAL_COUNT][DAMPING_COUNT][TANGENTIAL_COUNT][TANGENTIAL_COUNT]
                                     [TANGENTIAL_COUNT];
#define KERNELS_TABLE_(isa) kernels_table_##isa
#define KERNELS_TABLE(isa) KERNELS_TABLE_(isa)
#define KERNELS_PARTICLES_(isa) kernels_particles_##isa
#define KERNELS_PARTICLES(isa) KERNELS_PARTICLES_(isa)

/* Name of a level ("reference", "sse2", "avx2", "avx512"). */
const char *kernels_isa_name(kernels_isa isa);

/* 1 when this build has the level and this CPU runs it. */
int kernels_isa_supported(kernels_isa isa);

/* The level to use: DUST_SIMD if set, else the best supported.  Returns -1
 * with a message when DUST_SIMD names an unknown or unsupported level. */
int kernels_isa_choose(kernels_isa *out, char *err, size_t errlen);

/* The contact pass of a combination of effect ids at a level. */
contact_pass_fn kernels_select(kernels_isa isa, int normal, int damping, int sliding, int rolling, int twisting);

/* The particle passes at a level. */
particle_range_fn kernels_select_particles(kernels_isa isa);
#endif
