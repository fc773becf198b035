/*
 * state.c -- export and import of the full simulation state, for
 * checkpoints (dust_state in dust.h).
 *
 * What makes a continuation bitwise identical to an uninterrupted run:
 *   - positions, velocities, spins, and the force and torque of the last
 *     step (velocity Verlet opens the next step with a half kick by them);
 *   - every contact with its history: pointers, twist angle and the normal
 *     of the last step, the JKR Newton start value (it decides the rounding
 *     of the next root), the damping force of the last step (work booking);
 *   - the neighbour list as it was: the slot set decides the block
 *     boundaries of the energy sums, and the reference positions decide when
 *     the next rebuild happens.  Both follow from the positions at the last
 *     build (x_ref), so the import builds the list from x_ref, exactly as the
 *     original run did, then puts the current positions back;
 *   - the clock, the energy bookings and the counters.
 * The thread count is free: results do not depend on it (engine/layout.h).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/nlist.h"
#include "engine/sim.h"

#define SET_ERR(...)                                                                                             \
    do {                                                                                                         \
        if (err && errlen)                                                                                       \
            snprintf(err, errlen, __VA_ARGS__);                                                                  \
    } while (0)

void dust_state_free(dust_state *st)
{
    if (!st)
        return;
    free(st->x);
    free(st->v);
    free(st->w);
    free(st->f);
    free(st->t);
    free(st->x_ref);
    free(st->material);
    free(st->pairs);
    free(st->sqrt_q);
    free(st->ni);
    free(st->nj);
    free(st->phi);
    free(st->nc_prev);
    free(st->f_damp);
    memset(st, 0, sizeof *st);
}

static double *dup_doubles(const double *src, size_t count)
{
    double *d = malloc((count ? count : 1) * sizeof *d);
    if (d && count)
        memcpy(d, src, count * sizeof *d);
    return d;
}

dust_status dust_sim_export(const dust_sim *cs, dust_state *out)
{
    const struct dust_sim *s = sim_host(cs);
    memset(out, 0, sizeof *out);
    if (s->gpu_err)
        return s->gpu_err;
    out->effects = s->effects;
    out->n_materials = s->n_materials;
    memcpy(out->materials, s->materials, sizeof out->materials);
    out->time_step = s->h;
    out->skin = s->skin;
    out->creation = s->creation;
    out->step = s->step;
    out->time = s->time;
    size_t n = s->n;
    out->n = n;
    out->x = dup_doubles(s->x, 3 * n);
    out->v = dup_doubles(s->v, 3 * n);
    out->w = dup_doubles(s->w, 3 * n);
    out->f = dup_doubles(s->f, 3 * n);
    out->t = dup_doubles(s->t, 3 * n);
    out->x_ref = dup_doubles(s->x_ref, 3 * n);
    out->material = malloc(n ? n : 1);
    size_t nc = 0;
    for (size_t k = 0; k < s->n_slots; k++)
        nc += s->in_contact[k];
    out->n_contacts = nc;
    out->pairs = malloc((2 * nc + 2) * sizeof *out->pairs);
    int ok = out->x && out->v && out->w && out->f && out->t && out->x_ref && out->material && out->pairs;
    if (s->sq)
        ok = ok && (out->sqrt_q = malloc((nc + 1) * sizeof(double)));
    if (s->ni)
        ok = ok && (out->ni = malloc((3 * nc + 1) * sizeof(double))) && (out->nj = malloc((3 * nc + 1) * sizeof(double)));
    if (s->phi)
        ok = ok && (out->phi = malloc((nc + 1) * sizeof(double))) &&
             (out->nc_prev = malloc((3 * nc + 1) * sizeof(double)));
    if (s->fdp)
        ok = ok && (out->f_damp = malloc((nc + 1) * sizeof(double)));
    if (!ok) {
        dust_state_free(out);
        return DUST_ENOMEM;
    }
    if (n)
        memcpy(out->material, s->mat, n);
    size_t c = 0;
    for (size_t k = 0; k < s->n_slots; k++) {
        if (!s->in_contact[k])
            continue;
        out->pairs[2 * c] = s->slot_i[k];
        out->pairs[2 * c + 1] = s->slot_j[k];
        if (s->sq)
            out->sqrt_q[c] = s->sq[k];
        if (s->ni) {
            slot_load3(s->ni, s->stride, k, &out->ni[3 * c]);
            slot_load3(s->nj, s->stride, k, &out->nj[3 * c]);
        }
        if (s->phi) {
            out->phi[c] = s->phi[k];
            slot_load3(s->ncp, s->stride, k, &out->nc_prev[3 * c]);
        }
        if (s->fdp)
            out->f_damp[c] = s->fdp[k];
        c++;
    }
    out->e_formed = s->e_formed;
    out->e_broken = s->e_broken;
    out->e_inel_sliding = s->e_inel_s;
    out->e_inel_rolling = s->e_inel_r;
    out->e_inel_twisting = s->e_inel_t;
    out->e_damping = s->e_damp;
    out->counters = s->cnt;
    return DUST_OK;
}

static int all_finite(const double *a, size_t count)
{
    for (size_t k = 0; k < count; k++)
        if (!isfinite(a[k]))
            return 0;
    return 1;
}

dust_status dust_sim_import(dust_sim **out, const dust_state *st, int threads, char *err, size_t errlen)
{
    *out = NULL;
    if (!st->x || !st->v || !st->w || !st->f || !st->t || !st->x_ref || !st->material ||
        (st->n_contacts && !st->pairs)) {
        SET_ERR("state: missing particle or contact arrays");
        return DUST_EINVAL;
    }
    if (!all_finite(st->f, 3 * st->n) || !all_finite(st->t, 3 * st->n) || !all_finite(st->x_ref, 3 * st->n)) {
        SET_ERR("state: non-finite force, torque or reference position");
        return DUST_EINVAL;
    }
    if (st->step < 0 || !isfinite(st->time)) {
        SET_ERR("state: bad clock (step %lld, time %g)", (long long)st->step, st->time);
        return DUST_EINVAL;
    }
    dust_system view;
    memset(&view, 0, sizeof view);
    view.n = st->n;
    view.x = st->x;
    view.v = st->v;
    view.w = st->w;
    view.material = st->material;
    view.n_materials = st->n_materials;
    memcpy(view.materials, st->materials, sizeof view.materials);
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = st->effects;
    p.time_step = st->time_step;
    p.threads = threads;
    p.skin = st->skin;
    p.creation = st->creation;
    if (!(st->skin > 0.0 && isfinite(st->skin))) {
        SET_ERR("state: skin must be > 0, got %g", st->skin);
        return DUST_EINVAL;
    }
    struct dust_sim *s;
    dust_status rc = sim_create(&s, &view, &p, err, errlen);
    if (rc)
        return rc;
    /* history arrays must match the effects */
    if ((s->id_normal == NORMAL_JKR) != (st->sqrt_q != NULL) ||
        ((s->flags & EFFECT_NEEDS_POINTERS) != 0) != (st->ni != NULL && st->nj != NULL) ||
        ((s->flags & EFFECT_NEEDS_TWIST) != 0) != (st->phi != NULL && st->nc_prev != NULL) ||
        ((s->flags & EFFECT_NEEDS_FORCE_HISTORY) != 0) != (st->f_damp != NULL)) {
        SET_ERR("state: contact history does not match the effects");
        dust_sim_destroy(&s);
        return DUST_EINVAL;
    }
    /* the neighbour list of the original run: built from x_ref */
    size_t n = s->n;
    memcpy(s->x, st->x_ref, 3 * n * sizeof(double));
    rc = nlist_build(s, err, errlen);
    memcpy(s->x, st->x, 3 * n * sizeof(double));
    if (rc) {
        dust_sim_destroy(&s);
        return rc;
    }
    s->cnt.nlist_builds--; /* the rebuild of the original list is not a new build */
    int64_t prev_i = -1, prev_j = -1;
    for (size_t c = 0; c < st->n_contacts; c++) {
        int32_t i = st->pairs[2 * c], j = st->pairs[2 * c + 1];
        if (i < 0 || j <= i || (size_t)j >= n || i < prev_i || (i == prev_i && j <= prev_j)) {
            SET_ERR("state: contact %zu (%d, %d) is invalid or out of canonical order", c, i, j);
            dust_sim_destroy(&s);
            return DUST_EINVAL;
        }
        prev_i = i;
        prev_j = j;
        int64_t lo = nlist_find_slot(s, i, j);
        if (lo < 0) {
            SET_ERR("state: contact (%d, %d) is beyond the neighbour reach of the saved reference positions", i, j);
            dust_sim_destroy(&s);
            return DUST_EINVAL;
        }
        size_t k = (size_t)lo;
        s->in_contact[k] = 1;
        if (s->sq)
            s->sq[k] = st->sqrt_q[c];
        if (s->ni) {
            slot_store3(s->ni, s->stride, k, &st->ni[3 * c]);
            slot_store3(s->nj, s->stride, k, &st->nj[3 * c]);
        }
        if (s->phi) {
            s->phi[k] = st->phi[c];
            slot_store3(s->ncp, s->stride, k, &st->nc_prev[3 * c]);
        }
        if (s->fdp)
            s->fdp[k] = st->f_damp[c];
    }
    size_t nc = st->n_contacts;
    if ((s->sq && !all_finite(st->sqrt_q, nc)) || (s->ni && (!all_finite(st->ni, 3 * nc) || !all_finite(st->nj, 3 * nc))) ||
        (s->phi && (!all_finite(st->phi, nc) || !all_finite(st->nc_prev, 3 * nc))) ||
        (s->fdp && !all_finite(st->f_damp, nc))) {
        SET_ERR("state: non-finite contact history");
        dust_sim_destroy(&s);
        return DUST_EINVAL;
    }
    memcpy(s->f, st->f, 3 * n * sizeof(double));
    memcpy(s->t, st->t, 3 * n * sizeof(double));
    s->step = st->step;
    s->time = st->time;
    s->e_formed = st->e_formed;
    s->e_broken = st->e_broken;
    s->e_inel_s = st->e_inel_sliding;
    s->e_inel_r = st->e_inel_rolling;
    s->e_inel_t = st->e_inel_twisting;
    s->e_damp = st->e_damping;
    s->cnt = st->counters;
    *out = s;
    return DUST_OK;
}

static size_t name_len(const char *s)
{
    size_t k = 0;
    while (k < DUST_EFFECT_NAME_MAX && s[k])
        k++;
    return k;
}

#define HASH_VAL(h, v) ((h) = dust_fnv1a((h), &(v), sizeof(v)))
#define HASH_ARR(h, a, count)                                                                                    \
    do {                                                                                                         \
        uint64_t present_ = (a) != NULL;                                                                         \
        HASH_VAL(h, present_);                                                                                   \
        if (a)                                                                                                   \
            (h) = dust_fnv1a((h), (a), (count) * sizeof *(a));                                                   \
    } while (0)

uint64_t dust_state_hash(const dust_state *st)
{
    uint64_t h = DUST_FNV1A_BASIS;
    for (int k = 0; k < DUST_KIND_COUNT; k++)
        h = dust_fnv1a(h, st->effects.name[k], name_len(st->effects.name[k]));
    HASH_VAL(h, st->effects.damping_ratio);
    HASH_VAL(h, st->effects.t_vis);
    int32_t nm = st->n_materials;
    HASH_VAL(h, nm);
    for (int a = 0; a < st->n_materials && a < DUST_MAX_MATERIALS; a++) {
        double v[DUST_MATERIAL_FIELDS];
        dust_material_values(&st->materials[a], v);
        HASH_VAL(h, v);
    }
    int32_t cr = (int32_t)st->creation;
    HASH_VAL(h, st->time_step);
    HASH_VAL(h, st->skin);
    HASH_VAL(h, cr);
    HASH_VAL(h, st->step);
    HASH_VAL(h, st->time);
    uint64_t n = st->n, nc = st->n_contacts;
    HASH_VAL(h, n);
    HASH_ARR(h, st->x, 3 * n);
    HASH_ARR(h, st->v, 3 * n);
    HASH_ARR(h, st->w, 3 * n);
    HASH_ARR(h, st->f, 3 * n);
    HASH_ARR(h, st->t, 3 * n);
    HASH_ARR(h, st->x_ref, 3 * n);
    HASH_ARR(h, st->material, n);
    HASH_VAL(h, nc);
    HASH_ARR(h, st->pairs, 2 * nc);
    HASH_ARR(h, st->sqrt_q, nc);
    HASH_ARR(h, st->ni, 3 * nc);
    HASH_ARR(h, st->nj, 3 * nc);
    HASH_ARR(h, st->phi, nc);
    HASH_ARR(h, st->nc_prev, 3 * nc);
    HASH_ARR(h, st->f_damp, nc);
    HASH_VAL(h, st->e_formed);
    HASH_VAL(h, st->e_broken);
    HASH_VAL(h, st->e_inel_sliding);
    HASH_VAL(h, st->e_inel_rolling);
    HASH_VAL(h, st->e_inel_twisting);
    HASH_VAL(h, st->e_damping);
    HASH_VAL(h, st->counters.contacts);
    HASH_VAL(h, st->counters.created);
    HASH_VAL(h, st->counters.deleted);
    HASH_VAL(h, st->counters.inel_sliding);
    HASH_VAL(h, st->counters.inel_rolling);
    HASH_VAL(h, st->counters.inel_twisting);
    HASH_VAL(h, st->counters.nlist_builds);
    return h;
}
