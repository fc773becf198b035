/*
 * cluster_util.h -- small CPE clusters for the run-invariant tests
 * (docs/model.md §13.10, §14).  Header-only, static inline.
 *
 *   pu_cluster        a CPE aggregate (dust_cpe_build: fcc at d_nn = 2 r1 -
 *                     delta_0, every initial contact at JKR equilibrium),
 *                     with random velocities of magnitude vscale * [0.5, 1.5)
 *                     and spins of magnitude wscale * [0.5, 1.5) in random
 *                     directions, from a fixed seed
 *   pu_two_clusters   two such clusters (seeds seed, seed + 1) on the x axis
 *                     with a surface gap of about gap, approaching at vrel
 *                     (each at vrel/2 towards the other) on top of their
 *                     random motion, so that contacts are created at the
 *                     interface and some break
 *   pu_momentum       total momentum sum m v and angular momentum about the
 *                     origin sum (m x x v + I omega), with scales
 *                     (sum m |v| and sum m |x||v| + I |omega|) for relative
 *                     comparisons
 *
 * In support/: shared by tests/ and bench/ (bench/accuracy.c); includes
 * only dust.h and each other (LAYERS).
 */
#ifndef DUST_TESTS_CLUSTER_UTIL_H
#define DUST_TESTS_CLUSTER_UTIL_H
#include "pair_util.h"

static inline int pu_cluster(dust_system *sys, double radius_over_r1, uint64_t seed, double vscale, double wscale)
{
    dust_aggregate_params p = {.radius_over_r1 = radius_over_r1, .filling_factor = 0.4,
                         .spacing = DUST_SPACING_EQUILIBRIUM};
    dust_material ice = dust_material_ice();
    dust_rng r;
    dust_rng_seed(&r, seed, 0u);
    dust_aggregate_report rep;
    char err[256] = "";
    if (dust_cpe_build(&p, &ice, &r, sys, &rep, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "dust_cpe_build: %s\n", err);
        return -1;
    }
    uint64_t st = seed * 7u + 1u;
    for (size_t i = 0; i < sys->n; i++) {
        double u[3];
        pu_rand_unit(&st, u);
        double a = vscale * (0.5 + pu_rand(&st));
        for (int c = 0; c < 3; c++)
            sys->v[3 * i + c] = a * u[c];
        pu_rand_unit(&st, u);
        a = wscale * (0.5 + pu_rand(&st));
        for (int c = 0; c < 3; c++)
            sys->w[3 * i + c] = a * u[c];
    }
    return 0;
}

static inline int pu_two_clusters(dust_system *sys, double radius_over_r1, uint64_t seed, double vscale,
                                  double wscale, double vrel, double gap)
{
    dust_system a, b;
    if (pu_cluster(&a, radius_over_r1, seed, vscale, wscale))
        return -1;
    if (pu_cluster(&b, radius_over_r1, seed + 1u, vscale, wscale)) {
        dust_system_free(&a);
        return -1;
    }
    double r1 = a.materials[0].radius, xa = -INFINITY, xb = INFINITY;
    for (size_t i = 0; i < a.n; i++)
        xa = fmax(xa, a.x[3 * i]);
    for (size_t i = 0; i < b.n; i++)
        xb = fmin(xb, b.x[3 * i]);
    /* shift B so that the extreme x centres are 2 r1 + gap apart */
    double shift = xa - xb + 2.0 * r1 + gap;
    if (dust_system_alloc(sys, a.n + b.n, a.n_contacts + b.n_contacts) != DUST_OK) {
        dust_system_free(&a);
        dust_system_free(&b);
        return -1;
    }
    sys->n_materials = 1;
    sys->materials[0] = a.materials[0];
    memcpy(sys->x, a.x, 3 * a.n * sizeof(double));
    memcpy(sys->v, a.v, 3 * a.n * sizeof(double));
    memcpy(sys->w, a.w, 3 * a.n * sizeof(double));
    memcpy(sys->x + 3 * a.n, b.x, 3 * b.n * sizeof(double));
    memcpy(sys->v + 3 * a.n, b.v, 3 * b.n * sizeof(double));
    memcpy(sys->w + 3 * a.n, b.w, 3 * b.n * sizeof(double));
    for (size_t i = 0; i < a.n; i++)
        sys->v[3 * i] += 0.5 * vrel;
    for (size_t i = a.n; i < a.n + b.n; i++) {
        sys->x[3 * i] += shift;
        sys->v[3 * i] -= 0.5 * vrel;
    }
    memcpy(sys->contacts, a.contacts, 2 * a.n_contacts * sizeof(int32_t));
    for (size_t c = 0; c < 2 * b.n_contacts; c++)
        sys->contacts[2 * a.n_contacts + c] = b.contacts[c] + (int32_t)a.n;
    dust_system_free(&a);
    dust_system_free(&b);
    return 0;
}

typedef struct pu_mom {
    double P[3], L[3];
    double p_scale, l_scale;
} pu_mom;

static inline pu_mom pu_momentum(const dust_sim *s)
{
    pu_mom m;
    memset(&m, 0, sizeof m);
    const double *x = dust_sim_positions(s), *v = dust_sim_velocities(s), *w = dust_sim_spins(s);
    for (size_t i = 0; i < dust_sim_n(s); i++) {
        double mi = dust_sim_mass(s, i), I = dust_sim_inertia(s, i);
        const double *xi = &x[3 * i], *vi = &v[3 * i], *wi = &w[3 * i];
        double xv[3] = {xi[1] * vi[2] - xi[2] * vi[1], xi[2] * vi[0] - xi[0] * vi[2], xi[0] * vi[1] - xi[1] * vi[0]};
        for (int c = 0; c < 3; c++) {
            m.P[c] += mi * vi[c];
            m.L[c] += mi * xv[c] + I * wi[c];
        }
        double vn = sqrt(vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2]);
        double xn = sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        double wn = sqrt(wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]);
        m.p_scale += mi * vn;
        m.l_scale += mi * xn * vn + I * wn;
    }
    return m;
}
#endif
