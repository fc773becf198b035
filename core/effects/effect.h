/*
 * effect.h -- the effect registry: one descriptor per named effect
 * (after LAMMPS GRANULAR's sub-model tables).
 *
 * Each kind (normal, damping, sliding, rolling, twisting) has a "none" entry.
 * A descriptor declares what the effect needs and provides:
 *   NEEDS_POINTERS        per-contact body-fixed pointers n_i, n_j (sliding, rolling)
 *   NEEDS_TWIST           per-contact twist angle and previous normal (twisting)
 *   NEEDS_CONTACT_RADIUS  the current contact radius a (viscoelastic damping)
 *   PROVIDES_CONTACT_RADIUS  the normal model computes a (jkr)
 *   TORQUE                produces torques (so spins must be integrated)
 *   NEEDS_FORCE_HISTORY   per-contact force of the previous step (damping work booking)
 * The simulation sizes its per-contact storage from these flags and refuses
 * combinations whose needs are not met, before the first step.  The id of
 * each chosen effect selects a kernel specialised at compile time
 * (engine/contact_pass.c): an effect that is off has no code in the step loop.
 *
 * Room core/effects/ (LAYERS): includes only core/; used by engine/ (and
 * engine/gpu/), aggregates/ and job/, and by tests and bench/ for the
 * kernel headers.
 */
#ifndef DUST_EFFECT_H
#define DUST_EFFECT_H
#include "dust.h"

enum {
    EFFECT_NEEDS_POINTERS = 1u << 0,
    EFFECT_NEEDS_TWIST = 1u << 1,
    EFFECT_NEEDS_CONTACT_RADIUS = 1u << 2,
    EFFECT_PROVIDES_CONTACT_RADIUS = 1u << 3,
    EFFECT_TORQUE = 1u << 4,
    EFFECT_NEEDS_FORCE_HISTORY = 1u << 5
};

/* Ids of the implemented effects within their kind (index into the kernel table). */
enum { NORMAL_NONE = 0, NORMAL_JKR = 1, NORMAL_COUNT };
enum { DAMPING_NONE = 0, DAMPING_VISCOUS = 1, DAMPING_VISCOELASTIC = 2, DAMPING_COUNT };
enum { TANGENTIAL_NONE = 0, TANGENTIAL_WADA = 1, TANGENTIAL_COUNT };

typedef struct effect_desc {
    dust_effect_kind kind;
    const char *name;
    int id;
    unsigned flags;
    const char *coefficient; /* name of its scene coefficient, or NULL */
    const char *summary;     /* one line, with the reference */
} effect_desc;

/* The descriptor of a named effect, or NULL. */
const effect_desc *effect_find(dust_effect_kind k, const char *name);

/* The union of the flags of the chosen effects (all names must be valid). */
unsigned effect_flags(const dust_effects *e);
#endif
