/*
 * test_aggregates.c -- the aggregate methods (core/aggregate*.c): the
 * registry, bpca, bcca, cpe with a coordination target, and file (from an
 * in-memory particle set; reading files is tests/checkpoint/test_particles.c).
 *
 * Proves, per method: N exact; one connected cluster (recomputed here from
 * the contacts); every contact a bond of the stated length (2 r1 - delta_0
 * with the default spacing, the equilibrium of JKR, or 2 r1 touching) and no
 * other pair nearer than 2 r1 (all pairs checked); centred on the centre of
 * mass, at rest; contacts i < j ascending; bitwise reproducible per seed,
 * different for another seed; the reported numbers equal a recomputation
 * (R_g, R_c = sqrt(5/3) R_g, phi(R_c), C) and lie in the stated ranges.
 *
 * Fractal dimensions (the literature: BPCA about 3, BCCA about 1.9-2.0;
 * Mukai et al. 1992, A&A 262, 315; Kozasa et al. 1992, A&A 263, 423;
 * Okuzumi et al. 2009, ApJ 707, 1247): the slope of the least-squares fit of
 * <ln R_g> against ln N over several N and seeds.  The tolerance is the
 * literature range widened by the fit's statistical error (printed; about
 * 0.03 for BPCA and 0.04 for BCCA with these samples): BPCA D in
 * [2.80, 3.20], BCCA D in [1.80, 2.05].  A bug in the sticking rule (e.g.
 * sticking at the first cell, not the first touch) moves D by far more.
 *
 * CPE coordination target: C within 0.1 of 4.6, 5.0, 6.0 and 6.5 at
 * R_agg/r1 = 10, phi = 0.4 (N unchanged; the range reachable without a
 * radial bias is about 4.5-7.0 there, tests/unit/test_cpe.c), and targets
 * outside the reachable range refused with the range in the message.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

static dust_material ice(void)
{
    return dust_material_ice();
}

static double delta0(const dust_material *m)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    return pc.delta0;
}

static dust_aggregate_params params(const char *method)
{
    dust_aggregate_params p;
    memset(&p, 0, sizeof p);
    snprintf(p.method, sizeof p.method, "%s", method);
    p.coordination_number = NAN;
    p.contact_tolerance = NAN;
    return p;
}

static dust_status build(const dust_aggregate_params *p, const dust_particle_set *set, uint64_t seed, dust_system *s,
                         dust_aggregate_report *rep, char *err, size_t errlen)
{
    dust_material m = ice();
    dust_rng rng;
    dust_rng_seed(&rng, seed, 0);
    return dust_aggregate_build(p, &m, set, &rng, s, rep, err, errlen);
}

/* Every invariant every method promises; bond: the contact length with the
 * equilibrium spacing (NAN: skip that check). */
static void check_invariants(const dust_system *s, const dust_aggregate_report *rep, size_t n_expected, double bond)
{
    const double r1 = s->materials[0].radius;
    CHECK(s->n == n_expected && rep->n == n_expected);
    CHECK(rep->contacts == s->n_contacts);
    CHECK(rep->components == 1);
    dust_fragments f;
    CHECK(dust_fragments_compute(s->n, s->contacts, s->n_contacts, &f) == DUST_OK);
    CHECK(f.n_fragments == 1);
    dust_fragments_free(&f);
    /* contacts ascending, i < j, and bonds of the right length */
    int order_ok = 1, len_ok = 1;
    for (size_t k = 0; k < s->n_contacts; k++) {
        int32_t i = s->contacts[2 * k], j = s->contacts[2 * k + 1];
        order_ok &= i < j;
        if (k > 0) {
            int32_t pi = s->contacts[2 * k - 2], pj = s->contacts[2 * k - 1];
            order_ok &= pi < i || (pi == i && pj < j);
        }
        const double *a = s->x + 3 * (size_t)i, *b = s->x + 3 * (size_t)j;
        double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        double lo = isnan(bond) ? 2.0 * r1 - 3.0 * delta0(&s->materials[0]) : bond - 1e-12 * r1;
        len_ok &= d >= lo && d < 2.0 * r1 * (1.0 + 1e-9);
    }
    CHECK(order_ok);
    CHECK(len_ok);
    /* no other pair nearer than 2 r1 (all pairs: N is small here); touching contacts sit at 2 r1 up to
     * round-off, hence the 1e-9 */
    size_t close = 0;
    const double cut = 2.0 * r1 * (1.0 + 1e-9);
    for (size_t i = 0; i < s->n; i++)
        for (size_t j = i + 1; j < s->n; j++) {
            const double *a = s->x + 3 * i, *b = s->x + 3 * j;
            double d2 = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
            close += d2 < cut * cut;
        }
    CHECK(close == s->n_contacts);
    /* centred, at rest, and the structure numbers recomputed */
    double c[3] = {0, 0, 0}, s2 = 0.0;
    for (size_t i = 0; i < s->n; i++)
        for (int d = 0; d < 3; d++)
            c[d] += s->x[3 * i + d] / (double)s->n;
    for (size_t i = 0; i < s->n; i++)
        for (int d = 0; d < 3; d++)
            s2 += (s->x[3 * i + d] - c[d]) * (s->x[3 * i + d] - c[d]);
    double rg = sqrt(s2 / (double)s->n);
    CHECK(fabs(c[0]) + fabs(c[1]) + fabs(c[2]) < 1e-12 * (rg + r1));
    int rest = 1;
    for (size_t i = 0; i < 3 * s->n; i++)
        rest &= s->v[i] == 0.0 && s->w[i] == 0.0;
    CHECK(rest);
    CHECK_CLOSE(rep->radius_of_gyration, rg, 1e-12);
    CHECK_CLOSE(rep->characteristic_radius, sqrt(5.0 / 3.0) * rg, 1e-12);
    double rc = sqrt(5.0 / 3.0) * rg;
    if (s->n > 1)
        CHECK_CLOSE(rep->filling_factor, (double)s->n * pow(r1 / rc, 3), 1e-12);
    CHECK_CLOSE(rep->coordination, 2.0 * (double)s->n_contacts / (double)s->n, 1e-15);
    size_t hist = 0;
    for (int k = 0; k < 13; k++)
        hist += rep->histogram[k];
    CHECK(hist == s->n && rep->histogram[0] == (s->n == 1 ? 1u : 0u));
}

static int same_system(const dust_system *a, const dust_system *b)
{
    return a->n == b->n && a->n_contacts == b->n_contacts && memcmp(a->x, b->x, 3 * a->n * sizeof *a->x) == 0 &&
           memcmp(a->contacts, b->contacts, 2 * a->n_contacts * sizeof *a->contacts) == 0;
}

/* ------------------------------------------------------------ registry */

TEST(registry_lists_the_methods)
{
    const char *want[] = {"cpe", "bpca", "bcca", "compressed", "file"};
    int i = 0;
    for (; dust_aggregate_method_registered(i) != NULL; i++) {
        CHECK(i < 5 && strcmp(dust_aggregate_method_registered(i), want[i]) == 0);
        CHECK(dust_aggregate_method_description(dust_aggregate_method_registered(i)) != NULL);
    }
    CHECK(i == 5);
    dust_aggregate_params p = params("dla");
    dust_material m = ice();
    char err[256] = "";
    CHECK(dust_aggregate_check(&p, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.aggregate.method: unknown method 'dla' (known: cpe bpca bcca compressed file)") != NULL);
    dust_aggregate_params f = params("file");
    CHECK(dust_aggregate_needs_file(&f) && !dust_aggregate_needs_file(&p));
    dust_system s;
    dust_rng rng;
    dust_rng_seed(&rng, 1, 0);
    snprintf(f.path, sizeof f.path, "x.csv");
    CHECK(dust_aggregate_build(&f, &m, NULL, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "needs the particle set") != NULL);
}

/* ----------------------------------------------------------- ballistic */

static void ballistic_case(const char *method, uint64_t n, dust_spacing sp)
{
    dust_material m = ice();
    dust_aggregate_params p = params(method);
    p.n_particles = n;
    p.spacing = sp;
    dust_system a, b, c;
    dust_aggregate_report ra, rb, rc;
    char err[256] = "";
    CHECK(build(&p, NULL, 7, &a, &ra, err, sizeof err) == DUST_OK);
    CHECK(build(&p, NULL, 7, &b, &rb, err, sizeof err) == DUST_OK);
    CHECK(build(&p, NULL, 8, &c, &rc, err, sizeof err) == DUST_OK);
    double bond = sp == DUST_SPACING_TOUCHING ? 2.0 * m.radius : 2.0 * m.radius - delta0(&m);
    check_invariants(&a, &ra, (size_t)n, bond);
    CHECK(same_system(&a, &b) && memcmp(&ra, &rb, sizeof ra) == 0);
    if (n > 1)
        CHECK(!same_system(&a, &c));
    /* ballistic aggregates are trees: N - 1 contacts, C = 2 (N - 1)/N (a sticking point within 2 r1 of a second
     * grain is drawn again, issue 19) */
    CHECK(a.n_contacts == (size_t)n - 1);
    CHECK(ra.coordination == 2.0 * (double)(n - 1) / (double)n);
    printf("%s N = %llu (%s): C = %.4f, R_g = %.3f r1, R_c = %.3f r1 (estimate %.3f), phi(R_c) = %.4f, misses %zu\n",
           method, (unsigned long long)n, sp == DUST_SPACING_TOUCHING ? "touching" : "equilibrium", ra.coordination,
           ra.radius_of_gyration / m.radius, ra.characteristic_radius / m.radius,
           dust_aggregate_radius_estimate(&p, m.radius) / m.radius, ra.filling_factor, ra.misses);
    /* the T_R estimate (a fit of the mean R_c, core/aggregates/registry.c) is within 35 % of one aggregate's R_c: the
     * seed-to-seed scatter of R_c is about 5 % for BPCA and 10-15 % for BCCA at these N; small N (where the
     * power law does not hold yet) is not compared */
    if (n >= 100)
        CHECK_CLOSE(dust_aggregate_radius_estimate(&p, m.radius), ra.characteristic_radius, 0.35);
    dust_system_free(&a);
    dust_system_free(&b);
    dust_system_free(&c);
}

TEST(bpca_invariants)
{
    ballistic_case("bpca", 1, DUST_SPACING_EQUILIBRIUM);
    ballistic_case("bpca", 2, DUST_SPACING_EQUILIBRIUM);
    ballistic_case("bpca", 600, DUST_SPACING_EQUILIBRIUM);
    ballistic_case("bpca", 300, DUST_SPACING_TOUCHING);
    /* BPCA's filling factor by R_c: about 0.13-0.15 for N of hundreds to thousands (measured 0.130-0.139 over
     * N = 256-4096, 4 seeds each; Kozasa et al. 1992 give about 0.15 by a slightly different radius) */
    dust_aggregate_params p = params("bpca");
    p.n_particles = 1000;
    dust_system s;
    dust_aggregate_report r;
    CHECK(build(&p, NULL, 3, &s, &r, NULL, 0) == DUST_OK);
    CHECK(r.filling_factor > 0.10 && r.filling_factor < 0.18);
    dust_system_free(&s);
}

TEST(bcca_invariants_and_any_n)
{
    ballistic_case("bcca", 1, DUST_SPACING_EQUILIBRIUM);
    ballistic_case("bcca", 512, DUST_SPACING_EQUILIBRIUM);
    ballistic_case("bcca", 256, DUST_SPACING_TOUCHING);
    ballistic_case("bcca", 3, DUST_SPACING_EQUILIBRIUM);
    ballistic_case("bcca", 1000, DUST_SPACING_EQUILIBRIUM); /* not a power of two: quasi-BCCA */
    /* fluffy: phi(R_c) far below BPCA's at the same N */
    dust_aggregate_params p = params("bcca");
    p.n_particles = 1024;
    dust_system s;
    dust_aggregate_report r;
    CHECK(build(&p, NULL, 3, &s, &r, NULL, 0) == DUST_OK);
    CHECK(r.filling_factor < 0.03);
    dust_system_free(&s);
}

/* Issue 19, defect 4: the delta_0 move of a sticking grain (BPCA) or cluster (BCCA) brought a second pair within
 * 2 r1, which became a contact at a partial overlap 0 < delta < delta_0, pulled by up to (8/9) F_c, and a loop in
 * the tree hit-and-stick makes (7 of 4102 contacts at N = 4096).  Now: exactly N - 1 contacts, each at the
 * equilibrium overlap delta_0 to round-off, every other pair at >= 2 r1, and the engine finds the same contacts at
 * t = 0, none in tension. */
static void ballistic_tree_at_rest(const char *method, uint64_t n, uint64_t seed)
{
    dust_material m = ice();
    dust_pair_constants pc;
    dust_pair_constants_compute(&m, &m, &pc);
    dust_aggregate_params p = params(method);
    p.n_particles = n;
    p.spacing = DUST_SPACING_EQUILIBRIUM;
    dust_system s;
    dust_aggregate_report r;
    char err[256] = "";
    CHECK(build(&p, NULL, seed, &s, &r, err, sizeof err) == DUST_OK);
    if (s.n != n)
        return;
    CHECK(s.n_contacts == n - 1 && r.contacts == n - 1);
    /* every contact at 2 r1 - delta_0 (round-off: positions of up to ~100 r1 carry errors of ~1e-20 m) */
    double worst = 0.0;
    for (size_t k = 0; k < s.n_contacts; k++) {
        const double *a = s.x + 3 * (size_t)s.contacts[2 * k], *b = s.x + 3 * (size_t)s.contacts[2 * k + 1];
        double d = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
        worst = fmax(worst, fabs(2.0 * m.radius - d - pc.delta0));
    }
    CHECK(worst <= 1e-6 * pc.delta0);
    /* no other pair within 2 r1 (all pairs) */
    size_t close = 0;
    double dmin = INFINITY;
    for (size_t i = 0; i < s.n; i++)
        for (size_t j = i + 1; j < s.n; j++) {
            const double *a = s.x + 3 * i, *b = s.x + 3 * j;
            double d2 = (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
            if (d2 < 4.0 * m.radius * m.radius) {
                close++;
                continue;
            }
            dmin = fmin(dmin, sqrt(d2));
        }
    CHECK(close == n - 1);
    printf("%s N = %llu seed %llu: %zu contacts, worst |overlap - delta_0| = %.3g delta_0, nearest other pair "
           "2 r1 + %.3g delta_0, misses %zu\n",
           method, (unsigned long long)n, (unsigned long long)seed, s.n_contacts, worst / pc.delta0,
           (dmin - 2.0 * m.radius) / pc.delta0, r.misses);
    /* the engine at t = 0: the same N - 1 contacts, each at delta_0 with no force */
    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = dust_effects_default();
    sp.time_step = 0.05;
    dust_sim *sim = NULL;
    CHECK(dust_sim_new(&sim, &s, &sp, err, sizeof err) == DUST_OK);
    if (sim != NULL) {
        CHECK(dust_sim_contacts(sim, NULL, 0) == n - 1);
        double fmax_c = 0.0, dworst = 0.0;
        for (size_t k = 0; k < n - 1; k++) {
            dust_contact_info ci;
            if (dust_sim_contact_info(sim, k, &ci) != DUST_OK) {
                CHECK(0);
                break;
            }
            fmax_c = fmax(fmax_c, sqrt(ci.force_i[0] * ci.force_i[0] + ci.force_i[1] * ci.force_i[1] +
                                       ci.force_i[2] * ci.force_i[2]));
            dworst = fmax(dworst, fabs(ci.delta - pc.delta0));
        }
        CHECK(dworst <= 1e-6 * pc.delta0);
        CHECK(fmax_c <= 1e-6 * pc.fc);
        printf("  engine at t = 0: %zu contacts, largest contact force %.3g F_c\n", dust_sim_contacts(sim, NULL, 0),
               fmax_c / pc.fc);
        dust_sim_destroy(&sim);
    }
    dust_system_free(&s);
}

TEST(ballistic_trees_start_at_equilibrium)
{
    ballistic_tree_at_rest("bpca", 4096, 1);
    ballistic_tree_at_rest("bcca", 4096, 1);
    ballistic_tree_at_rest("bcca", 1000, 2); /* quasi-BCCA */
}

TEST(ballistic_parameters_refused)
{
    dust_material m = ice();
    char err[256] = "";
    dust_aggregate_params p = params("bpca");
    p.n_particles = 0;
    CHECK(dust_aggregate_check(&p, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.aggregate.n_particles must be in [1, 1048576], got 0") != NULL);
    p.n_particles = 2000000;
    CHECK(dust_aggregate_check(&p, &m, "setup.projectile", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.projectile.n_particles") != NULL);
}

/* Least-squares slope of y on x. */
static double slope(const double *x, const double *y, int n)
{
    double mx = 0, my = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) {
        mx += x[i] / n;
        my += y[i] / n;
    }
    for (int i = 0; i < n; i++) {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
    }
    return sxy / sxx;
}

/* D = 1 / slope of <ln R_g> against ln N, and its standard error from the
 * spread of the per-seed slopes. */
static void fractal_dimension(const char *method, const uint64_t *ns, int n_sizes, int seeds, double *D, double *se)
{
    double lx[16], ly[16], per_seed[32];
    for (int k = 0; k < n_sizes; k++) {
        lx[k] = log((double)ns[k]);
        ly[k] = 0.0;
    }
    double yseed[32][16];
    for (int s = 0; s < seeds; s++)
        for (int k = 0; k < n_sizes; k++) {
            dust_aggregate_params p = params(method);
            p.n_particles = ns[k];
            dust_system sys;
            dust_aggregate_report r;
            CHECK(build(&p, NULL, 100 + (uint64_t)s, &sys, &r, NULL, 0) == DUST_OK);
            yseed[s][k] = log(r.radius_of_gyration / sys.materials[0].radius);
            ly[k] += yseed[s][k] / seeds;
            dust_system_free(&sys);
        }
    *D = 1.0 / slope(lx, ly, n_sizes);
    double mean = 0.0, var = 0.0;
    for (int s = 0; s < seeds; s++) {
        per_seed[s] = 1.0 / slope(lx, yseed[s], n_sizes);
        mean += per_seed[s] / seeds;
    }
    for (int s = 0; s < seeds; s++)
        var += (per_seed[s] - mean) * (per_seed[s] - mean) / (seeds - 1);
    *se = sqrt(var / seeds);
}

TEST(bpca_fractal_dimension_about_3)
{
    const uint64_t ns[] = {128, 256, 512, 1024, 2048};
    double D, se;
    fractal_dimension("bpca", ns, 5, 6, &D, &se);
    printf("BPCA fractal dimension (N = 128..2048, 6 seeds): D = %.3f +- %.3f (literature: about 3)\n", D, se);
    CHECK(D >= 2.80 && D <= 3.20);
}

TEST(bcca_fractal_dimension_about_1_9)
{
    const uint64_t ns[] = {64, 128, 256, 512, 1024, 2048, 4096};
    double D, se;
    fractal_dimension("bcca", ns, 7, 8, &D, &se);
    printf("BCCA fractal dimension (N = 64..4096, 8 seeds): D = %.3f +- %.3f (literature: 1.9-2.0)\n", D, se);
    CHECK(D >= 1.80 && D <= 2.05);
}

/* ------------------------------------------------------ cpe coordination */

TEST(cpe_coordination_target_reached)
{
    dust_material m = ice();
    const double targets[] = {4.6, 5.0, 6.0, 6.5};
    for (int k = 0; k < 4; k++) {
        dust_aggregate_params p = params("cpe");
        p.radius_over_r1 = 10;
        p.filling_factor = 0.4;
        p.coordination_number = targets[k];
        dust_system a, b;
        dust_aggregate_report ra, rb;
        char err[512] = "";
        CHECK(build(&p, NULL, 5, &a, &ra, err, sizeof err) == DUST_OK);
        if (a.n == 0) {
            fprintf(stderr, "refused: %s\n", err);
            continue;
        }
        check_invariants(&a, &ra, 400, 2.0 * m.radius - delta0(&m));
        printf("cpe R = 10 r1, phi = 0.4, target C = %.1f: C = %.4f (bias %.4f), interior C = %.3f, phi(R_c) = %.3f\n",
               targets[k], ra.coordination, ra.extraction_bias, ra.coordination_interior, ra.filling_factor);
        CHECK(fabs(ra.coordination - targets[k]) <= 0.1);
        CHECK(build(&p, NULL, 5, &b, &rb, err, sizeof err) == DUST_OK);
        CHECK(same_system(&a, &b));
        dust_system_free(&a);
        dust_system_free(&b);
    }
}

TEST(cpe_coordination_out_of_reach_refused)
{
    const double bad[] = {2.5, 11.5};
    for (int k = 0; k < 2; k++) {
        dust_aggregate_params p = params("cpe");
        p.radius_over_r1 = 10;
        p.filling_factor = 0.4;
        p.coordination_number = bad[k];
        dust_system s;
        char err[512] = "";
        CHECK(build(&p, NULL, 5, &s, NULL, err, sizeof err) == DUST_EINVAL);
        CHECK(strstr(err, "is out of reach") != NULL && strstr(err, "reaches C in [") != NULL &&
              strstr(err, "] without a radial bias") != NULL);
        printf("target %.1f: %s\n", bad[k], err);
    }
    /* below the tree limit 2 (N - 1)/N: refused by the check, naming the field */
    dust_aggregate_params p = params("cpe");
    p.radius_over_r1 = 10;
    p.filling_factor = 0.4;
    p.coordination_number = 1.5;
    dust_material m = ice();
    char err[512] = "";
    CHECK(dust_aggregate_check(&p, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.aggregate.coordination_number 1.5 is below 2 (N - 1)/N") != NULL);
    p.coordination_number = 13;
    CHECK(dust_aggregate_check(&p, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "coordination_number must be in (0, 12]") != NULL);
}

TEST(cpe_without_target_unchanged)
{
    /* no target: the random extraction of §14.3, as dust_cpe_build always did */
    dust_aggregate_params p = params("cpe");
    p.radius_over_r1 = 8;
    p.filling_factor = 0.4;
    dust_material m = ice();
    dust_system a, b;
    dust_aggregate_report ra, rb;
    CHECK(build(&p, NULL, 2, &a, &ra, NULL, 0) == DUST_OK);
    dust_rng rng;
    dust_rng_seed(&rng, 2, 0);
    CHECK(dust_cpe_build(&p, &m, &rng, &b, &rb, NULL, 0) == DUST_OK);
    CHECK(same_system(&a, &b) && ra.extraction_bias == 0.0);
    check_invariants(&a, &ra, 205, 2.0 * m.radius - delta0(&m));
    dust_system_free(&a);
    dust_system_free(&b);
}

/* ------------------------------------------------------------------ file */

/* A particle set copied from a system (positions only, lines 1..n). */
static void set_from(const dust_system *s, dust_particle_set *out)
{
    memset(out, 0, sizeof *out);
    out->n = s->n;
    out->x = malloc(3 * s->n * sizeof *out->x);
    out->line = malloc(s->n * sizeof *out->line);
    memcpy(out->x, s->x, 3 * s->n * sizeof *out->x);
    for (size_t i = 0; i < s->n; i++)
        out->line[i] = (uint32_t)i + 1;
    snprintf(out->origin, sizeof out->origin, "test.csv");
}

TEST(file_from_positions_equals_the_aggregate)
{
    dust_material m = ice();
    dust_aggregate_params c = params("cpe");
    c.radius_over_r1 = 7;
    c.filling_factor = 0.4;
    dust_system a, b;
    dust_aggregate_report ra, rb;
    CHECK(build(&c, NULL, 4, &a, &ra, NULL, 0) == DUST_OK);
    dust_particle_set set;
    set_from(&a, &set);
    dust_aggregate_params f = params("file");
    snprintf(f.path, sizeof f.path, "test.csv");
    char err[512] = "";
    CHECK(build(&f, &set, 1, &b, &rb, err, sizeof err) == DUST_OK);
    /* same particles, same contacts (the lattice bonds at 2 r1 - delta_0 are within 2 r1 + tol; the next
     * lattice neighbours are sqrt(2) d_nn apart, far beyond), and it was centred already */
    CHECK(same_system(&a, &b) || (a.n == b.n && a.n_contacts == b.n_contacts));
    CHECK(a.n_contacts == b.n_contacts &&
          memcmp(a.contacts, b.contacts, 2 * a.n_contacts * sizeof *a.contacts) == 0);
    double worst = 0.0;
    for (size_t i = 0; i < 3 * a.n; i++)
        worst = fmax(worst, fabs(a.x[i] - b.x[i]));
    CHECK(worst < 1e-12 * m.radius);
    CHECK(rb.source_particles == a.n && rb.source_hash == dust_particle_set_hash(&set));
    check_invariants(&b, &rb, a.n, 2.0 * m.radius - delta0(&m));
    dust_system_free(&b);
    /* select "largest" of a connected set is the set */
    f.select = DUST_SELECT_LARGEST;
    CHECK(build(&f, &set, 1, &b, &rb, err, sizeof err) == DUST_OK && b.n == a.n);
    dust_system_free(&b);
    dust_particle_set_free(&set);
    dust_system_free(&a);
}

TEST(file_refuses_bad_sets)
{
    dust_material m = ice();
    dust_aggregate_params c = params("bpca");
    c.n_particles = 50;
    dust_system a, b;
    dust_aggregate_report r;
    CHECK(build(&c, NULL, 4, &a, &r, NULL, 0) == DUST_OK);
    dust_aggregate_params f = params("file");
    snprintf(f.path, sizeof f.path, "test.csv");
    char err[512] = "";
    dust_particle_set set;

    /* overlap: particle 10 (line 11) onto particle 3 (line 4) */
    set_from(&a, &set);
    for (int d = 0; d < 3; d++)
        set.x[30 + d] = set.x[9 + d] + (d == 0 ? 0.5 * m.radius : 0.0);
    CHECK(build(&f, &set, 1, &b, NULL, err, sizeof err) == DUST_EOVERLAP);
    CHECK(strstr(err, "test.csv line 4 and line 11: grains overlap by") != NULL);
    printf("overlap: %s\n", err);
    CHECK(b.n == 0 && b.x == NULL);
    dust_particle_set_free(&set);

    /* disconnected: particle 49 far away */
    set_from(&a, &set);
    set.x[3 * 49] += 100.0 * m.radius;
    CHECK(build(&f, &set, 1, &b, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "test.csv: the particles form 2 separate clusters") != NULL &&
          strstr(err, "\"select\": \"largest\"") != NULL);
    printf("disconnected: %s\n", err);
    f.select = DUST_SELECT_LARGEST; /* the remnant: 49 particles kept */
    CHECK(build(&f, &set, 1, &b, &r, err, sizeof err) == DUST_OK);
    CHECK(b.n == 49 && r.source_particles == 50 && r.components == 1);
    dust_system_free(&b);
    f.select = DUST_SELECT_ALL;
    dust_particle_set_free(&set);

    /* non-finite */
    set_from(&a, &set);
    set.x[3 * 7 + 2] = NAN;
    CHECK(build(&f, &set, 1, &b, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "test.csv line 8: the position is not finite") != NULL);
    dust_particle_set_free(&set);

    /* bad radius; and HDF5-style naming (no lines): rows */
    set_from(&a, &set);
    free(set.line);
    set.line = NULL;
    snprintf(set.origin, sizeof set.origin, "x.h5: /particles/all/position");
    set.radius = malloc(set.n * sizeof *set.radius);
    for (size_t i = 0; i < set.n; i++)
        set.radius[i] = m.radius;
    set.radius[5] = -1.0;
    CHECK(build(&f, &set, 1, &b, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "x.h5: /particles/all/position row 5: the radius -1 is not a finite number > 0") != NULL);
    dust_particle_set_free(&set);

    /* a contact list naming a pair beyond breaking */
    set_from(&a, &set);
    set.has_contacts = true;
    set.n_contacts = 1;
    set.contacts = malloc(2 * sizeof *set.contacts);
    set.contacts[0] = 0;
    set.contacts[1] = 40;
    CHECK(build(&f, &set, 1, &b, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "listed as a contact") != NULL);
    dust_particle_set_free(&set);

    /* tolerance beyond delta_c refused by the check */
    f.contact_tolerance = 1e-9;
    CHECK(dust_aggregate_check(&f, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "setup.aggregate.contact_tolerance must be in [0, delta_c)") != NULL);
    f.contact_tolerance = NAN;
    /* path and job: exactly one */
    snprintf(f.job, sizeof f.job, "abc");
    CHECK(dust_aggregate_check(&f, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "exactly one of") != NULL);
    f.path[0] = '\0';
    CHECK(dust_aggregate_check(&f, &m, "setup.aggregate", err, sizeof err) == DUST_OK);
    snprintf(f.job, sizeof f.job, "../etc");
    CHECK(dust_aggregate_check(&f, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    dust_system_free(&a);
}

/* Issue 19, defect 2: the default contact tolerance was 1e-3 of the mean radius = 1e-10 m at r1 = 0.1 um, above
 * silicate's delta_c = 8.76e-11 m, so every file aggregate of 0.1 um silicate was refused; it is now 0.1 delta_c
 * of the pair.  A CSV's worth of grains (positions printed with %.9g and read back, as a CSV file holds them): a
 * chain at the equilibrium spacing 2 r1 - delta_0, a grain touching at 2 r1, one at a gap of 0.05 delta_c (within
 * the tolerance: a contact) and one at a gap of 0.5 delta_c (beyond it: no contact, so "largest" leaves it out).
 * Every preset: silicate (0.1 um and 0.6 um, both refused before) and ice. */
static void file_chain_of(const char *preset)
{
    const dust_material m = dust_material_preset_find(preset)->material;
    dust_pair_constants pc;
    dust_pair_constants_compute(&m, &m, &pc);
    const double r1 = m.radius, bond = 2.0 * r1 - pc.delta0;
    double x[9][3];
    memset(x, 0, sizeof x);
    for (int i = 0; i < 6; i++)
        x[i][0] = bond * i; /* 0-5: a chain at equilibrium */
    x[6][0] = x[2][0]; /* 6: touching grain 2 */
    x[6][1] = 2.0 * r1;
    x[7][0] = x[4][0]; /* 7: 0.05 delta_c from grain 4 */
    x[7][1] = 2.0 * r1 + 0.05 * pc.deltac;
    x[8][0] = x[3][0]; /* 8: 0.5 delta_c from grain 3 */
    x[8][1] = -(2.0 * r1 + 0.5 * pc.deltac);
    /* the text of a CSV file and its values read back */
    char csv[2048];
    size_t len = 0;
    for (int i = 0; i < 9; i++)
        len += (size_t)snprintf(csv + len, sizeof csv - len, "%.9g, %.9g, %.9g\n", x[i][0], x[i][1], x[i][2]);
    dust_particle_set set;
    memset(&set, 0, sizeof set);
    set.n = 9;
    set.x = malloc(27 * sizeof *set.x);
    set.line = malloc(9 * sizeof *set.line);
    const char *c = csv;
    for (int i = 0; i < 27; i++) {
        char *end;
        set.x[i] = strtod(c, &end);
        c = end + (*end == ',' ? 1 : 0);
    }
    for (int i = 0; i < 9; i++)
        set.line[i] = (uint32_t)i + 1;
    snprintf(set.origin, sizeof set.origin, "%s.csv", preset);
    dust_aggregate_params f = params("file");
    snprintf(f.path, sizeof f.path, "%s.csv", preset);
    char err[512] = "";
    CHECK(dust_aggregate_check(&f, &m, "setup.aggregate", err, sizeof err) == DUST_OK);
    dust_system b;
    dust_aggregate_report r;
    dust_rng rng;
    dust_rng_seed(&rng, 1, 0);
    /* "all": grain 8 is not connected (0.5 delta_c is beyond the tolerance), and the message says so */
    dust_status st = dust_aggregate_build(&f, &m, &set, &rng, &b, &r, err, sizeof err);
    CHECK(st == DUST_EINVAL && strstr(err, "the particles form 2 separate clusters") != NULL);
    if (st != DUST_EINVAL || strstr(err, "separate clusters") == NULL)
        fprintf(stderr, "%s: %s\n", preset, err);
    f.select = DUST_SELECT_LARGEST;
    st = dust_aggregate_build(&f, &m, &set, &rng, &b, &r, err, sizeof err);
    CHECK(st == DUST_OK);
    if (st != DUST_OK) {
        fprintf(stderr, "%s refused: %s\n", preset, err);
    } else {
        CHECK(b.n == 8 && r.source_particles == 9 && r.components == 1);
        /* the contacts: the chain (0-1 .. 4-5), 2-6 touching and 4-7 at the small gap */
        const int32_t want[7][2] = {{0, 1}, {1, 2}, {2, 3}, {2, 6}, {3, 4}, {4, 5}, {4, 7}};
        CHECK(b.n_contacts == 7);
        for (size_t k = 0; k < b.n_contacts && k < 7; k++)
            CHECK(b.contacts[2 * k] == want[k][0] && b.contacts[2 * k + 1] == want[k][1]);
        /* the engine takes them as they are */
        dust_sim_params sp;
        memset(&sp, 0, sizeof sp);
        sp.effects = dust_effects_default();
        sp.time_step = 0.05;
        dust_sim *sim = NULL;
        CHECK(dust_sim_new(&sim, &b, &sp, err, sizeof err) == DUST_OK);
        if (sim != NULL)
            CHECK(dust_sim_contacts(sim, NULL, 0) == 7);
        dust_sim_destroy(&sim);
        dust_system_free(&b);
    }
    dust_particle_set_free(&set);
}

TEST(file_contacts_of_every_preset)
{
    file_chain_of("silicate");
    file_chain_of("silicate_0.6um");
    file_chain_of("ice");
}

TEST(file_species_and_radii)
{
    /* a checkpoint-like set: two species with their own constants and a contact list */
    dust_material ice_m = ice(), sil = dust_material_preset_find("silicate")->material;
    dust_aggregate_params c = params("bpca");
    c.n_particles = 40;
    c.spacing = DUST_SPACING_TOUCHING; /* ice's equilibrium overlap would be too deep for ice-silicate bonds */
    dust_system a, b;
    dust_aggregate_report r;
    CHECK(build(&c, NULL, 9, &a, &r, NULL, 0) == DUST_OK);
    dust_particle_set set;
    set_from(&a, &set);
    set.species = malloc(set.n);
    for (size_t i = 0; i < set.n; i++)
        set.species[i] = (uint8_t)(i % 2);
    set.has_materials = true;
    set.n_species = 2;
    set.materials[0] = ice_m;
    set.materials[1] = sil;
    set.has_contacts = true;
    set.n_contacts = a.n_contacts;
    set.contacts = malloc(2 * a.n_contacts * sizeof *set.contacts);
    memcpy(set.contacts, a.contacts, 2 * a.n_contacts * sizeof *set.contacts);
    dust_aggregate_params f = params("file");
    snprintf(f.path, sizeof f.path, "remnant");
    char err[512] = "";
    CHECK(build(&f, &set, 1, &b, &r, err, sizeof err) == DUST_OK);
    if (b.n == 0)
        fprintf(stderr, "refused: %s\n", err);
    CHECK(b.n_materials == 2 && b.n_contacts == a.n_contacts);
    int species_ok = 1;
    for (size_t i = 0; i < b.n; i++)
        species_ok &= b.material[i] == (uint8_t)(i % 2);
    CHECK(species_ok);
    CHECK(memcmp(&b.materials[1], &sil, sizeof sil) == 0);
    dust_system_free(&b);
    /* an aggregate material (the scene passes it as the method's material) overrides the species'
     * constants, radii stay */
    f.material_set = true;
    f.material = sil;
    dust_rng rng;
    dust_rng_seed(&rng, 1, 0);
    CHECK(dust_aggregate_build(&f, &sil, &set, &rng, &b, &r, err, sizeof err) == DUST_OK);
    CHECK(b.n_materials == 1 && memcmp(&b.materials[0], &sil, sizeof sil) == 0);
    dust_system_free(&b);
    dust_particle_set_free(&set);
    dust_system_free(&a);
}

int main(void)
{
    RUN(registry_lists_the_methods);
    RUN(bpca_invariants);
    RUN(bcca_invariants_and_any_n);
    RUN(ballistic_trees_start_at_equilibrium);
    RUN(ballistic_parameters_refused);
    RUN(bpca_fractal_dimension_about_3);
    RUN(bcca_fractal_dimension_about_1_9);
    RUN(cpe_coordination_target_reached);
    RUN(cpe_coordination_out_of_reach_refused);
    RUN(cpe_without_target_unchanged);
    RUN(file_from_positions_equals_the_aggregate);
    RUN(file_refuses_bad_sets);
    RUN(file_species_and_radii);
    RUN(file_contacts_of_every_preset);
    return test_summary();
}
