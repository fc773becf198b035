/*
 * sim.c -- a simulation: set-up, the time step, energies and views.
 *
 * The time step is velocity Verlet (kick-drift-kick) for translation and
 * rotation, in the order of docs/model.md §11:
 *
 *   pass A (particles)  1. v += dt/2 F/m, omega += dt/2 M/I     (half kick)
 *                       2. x += dt v                             (drift)
 *                          displacement since the neighbour build
 *   [neighbour rebuild when a particle moved more than skin/2]
 *   contact pass        3.-6. pointers, lifecycle, inelastic corrections,
 *                          forces into per-slot outputs (engine/contact_pass.c),
 *                          or added into the particles' sums in slot order
 *                          (sweep_run, team_sweep_run)
 *   pass C (particles)  gather each particle's slot forces in fixed order
 *                       7. v += dt/2 F/m, omega += dt/2 M/I     (half kick)
 *
 * Spheres have isotropic inertia I = (2/5) m r^2, so omega is integrated
 * like v.  The time unit is t_c = sqrt(m delta_c/F_c) of materials[0]
 * (§10); dt = h t_c.  SI throughout.
 *
 * Stability limit (dust_stability_limit): the stiffest linearised mode of one
 * contact among the active springs, for each material pair:
 *   normal   k_n (1/m_i + 1/m_j), reduced by the damping factor
 *            (sqrt(1 + zeta^2) - zeta) of the explicit damped oscillator
 *   sliding  k_s (1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j)   (slide-and-spin)
 *   rolling  k_r R^2 (1/I_i + 1/I_j);   twisting  k_t (1/I_i + 1/I_j)
 * The largest eigenvalue lambda of a pair times 4 bounds a fully
 * coordinated site (a 12-neighbour fcc cluster is about 2x faster than a
 * pair, docs/model.md §10), and Verlet is stable for dt < 2/sqrt(lambda), i.e.
 * dt < T_min/pi.  For ice with the full model this gives h < 0.318.
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "effects/damping_viscoelastic.h"
#include "effects/damping_viscous.h"
#include "effects/normal_jkr.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "effects/twisting_wada.h"
#include "engine/gpu/gpu.h"
#include "engine/mem.h"
#include "engine/nlist.h"
#include "engine/sim.h"
#include "vec3.h"

/* Initial overlaps beyond this many delta_0 are refused (EOVERLAP): the
 * aggregate builder produces delta_0 exactly, and deeper initial overlaps
 * store energies that explode the configuration on the first steps. */
#define MAX_INITIAL_OVERLAP 3.0

/* The throttle (engine/layout.h, throttle_step) */
#define THROTTLE_WINDOW 16       /* steps per measurement */
#define THROTTLE_PERIOD_MIN 32   /* windows between probes: 512 steps ... */
#define THROTTLE_PERIOD_MAX 1024 /* ... up to 16384 steps while the choice holds */
#define THROTTLE_PROBE 1         /* windows per probe, the last one measured */

static void throttle_reset(struct dust_sim *s, int fixed);

#define SET_ERR(...)                                                                                             \
    do {                                                                                                         \
        if (err && errlen)                                                                                       \
            snprintf(err, errlen, __VA_ARGS__);                                                                  \
    } while (0)

static double pair_mode_lambda(const dust_pair_constants *pc, const dust_effects *e, unsigned flags)
{
    const effect_desc *nd = effect_find(DUST_KIND_NORMAL, e->name[DUST_KIND_NORMAL]);
    const effect_desc *dd = effect_find(DUST_KIND_DAMPING, e->name[DUST_KIND_DAMPING]);
    const effect_desc *sd = effect_find(DUST_KIND_SLIDING, e->name[DUST_KIND_SLIDING]);
    const effect_desc *rd = effect_find(DUST_KIND_ROLLING, e->name[DUST_KIND_ROLLING]);
    const effect_desc *td = effect_find(DUST_KIND_TWISTING, e->name[DUST_KIND_TWISTING]);
    (void)flags;
    double Ii = 0.4 * pc->mi * pc->ri * pc->ri, Ij = 0.4 * pc->mj * pc->rj * pc->rj;
    double lam = 0.0;
    if (nd && nd->id == NORMAL_JKR) {
        double l = pc->kn * (1.0 / pc->mi + 1.0 / pc->mj);
        double zeta = 0.0, crit = 2.0 * sqrt(pc->mu * pc->kn);
        if (dd && dd->id == DAMPING_VISCOUS)
            zeta = e->damping_ratio;
        if (dd && dd->id == DAMPING_VISCOELASTIC)
            zeta = damping_viscoelastic_coefficient(e->t_vis, pc->nu_i, pc->nu_j, pc->estar) * pc->a0 / crit;
        double f = sqrt(1.0 + zeta * zeta) - zeta;
        l /= f * f;
        if (l > lam)
            lam = l;
    }
    if (sd && sd->id == TANGENTIAL_WADA) {
        double l = pc->ks * (1.0 / pc->mi + 1.0 / pc->mj + pc->ri * pc->ri / Ii + pc->rj * pc->rj / Ij);
        if (l > lam)
            lam = l;
    }
    if (rd && rd->id == TANGENTIAL_WADA) {
        double l = pc->kr * pc->R * pc->R * (1.0 / Ii + 1.0 / Ij);
        if (l > lam)
            lam = l;
    }
    if (td && td->id == TANGENTIAL_WADA) {
        double l = pc->kt * (1.0 / Ii + 1.0 / Ij);
        if (l > lam)
            lam = l;
    }
    return lam;
}

double dust_stability_limit(const dust_system *sys, const dust_effects *e)
{
    if (sys->n_materials < 1)
        return 0.0;
    unsigned flags = effect_flags(e);
    double tc = dust_time_unit(&sys->materials[0]);
    double lam = 0.0;
    for (int a = 0; a < sys->n_materials; a++)
        for (int b = 0; b < sys->n_materials; b++) {
            dust_pair_constants pc;
            dust_pair_constants_compute(&sys->materials[a], &sys->materials[b], &pc);
            double l = pair_mode_lambda(&pc, e, flags);
            if (l > lam)
                lam = l;
        }
    if (lam == 0.0)
        return INFINITY;
    return 2.0 / sqrt(4.0 * lam) / tc;
}

/* The largest tangential part |tau'| a pointer can have after the inelastic
 * correction of §8 (core/effects/inelastic_wada.h: the bound on the tilt),
 * s_crit/(r_i + r_j) + xi_crit/min(r_i, r_j); ice: 0.0102.  The rebuild
 * of the pointers needs it below 1. */
static double pointer_tilt_bound(const dust_material *a, const dust_material *b)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(a, b, &pc);
    return pc.s_crit / (pc.ri + pc.rj) + pc.xi_crit / fmin(pc.ri, pc.rj);
}

static void pair_kernel_fill(struct dust_sim *s, int a, int b)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(&s->materials[a], &s->materials[b], &pc);
    pair_kernel *k = &s->pk[a * s->n_materials + b];
    k->ri = pc.ri;
    k->rj = pc.rj;
    k->sumr = pc.ri + pc.rj;
    k->R = pc.R;
    k->touch2 = k->sumr * k->sumr;
    k->break_d = k->sumr + pc.deltac;
    double cut = k->sumr + pc.deltac + s->skin;
    k->cut2 = cut * cut;
    k->delta0 = pc.delta0;
    k->inv_delta0 = 1.0 / pc.delta0;
    k->deltac = pc.deltac;
    k->a0 = pc.a0;
    k->fc = pc.fc;
    k->fcdc = pc.fc * pc.deltac;
    k->un_break = (s->id_normal == NORMAL_JKR) ? pc.un_break : 0.0;
    k->ks = pc.ks;
    k->kr = pc.kr;
    k->kt = pc.kt;
    k->kr_R2 = pc.kr * pc.R * pc.R;
    k->s_crit = pc.s_crit;
    k->xi_crit = pc.xi_crit;
    k->phit_crit = pc.phit_crit;
    k->c_damp = 0.0;
    if (s->id_damping == DAMPING_VISCOUS)
        k->c_damp = damping_viscous_coefficient(s->effects.damping_ratio, pc.mu, pc.kn);
    else if (s->id_damping == DAMPING_VISCOELASTIC)
        k->c_damp = damping_viscoelastic_coefficient(s->effects.t_vis, pc.nu_i, pc.nu_j, pc.estar);
}

static void block_sum(struct dust_sim *s, block_acc *tot)
{
    size_t nb = (s->n_slots + SIM_BLOCK - 1) / SIM_BLOCK;
    memset(tot, 0, sizeof *tot);
    tot->bad_slot = -1;
    for (size_t b = 0; b < nb; b++) {
        const block_acc *a = &s->blocks[b];
        tot->formed += a->formed;
        tot->broken += a->broken;
        tot->inel_s += a->inel_s;
        tot->inel_r += a->inel_r;
        tot->inel_t += a->inel_t;
        tot->damp += a->damp;
        tot->created += a->created;
        tot->deleted += a->deleted;
        tot->n_inel_s += a->n_inel_s;
        tot->n_inel_r += a->n_inel_r;
        tot->n_inel_t += a->n_inel_t;
        tot->contacts += a->contacts;
        if (tot->bad_slot < 0 && a->bad_slot >= 0)
            tot->bad_slot = a->bad_slot;
    }
}

static size_t slot_blocks(const struct dust_sim *s) { return (s->n_slots + SIM_BLOCK - 1) / SIM_BLOCK; }

/* Books the sums of a contact pass over every block; reports coincident
 * centres. */
static dust_status book_contact_pass(struct dust_sim *s, char *err, size_t errlen)
{
    block_acc t;
    block_sum(s, &t);
    s->e_formed += t.formed;
    s->e_broken += t.broken;
    s->e_inel_s += t.inel_s;
    s->e_inel_r += t.inel_r;
    s->e_inel_t += t.inel_t;
    s->e_damp += t.damp;
    s->cnt.created += t.created;
    s->cnt.deleted += t.deleted;
    s->cnt.inel_sliding += t.n_inel_s;
    s->cnt.inel_rolling += t.n_inel_r;
    s->cnt.inel_twisting += t.n_inel_t;
    s->cnt.contacts = t.contacts;
    if (t.bad_slot >= 0) {
        size_t k = (size_t)t.bad_slot;
        SET_ERR("particles %d and %d have (nearly) coincident centres at step %lld", s->slot_i[k], s->slot_j[k],
                (long long)s->step);
        return DUST_ECOINCIDENT;
    }
    return DUST_OK;
}

/* Runs the contact pass and books its sums; reports coincident centres. */
static dust_status run_contact_pass(struct dust_sim *s, double dt_book, char *err, size_t errlen)
{
    s->contact_pass(s, dt_book, s->blocks, 0, slot_blocks(s), CP_STORE);
    return book_contact_pass(s, err, errlen);
}

/* The particle passes (modes in engine/layout.h; the chunk kernels in
 * engine/contact_pass.c).  Within dust_sim_step the closing pass of one step and the
 * opening pass of the next are one pass over the particles: the same
 * operations in the same order as two passes, as nothing reads the state in
 * between. */
typedef struct particle_pass {
    struct dust_sim *s;
    int mode;
} particle_pass;

static size_t particle_chunks(const struct dust_sim *s) { return (s->n + SIM_PARTICLE_CHUNK - 1) / SIM_PARTICLE_CHUNK; }

/* Chunk c of a particle pass, its flags into chunk_bad and chunk_moved. */
static void particle_chunk_run(struct dust_sim *s, size_t c, int mode)
{
    size_t p0 = c * SIM_PARTICLE_CHUNK, p1 = p0 + SIM_PARTICLE_CHUNK < s->n ? p0 + SIM_PARTICLE_CHUNK : s->n;
    int fl = s->particle_range(s, p0, p1, mode);
    s->chunk_bad[c] = fl & (PART_BAD_KICK | PART_BAD_DRIFT);
    s->chunk_moved[c] = (fl & PART_MOVED) != 0;
}

static void particle_pass_chunk(void *ctx, size_t c)
{
    const particle_pass *pp = ctx;
    particle_chunk_run(pp->s, c, pp->mode);
}

/* Runs a particle pass; returns its flags of non-finite values (bit 0: the
 * closing kick, bit 1: the drift) and, after an opening, in *rebuild whether
 * a particle moved more than skin/2 since the neighbour build. */
static int particle_pass_run(struct dust_sim *s, int mode, int *rebuild)
{
    particle_pass pp = {s, mode};
    size_t nc = particle_chunks(s);
    pool_for(s->team, nc, particle_pass_chunk, &pp);
    int bad = 0, moved = 0;
    for (size_t c = 0; c < nc; c++) {
        bad |= s->chunk_bad[c];
        moved |= s->chunk_moved[c];
    }
    if (rebuild)
        *rebuild = moved;
    return bad;
}

/* Makes f and t zero for a contact pass that adds into them, unless *zeroed
 * says they are; clears *zeroed (the sweep sets it again once it zeroed
 * them itself). */
static void sums_zero(struct dust_sim *s, int *zeroed)
{
    if (!*zeroed) {
        memset(s->f, 0, 3 * s->n * sizeof *s->f);
        if (s->flags & EFFECT_TORQUE)
            memset(s->t, 0, 3 * s->n * sizeof *s->t);
    }
    *zeroed = 0;
}

/* One step's contact pass and particle pass as one sweep over the particle
 * chunks, on one thread: before chunk c, the contact blocks up to the end
 * of the slots of its particles' rows; then chunk c's kicks and drift.  The
 * contact pass adds each slot's force and torques straight into f and t
 * (CP_ADD: in slot order, the gather's order), so no gather runs.  By the
 * time chunk c is kicked every slot that involves a particle of c has been
 * computed (slot (i, j) has i < j and lies in row i, and rows are in
 * particle order), and no slot still to come reads or adds to a particle of
 * c (its row and partner are both beyond c), so each slot and each particle
 * gets the same inputs and the same numbers as in the two passes one after
 * the other; only the memory traffic differs: the per-slot outputs are
 * neither written nor read back, and chunk c's particles are still in the
 * cache when the kicks read them (docs/performance.md, "One sweep").
 *
 * f and t must be zero on entry when *zeroed is set, else they are zeroed
 * here.  last: the step ends the call -- the per-slot outputs are stored as
 * well (dust_sim_contact_info reads them) and f and t keep the forces;
 * otherwise the kicks zero f and t once read and *zeroed is set.  Returns
 * what particle_pass_run returns; the contact pass's sums are booked by the
 * caller. */
static int sweep_run(struct dust_sim *s, double dt_book, int last, int *zeroed, int *rebuild)
{
    size_t nc = particle_chunks(s), nb = slot_blocks(s), b = 0;
    int bad = 0, moved = 0;
    int out = last ? CP_ADD | CP_STORE : CP_ADD;
    int mode = last ? PASS_CLOSE : PASS_CLOSE | PASS_OPEN | PASS_ZERO;
    sums_zero(s, zeroed);
    for (size_t c = 0; c < nc; c++) {
        size_t p1 = (c + 1) * SIM_PARTICLE_CHUNK < s->n ? (c + 1) * SIM_PARTICLE_CHUNK : s->n;
        size_t end = (size_t)s->slot_start[p1];
        size_t b1 = (end + SIM_BLOCK - 1) / SIM_BLOCK;
        if (b1 > nb)
            b1 = nb;
        if (b1 > b) {
            s->contact_pass(s, dt_book, s->blocks, b, b1, out);
            b = b1;
        }
        particle_chunk_run(s, c, mode);
        bad |= s->chunk_bad[c];
        moved |= s->chunk_moved[c];
    }
    if (b < nb) /* none: the last row ends the slots */
        s->contact_pass(s, dt_book, s->blocks, b, nb, out);
    *zeroed = !last;
    if (rebuild)
        *rebuild = moved;
    return bad;
}

/* The same on a team (team_sweep_run), for a step that does not end the
 * call.  The slot blocks are cut into one contiguous range per thread, a
 * domain, and the particles follow their rows: domain t holds the
 * particles whose rows start in its blocks.  A particle is interior to its
 * domain when all of its slots (its row and the slots where it is j) lie in
 * the domain's blocks, else it is a boundary particle.  Phase 1, one task
 * per domain: the domain's blocks in order, as the one-thread sweep does
 * (CP_SPLIT: the slots' outputs are added into the sums of interior
 * particles and stored where a boundary particle is involved), and after
 * the blocks up to the end of each run of rows the kicks and drift of its
 * interior particles.  Each interior particle's sums get every addition of
 * its slots in slot order, on one thread; no other domain reads or adds to
 * it, and nothing in its own domain reads it after its kick.  Phase 2,
 * once every domain is done: the boundary particles, each gathered in slot
 * order from the stored outputs, kicked and drifted.  So every particle
 * gets its slots' additions in slot order (the gather's and the one-thread
 * sweep's) and every slot block is run whole by one thread: the same bits
 * for any thread count, and the boundary particles -- a lattice layer or
 * so at each of the few cuts -- are all that still go through the stored
 * outputs and the gather. */
#define BND_GROUP 256 /* boundary particles per task of phase 2 */

/* Cuts the domains for the current neighbour list; 0, or -1 when out of
 * memory (the caller then runs the two passes). */
static int domains_build(struct dust_sim *s)
{
    if (s->dom_gen == s->nlist_gen && s->dom_b)
        return 0;
    const int T = s->threads;
    const size_t n = s->n, nb = slot_blocks(s);
    if (!s->dom_b) {
        s->dom_b = malloc((size_t)(T + 1) * sizeof *s->dom_b);
        s->dom_p = malloc((size_t)(T + 1) * sizeof *s->dom_p);
        s->bnd = malloc(n);
        s->bnd_list = malloc(n * sizeof *s->bnd_list);
        s->dom_flags = malloc(((size_t)T + n / BND_GROUP + 1) * sizeof *s->dom_flags);
        if (!s->dom_b || !s->dom_p || !s->bnd || !s->bnd_list || !s->dom_flags) {
            free(s->dom_b), free(s->dom_p), free(s->bnd), free(s->bnd_list), free(s->dom_flags);
            s->dom_b = s->dom_p = NULL, s->bnd = NULL, s->bnd_list = NULL, s->dom_flags = NULL;
            return -1;
        }
        s->n_dom = T;
    }
    const int32_t *start = s->slot_start;
    size_t p = 0;
    for (int t = 0; t <= T; t++) {
        s->dom_b[t] = nb * (size_t)t / (size_t)T;
        size_t first = s->dom_b[t] * SIM_BLOCK;
        while (p < n && (size_t)start[p] < first)
            p++;
        s->dom_p[t] = t == 0 ? 0 : (t == T ? n : p);
    }
    s->n_bnd = 0;
    for (int t = 0; t < T; t++) {
        size_t lo = s->dom_b[t] * SIM_BLOCK, hi = s->dom_b[t + 1] * SIM_BLOCK;
        for (size_t q = s->dom_p[t]; q < s->dom_p[t + 1]; q++) {
            int32_t r0 = s->rev_start[q], r1 = s->rev_start[q + 1];
            int b = (size_t)start[q + 1] > hi || (r1 > r0 && (size_t)s->rev_slot[r0] < lo);
            s->bnd[q] = (uint8_t)b;
            if (b)
                s->bnd_list[s->n_bnd++] = (int32_t)q;
        }
    }
    s->dom_gen = s->nlist_gen;
    return 0;
}

typedef struct team_sweep {
    struct dust_sim *s;
    double dt_book;
} team_sweep;

/* Phase 1 for domain t. */
static void domain_task(void *ctx, size_t t)
{
    const team_sweep *ts = ctx;
    struct dust_sim *s = ts->s;
    const size_t bB = s->dom_b[t + 1], pB = s->dom_p[t + 1];
    const int mode = PASS_CLOSE | PASS_OPEN | PASS_ZERO, out = CP_SPLIT | CP_INLINE;
    size_t b = s->dom_b[t];
    int fl = 0;
    for (size_t q0 = s->dom_p[t]; q0 < pB; q0 += SIM_PARTICLE_CHUNK) {
        size_t q1 = q0 + SIM_PARTICLE_CHUNK < pB ? q0 + SIM_PARTICLE_CHUNK : pB;
        size_t b1 = ((size_t)s->slot_start[q1] + SIM_BLOCK - 1) / SIM_BLOCK;
        if (b1 > bB)
            b1 = bB;
        if (b1 > b) {
            s->contact_pass(s, ts->dt_book, s->blocks, b, b1, out);
            b = b1;
        }
        for (size_t r = q0; r < q1;) { /* the runs of interior particles */
            while (r < q1 && s->bnd[r])
                r++;
            size_t e = r;
            while (e < q1 && !s->bnd[e])
                e++;
            if (e > r)
                fl |= s->particle_range(s, r, e, mode);
            r = e;
        }
    }
    if (b < bB)
        s->contact_pass(s, ts->dt_book, s->blocks, b, bB, out);
    s->dom_flags[t] = fl;
}

/* Phase 2 for the boundary particles of group g, by runs of consecutive ones. */
static void boundary_task(void *ctx, size_t g)
{
    struct dust_sim *s = ((const team_sweep *)ctx)->s;
    const int mode = PASS_GATHER | PASS_CLOSE | PASS_OPEN | PASS_ZERO;
    size_t a = g * BND_GROUP, z = a + BND_GROUP < s->n_bnd ? a + BND_GROUP : s->n_bnd;
    int fl = 0;
    while (a < z) {
        size_t e = a + 1;
        while (e < z && s->bnd_list[e] == s->bnd_list[e - 1] + 1)
            e++;
        fl |= s->particle_range(s, (size_t)s->bnd_list[a], (size_t)s->bnd_list[e - 1] + 1, mode);
        a = e;
    }
    s->dom_flags[(size_t)s->n_dom + g] = fl;
}

/* The team's step that does not end the call (above): f and t must be zero
 * on entry when *zeroed is set, else they are zeroed here; they are zero
 * after it (*zeroed set).  Returns what particle_pass_run returns, or -1
 * (nothing done) when the domains could not be cut. */
static int team_sweep_run(struct dust_sim *s, double dt_book, int *zeroed, int *rebuild)
{
    if (domains_build(s))
        return -1;
    sums_zero(s, zeroed);
    team_sweep ts = {s, dt_book};
    pool_for(s->team, (size_t)s->n_dom, domain_task, &ts);
    size_t groups = (s->n_bnd + BND_GROUP - 1) / BND_GROUP;
    pool_for(s->team, groups, boundary_task, &ts);
    int fl = 0;
    for (size_t k = 0; k < (size_t)s->n_dom + groups; k++)
        fl |= s->dom_flags[k];
    *zeroed = 1;
    if (rebuild)
        *rebuild = (fl & PART_MOVED) != 0;
    return fl & (PART_BAD_KICK | PART_BAD_DRIFT);
}

/* Checks the configuration of sys and p, allocates the simulation and copies
 * the particle state (positions, velocities, spins, materials) of sys.  No
 * neighbour list or contact yet.  Shared by dust_sim_new and dust_sim_import. */
dust_status sim_create(struct dust_sim **out, const dust_system *sys, const dust_sim_params *p, char *err,
                       size_t errlen)
{
    *out = NULL;
    dust_status st = dust_effects_check(&p->effects, err, errlen);
    if (st)
        return st;
    if (sys->n < 1) {
        SET_ERR("system has no particles");
        return DUST_EINVAL;
    }
    if (sys->n > (size_t)INT32_MAX / 16) {
        SET_ERR("system has too many particles (%zu)", sys->n);
        return DUST_EINVAL;
    }
    if (sys->n_materials < 1 || sys->n_materials > DUST_MAX_MATERIALS) {
        SET_ERR("system.n_materials must be in [1, %d], got %d", DUST_MAX_MATERIALS, sys->n_materials);
        return DUST_EINVAL;
    }
    for (int a = 0; a < sys->n_materials; a++) {
        char path[32];
        snprintf(path, sizeof path, "materials[%d]", a);
        if ((st = dust_material_check(&sys->materials[a], path, err, errlen)))
            return st;
    }
    if (effect_flags(&p->effects) & EFFECT_NEEDS_POINTERS)
        for (int a = 0; a < sys->n_materials; a++)
            for (int b = a; b < sys->n_materials; b++) {
                double bound = pointer_tilt_bound(&sys->materials[a], &sys->materials[b]);
                if (!(bound < 1.0)) {
                    SET_ERR("materials[%d] and materials[%d]: the critical displacements allow a pointer tilt "
                            "|tau| = s_crit/(r_i + r_j) + xi_crit/min(r_i, r_j) = %.4g >= 1 (docs/model.md §8 needs < 1): "
                            "critical_rolling_displacement is too large for the radius",
                            a, b, bound);
                    return DUST_EINVAL;
                }
            }
    double hmax = dust_stability_limit(sys, &p->effects);
    if (!(isfinite(p->time_step) && p->time_step > 0.0)) {
        SET_ERR("time_step must be a positive number (units of t_c), got %g", p->time_step);
        return DUST_EINVAL;
    }
    if (p->time_step > hmax) {
        SET_ERR("time_step %g t_c exceeds the stability limit %.4g t_c for these effects and materials",
                p->time_step, hmax);
        return DUST_ESTABILITY;
    }
    for (size_t i = 0; i < sys->n; i++) {
        if (sys->material[i] >= sys->n_materials) {
            SET_ERR("particle %zu has material %d, but only %d are defined", i, sys->material[i], sys->n_materials);
            return DUST_EINVAL;
        }
        for (int c = 0; c < 3; c++)
            if (!isfinite(sys->x[3 * i + c]) || !isfinite(sys->v[3 * i + c]) || !isfinite(sys->w[3 * i + c])) {
                SET_ERR("particle %zu has a non-finite position, velocity or spin", i);
                return DUST_EINVAL;
            }
    }

    if (p->creation != DUST_CREATION_BOUNDARY && p->creation != DUST_CREATION_SUBSTEP) {
        SET_ERR("creation must be boundary (0) or substep (1), got %d", (int)p->creation);
        return DUST_EINVAL;
    }
    struct dust_sim *s = calloc(1, sizeof *s);
    if (!s)
        return DUST_ENOMEM;
    s->effects = p->effects;
    s->flags = effect_flags(&p->effects);
    s->id_normal = effect_find(DUST_KIND_NORMAL, p->effects.name[DUST_KIND_NORMAL])->id;
    s->id_damping = effect_find(DUST_KIND_DAMPING, p->effects.name[DUST_KIND_DAMPING])->id;
    s->id_sliding = effect_find(DUST_KIND_SLIDING, p->effects.name[DUST_KIND_SLIDING])->id;
    s->id_rolling = effect_find(DUST_KIND_ROLLING, p->effects.name[DUST_KIND_ROLLING])->id;
    s->id_twisting = effect_find(DUST_KIND_TWISTING, p->effects.name[DUST_KIND_TWISTING])->id;
    if (kernels_isa_choose(&s->isa, err, errlen)) {
        free(s);
        return DUST_EINVAL;
    }
    s->contact_pass =
        kernels_select(s->isa, s->id_normal, s->id_damping, s->id_sliding, s->id_rolling, s->id_twisting);
    s->particle_range = kernels_select_particles(s->isa);
    s->dom_gen = -1;
    s->threads = p->threads > 0 ? p->threads : 1;
    s->creation = p->creation;
    s->parallel = s->threads > 1 && sys->n >= (p->parallel_min ? p->parallel_min : SIM_PARALLEL_MIN);
    s->n_materials = sys->n_materials;
    memcpy(s->materials, sys->materials, sizeof s->materials);
    double rmin = INFINITY;
    for (int a = 0; a < s->n_materials; a++) {
        const dust_material *m = &s->materials[a];
        s->radius[a] = m->radius;
        s->mass[a] = (4.0 / 3.0) * 3.14159265358979323846 * m->density * m->radius * m->radius * m->radius;
        s->inertia[a] = 0.4 * s->mass[a] * m->radius * m->radius;
        s->inv_mass[a] = 1.0 / s->mass[a];
        s->inv_inertia[a] = 1.0 / s->inertia[a];
        if (m->radius < rmin)
            rmin = m->radius;
    }
    s->skin = p->skin > 0.0 ? p->skin : 0.3 * rmin;
    for (int a = 0; a < s->n_materials; a++)
        for (int b = 0; b < s->n_materials; b++)
            pair_kernel_fill(s, a, b);
    s->h = p->time_step;
    s->t_c = dust_time_unit(&s->materials[0]);
    s->dt = s->h * s->t_c;

    size_t n = sys->n;
    s->n = n;
    s->x = engine_malloc(3 * n, sizeof(double));
    s->v = engine_malloc(3 * n, sizeof(double));
    s->w = engine_malloc(3 * n, sizeof(double));
    s->f = engine_calloc(3 * n, sizeof(double));
    s->t = engine_calloc(3 * n, sizeof(double));
    s->x_ref = engine_malloc(3 * n, sizeof(double));
    s->mat = malloc(n);
    s->cell_key = malloc(n * sizeof(int64_t));
    s->cell_order = malloc(n * sizeof(int32_t));
    s->chunk_moved = malloc(particle_chunks(s) * sizeof(int));
    s->chunk_bad = malloc(particle_chunks(s) * sizeof(int));
    if (!s->x || !s->v || !s->w || !s->f || !s->t || !s->x_ref || !s->mat || !s->cell_key || !s->cell_order ||
        !s->chunk_moved || !s->chunk_bad) {
        dust_sim_destroy(&s);
        return DUST_ENOMEM;
    }
    if (s->parallel && pool_new(&s->pool, s->threads)) {
        SET_ERR("could not start %d threads", s->threads);
        dust_sim_destroy(&s);
        return DUST_ENOMEM;
    }
    throttle_reset(s, p->fixed_threads);
    memcpy(s->x, sys->x, 3 * n * sizeof(double));
    memcpy(s->v, sys->v, 3 * n * sizeof(double));
    memcpy(s->w, sys->w, 3 * n * sizeof(double));
    memcpy(s->mat, sys->material, n);
    *out = s;
    return DUST_OK;
}

dust_status dust_sim_new(dust_sim **out, const dust_system *sys, const dust_sim_params *p, char *err, size_t errlen)
{
    struct dust_sim *s;
    dust_status st = sim_create(&s, sys, p, err, errlen);
    *out = NULL;
    if (st)
        return st;
    size_t n = s->n;
    if ((st = nlist_build(s, err, errlen))) {
        dust_sim_destroy(&s);
        return st;
    }

    /* initial contacts, from the builder's bond list (never a distance test) */
    for (size_t c = 0; c < sys->n_contacts; c++) {
        int32_t i = sys->contacts[2 * c], j = sys->contacts[2 * c + 1];
        if (i > j) {
            int32_t tmp = i;
            i = j;
            j = tmp;
        }
        if (i < 0 || (size_t)j >= n || i == j) {
            SET_ERR("initial contact %zu has invalid particles (%d, %d)", c, sys->contacts[2 * c],
                    sys->contacts[2 * c + 1]);
            dust_sim_destroy(&s);
            return DUST_EINVAL;
        }
        int64_t lo = nlist_find_slot(s, i, j);
        const pair_kernel *pk = &s->pk[s->mat[i] * s->n_materials + s->mat[j]];
        double dx[3] = {s->x[3 * i] - s->x[3 * j], s->x[3 * i + 1] - s->x[3 * j + 1],
                        s->x[3 * i + 2] - s->x[3 * j + 2]};
        double d = v3_norm(dx);
        if (lo < 0 || d > pk->break_d) {
            SET_ERR("initial contact (%d, %d) is stretched beyond breaking: d = %.6g m > %.6g m", i, j, d,
                    pk->break_d);
            dust_sim_destroy(&s);
            return DUST_EINVAL;
        }
        if (s->in_contact[lo]) {
            SET_ERR("initial contact (%d, %d) is listed twice", i, j);
            dust_sim_destroy(&s);
            return DUST_EINVAL;
        }
        s->in_contact[lo] = 1;
        double nc[3] = {dx[0] / d, dx[1] / d, dx[2] / d};
        if (s->sq)
            s->sq[lo] = 1.0;
        if (s->ni) {
            double mnc[3] = {-nc[0], -nc[1], -nc[2]};
            slot_store3(s->ni, s->stride, (size_t)lo, mnc);
            slot_store3(s->nj, s->stride, (size_t)lo, nc);
        }
        if (s->phi) {
            s->phi[lo] = 0.0;
            slot_store3(s->ncp, s->stride, (size_t)lo, nc);
        }
        if (s->fdp)
            s->fdp[lo] = 0.0;
    }

    /* refuse coincident or deeply overlapping initial particles */
    for (size_t k = 0; k < s->n_slots; k++) {
        int32_t i = s->slot_i[k], j = s->slot_j[k];
        const pair_kernel *pk = &s->pk[s->mat[i] * s->n_materials + s->mat[j]];
        double dx[3] = {s->x[3 * i] - s->x[3 * j], s->x[3 * i + 1] - s->x[3 * j + 1],
                        s->x[3 * i + 2] - s->x[3 * j + 2]};
        double d = v3_norm(dx);
        if (!(d > 1e-3 * pk->sumr)) {
            SET_ERR("particles %d and %d have (nearly) coincident centres (d = %.3g m)", i, j, d);
            dust_sim_destroy(&s);
            return DUST_ECOINCIDENT;
        }
        if (pk->sumr - d > MAX_INITIAL_OVERLAP * pk->delta0) {
            SET_ERR("particles %d and %d overlap by %.4g m, more than %g delta_0 = %.4g m", i, j, pk->sumr - d,
                    MAX_INITIAL_OVERLAP, MAX_INITIAL_OVERLAP * pk->delta0);
            dust_sim_destroy(&s);
            return DUST_EOVERLAP;
        }
    }

    /* forces of the initial state (no step happened: nothing to book but formation) */
    if ((st = run_contact_pass(s, 0.0, err, errlen))) {
        dust_sim_destroy(&s);
        return st;
    }
    particle_pass_run(s, PASS_GATHER, NULL);
    if (p->engine != DUST_ENGINE_CPU && (st = dust_sim_set_engine(s, p->engine, err, errlen))) {
        dust_sim_destroy(&s);
        return st;
    }
    *out = s;
    return DUST_OK;
}

/* ------------------------------------------------------------- engines */

static const char *const engine_names[] = {"cpu", "cuda", "gpu-host"};

const char *dust_engine_name(dust_engine e)
{
    return ((unsigned)e < sizeof engine_names / sizeof engine_names[0]) ? engine_names[e] : NULL;
}

int dust_engine_parse(const char *name)
{
    for (size_t i = 0; i < sizeof engine_names / sizeof engine_names[0]; i++)
        if (name && strcmp(name, engine_names[i]) == 0)
            return (int)i;
    return -1;
}

static int engine_backend(dust_engine e) { return e == DUST_ENGINE_CUDA ? GPU_BACKEND_CUDA : GPU_BACKEND_HOST; }

int dust_engine_available(dust_engine e, char *err, size_t errlen)
{
    if (e == DUST_ENGINE_CPU)
        return 1;
    if (e != DUST_ENGINE_CUDA && e != DUST_ENGINE_GPU_HOST) {
        SET_ERR("unknown engine %d", (int)e);
        return 0;
    }
    return gpu_backend_available((gpu_backend)engine_backend(e), err, errlen);
}

const char *dust_engine_device(dust_engine e)
{
    if (e == DUST_ENGINE_CPU)
        return "host";
    return gpu_backend_device((gpu_backend)engine_backend(e));
}

int dust_engine_peaks(dust_engine e, double *bytes_per_s, double *flops_per_s)
{
    if (e != DUST_ENGINE_CUDA) {
        *bytes_per_s = *flops_per_s = NAN;
        return -1;
    }
    return gpu_backend_peaks(GPU_BACKEND_CUDA, bytes_per_s, flops_per_s);
}

struct dust_sim *sim_host(const struct dust_sim *cs)
{
    struct dust_sim *s = (struct dust_sim *)cs;
    if (s->gpu && s->gpu_sync == SIM_GPU_DEVICE_NEWER) {
        dust_status st = gpu_sim_download(s->gpu, s, s->gpu_msg, sizeof s->gpu_msg);
        if (st)
            s->gpu_err = st;
        else
            s->gpu_sync = SIM_GPU_IN_SYNC;
    }
    return s;
}

dust_status dust_sim_set_engine(dust_sim *s, dust_engine e, char *err, size_t errlen)
{
    if (e == s->engine)
        return DUST_OK;
    if (!dust_engine_available(e, err, errlen))
        return DUST_EUNSUPPORTED;
    if (s->gpu) { /* back to the host first */
        sim_host(s);
        if (s->gpu_err) {
            SET_ERR("%s", s->gpu_msg);
            return s->gpu_err;
        }
        gpu_sim_destroy(&s->gpu);
        s->engine = DUST_ENGINE_CPU;
    }
    if (e != DUST_ENGINE_CPU) {
        dust_status st = gpu_sim_new(&s->gpu, (gpu_backend)engine_backend(e), s, err, errlen);
        if (st)
            return st;
        s->gpu_sync = SIM_GPU_IN_SYNC;
    }
    s->engine = e;
    return DUST_OK;
}

dust_engine dust_sim_engine(const dust_sim *s) { return s->engine; }

void dust_sim_destroy(dust_sim **sp)
{
    if (!sp || !*sp)
        return;
    struct dust_sim *s = *sp;
    gpu_sim_destroy(&s->gpu);
    pool_destroy(&s->pool);
    free(s->chunk_moved);
    free(s->chunk_bad);
    free(s->dom_b);
    free(s->dom_p);
    free(s->bnd);
    free(s->bnd_list);
    free(s->dom_flags);
    free(s->x);
    free(s->v);
    free(s->w);
    free(s->f);
    free(s->t);
    free(s->x_ref);
    free(s->mat);
    free(s->slot_start);
    free(s->slot_i);
    free(s->slot_j);
    free(s->in_contact);
    free(s->sq);
    free(s->ni);
    free(s->nj);
    free(s->phi);
    free(s->ncp);
    free(s->fdp);
    free(s->sf);
    free(s->sti);
    free(s->stj);
    free(s->rev_start);
    free(s->rev_slot);
    free(s->blocks);
    free(s->cell_key);
    free(s->cell_order);
    free(s);
    *sp = NULL;
}

/* ----------------------------------------------------------- throttle */


static double monotonic(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void throttle_use(struct dust_sim *s, int team)
{
    s->thr.cur = team;
    s->team = team ? s->pool : NULL;
}

/* The throttle from the start: with fixed threads (or no team) the team
 * whenever there is one; else it starts on one thread and probes the team
 * at once -- one window to warm up, one measured window of one thread, then
 * the team's probe (one measured window) and the choice, so a busy machine
 * costs the team's slower steps for one window, not for the
 * THROTTLE_PERIOD_MIN windows before a first probe.  (A probe had a window
 * to warm up as well until the one-thread step got faster than the team's
 * per thread; beside a CPU-bound process that second window cost 2-4 % of a
 * 1000-step run: docs/performance.md.) */
static void throttle_reset(struct dust_sim *s, int fixed)
{
    sim_throttle *t = &s->thr;
    int64_t solo = t->solo_steps;
    memset(t, 0, sizeof *t);
    t->solo_steps = solo;
    t->on = s->pool != NULL && !fixed;
    t->period = THROTTLE_PERIOD_MIN;
    t->home = t->on ? 0 : 1;
    t->since = t->period - 1; /* the first measured window ends in the probe */
    t->warm = 1;
    throttle_use(s, t->home);
}

/* Books one step's wall time; at the end of a window, probes or decides.  A
 * probe switches to the other mode for THROTTLE_PROBE windows, the last of
 * them measured; then the faster mode is kept (the team must be 5 % slower
 * to lose it), and the next probe comes twice as late if the choice did not
 * change, soonest if it did or if the team suddenly got 50 % slower. */
static void throttle_step(struct dust_sim *s, double secs)
{
    sim_throttle *t = &s->thr;
    t->sum += secs;
    if (++t->steps < THROTTLE_WINDOW)
        return;
    double w = t->sum / t->steps, prev = t->ema[t->cur];
    t->sum = 0.0;
    t->steps = 0;
    if (t->warm > 0) { /* caches and pages still cold: not a measurement */
        t->warm--;
        return;
    }
    if (t->probe > 0) {
        if (--t->probe > 0)
            return;
        t->ema[t->cur] = w; /* the probe's last window */
        int best = t->ema[0] < 0.95 * t->ema[1] ? 0 : 1;
        t->period = best == t->home ? (t->period < THROTTLE_PERIOD_MAX ? 2 * t->period : THROTTLE_PERIOD_MAX)
                                    : THROTTLE_PERIOD_MIN;
        t->home = best;
        t->since = 0;
        throttle_use(s, best);
        return;
    }
    t->ema[t->cur] = prev > 0.0 ? 0.5 * (prev + w) : w;
    if (t->cur == 1 && prev > 0.0 && w > 1.5 * prev)
        t->since = t->period;
    if (++t->since >= t->period) {
        t->probe = THROTTLE_PROBE;
        throttle_use(s, !t->home);
    }
}

/* The device engine's step: upload what the host changed, step, and leave
 * the mirror stale until something reads it. */
static dust_status gpu_step(dust_sim *s, int64_t nsteps, char *err, size_t errlen)
{
    dust_status st;
    if (s->gpu_err) {
        SET_ERR("%s", s->gpu_msg);
        return s->gpu_err;
    }
    if (s->gpu_sync == SIM_GPU_HOST_NEWER) {
        if ((st = gpu_sim_upload(s->gpu, s, err, errlen)))
            return st;
        s->gpu_sync = SIM_GPU_IN_SYNC;
    }
    if (nsteps <= 0)
        return DUST_OK;
    st = gpu_sim_step(s->gpu, nsteps, err, errlen);
    s->gpu_sync = SIM_GPU_DEVICE_NEWER;
    s->step = gpu_sim_steps(s->gpu);
    s->time = (double)s->step * s->dt;
    return st;
}

dust_status dust_sim_step(dust_sim *s, int64_t nsteps, char *err, size_t errlen)
{
    if (s->gpu)
        return gpu_step(s, nsteps, err, errlen);
    if (nsteps <= 0)
        return DUST_OK;
    int rebuild;
    if (particle_pass_run(s, PASS_OPEN, &rebuild)) {
        SET_ERR("non-finite position or velocity at step %lld", (long long)s->step + 1);
        return DUST_ENONFINITE;
    }
    double t0 = s->thr.on ? monotonic() : 0.0;
    int zeroed = 0; /* f and t are zero (the last step ran sweep_run and zeroed them) */
    for (int64_t it = 0; it < nsteps; it++) {
        dust_status st;
        if (rebuild && (st = nlist_build(s, err, errlen)))
            return st;
        int last = it == nsteps - 1;
        int mode = last ? PASS_GATHER | PASS_CLOSE : PASS_GATHER | PASS_CLOSE | PASS_OPEN;
        int bad;
        if (s->team == NULL) { /* one thread: one sweep, the same numbers */
            bad = sweep_run(s, s->dt, last, &zeroed, &rebuild);
            if ((st = book_contact_pass(s, err, errlen)))
                return st;
        } else if (!last && (bad = team_sweep_run(s, s->dt, &zeroed, &rebuild)) >= 0) {
            /* the team: the same sweep by domains */
            if ((st = book_contact_pass(s, err, errlen)))
                return st;
        } else {
            zeroed = 0;
            if ((st = run_contact_pass(s, s->dt, err, errlen)))
                return st;
            bad = particle_pass_run(s, mode, &rebuild);
        }
        if (bad & 1) {
            SET_ERR("non-finite force or velocity at step %lld", (long long)s->step + 1);
            return DUST_ENONFINITE;
        }
        s->step++;
        s->time = (double)s->step * s->dt;
        if (s->thr.on) {
            double t1 = monotonic();
            s->thr.solo_steps += !s->thr.cur;
            throttle_step(s, t1 - t0);
            t0 = t1;
        }
        if (bad) {
            SET_ERR("non-finite position or velocity at step %lld", (long long)s->step + 1);
            return DUST_ENONFINITE;
        }
    }
    return DUST_OK;
}

int64_t dust_sim_steps(const dust_sim *s) { return s->step; }
double dust_sim_time(const dust_sim *s) { return s->time; }
double dust_sim_dt(const dust_sim *s) { return s->dt; }
double dust_sim_t_c(const dust_sim *s) { return s->t_c; }
size_t dust_sim_n(const dust_sim *s) { return s->n; }
int dust_sim_threads(const dust_sim *s) { return s->threads; }
const char *dust_sim_simd(const dust_sim *s) { return kernels_isa_name(s->isa); }
int64_t dust_sim_solo_steps(const dust_sim *s) { return s->thr.solo_steps; }
void dust_sim_set_fixed_threads(dust_sim *s, int fixed) { throttle_reset(s, fixed); }
const dust_effects *dust_sim_effects(const dust_sim *s) { return &s->effects; }
const double *dust_sim_positions(const dust_sim *s) { return sim_host(s)->x; }
const double *dust_sim_velocities(const dust_sim *s) { return sim_host(s)->v; }
const double *dust_sim_spins(const dust_sim *s) { return sim_host(s)->w; }
const double *dust_sim_forces(const dust_sim *s) { return sim_host(s)->f; }
const double *dust_sim_torques(const dust_sim *s) { return sim_host(s)->t; }
double *dust_sim_velocities_mut(dust_sim *s)
{
    sim_host(s);
    if (s->gpu)
        s->gpu_sync = SIM_GPU_HOST_NEWER;
    return s->v;
}
double *dust_sim_spins_mut(dust_sim *s)
{
    sim_host(s);
    if (s->gpu)
        s->gpu_sync = SIM_GPU_HOST_NEWER;
    return s->w;
}
double dust_sim_mass(const dust_sim *s, size_t i) { return s->mass[s->mat[i]]; }
double dust_sim_radius(const dust_sim *s, size_t i) { return s->radius[s->mat[i]]; }
double dust_sim_inertia(const dust_sim *s, size_t i) { return s->inertia[s->mat[i]]; }

/* Potential energies of slot k (a contact), J. */
static void slot_potentials(const struct dust_sim *s, size_t k, double *un, double *us, double *ur, double *ut)
{
    size_t i = (size_t)s->slot_i[k], j = (size_t)s->slot_j[k];
    const pair_kernel *pk = &s->pk[s->mat[i] * s->n_materials + s->mat[j]];
    double dx[3] = {s->x[3 * i] - s->x[3 * j], s->x[3 * i + 1] - s->x[3 * j + 1], s->x[3 * i + 2] - s->x[3 * j + 2]};
    double d = v3_norm(dx);
    double nc[3] = {dx[0] / d, dx[1] / d, dx[2] / d};
    *un = *us = *ur = *ut = 0.0;
    if (s->id_normal == NORMAL_JKR)
        *un = pk->fcdc * jkr_energy_over_fcdc(jkr_solve_s((pk->sumr - d) * pk->inv_delta0, s->sq[k]));
    double ni[3] = {0, 0, 0}, nj[3] = {0, 0, 0};
    if (s->ni) {
        slot_load3(s->ni, s->stride, k, ni);
        slot_load3(s->nj, s->stride, k, nj);
    }
    if (s->id_sliding == TANGENTIAL_WADA) {
        double sv[3], b;
        sliding_wada_displacement(ni, nj, nc, pk->ri, pk->rj, d, sv, &b);
        *us = sliding_wada_energy(pk->ks, sv);
    }
    if (s->id_rolling == TANGENTIAL_WADA)
        *ur = rolling_wada_energy(pk->kr, pk->R, ni, nj);
    if (s->id_twisting == TANGENTIAL_WADA)
        *ut = twisting_wada_energy(pk->kt, s->phi[k]);
}

/* Partial energy sums of one block (particles first, then slots). */
typedef struct energy_pass {
    const struct dust_sim *s;
    size_t nbp;
    double (*part)[6];
} energy_pass;

static void energy_chunk(void *ctx, size_t b)
{
    const energy_pass *ep = ctx;
    const struct dust_sim *s = ep->s;
    double *q = ep->part[b];
    if (b < ep->nbp) {
        size_t p1 = (b + 1) * SIM_BLOCK < s->n ? (b + 1) * SIM_BLOCK : s->n;
        for (size_t p = b * SIM_BLOCK; p < p1; p++) {
            int mt = s->mat[p];
            q[0] += 0.5 * s->mass[mt] * v3_norm2(&s->v[3 * p]);
            q[1] += 0.5 * s->inertia[mt] * v3_norm2(&s->w[3 * p]);
        }
    } else {
        size_t bb = b - ep->nbp;
        size_t k1 = (bb + 1) * SIM_BLOCK < s->n_slots ? (bb + 1) * SIM_BLOCK : s->n_slots;
        for (size_t k = bb * SIM_BLOCK; k < k1; k++) {
            if (!s->in_contact[k])
                continue;
            double un, us, ur, ut;
            slot_potentials(s, k, &un, &us, &ur, &ut);
            q[2] += un;
            q[3] += us;
            q[4] += ur;
            q[5] += ut;
        }
    }
}

/* The booked terms of the host state into e (the other terms untouched). */
static void booked_terms(const struct dust_sim *s, dust_energy *e)
{
    e->formed = s->e_formed;
    e->broken = s->e_broken;
    e->inel_sliding = s->e_inel_s;
    e->inel_rolling = s->e_inel_r;
    e->inel_twisting = s->e_inel_t;
    e->damping = s->e_damp;
}

void dust_sim_energy(const dust_sim *cs, dust_energy *e)
{
    const struct dust_sim *s = sim_host(cs);
    memset(e, 0, sizeof *e);
    /* fixed blocks, summed in order: independent of the thread count */
    size_t nbp = (s->n + SIM_BLOCK - 1) / SIM_BLOCK, nbs = (s->n_slots + SIM_BLOCK - 1) / SIM_BLOCK;
    size_t nb = nbp + nbs;
    double(*part)[6] = calloc(nb + 1, sizeof *part);
    if (!part) {
        e->total = NAN;
        return;
    }
    energy_pass ep = {s, nbp, part};
    pool_for(s->team, nb, energy_chunk, &ep);
    for (size_t b = 0; b < nb; b++) {
        e->kin_trans += part[b][0];
        e->kin_rot += part[b][1];
        e->u_normal += part[b][2];
        e->u_sliding += part[b][3];
        e->u_rolling += part[b][4];
        e->u_twisting += part[b][5];
    }
    free(part);
    booked_terms(s, e);
    e->total = e->kin_trans + e->kin_rot + e->u_normal + e->u_sliding + e->u_rolling + e->u_twisting + e->formed +
               e->broken + e->inel_sliding + e->inel_rolling + e->inel_twisting + e->damping;
}

void dust_sim_booked(const dust_sim *s, dust_energy *e)
{
    if (s->gpu && s->gpu_sync == SIM_GPU_DEVICE_NEWER) {
        gpu_sim_booked(s->gpu, e); /* cheap: the outcome checks poll this */
        return;
    }
    memset(e, 0, sizeof *e);
    booked_terms(s, e);
}

void dust_sim_counters(const dust_sim *s, dust_counters *c)
{
    if (s->gpu && s->gpu_sync == SIM_GPU_DEVICE_NEWER)
        gpu_sim_counters(s->gpu, c); /* cheap: progress lines poll this */
    else
        *c = s->cnt;
}

size_t dust_sim_contacts(const dust_sim *cs, int32_t *pairs, size_t cap)
{
    const struct dust_sim *s = sim_host(cs);
    size_t cnt = 0;
    for (size_t k = 0; k < s->n_slots; k++) {
        if (!s->in_contact[k])
            continue;
        if (cnt < cap) {
            pairs[2 * cnt] = s->slot_i[k];
            pairs[2 * cnt + 1] = s->slot_j[k];
        }
        cnt++;
    }
    return cnt;
}

dust_status dust_sim_contact_info(const dust_sim *cs, size_t idx, dust_contact_info *out)
{
    const struct dust_sim *s = sim_host(cs);
    memset(out, 0, sizeof *out);
    size_t cnt = 0;
    for (size_t k = 0; k < s->n_slots; k++) {
        if (!s->in_contact[k])
            continue;
        if (cnt++ != idx)
            continue;
        size_t i = (size_t)s->slot_i[k], j = (size_t)s->slot_j[k];
        const pair_kernel *pk = &s->pk[s->mat[i] * s->n_materials + s->mat[j]];
        double dx[3] = {s->x[3 * i] - s->x[3 * j], s->x[3 * i + 1] - s->x[3 * j + 1],
                        s->x[3 * i + 2] - s->x[3 * j + 2]};
        double d = v3_norm(dx);
        out->i = (int32_t)i;
        out->j = (int32_t)j;
        out->delta = pk->sumr - d;
        if (s->sq)
            out->a = pk->a0 * s->sq[k] * s->sq[k];
        if (s->ni) {
            slot_load3(s->ni, s->stride, k, out->ni);
            slot_load3(s->nj, s->stride, k, out->nj);
        }
        if (s->phi)
            out->phi_t = s->phi[k];
        slot_load3(s->sf, s->stride, k, out->force_i);
        if (s->sti) {
            slot_load3(s->sti, s->stride, k, out->torque_i);
            slot_load3(s->stj, s->stride, k, out->torque_j);
        }
        return DUST_OK;
    }
    return DUST_EINVAL;
}

/* The fragments of s (core/fragments.c) from its current contact list. */
dust_status dust_sim_fragments(const dust_sim *s, dust_fragments *out)
{
    if (!s || !out)
        return DUST_EINVAL;
    memset(out, 0, sizeof *out);
    size_t n = dust_sim_n(s);
    size_t nc = dust_sim_contacts(s, NULL, 0);
    int32_t *pairs = malloc((nc ? 2 * nc : 2) * sizeof *pairs);
    if (!pairs)
        return DUST_ENOMEM;
    size_t got = dust_sim_contacts(s, pairs, nc);
    if (got != nc) {
        free(pairs);
        return DUST_EINTERNAL;
    }
    dust_status st = dust_fragments_compute(n, pairs, nc, out);
    free(pairs);
    return st;
}
