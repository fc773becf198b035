/*
 * aggregates/bcca.c -- ballistic cluster-cluster aggregation (BCCA): clusters
 * of equal size collide on straight lines from random directions and stick
 * where they first touch (Meakin 1984; as in Mukai et al. 1992, A&A 262, 315
 * and Okuzumi et al. 2009, ApJ 707, 1247, whose BCCA has fractal dimension
 * about 1.9-2.0).
 *
 * Recipe (project decisions where the literature leaves a choice):
 *  1. BCCA(N) for N = 1 is one grain at the origin.  For N >= 2 it is the
 *     collision of A = BCCA(floor(N/2)) with B = BCCA(ceil(N/2)), built in
 *     that order (depth first), each centred on its centre of mass.  For N a
 *     power of two every collision is between two clusters of exactly equal
 *     size: the classical BCCA.  Any other N is handled by the same
 *     recursion, with the two clusters of each collision differing by at
 *     most one grain (a quasi-BCCA; its structure converges to BCCA's).
 *  2. A collision: B gets a uniform random rotation about its centre
 *     (three uniforms), a direction d uniform on the sphere (two) and an
 *     offset uniform on the disc of radius R_A + R_B + D perpendicular to d
 *     (two), R_A and R_B the largest centre distances of the grains of A and
 *     B and D = 2 r1.  B starts at -(R_A + R_B + 2 D) d + offset (clear of
 *     A) and moves along +d until one of its grains first touches a grain
 *     of A: the smallest hit parameter over the rays of B's grains against
 *     the hash grid of A (rays that pass farther than R_A + D from A's
 *     centre are skipped; ties go to the lower grain index).  If none
 *     touches, the direction and offset are drawn again (`misses`).
 *  3. B is moved to the touching point.  With the default equilibrium
 *     spacing it is then moved by D - (2 r1 - delta_0) along the line of
 *     centres of the touching pair, which puts that pair at the JKR
 *     equilibrium distance.  The one new contact is the touching pair.  If
 *     the move would bring any other pair of A and B nearer than 2 r1 (all
 *     were at >= 2 r1 at the touching point; with "touching" only
 *     round-off can), the trajectory is refused and drawn again (counted
 *     in `misses` too): such a pair would start as a contact at a partial
 *     overlap 0 < delta < delta_0, pulled by up to (8/9) F_c, and would add
 *     a loop to the tree that hit-and-stick makes.  (With equilibrium
 *     spacing about 1 in 500 collisions has a sticking point refused: 5-12
 *     of the 4095 of N = 4096, seeds 1-8, mostly of small clusters.)
 *  4. The merged cluster is centred on its centre of mass.  The final
 *     aggregate is at rest with its contacts sorted ascending; every
 *     collision joins two trees by one contact, so it is a tree: one
 *     connected cluster of N - 1 contacts, every contact at the bond length,
 *     every other pair at >= 2 r1.
 * The rng is consumed in that order (seven uniforms per trajectory, refused
 * or not, three more per collision for the rotation), so a seed reproduces
 * the aggregate bit for bit.  Units SI (m).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"

typedef struct bcca_ctx {
    double *x;       /* 3 N positions */
    int32_t *pairs;  /* contacts */
    size_t n_pairs, cap;
    agg_grid g;      /* of the current A (one per collision, sized to A) */
    dust_rng *rng;
    double D, bond;
    size_t misses;
    dust_status st;
} bcca_ctx;

static void add_pair(bcca_ctx *c, int32_t i, int32_t j)
{
    if (c->st != DUST_OK)
        return;
    if (c->n_pairs == c->cap) {
        size_t nc = c->cap ? 2 * c->cap : 256;
        int32_t *np = realloc(c->pairs, 2 * nc * sizeof *np);
        if (np == NULL) {
            c->st = DUST_ENOMEM;
            return;
        }
        c->pairs = np;
        c->cap = nc;
    }
    c->pairs[2 * c->n_pairs] = i < j ? i : j;
    c->pairs[2 * c->n_pairs + 1] = i < j ? j : i;
    c->n_pairs++;
}

static void centre_range(double *x, size_t lo, size_t n)
{
    for (int pass = 0; pass < 2; pass++) {
        double s[3] = {0.0, 0.0, 0.0};
        for (size_t i = lo; i < lo + n; i++)
            for (int d = 0; d < 3; d++)
                s[d] += x[3 * i + d];
        for (int d = 0; d < 3; d++)
            s[d] /= (double)n;
        for (size_t i = lo; i < lo + n; i++)
            for (int d = 0; d < 3; d++)
                x[3 * i + d] -= s[d];
    }
}

static double max_radius(const double *x, size_t lo, size_t n)
{
    double r2 = 0.0;
    for (size_t i = lo; i < lo + n; i++)
        r2 = fmax(r2, x[3 * i] * x[3 * i] + x[3 * i + 1] * x[3 * i + 1] + x[3 * i + 2] * x[3 * i + 2]);
    return sqrt(r2);
}

/* Whether a grain of B at p is clear of A: no grain of A nearer than D but
 * `skip` (the touching partner, or -1). */
typedef struct bcca_clear {
    const double *x;
    const double *p;
    double D2;
    int32_t skip;
    bool near;
} bcca_clear;

static void clear_pair(int32_t a, void *ctx)
{
    bcca_clear *q = ctx;
    if (a == q->skip || q->near)
        return;
    const double *xa = q->x + 3 * (size_t)a;
    double dx = xa[0] - q->p[0], dy = xa[1] - q->p[1], dz = xa[2] - q->p[2];
    q->near = dx * dx + dy * dy + dz * dz < q->D2;
}

/* Collides A = [lo, lo + na) with B = [lo + na, lo + na + nb), both centred. */
static void bcca_collide(bcca_ctx *c, size_t lo, size_t na, size_t nb)
{
    const double two_pi = 6.283185307179586476925287;
    const double D = c->D;
    double *x = c->x;
    size_t b0 = lo + na;
    double rot[9];
    agg_random_rotation(c->rng, rot);
    for (size_t i = b0; i < b0 + nb; i++) {
        double p0 = x[3 * i], p1 = x[3 * i + 1], p2 = x[3 * i + 2];
        x[3 * i] = rot[0] * p0 + rot[1] * p1 + rot[2] * p2;
        x[3 * i + 1] = rot[3] * p0 + rot[4] * p1 + rot[5] * p2;
        x[3 * i + 2] = rot[6] * p0 + rot[7] * p1 + rot[8] * p2;
    }
    double ra = max_radius(x, lo, na), rb = max_radius(x, b0, nb);
    if ((c->st = agg_grid_init(&c->g, D, na)) != DUST_OK)
        return;
    for (size_t i = lo; i < lo + na && c->st == DUST_OK; i++)
        c->st = agg_grid_insert(&c->g, (int32_t)i, x + 3 * i);
    if (c->st != DUST_OK) {
        agg_grid_free(&c->g);
        return;
    }
    const double reach = ra + D, reach2 = reach * reach;
    double d[3], s[3], shift[3], w[3] = {0.0, 0.0, 0.0}, best = INFINITY;
    int32_t hit_a = -1, hit_b = -1;
    for (;;) {
        double e1[3], e2[3];
        agg_random_direction(c->rng, d);
        agg_basis(d, e1, e2);
        double rr = (ra + rb + D) * sqrt(dust_rng_uniform(c->rng)), ph = two_pi * dust_rng_uniform(c->rng);
        double u = rr * cos(ph), v = rr * sin(ph), back = ra + rb + 2.0 * D;
        for (int k = 0; k < 3; k++)
            s[k] = -back * d[k] + u * e1[k] + v * e2[k];
        best = INFINITY;
        hit_a = hit_b = -1;
        for (size_t i = b0; i < b0 + nb; i++) {
            double o[3] = {x[3 * i] + s[0], x[3 * i + 1] + s[1], x[3 * i + 2] + s[2]};
            double proj = -(o[0] * d[0] + o[1] * d[1] + o[2] * d[2]); /* foot of A's centre on the ray */
            double perp2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - proj * proj;
            if (perp2 >= reach2)
                continue;
            double half = sqrt(reach2 - perp2);
            double t0 = fmax(0.0, proj - half), t1 = fmin(proj + half, best);
            double t;
            int32_t a;
            agg_grid_ray(&c->g, x, o, d, D, t0, t1, &t, &a);
            if (a >= 0 && t < best) {
                best = t;
                hit_a = a;
                hit_b = (int32_t)i;
            }
        }
        if (hit_a < 0) {
            c->misses++;
            continue;
        }
        /* the move: to the touching point, then (equilibrium spacing) by w along the line of centres of the
         * touching pair; B is moved only if every other pair of A and B stays at >= D (step 3) */
        for (int k = 0; k < 3; k++)
            shift[k] = s[k] + best * d[k];
        if (c->bond < D) {
            const double *xa = x + 3 * (size_t)hit_a, *xb = x + 3 * (size_t)hit_b;
            for (int k = 0; k < 3; k++)
                w[k] = (xb[k] + shift[k]) - xa[k];
            double l = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            double by = (c->bond - l) / l; /* the pair ends at exactly bond (to round-off) */
            for (int k = 0; k < 3; k++)
                w[k] *= by;
        }
        bool clear = true;
        for (size_t i = b0; i < b0 + nb && clear; i++) {
            double p[3];
            for (int k = 0; k < 3; k++) {
                p[k] = x[3 * i + k] + shift[k];
                if (c->bond < D)
                    p[k] += w[k];
            }
            bcca_clear q = {x, p, D * D, i == (size_t)hit_b ? hit_a : -1, false};
            agg_grid_near(&c->g, p, clear_pair, &q);
            clear = !q.near;
        }
        if (clear)
            break;
        c->misses++;
    }
    for (size_t i = b0; i < b0 + nb; i++)
        for (int k = 0; k < 3; k++)
            x[3 * i + k] += shift[k];
    if (c->bond < D)
        for (size_t i = b0; i < b0 + nb; i++)
            for (int k = 0; k < 3; k++)
                x[3 * i + k] += w[k];
    add_pair(c, hit_a, hit_b);
    agg_grid_free(&c->g);
    centre_range(x, lo, na + nb);
}

static void bcca_range(bcca_ctx *c, size_t lo, size_t n)
{
    if (c->st != DUST_OK)
        return;
    if (n == 1) {
        c->x[3 * lo] = c->x[3 * lo + 1] = c->x[3 * lo + 2] = 0.0;
        return;
    }
    size_t na = n / 2, nb = n - na;
    bcca_range(c, lo, na);
    bcca_range(c, lo + na, nb);
    if (c->st == DUST_OK)
        bcca_collide(c, lo, na, nb);
}

dust_status agg_bcca_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                           dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen)
{
    (void)loaded;
    dust_status st = agg_ballistic_check(p, m, "aggregate", err, errlen);
    if (st != DUST_OK)
        return st;
    const size_t n = (size_t)p->n_particles;
    bcca_ctx c;
    memset(&c, 0, sizeof c);
    memset(sys, 0, sizeof *sys);
    c.D = 2.0 * m->radius;
    c.bond = agg_bond_length(m, p->spacing);
    c.rng = rng;
    c.x = malloc(3 * n * sizeof *c.x);
    if (c.x == NULL) {
        if (err)
            snprintf(err, errlen, "aggregate: out of memory for a BCCA aggregate of %zu grains", n);
        return DUST_ENOMEM;
    }
    bcca_range(&c, 0, n);
    return agg_ballistic_finish("BCCA", c.st, n, c.x, c.pairs, c.n_pairs, m, c.misses, sys, rep, err, errlen);
}
