/*
 * aggregates/bpca.c -- ballistic particle-cluster aggregation (BPCA): the
 * aggregate grows by single grains that arrive on straight lines from random
 * directions and stick where they first touch (Meakin 1983, J. Colloid
 * Interface Sci. 96, 415; as in Mukai et al. 1992, A&A 262, 315 and Kozasa,
 * Blum & Mukai 1992, A&A 263, 423, whose BPCA has fractal dimension about 3).
 *
 * Recipe (project decisions where the literature leaves a choice):
 *  1. Grain 0 sits at the origin.
 *  2. For grain k = 1..N-1, with X the centre of the k grains so far and
 *     R_b an upper bound of max |x_i - X| (kept as
 *     R_b' = max(R_b + |X' - X|, |x_k - X'|), the triangle inequality):
 *     draw a direction d uniformly on the sphere (two uniforms) and an
 *     offset uniformly on the disc of radius R_b + D perpendicular to d
 *     (radius (R_b + D) sqrt(u), angle 2 pi u': two uniforms, in the basis
 *     agg_basis(d)), D = 2 r1 the contact distance.  The grain starts at
 *     o = X - (R_b + 2 D) d + offset and moves along +d; it stops at the
 *     first t with |o + t d - x_j| = D for some grain j of the cluster (the
 *     ray cast of registry.c over a hash grid of cell edge D).  A line that
 *     misses the cluster is drawn again (counted in `misses`).
 *  3. Where it stops it touches grain j.  With the default equilibrium
 *     spacing it is then moved along the line of centres to the JKR
 *     equilibrium distance 2 r1 - delta_0 of j (a zero-force contact, like
 *     the CPE bonds); with "touching" it stays at 2 r1.  Its one contact is
 *     j.  If that point is nearer than 2 r1 to any other grain (the move by
 *     delta_0 can bring a second neighbour within 2 r1; with "touching" only
 *     round-off can), the trajectory is refused and drawn again (counted in
 *     `misses` too): such a pair would start as a contact at a partial
 *     overlap 0 < delta < delta_0, pulled by up to (8/9) F_c, and would add
 *     a loop to the tree that hit-and-stick makes.  (With equilibrium
 *     spacing about 1 in 400 sticking points is refused: 3-15 of the 4095
 *     of N = 4096, seeds 1-8.)
 *  4. After N grains: centred on the centre of mass, at rest; contacts
 *     sorted ascending.  Every grain joined the cluster by exactly one
 *     contact, so the aggregate is a tree: one connected cluster of N - 1
 *     contacts (C = 2 (N - 1)/N), every contact at the bond length, every
 *     other pair at >= 2 r1.
 * The rng is consumed in that order, four uniforms per trajectory (refused
 * or not), so a seed reproduces the aggregate bit for bit.  Units SI (m).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"

typedef struct bpca_near {
    const double *x;
    const double *p;
    double cut2;
    int32_t self, partner;
    int32_t *found;
    size_t n_found, cap;
    bool oom;
} bpca_near;

static void bpca_collect(int32_t j, void *ctx)
{
    bpca_near *c = ctx;
    if (j == c->self || j == c->partner)
        return;
    const double *xj = c->x + 3 * (size_t)j;
    double dx = xj[0] - c->p[0], dy = xj[1] - c->p[1], dz = xj[2] - c->p[2];
    if (dx * dx + dy * dy + dz * dz >= c->cut2)
        return;
    if (c->n_found == c->cap) {
        size_t nc = c->cap ? 2 * c->cap : 16;
        int32_t *nf = realloc(c->found, nc * sizeof *nf);
        if (nf == NULL) {
            c->oom = true;
            return;
        }
        c->found = nf;
        c->cap = nc;
    }
    c->found[c->n_found++] = j;
}

/* The growing contact list (pairs of int32). */
typedef struct bpca_pairs {
    int32_t *p;
    size_t n, cap;
} bpca_pairs;

static bool pairs_add(bpca_pairs *b, int32_t i, int32_t j)
{
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 256;
        int32_t *np = realloc(b->p, 2 * nc * sizeof *np);
        if (np == NULL)
            return false;
        b->p = np;
        b->cap = nc;
    }
    b->p[2 * b->n] = i < j ? i : j;
    b->p[2 * b->n + 1] = i < j ? j : i;
    b->n++;
    return true;
}

dust_status agg_bpca_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                           dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen)
{
    (void)loaded;
    dust_status st = agg_ballistic_check(p, m, "aggregate", err, errlen);
    if (st != DUST_OK)
        return st;
    const size_t n = (size_t)p->n_particles;
    const double D = 2.0 * m->radius;
    const double bond = agg_bond_length(m, p->spacing);
    const double two_pi = 6.283185307179586476925287;

    double *x = malloc(3 * n * sizeof *x);
    bpca_pairs pairs = {NULL, 0, 0};
    bpca_near nb = {0};
    agg_grid g;
    memset(sys, 0, sizeof *sys);
    if (x == NULL || agg_grid_init(&g, D, n) != DUST_OK) {
        free(x);
        if (err)
            snprintf(err, errlen, "aggregate: out of memory for a BPCA aggregate of %zu grains", n);
        return DUST_ENOMEM;
    }
    x[0] = x[1] = x[2] = 0.0;
    st = agg_grid_insert(&g, 0, x);
    double com[3] = {0.0, 0.0, 0.0}, rb = 0.0;
    size_t misses = 0;
    for (size_t k = 1; k < n && st == DUST_OK; k++) {
        double *xk = x + 3 * k;
        int32_t j = -1;
        for (;;) {
            double o[3], d[3], e1[3], e2[3], t = 0.0;
            agg_random_direction(rng, d);
            agg_basis(d, e1, e2);
            double rr = (rb + D) * sqrt(dust_rng_uniform(rng)), ph = two_pi * dust_rng_uniform(rng);
            double a = rr * cos(ph), b = rr * sin(ph), back = rb + 2.0 * D;
            for (int c = 0; c < 3; c++)
                o[c] = com[c] - back * d[c] + a * e1[c] + b * e2[c];
            agg_grid_ray(&g, x, o, d, D, 0.0, 2.0 * back, &t, &j);
            if (j < 0) {
                misses++;
                continue;
            }
            const double *xj = x + 3 * (size_t)j;
            for (int c = 0; c < 3; c++)
                xk[c] = o[c] + t * d[c];
            if (p->spacing == DUST_SPACING_EQUILIBRIUM) {
                double u[3] = {xk[0] - xj[0], xk[1] - xj[1], xk[2] - xj[2]};
                double l = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
                for (int c = 0; c < 3; c++)
                    xk[c] = xj[c] + bond * u[c] / l;
            }
            /* a sticking point nearer than D to a second grain is refused (step 3) */
            nb.x = x;
            nb.p = xk;
            nb.cut2 = D * D;
            nb.self = (int32_t)k;
            nb.partner = j;
            nb.n_found = 0;
            agg_grid_near(&g, xk, bpca_collect, &nb);
            if (nb.oom) {
                st = DUST_ENOMEM;
                break;
            }
            if (nb.n_found == 0)
                break;
            misses++;
        }
        if (st != DUST_OK)
            break;
        if (!pairs_add(&pairs, j, (int32_t)k)) {
            st = DUST_ENOMEM;
            break;
        }
        st = agg_grid_insert(&g, (int32_t)k, xk);
        /* centre and radius bound of the k + 1 grains */
        double nc[3], shift2 = 0.0, r2 = 0.0;
        for (int c = 0; c < 3; c++) {
            nc[c] = com[c] + (xk[c] - com[c]) / (double)(k + 1);
            shift2 += (nc[c] - com[c]) * (nc[c] - com[c]);
            r2 += (xk[c] - nc[c]) * (xk[c] - nc[c]);
            com[c] = nc[c];
        }
        rb = fmax(rb + sqrt(shift2), sqrt(r2));
    }
    agg_grid_free(&g);
    free(nb.found);
    return agg_ballistic_finish("BPCA", st, n, x, pairs.p, pairs.n, m, misses, sys, rep, err, errlen);
}
