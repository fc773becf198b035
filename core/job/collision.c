/*
 * collision.c -- the two-aggregate collision set-up of docs/model.md §15 and the
 * two-particle scene used by the validation cases of §13.3-4.
 *
 * Collision.  A (target) is built with rng stream (seed, 0) from
 * collision.aggregate, B (projectile) with stream (seed, 1) from
 * collision.projectile when projectile_differs, else from
 * collision.aggregate (§14.5), each by its method (dust_aggregate_build,
 * the registry of aggregates/registry.c) and of its material
 * (dust_scene_aggregate_material); a "file" aggregate takes the particle
 * set the caller read (loaded[0], loaded[1]; the projectile reuses the
 * target's set when it has none of its own).  Each comes centred on its
 * centre of mass.  The system's material table is A's followed by those of
 * B that differ from all of A's (bit for bit), at most DUST_MAX_MATERIALS.
 * B is translated by (X, b_imp, 0).  With D_ab = r_a + r_b + g, a pair
 * (a, b) whose lateral distance rho (in y, z, after the b_imp shift) is
 * below D_ab reaches centre distance D_ab at the x shift
 *
 *     X_ab = x_a - x_b + sqrt(D_ab^2 - rho^2),
 *
 * and X = max over those pairs makes the smallest surface gap exactly g:
 * every such pair then has x_b + X - x_a >= sqrt(D_ab^2 - rho^2) > 0, so its
 * distance is >= D_ab, with equality for the maximising pair, and pairs with
 * rho >= D_ab are at distance >= D_ab anyway.  The pairs are found with a
 * 2-D grid over (y, z) of cell edge D_max = 2 r_max + g holding the A
 * particles of each cell sorted by x descending; for a B particle the scan
 * of a cell stops once x_a - x_b + D_max <= X (no later candidate can exceed
 * the running maximum), so only the facing surfaces are examined: O(N)
 * beyond the sorts.  (Equal radii: D_ab = D_max = 2 r1 + g.)
 * Velocities (centre-of-mass frame): A gets +v M_B/(M_A + M_B) e_x, B gets
 * -v M_A/(M_A + M_B) e_x with M the aggregates' masses (computed as
 * N_B/(N_A + N_B) when every grain has the same material, as before
 * materials could differ); spins zero.  Particles [0, N_A) are the target,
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

#include "aggregates/aggregates.h"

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

/* The x shift X of B that makes the smallest surface gap exactly gap (see
 * the header).  xa, ra: na positions and radii of A; xb, rb: nb of B, before
 * the shift; b_imp: y shift of B.  *found = false when no pair can come
 * within r_a + r_b + gap laterally. */
static dust_status coll_x_shift(const double *xa, const double *ra, size_t na, const double *xb, const double *rb,
                                size_t nb, double b_imp, double gap, double *shift, bool *found)
{
    double rmax = 0.0;
    for (size_t i = 0; i < na; i++)
        rmax = fmax(rmax, ra[i]);
    for (size_t i = 0; i < nb; i++)
        rmax = fmax(rmax, rb[i]);
    const double dist = 2.0 * rmax + gap;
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
    coll_rec *reca = malloc(na * sizeof *reca);
    coll_rec *recb = malloc(nb * sizeof *recb);
    size_t *start = malloc((ncell + 1) * sizeof *start);
    if (!reca || !recb || !start) {
        free(reca);
        free(recb);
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
        reca[i].x = xa[3 * i];
        reca[i].idx = (int32_t)i;
        reca[i].cell = (int32_t)(cy * nz + cz);
    }
    qsort(reca, na, sizeof *reca, coll_cmp_cell_xdesc);
    size_t k = 0;
    for (size_t c = 0; c <= ncell; c++) {
        while (k < na && (size_t)reca[k].cell < c)
            k++;
        start[c] = k;
    }
    for (size_t i = 0; i < nb; i++) {
        recb[i].x = xb[3 * i];
        recb[i].idx = (int32_t)i;
        recb[i].cell = 0;
    }
    /* B particles with the smallest x first: they set a high running maximum
     * early, which makes the pruning effective. */
    qsort(recb, nb, sizeof *recb, coll_cmp_xasc);

    double best = -INFINITY;
    for (size_t q = 0; q < nb; q++) {
        size_t ib = (size_t)recb[q].idx;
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
                    double xax = reca[r].x;
                    if (*found && xax - xbx + dist <= best)
                        break; /* sorted by x descending: no better candidate follows */
                    size_t ia = (size_t)reca[r].idx;
                    double dy = yb - xa[3 * ia + 1], dz = zb - xa[3 * ia + 2];
                    double rho2 = dy * dy + dz * dz;
                    double dab = ra[ia] + rb[ib] + gap, d2 = dab * dab;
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
    free(reca);
    free(recb);
    free(start);
    *shift = best;
    return DUST_OK;
}

/* -------------------------------------------------------------- collision */

/* Per-particle radii of a built aggregate, from its material table. */
static double *coll_radii(const dust_system *s)
{
    double *r = malloc((s->n ? s->n : 1) * sizeof *r);
    if (r != NULL)
        for (size_t i = 0; i < s->n; i++)
            r[i] = s->materials[s->material[i]].radius;
    return r;
}


static double coll_mass(const dust_system *s)
{
    double m = 0.0;
    for (size_t i = 0; i < s->n; i++) {
        const dust_material *mt = &s->materials[s->material[i]];
        m += mt->density * mt->radius * mt->radius * mt->radius;
    }
    return m;
}

dust_status dust_collision_build(const dust_scene *sc, dust_system *sys, dust_aggregate_report *rep_a,
                                 dust_aggregate_report *rep_b, char *err, size_t errlen)
{
    return dust_collision_build_loaded(sc, NULL, sys, rep_a, rep_b, err, errlen);
}

dust_status dust_collision_build_loaded(const dust_scene *sc, const dust_particle_set *const loaded[2],
                                        dust_system *sys, dust_aggregate_report *rep_a,
                                        dust_aggregate_report *rep_b, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!sc || !sys) {
        if (err)
            snprintf(err, errlen, "dust_collision_build: NULL argument");
        return DUST_EINVAL;
    }
    const dust_collision_setup *cs = &sc->collision;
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
    const char *path[2] = {"setup.aggregate", cs->projectile_differs ? "setup.projectile" : "setup.aggregate"};
    const char *role[2] = {"target", "projectile"};
    const dust_particle_set *set[2] = {loaded ? loaded[0] : NULL, loaded ? loaded[1] : NULL};
    if (set[1] == NULL && !cs->projectile_differs)
        set[1] = set[0];
    dust_status st;
    for (int k = 0; k < 2; k++) {
        st = dust_aggregate_check(dust_scene_aggregate(sc, k), dust_scene_aggregate_material(sc, k), path[k], err,
                                  errlen);
        if (st != DUST_OK)
            return st;
    }

    dust_system ag[2];
    memset(ag, 0, sizeof ag);
    memset(sys, 0, sizeof *sys);
    dust_aggregate_report rep[2];
    dust_rng rng;
    char sub[512];
    double *rad[2] = {NULL, NULL};
    for (int k = 0; k < 2; k++) {
        dust_rng_seed(&rng, cs->seed, (uint64_t)k);
        st = dust_aggregate_build(dust_scene_aggregate(sc, k), dust_scene_aggregate_material(sc, k), set[k], &rng,
                                  &ag[k], &rep[k], sub, sizeof sub);
        if (st != DUST_OK) {
            if (err)
                snprintf(err, errlen, "%s (%s): %s", role[k], path[k], sub);
            goto done;
        }
    }

    /* the material table: A's, then B's new ones */
    dust_material table[DUST_MAX_MATERIALS];
    int nt = ag[0].n_materials;
    uint8_t map_b[DUST_MAX_MATERIALS];
    memcpy(table, ag[0].materials, (size_t)nt * sizeof table[0]);
    for (int q = 0; q < ag[1].n_materials; q++) {
        int k = 0;
        while (k < nt && !dust_material_same(&table[k], &ag[1].materials[q]))
            k++;
        if (k == nt) {
            if (nt == DUST_MAX_MATERIALS) {
                st = DUST_EINVAL;
                if (err)
                    snprintf(err, errlen, "collision: target and projectile together have more than %d distinct "
                                          "materials and radii",
                             DUST_MAX_MATERIALS);
                goto done;
            }
            table[nt++] = ag[1].materials[q];
        }
        map_b[q] = (uint8_t)k;
    }

    rad[0] = coll_radii(&ag[0]);
    rad[1] = coll_radii(&ag[1]);
    if (!rad[0] || !rad[1]) {
        st = DUST_ENOMEM;
        if (err)
            snprintf(err, errlen, "collision: out of memory");
        goto done;
    }
    const double b_imp = cs->impact_parameter;
    double shift = 0.0;
    bool found = false;
    st = coll_x_shift(ag[0].x, rad[0], ag[0].n, ag[1].x, rad[1], ag[1].n, b_imp, cs->gap, &shift, &found);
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
                     "r_a + r_b + gap of the target",
                     b_imp);
        goto done;
    }

    size_t na = ag[0].n, nb = ag[1].n;
    st = dust_system_alloc(sys, na + nb, ag[0].n_contacts + ag[1].n_contacts);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "collision: cannot allocate a system of %zu particles", na + nb);
        goto done;
    }
    sys->n_materials = nt;
    memcpy(sys->materials, table, (size_t)nt * sizeof table[0]);
    sys->n_target = na;
    sys->n_projectile = nb;
    const double v = cs->relative_velocity;
    double va, vb;
    if (nt == 1) {
        const double ntot = (double)(na + nb);
        va = v * (double)nb / ntot;
        vb = -v * (double)na / ntot;
    } else {
        const double ma = coll_mass(&ag[0]), mb = coll_mass(&ag[1]);
        va = v * mb / (ma + mb);
        vb = -v * ma / (ma + mb);
    }
    for (size_t i = 0; i < na; i++) {
        for (int d = 0; d < 3; d++) {
            sys->x[3 * i + d] = ag[0].x[3 * i + d];
            sys->v[3 * i + d] = 0.0;
            sys->w[3 * i + d] = 0.0;
        }
        sys->v[3 * i] = va;
        sys->material[i] = ag[0].material[i];
    }
    for (size_t i = 0; i < nb; i++) {
        size_t o = na + i;
        sys->x[3 * o] = ag[1].x[3 * i] + shift;
        sys->x[3 * o + 1] = ag[1].x[3 * i + 1] + b_imp;
        sys->x[3 * o + 2] = ag[1].x[3 * i + 2];
        for (int d = 0; d < 3; d++) {
            sys->v[3 * o + d] = 0.0;
            sys->w[3 * o + d] = 0.0;
        }
        sys->v[3 * o] = vb;
        sys->material[o] = map_b[ag[1].material[i]];
    }
    memcpy(sys->contacts, ag[0].contacts, 2 * ag[0].n_contacts * sizeof *ag[0].contacts);
    for (size_t c = 0; c < ag[1].n_contacts; c++) {
        sys->contacts[2 * (ag[0].n_contacts + c)] = ag[1].contacts[2 * c] + (int32_t)na;
        sys->contacts[2 * (ag[0].n_contacts + c) + 1] = ag[1].contacts[2 * c + 1] + (int32_t)na;
    }
    if (rep_a)
        *rep_a = rep[0];
    if (rep_b)
        *rep_b = rep[1];

done:
    free(rad[0]);
    free(rad[1]);
    dust_system_free(&ag[0]);
    dust_system_free(&ag[1]);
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
