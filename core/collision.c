/*
 * collision.c -- the two-aggregate collision set-up of docs/model.md §15 and the
 * two-particle scene used by the validation cases of §13.3-4.
 *
 * Collision.  A (target) is built with rng stream (seed, 0) from
 * collision.aggregate, B (projectile) with stream (seed, 1) from
 * collision.projectile when projectile_differs, else from
 * collision.aggregate (§14.5).  Each comes centred on its centre of mass.
 * B is translated by (X, b_imp, 0).  With D = 2 r1 + g, a pair (a, b) whose
 * lateral distance rho (in y, z, after the b_imp shift) is below D reaches
 * centre distance D at the x shift
 *
 *     X_ab = x_a - x_b + sqrt(D^2 - rho^2),
 *
 * and X = max over those pairs makes the smallest surface gap exactly g:
 * every such pair then has x_b + X - x_a >= sqrt(D^2 - rho^2) > 0, so its
 * distance is >= D, with equality for the maximising pair, and pairs with
 * rho >= D are at distance >= D anyway.  The pairs are found with a 2-D grid
 * over (y, z) of cell edge D holding the A particles of each cell sorted by
 * x descending; for a B particle the scan of a cell stops once
 * x_a - x_b + D <= X (no later candidate can exceed the running maximum), so
 * only the facing surfaces are examined: O(N) beyond the sorts.
 * Velocities (centre-of-mass frame): A gets +v N_B/(N_A + N_B) e_x, B gets
 * -v N_A/(N_A + N_B) e_x; spins zero.  Particles [0, N_A) are the target,
 * [N_A, N_A + N_B) the projectile; B's contacts are offset by N_A.
 *
 * Pair.  Particle i = 0 sits at the origin and moves with +v/2 e_x;
 * particle j = 1 sits on the +x side, displaced by `offset` along +y, and
 * moves with -v/2 e_x.  Head-on the centre distance is d = 2 r1 + gap.  With
 * an offset b < 2 r1 the x separation is sqrt((2 r1)^2 - b^2) + gap, so that
 * the pair flies exactly `gap` before touching (t_touch = gap / v, and the
 * default gap v dt (10 + 1/2) keeps touching at mid-step); for b >= 2 r1 (a
 * miss) it is 2 r1 + gap.  Spins spin_i, spin_j; no initial contact.
 *
 * Units SI (m, m/s, rad/s).  The scene is expected resolved
 * (dust_scene_resolve); unresolved NaN fields are refused.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "job_internal.h"

/* ------------------------------------------------------------ gap search */

/* One particle in the sorted tables of the gap search; the sort key is
 * carried in the record, so the comparators need no outside state. */
typedef struct coll_rec {
    double x;     /* sort key */
    int32_t idx;  /* particle index */
    int32_t cell; /* 2-D cell */
} coll_rec;

static int coll_cmp_cell_xdesc(const void *pa, const void *pb)
{
    const coll_rec *a = pa, *b = pb;
    if (a->cell != b->cell)
        return a->cell < b->cell ? -1 : 1;
    if (a->x != b->x)
        return a->x > b->x ? -1 : 1;
    return (a->idx > b->idx) - (a->idx < b->idx);
}

static int coll_cmp_xasc(const void *pa, const void *pb)
{
    const coll_rec *a = pa, *b = pb;
    if (a->x != b->x)
        return a->x < b->x ? -1 : 1;
    return (a->idx > b->idx) - (a->idx < b->idx);
}

/* The x shift X of B that makes the smallest centre distance exactly dist
 * (see the header).  xa: na positions of A; xb: nb positions of B, before the
 * shift; b_imp: y shift of B.  *found = false when no pair can come within
 * dist laterally. */
static dust_status coll_x_shift(const double *xa, size_t na, const double *xb, size_t nb, double b_imp,
                                double dist, double *shift, bool *found)
{
    *found = false;
    double ymin = INFINITY, ymax = -INFINITY, zmin = INFINITY, zmax = -INFINITY;
    for (size_t i = 0; i < na; i++) {
        ymin = fmin(ymin, xa[3 * i + 1]);
        ymax = fmax(ymax, xa[3 * i + 1]);
        zmin = fmin(zmin, xa[3 * i + 2]);
        zmax = fmax(zmax, xa[3 * i + 2]);
    }
    long ny = (long)floor((ymax - ymin) / dist) + 1;
    long nz = (long)floor((zmax - zmin) / dist) + 1;
    size_t ncell = (size_t)ny * (size_t)nz;
    coll_rec *ra = malloc(na * sizeof *ra);
    coll_rec *rb = malloc(nb * sizeof *rb);
    size_t *start = malloc((ncell + 1) * sizeof *start);
    if (!ra || !rb || !start) {
        free(ra);
        free(rb);
        free(start);
        return DUST_ENOMEM;
    }
    for (size_t i = 0; i < na; i++) {
        long cy = (long)floor((xa[3 * i + 1] - ymin) / dist);
        long cz = (long)floor((xa[3 * i + 2] - zmin) / dist);
        if (cy >= ny)
            cy = ny - 1;
        if (cz >= nz)
            cz = nz - 1;
        ra[i].x = xa[3 * i];
        ra[i].idx = (int32_t)i;
        ra[i].cell = (int32_t)(cy * nz + cz);
    }
    qsort(ra, na, sizeof *ra, coll_cmp_cell_xdesc);
    size_t k = 0;
    for (size_t c = 0; c <= ncell; c++) {
        while (k < na && (size_t)ra[k].cell < c)
            k++;
        start[c] = k;
    }
    for (size_t i = 0; i < nb; i++) {
        rb[i].x = xb[3 * i];
        rb[i].idx = (int32_t)i;
        rb[i].cell = 0;
    }
    /* B particles with the smallest x first: they set a high running maximum
     * early, which makes the pruning effective. */
    qsort(rb, nb, sizeof *rb, coll_cmp_xasc);

    double best = -INFINITY;
    const double d2 = dist * dist;
    for (size_t q = 0; q < nb; q++) {
        size_t ib = (size_t)rb[q].idx;
        double xbx = xb[3 * ib], yb = xb[3 * ib + 1] + b_imp, zb = xb[3 * ib + 2];
        long cy = (long)floor((yb - ymin) / dist);
        long cz = (long)floor((zb - zmin) / dist);
        for (long ey = cy - 1; ey <= cy + 1; ey++) {
            if (ey < 0 || ey >= ny)
                continue;
            for (long ez = cz - 1; ez <= cz + 1; ez++) {
                if (ez < 0 || ez >= nz)
                    continue;
                size_t c = (size_t)(ey * nz + ez);
                for (size_t r = start[c]; r < start[c + 1]; r++) {
                    double xax = ra[r].x;
                    if (*found && xax - xbx + dist <= best)
                        break; /* sorted by x descending: no better candidate follows */
                    size_t ia = (size_t)ra[r].idx;
                    double dy = yb - xa[3 * ia + 1], dz = zb - xa[3 * ia + 2];
                    double rho2 = dy * dy + dz * dz;
                    if (rho2 >= d2)
                        continue;
                    double cand = xax - xbx + sqrt(d2 - rho2);
                    if (!*found || cand > best) {
                        best = cand;
                        *found = true;
                    }
                }
            }
        }
    }
    free(ra);
    free(rb);
    free(start);
    *shift = best;
    return DUST_OK;
}

/* -------------------------------------------------------------- collision */

dust_status dust_collision_build(const dust_scene *sc, dust_system *sys, dust_cpe_report *rep_a,
                                 dust_cpe_report *rep_b, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!sc || !sys) {
        if (err)
            snprintf(err, errlen, "dust_collision_build: NULL argument");
        return DUST_EINVAL;
    }
    const dust_collision_setup *cs = &sc->collision;
    const double r1 = sc->material.radius;
    if (!(cs->relative_velocity > 0.0 && isfinite(cs->relative_velocity))) {
        if (err)
            snprintf(err, errlen, "setup.relative_velocity must be > 0 and finite, got %g",
                     cs->relative_velocity);
        return DUST_EINVAL;
    }
    if (!(cs->gap >= 0.0 && isfinite(cs->gap))) {
        if (err)
            snprintf(err, errlen, "setup.gap must be >= 0 and finite (resolve the scene first), got %g",
                     cs->gap);
        return DUST_EINVAL;
    }
    if (!isfinite(cs->impact_parameter)) {
        if (err)
            snprintf(err, errlen, "setup.impact_parameter must be finite, got %g", cs->impact_parameter);
        return DUST_EINVAL;
    }
    const dust_cpe_params *pa = &cs->aggregate;
    const dust_cpe_params *pb = cs->projectile_differs ? &cs->projectile : &cs->aggregate;
    dust_status st = dust_cpe_params_check(pa, "setup.aggregate", err, errlen);
    if (st != DUST_OK)
        return st;
    st = dust_cpe_params_check(pb, cs->projectile_differs ? "setup.projectile" : "setup.aggregate", err,
                               errlen);
    if (st != DUST_OK)
        return st;

    dust_system a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(sys, 0, sizeof *sys);
    dust_cpe_report ra, rb;
    dust_rng rng;
    char sub[256];

    dust_rng_seed(&rng, cs->seed, 0);
    st = dust_cpe_build(pa, &sc->material, &rng, &a, &ra, sub, sizeof sub);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "target: %s", sub);
        return st;
    }
    dust_rng_seed(&rng, cs->seed, 1);
    st = dust_cpe_build(pb, &sc->material, &rng, &b, &rb, sub, sizeof sub);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "projectile: %s", sub);
        dust_system_free(&a);
        return st;
    }

    const double b_imp = cs->impact_parameter;
    const double dist = 2.0 * r1 + cs->gap;
    double shift = 0.0;
    bool found = false;
    st = coll_x_shift(a.x, a.n, b.x, b.n, b_imp, dist, &shift, &found);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "collision: out of memory placing the projectile");
        goto done;
    }
    if (!found) {
        st = DUST_EINVAL;
        if (err)
            snprintf(err, errlen,
                     "setup.impact_parameter %g m is too large: no monomer of the projectile passes within "
                     "2 r1 + gap of the target",
                     b_imp);
        goto done;
    }

    size_t na = a.n, nb = b.n;
    st = dust_system_alloc(sys, na + nb, a.n_contacts + b.n_contacts);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "collision: cannot allocate a system of %zu particles", na + nb);
        goto done;
    }
    sys->n_materials = 1;
    sys->materials[0] = sc->material;
    sys->n_target = na;
    sys->n_projectile = nb;
    const double v = cs->relative_velocity;
    const double ntot = (double)(na + nb);
    const double va = v * (double)nb / ntot, vb = -v * (double)na / ntot;
    for (size_t i = 0; i < na; i++) {
        for (int d = 0; d < 3; d++) {
            sys->x[3 * i + d] = a.x[3 * i + d];
            sys->v[3 * i + d] = 0.0;
            sys->w[3 * i + d] = 0.0;
        }
        sys->v[3 * i] = va;
        sys->material[i] = 0;
    }
    for (size_t i = 0; i < nb; i++) {
        size_t o = na + i;
        sys->x[3 * o] = b.x[3 * i] + shift;
        sys->x[3 * o + 1] = b.x[3 * i + 1] + b_imp;
        sys->x[3 * o + 2] = b.x[3 * i + 2];
        for (int d = 0; d < 3; d++) {
            sys->v[3 * o + d] = 0.0;
            sys->w[3 * o + d] = 0.0;
        }
        sys->v[3 * o] = vb;
        sys->material[o] = 0;
    }
    memcpy(sys->contacts, a.contacts, 2 * a.n_contacts * sizeof *a.contacts);
    for (size_t c = 0; c < b.n_contacts; c++) {
        sys->contacts[2 * (a.n_contacts + c)] = b.contacts[2 * c] + (int32_t)na;
        sys->contacts[2 * (a.n_contacts + c) + 1] = b.contacts[2 * c + 1] + (int32_t)na;
    }
    if (rep_a)
        *rep_a = ra;
    if (rep_b)
        *rep_b = rb;

done:
    dust_system_free(&a);
    dust_system_free(&b);
    return st;
}

/* ------------------------------------------------------------------- pair */

dust_status dust_pair_build(const dust_scene *sc, dust_system *sys, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!sc || !sys) {
        if (err)
            snprintf(err, errlen, "dust_pair_build: NULL argument");
        return DUST_EINVAL;
    }
    const dust_pair_setup *ps = &sc->pair;
    const double r1 = sc->material.radius;
    if (!(ps->relative_velocity > 0.0 && isfinite(ps->relative_velocity))) {
        if (err)
            snprintf(err, errlen, "setup.relative_velocity must be > 0 and finite, got %g", ps->relative_velocity);
        return DUST_EINVAL;
    }
    if (!(ps->gap >= 0.0 && isfinite(ps->gap))) {
        if (err)
            snprintf(err, errlen, "setup.gap must be >= 0 and finite (resolve the scene first), got %g", ps->gap);
        return DUST_EINVAL;
    }
    if (!isfinite(ps->offset)) {
        if (err)
            snprintf(err, errlen, "setup.offset must be finite, got %g", ps->offset);
        return DUST_EINVAL;
    }
    for (int d = 0; d < 3; d++) {
        if (!isfinite(ps->spin_i[d]) || !isfinite(ps->spin_j[d])) {
            if (err)
                snprintf(err, errlen, "setup.spin_%c must be finite", isfinite(ps->spin_i[d]) ? 'j' : 'i');
            return DUST_EINVAL;
        }
    }
    memset(sys, 0, sizeof *sys);
    dust_status st = dust_system_alloc(sys, 2, 0);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "pair: cannot allocate the system");
        return st;
    }
    sys->n_materials = 1;
    sys->materials[0] = sc->material;
    sys->n_target = 1;
    sys->n_projectile = 1;
    const double b = ps->offset, dtouch = 2.0 * r1;
    const double dx = fabs(b) < dtouch ? sqrt(dtouch * dtouch - b * b) + ps->gap : dtouch + ps->gap;
    const double v = ps->relative_velocity;
    for (int d = 0; d < 3; d++) {
        sys->x[d] = 0.0;
        sys->x[3 + d] = 0.0;
        sys->v[d] = 0.0;
        sys->v[3 + d] = 0.0;
        sys->w[d] = ps->spin_i[d];
        sys->w[3 + d] = ps->spin_j[d];
    }
    sys->x[3] = dx;
    sys->x[4] = b;
    sys->v[0] = 0.5 * v;
    sys->v[3] = -0.5 * v;
    sys->material[0] = 0;
    sys->material[1] = 0;
    return DUST_OK;
}
