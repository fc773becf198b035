/*
 * test_cpe.c -- the random-number generator and the CPE aggregate builder
 * (docs/model.md §14).
 *
 * Proves: lattice site counts equal the regression values of §14.2 (both
 * spacings); N = round(phi (R_agg/r1)^3) exactly; one connected component;
 * the contacts are exactly the lattice bonds (every contact at d_nn, every
 * pair at d_nn a contact, no closer pair); contacts stored i < j in sorted
 * order; coordination in the expected range; bitwise reproducibility per
 * (seed, stream) and independence across seeds; centre of mass at the
 * origin; isotropy of the random orientation; parameter checks with messages
 * naming the field; with a coordination target, the radial profile (five
 * equal-volume shells) and phi(R_c) of the random extraction, and the
 * target met (issue 19).  The hcp lattice (setup.aggregate.lattice, issue 19):
 * 12 neighbours at d_nn, 6 at sqrt(2) d_nn and 2 at sqrt(8/3) d_nn (fcc: 0)
 * for every site whose neighbourhood is inside, the bond table exactly the
 * pairs at d_nn, the site count against a direct count of the hexagonal
 * Bravais lattice, and the aggregate checks above on hcp.  Also times the
 * builds of R_agg/r1 = 30 and 70.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dust.h"
#include "aggregates/cpe.h"
#include "testlib.h"

static double now_s(void)
{
    struct timespec ts;
    timespec_get(&ts, TIME_UTC);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double nn_distance(const dust_material *m, dust_spacing sp)
{
    if (sp == DUST_SPACING_TOUCHING)
        return 2.0 * m->radius;
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    return 2.0 * m->radius - pc.delta0;
}

/* ------------------------------------------------------------------ rng */

TEST(rng_reproducible_and_streams_differ)
{
    dust_rng a, b, c, d;
    dust_rng_seed(&a, 42, 0);
    dust_rng_seed(&b, 42, 0);
    dust_rng_seed(&c, 42, 1);
    dust_rng_seed(&d, 43, 0);
    int same_ab = 1, same_ac = 0, same_ad = 0;
    for (int k = 0; k < 1000; k++) {
        uint64_t xa = dust_rng_next(&a), xb = dust_rng_next(&b), xc = dust_rng_next(&c), xd = dust_rng_next(&d);
        same_ab &= xa == xb;
        same_ac += xa == xc;
        same_ad += xa == xd;
    }
    CHECK(same_ab);
    CHECK(same_ac == 0);
    CHECK(same_ad == 0);
    /* seed 0, stream 0 is a valid state too */
    dust_rng z;
    dust_rng_seed(&z, 0, 0);
    CHECK((z.s[0] | z.s[1] | z.s[2] | z.s[3]) != 0);
}

TEST(rng_uniform_moments)
{
    dust_rng r;
    dust_rng_seed(&r, 7, 3);
    const int n = 200000;
    double s1 = 0.0, s2 = 0.0, lo = 1.0, hi = 0.0;
    for (int k = 0; k < n; k++) {
        double u = dust_rng_uniform(&r);
        s1 += u;
        s2 += u * u;
        lo = fmin(lo, u);
        hi = fmax(hi, u);
    }
    CHECK(lo >= 0.0 && hi < 1.0);
    CHECK_NEAR(s1 / n, 0.5, 5.0 * sqrt(1.0 / 12.0 / n));
    CHECK_NEAR(s2 / n, 1.0 / 3.0, 5.0 * sqrt(4.0 / 45.0 / n));
}

TEST(rng_below_unbiased)
{
    dust_rng r;
    dust_rng_seed(&r, 11, 0);
    CHECK(dust_rng_below(&r, 0) == 0);
    CHECK(dust_rng_below(&r, 1) == 0);
    /* chi-square over 7 bins (7 does not divide 2^64) */
    enum { BINS = 7 };
    long cnt[BINS] = {0};
    const long n = 700000;
    for (long k = 0; k < n; k++) {
        uint64_t x = dust_rng_below(&r, BINS);
        CHECK(x < BINS);
        if (x < BINS)
            cnt[x]++;
    }
    double chi2 = 0.0, e = (double)n / BINS;
    for (int b = 0; b < BINS; b++)
        chi2 += ((double)cnt[b] - e) * ((double)cnt[b] - e) / e;
    CHECK(chi2 < 22.5); /* 6 degrees of freedom, p ~ 0.001 */
    /* a huge range: 2^63 + 1 rejects almost half the raw draws */
    uint64_t big = (UINT64_C(1) << 63) + 1;
    int above = 0;
    for (int k = 0; k < 10000; k++) {
        uint64_t x = dust_rng_below(&r, big);
        CHECK(x < big);
        above += x >= (UINT64_C(1) << 62);
    }
    CHECK(above > 4800 && above < 5200); /* half of [0, 2^63] lies at or above 2^62 */
}

/* ------------------------------------------------------------ lattice */

TEST(site_counts_regression)
{
    dust_material m = dust_material_ice();
    const double radii[5] = {30, 40, 50, 60, 70};
    const size_t eq[5] = {20377, 48149, 94155, 162631, 258221};
    const size_t touch[5] = {20113, 47453, 92739, 160063, 254285};
    for (int k = 0; k < 5; k++) {
        dust_aggregate_params p = {.radius_over_r1 = radii[k], .filling_factor = 0.4, .spacing = DUST_SPACING_EQUILIBRIUM};
        CHECK(dust_cpe_count_sites(&p, &m) == eq[k]);
        p.spacing = DUST_SPACING_TOUCHING;
        CHECK(dust_cpe_count_sites(&p, &m) == touch[k]);
    }
}

/* Full structural checks of one aggregate on lattice lt. */
static void check_aggregate_on(dust_cpe_lattice lt, double radius, double phi, dust_spacing sp, uint64_t seed,
                               size_t want_sites, dust_aggregate_report *rep_out)
{
    dust_material m = dust_material_ice();
    dust_aggregate_params p = {.radius_over_r1 = radius, .filling_factor = phi, .spacing = sp, .lattice = lt};
    dust_rng rng;
    dust_rng_seed(&rng, seed, 0);
    dust_system s;
    dust_aggregate_report rep;
    char err[256];
    dust_status st = dust_cpe_build(&p, &m, &rng, &s, &rep, err, sizeof err);
    CHECK(st == DUST_OK);
    if (st != DUST_OK) {
        fprintf(stderr, "  build failed: %s\n", err);
        return;
    }
    const double r1 = m.radius, dnn = nn_distance(&m, sp);
    const size_t n_want = (size_t)llround(phi * radius * radius * radius);
    if (want_sites)
        CHECK(rep.sites == want_sites);
    CHECK(rep.n == n_want);
    CHECK(s.n == n_want);
    CHECK(rep.contacts == s.n_contacts);
    CHECK(rep.components == 1);
    CHECK(s.n_materials == 1);
    CHECK(memcmp(&s.materials[0], &m, sizeof m) == 0);
    CHECK_CLOSE(rep.coordination, 2.0 * (double)s.n_contacts / (double)s.n, 1e-15);

    /* contacts: i < j, strictly ascending, at d_nn */
    int order_ok = 1, dist_ok = 1;
    double worst = 0.0;
    for (size_t c = 0; c < s.n_contacts; c++) {
        int32_t i = s.contacts[2 * c], j = s.contacts[2 * c + 1];
        if (!(i >= 0 && i < j && (size_t)j < s.n)) {
            order_ok = 0;
            continue;
        }
        if (c > 0) {
            int32_t pi = s.contacts[2 * c - 2], pj = s.contacts[2 * c - 1];
            if (!(pi < i || (pi == i && pj < j)))
                order_ok = 0;
        }
        double d2 = 0.0;
        for (int k = 0; k < 3; k++) {
            double e = s.x[3 * (size_t)i + k] - s.x[3 * (size_t)j + k];
            d2 += e * e;
        }
        double rel = fabs(sqrt(d2) - dnn) / dnn;
        worst = fmax(worst, rel);
        if (rel > 1e-12)
            dist_ok = 0;
    }
    CHECK(order_ok);
    CHECK(dist_ok);
    if (!dist_ok)
        fprintf(stderr, "  worst contact length error %.3g (relative)\n", worst);

    /* every pair closer than d_nn (1 + 1e-6) is a contact, none closer than
     * d_nn (1 - 1e-9); the next lattice distance is sqrt(2) d_nn */
    size_t close_pairs = 0, too_close = 0;
    for (size_t i = 0; i < s.n; i++)
        for (size_t j = i + 1; j < s.n; j++) {
            double d2 = 0.0;
            for (int k = 0; k < 3; k++) {
                double e = s.x[3 * i + k] - s.x[3 * j + k];
                d2 += e * e;
            }
            if (d2 < dnn * dnn * (1.0 + 2e-6))
                close_pairs++;
            if (d2 < dnn * dnn * (1.0 - 2e-9))
                too_close++;
        }
    CHECK(close_pairs == s.n_contacts);
    CHECK(too_close == 0);

    /* histogram and interior coordination, recomputed */
    size_t *deg = calloc(s.n, sizeof *deg);
    for (size_t c = 0; c < s.n_contacts; c++) {
        deg[s.contacts[2 * c]]++;
        deg[s.contacts[2 * c + 1]]++;
    }
    size_t hist[13] = {0}, n_in = 0, deg_in = 0;
    double com[3] = {0, 0, 0}, rmax = 0.0;
    for (size_t i = 0; i < s.n; i++) {
        hist[deg[i]]++;
        double r = sqrt(s.x[3 * i] * s.x[3 * i] + s.x[3 * i + 1] * s.x[3 * i + 1] + s.x[3 * i + 2] * s.x[3 * i + 2]);
        if (r < radius * r1 - 4.0 * r1) {
            n_in++;
            deg_in += deg[i];
        }
        rmax = fmax(rmax, r);
        for (int k = 0; k < 3; k++)
            com[k] += s.x[3 * i + k];
    }
    free(deg);
    CHECK(hist[0] == 0); /* connected: no isolated particle */
    /* the cut is about the lattice centre, the origin is the centre of mass */
    CHECK(rmax <= radius * r1 + 2.0 * r1);
    CHECK(memcmp(hist, rep.histogram, sizeof hist) == 0);
    if (n_in)
        CHECK_CLOSE(rep.coordination_interior, (double)deg_in / (double)n_in, 1e-14);
    for (int k = 0; k < 3; k++)
        CHECK(fabs(com[k] / (double)s.n) < 1e-12 * r1);

    /* zero velocities and spins, material 0 */
    int zero = 1;
    for (size_t i = 0; i < 3 * s.n; i++)
        zero &= s.v[i] == 0.0 && s.w[i] == 0.0;
    for (size_t i = 0; i < s.n; i++)
        zero &= s.material[i] == 0;
    CHECK(zero);

    /* one fragment by core/fragments.c too */
    dust_fragments f;
    CHECK(dust_fragments_compute(s.n, s.contacts, s.n_contacts, &f) == DUST_OK);
    CHECK(f.n_fragments == 1);
    dust_fragments_free(&f);

    if (rep_out)
        *rep_out = rep;
    dust_system_free(&s);
}

static void check_aggregate(double radius, double phi, dust_spacing sp, uint64_t seed, size_t want_sites,
                            dust_aggregate_report *rep_out)
{
    check_aggregate_on(DUST_LATTICE_FCC, radius, phi, sp, seed, want_sites, rep_out);
}

TEST(aggregate_r30_equilibrium)
{
    dust_aggregate_report rep;
    memset(&rep, 0, sizeof rep);
    check_aggregate(30, 0.4, DUST_SPACING_EQUILIBRIUM, 1, 20377, &rep);
    printf("R/r1 = 30, phi 0.4, spacing 2 r1 - delta_0, seed 1: N %zu, sites %zu, contacts %zu, C %.4f, "
           "C_interior %.4f, skips %zu\n",
           rep.n, rep.sites, rep.contacts, rep.coordination, rep.coordination_interior, rep.removal_skips);
    CHECK(rep.coordination >= 5.9 && rep.coordination <= 6.4);
    /* §14.6: interior C is about 12 N / N_sites = 6.36 */
    CHECK_NEAR(rep.coordination_interior, 12.0 * 10800.0 / 20377.0, 0.15);
}

TEST(aggregate_r30_touching)
{
    dust_aggregate_report rep;
    memset(&rep, 0, sizeof rep);
    check_aggregate(30, 0.4, DUST_SPACING_TOUCHING, 1, 20113, &rep);
    printf("R/r1 = 30, phi 0.4, spacing 2 r1, seed 1: N %zu, sites %zu, contacts %zu, C %.4f, C_interior %.4f\n",
           rep.n, rep.sites, rep.contacts, rep.coordination, rep.coordination_interior);
    CHECK(rep.coordination >= 5.9 && rep.coordination <= 6.5);
    CHECK_NEAR(rep.coordination_interior, 12.0 * 10800.0 / 20113.0, 0.15);
}

TEST(aggregate_r40_both_spacings)
{
    dust_material m = dust_material_ice();
    for (int sp = 0; sp < 2; sp++) {
        dust_aggregate_params p = {.radius_over_r1 = 40, .filling_factor = 0.4, .spacing = (dust_spacing)sp};
        dust_rng rng;
        dust_rng_seed(&rng, 5, 1);
        dust_system s;
        dust_aggregate_report rep;
        char err[256];
        CHECK(dust_cpe_build(&p, &m, &rng, &s, &rep, err, sizeof err) == DUST_OK);
        CHECK(rep.sites == (sp == 0 ? 48149u : 47453u));
        CHECK(rep.n == 25600);
        CHECK(rep.components == 1);
        CHECK(rep.coordination >= 5.9 && rep.coordination <= 6.5);
        printf("R/r1 = 40, spacing %s: sites %zu, C %.4f, C_interior %.4f\n", sp ? "2 r1" : "2 r1 - delta_0",
               rep.sites, rep.coordination, rep.coordination_interior);
        dust_system_free(&s);
    }
}

TEST(aggregate_small_and_dense_cases)
{
    /* small radii, a dense fill (R/r1 = 5 at spacing 2 r1 has 87 sites, phi
     * 0.6 keeps 75) and a sparse one */
    check_aggregate(3, 0.4, DUST_SPACING_EQUILIBRIUM, 2, 0, NULL);
    check_aggregate(5, 0.6, DUST_SPACING_TOUCHING, 3, 87, NULL);
    check_aggregate(8, 0.15, DUST_SPACING_EQUILIBRIUM, 4, 0, NULL);
    check_aggregate(12, 0.4, DUST_SPACING_TOUCHING, 5, 0, NULL);
}

static int build_seed_on(dust_cpe_lattice lt, uint64_t seed, uint64_t stream, double radius, dust_system *s,
                         dust_aggregate_report *rep)
{
    dust_material m = dust_material_ice();
    dust_aggregate_params p = {
        .radius_over_r1 = radius, .filling_factor = 0.4, .spacing = DUST_SPACING_EQUILIBRIUM, .lattice = lt};
    dust_rng rng;
    dust_rng_seed(&rng, seed, stream);
    return dust_cpe_build(&p, &m, &rng, s, rep, NULL, 0) == DUST_OK;
}

static int build_seed(uint64_t seed, uint64_t stream, double radius, dust_system *s, dust_aggregate_report *rep)
{
    return build_seed_on(DUST_LATTICE_FCC, seed, stream, radius, s, rep);
}

TEST(aggregate_reproducible_bitwise)
{
    dust_system a, b, c;
    dust_aggregate_report ra, rb, rc;
    CHECK(build_seed(9, 0, 15, &a, &ra));
    CHECK(build_seed(9, 0, 15, &b, &rb));
    CHECK(build_seed(10, 0, 15, &c, &rc));
    CHECK(a.n == b.n && a.n_contacts == b.n_contacts);
    CHECK(memcmp(a.x, b.x, 3 * a.n * sizeof *a.x) == 0);
    CHECK(memcmp(a.contacts, b.contacts, 2 * a.n_contacts * sizeof *a.contacts) == 0);
    CHECK(memcmp(&ra, &rb, sizeof ra) == 0);
    /* another seed: same N, different extraction and orientation */
    CHECK(c.n == a.n);
    CHECK(memcmp(a.x, c.x, 3 * a.n * sizeof *a.x) != 0);
    CHECK(a.n_contacts != c.n_contacts ||
          memcmp(a.contacts, c.contacts, 2 * a.n_contacts * sizeof *a.contacts) != 0);
    /* the rng state after the build is reproducible as well */
    dust_material m = dust_material_ice();
    dust_aggregate_params p = {.radius_over_r1 = 15, .filling_factor = 0.4, .spacing = DUST_SPACING_EQUILIBRIUM};
    dust_rng r1, r2;
    dust_rng_seed(&r1, 9, 0);
    dust_rng_seed(&r2, 9, 0);
    dust_system t1, t2;
    CHECK(dust_cpe_build(&p, &m, &r1, &t1, NULL, NULL, 0) == DUST_OK);
    CHECK(dust_cpe_build(&p, &m, &r2, &t2, NULL, NULL, 0) == DUST_OK);
    CHECK(memcmp(&r1, &r2, sizeof r1) == 0);
    dust_system_free(&t1);
    dust_system_free(&t2);
    dust_system_free(&a);
    dust_system_free(&b);
    dust_system_free(&c);
}

/* The bond directions of an unrotated fcc lattice have <e_x^4> averaged
 * over axes of 1/6; a uniform random orientation gives 1/5.  Average the
 * fourth moment of every bond over many small aggregates.  (The first bond
 * of an unrotated hcp aggregate lies in a layer or between two: 1/3 or
 * about 0.26.) */
static void check_isotropic(dust_cpe_lattice lt)
{
    const int n_agg = 1500;
    double s4 = 0.0, s2 = 0.0;
    double sxy = 0.0;
    long nb = 0;
    for (int k = 0; k < n_agg; k++) {
        dust_system s;
        if (!build_seed_on(lt, (uint64_t)k + 100, 0, 2.5, &s, NULL)) {
            CHECK(0);
            return;
        }
        /* one bond per aggregate keeps the samples independent */
        int32_t i = s.contacts[0], j = s.contacts[1];
        double e[3], d = 0.0;
        for (int q = 0; q < 3; q++) {
            e[q] = s.x[3 * (size_t)j + q] - s.x[3 * (size_t)i + q];
            d += e[q] * e[q];
        }
        d = sqrt(d);
        for (int q = 0; q < 3; q++) {
            double u = e[q] / d;
            s2 += u * u;
            s4 += u * u * u * u;
        }
        sxy += (e[0] / d) * (e[1] / d);
        nb++;
        dust_system_free(&s);
    }
    double m2 = s2 / (3.0 * (double)nb), m4 = s4 / (3.0 * (double)nb), mxy = sxy / (double)nb;
    printf("orientation (%s): <u^2> %.4f (1/3), <u^4> %.4f (uniform 0.2, unrotated fcc 0.1667), <u_x u_y> %.4f\n",
           lt == DUST_LATTICE_HCP ? "hcp" : "fcc", m2, m4, mxy);
    CHECK_NEAR(m2, 1.0 / 3.0, 1e-12); /* unit vectors: exact */
    CHECK_NEAR(m4, 0.2, 0.012);       /* standard error about 0.004 */
    CHECK_NEAR(mxy, 0.0, 0.025);
}

TEST(orientation_isotropic)
{
    check_isotropic(DUST_LATTICE_FCC);
}

TEST(parameter_checks)
{
    dust_material m = dust_material_ice();
    dust_rng rng;
    dust_rng_seed(&rng, 1, 0);
    dust_system s;
    char err[256];
    dust_aggregate_params p = {.radius_over_r1 = 10, .filling_factor = 1.2, .spacing = DUST_SPACING_EQUILIBRIUM};
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "aggregate.filling_factor must be in (0, 0.74], got 1.2") != NULL);
    p.filling_factor = 0.0;
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "filling_factor") != NULL);
    p.filling_factor = NAN;
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    p.filling_factor = 0.4;
    p.radius_over_r1 = 0.5;
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "aggregate.radius_over_r1 must be in [1, 500]") != NULL);
    p.radius_over_r1 = 501;
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    p.radius_over_r1 = 1.0; /* N = round(0.4) = 0 */
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "must be >= 1") != NULL);
    p.radius_over_r1 = 10;
    p.spacing = (dust_spacing)7;
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "aggregate.spacing") != NULL);
    /* N larger than the lattice: R/r1 = 1.5 has 13 sites at spacing 2 r1 -
     * delta_0 ... only if phi (1.5)^3 > 13, impossible at phi <= 0.74, so use
     * the one-site ball R/r1 = 1.3: N = round(0.74 * 2.197) = 2 > 1 site */
    p.spacing = DUST_SPACING_EQUILIBRIUM;
    p.radius_over_r1 = 1.3;
    p.filling_factor = 0.74;
    CHECK(dust_cpe_count_sites(&p, &m) == 1);
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "exceeds") != NULL);
    /* NULL message buffer is allowed */
    p.filling_factor = 2.0;
    CHECK(dust_cpe_build(&p, &m, &rng, &s, NULL, NULL, 0) == DUST_EINVAL);
}

/* ------------------------------------------- coordination target, profile */

/* Particles of s in five equal-volume shells of radius R about the origin
 * (the centre of mass), computed here from the positions. */
static void shell_counts(const dust_system *s, double R, double q[5])
{
    for (int k = 0; k < 5; k++)
        q[k] = 0.0;
    for (size_t i = 0; i < s->n; i++) {
        const double *x = s->x + 3 * i;
        double r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
        int b = (int)floor(5.0 * r2 * sqrt(r2) / (R * R * R));
        q[b > 4 ? 4 : b] += 1.0;
    }
}

/* Issue 19, set-up defect 1: a coordination target must not change the
 * radial profile.  At R_agg/r1 = 12, phi = 0.4 (N = 691), 32 seeds: the mean
 * count in each of five equal-volume shells with a target at either end of
 * the reachable range agrees with the mean without a target.  Tolerance:
 * a shell holds about N/5 grains; its count over aggregates spreads at most
 * binomially, sigma_1 = sqrt(N (1/5)(4/5)) = 10.5 (measured 7-10), so the
 * difference of two means over S = 32 seeds has sigma = sigma_1 sqrt(2/S)
 * = 2.6; 4 sigma = 10.5 grains (10 comparisons: a false alarm about 1 in
 * 1600).  The extraction biased by k over the whole aggregate missed this
 * by 40-90 grains (outer shell 182 at C* = 4.9, 56 at C* = 7.3, against
 * 141).  Also phi(R_c) within 0.02 of phi and C within 0.1 of C*.  The same on the hcp
 * lattice (its shells of the bias are its own distances from the centre). */
static void check_coordination_profile(dust_cpe_lattice lt)
{
    dust_material m = dust_material_ice();
    const double radius = 12.0, phi = 0.4;
    const int S = 32;
    const double targets[2] = {4.9, 7.3};
    const double R = radius * m.radius;
    dust_aggregate_params p = {.radius_over_r1 = radius, .filling_factor = phi, .spacing = DUST_SPACING_EQUILIBRIUM,
                         .coordination_number = NAN, .lattice = lt};
    const double n = (double)dust_cpe_target_n(&p);
    const double tol = 4.0 * sqrt(n * 0.2 * 0.8) * sqrt(2.0 / S);

    /* the reachable range (seed 1): the targets sit near its two ends */
    char err[512] = "";
    double c_lo = NAN, c_hi = NAN;
    {
        dust_aggregate_params q = p;
        q.coordination_number = 12.0;
        dust_rng rng;
        dust_rng_seed(&rng, 1, 0);
        dust_system s;
        CHECK(dust_cpe_build(&q, &m, &rng, &s, NULL, err, sizeof err) == DUST_EINVAL);
        const char *at = strstr(err, "reaches C in [");
        CHECK(strstr(err, "aggregate.coordination_number 12 is out of reach") != NULL);
        CHECK(strstr(err, "] without a radial bias") != NULL);
        CHECK(at != NULL && sscanf(at, "reaches C in [%lf, %lf]", &c_lo, &c_hi) == 2);
        printf("%s, R = 12 r1, phi = 0.4: reachable C in [%.3f, %.3f]\n", lt ? "hcp" : "fcc", c_lo, c_hi);
        CHECK(targets[0] - c_lo < 0.4 && c_hi - targets[1] < 0.6);
    }

    double ref[5] = {0}, rc_ref = 0.0, phi_ref = 0.0;
    for (int t = -1; t < 2; t++) {
        double mean[5] = {0}, rc = 0.0, phic = 0.0;
        p.coordination_number = t < 0 ? NAN : targets[t];
        for (int seed = 1; seed <= S; seed++) {
            dust_rng rng;
            dust_rng_seed(&rng, (uint64_t)seed, 0);
            dust_system s;
            dust_aggregate_report rep;
            dust_status st = dust_cpe_build(&p, &m, &rng, &s, &rep, err, sizeof err);
            CHECK(st == DUST_OK);
            if (st != DUST_OK) {
                fprintf(stderr, "seed %d target %g: %s\n", seed, p.coordination_number, err);
                return;
            }
            double q[5];
            shell_counts(&s, R, q);
            size_t sum = 0;
            for (int k = 0; k < 5; k++) {
                mean[k] += q[k] / S;
                CHECK(rep.profile[k] == (size_t)q[k]); /* the report's profile is this one */
                CHECK_CLOSE(rep.profile_filling[k], q[k] * pow(m.radius, 3) / (R * R * R / 5.0), 1e-12);
                sum += rep.profile[k];
            }
            CHECK(sum == rep.n && rep.profile_radius == R);
            rc += rep.characteristic_radius / R / S;
            phic += rep.filling_factor / S;
            if (t >= 0)
                CHECK(fabs(rep.coordination - targets[t]) <= 0.1);
            dust_system_free(&s);
        }
        printf("%s C* %-4s: R_c/R_agg %.3f, phi(R_c) %.3f, shells %.1f %.1f %.1f %.1f %.1f (tolerance %.1f)\n",
               lt ? "hcp" : "fcc", t < 0 ? "none" : (t == 0 ? "4.9" : "7.3"), rc, phic, mean[0], mean[1], mean[2], mean[3], mean[4],
               tol);
        if (t < 0) {
            memcpy(ref, mean, sizeof ref);
            rc_ref = rc;
            phi_ref = phic;
            continue;
        }
        for (int k = 0; k < 5; k++)
            CHECK(fabs(mean[k] - ref[k]) <= tol);
        CHECK(fabs(phic - phi) <= 0.02);
        CHECK(fabs(rc - rc_ref) <= 0.02 && fabs(phic - phi_ref) <= 0.02);
    }
}

TEST(coordination_target_keeps_radial_profile)
{
    check_coordination_profile(DUST_LATTICE_FCC);
}

TEST(hcp_coordination_target)
{
    check_coordination_profile(DUST_LATTICE_HCP);
}

/* The cut rule (setup.aggregate.cut, issue 19): "whole" keeps the sites whose whole grain is
 * inside R_agg -- exactly the sites the centre cut keeps at R_agg - r1 -- with the same N. */
TEST(cut_whole_grain)
{
    dust_material m = dust_material_ice();
    const double radii[3] = {10, 14, 30};
    for (int k = 0; k < 3; k++) {
        dust_aggregate_params whole = {.radius_over_r1 = radii[k], .filling_factor = 0.5, .cut = DUST_CUT_WHOLE};
        dust_aggregate_params inner = {.radius_over_r1 = radii[k] - 1.0, .filling_factor = 0.5};
        dust_aggregate_params centre = {.radius_over_r1 = radii[k], .filling_factor = 0.5};
        size_t nw = dust_cpe_count_sites(&whole, &m);
        CHECK(nw == dust_cpe_count_sites(&inner, &m));
        CHECK(nw < dust_cpe_count_sites(&centre, &m));
    }
    /* the built aggregate: N as for the centre cut, fewer sites, and every grain inside R_agg
     * about the lattice centre (the build moves the centre of mass to the origin, so the test
     * measures from the mean of the kept sites' centres before that shift: the kept set's
     * extent, max |x_i - x_j| <= 2 (R_agg - r1)) */
    dust_aggregate_params p = {.radius_over_r1 = 10, .filling_factor = 0.5, .cut = DUST_CUT_WHOLE};
    dust_aggregate_params c = {.radius_over_r1 = 10, .filling_factor = 0.5};
    dust_rng rng;
    dust_rng_seed(&rng, 7, 0);
    dust_system s;
    dust_aggregate_report rep, rep_c;
    char err[256];
    CHECK(dust_cpe_build(&p, &m, &rng, &s, &rep, err, sizeof err) == DUST_OK);
    CHECK(rep.n == 500);
    CHECK(rep.components == 1);
    double far = 0.0;
    for (size_t i = 0; i < s.n; i++)
        for (size_t j = i + 1; j < s.n; j++) {
            double d2 = 0.0;
            for (int q = 0; q < 3; q++) {
                double e = s.x[3 * i + q] - s.x[3 * j + q];
                d2 += e * e;
            }
            far = fmax(far, sqrt(d2));
        }
    CHECK(far <= 2.0 * (10.0 - 1.0) * m.radius * (1.0 + 1e-9));
    dust_system_free(&s);
    dust_rng_seed(&rng, 7, 0);
    CHECK(dust_cpe_build(&c, &m, &rng, &s, &rep_c, err, sizeof err) == DUST_OK);
    CHECK(rep_c.n == 500 && rep_c.sites > rep.sites);
    dust_system_free(&s);
    /* a value that is neither is refused, naming the field */
    p.cut = (dust_cpe_cut)2;
    dust_rng_seed(&rng, 7, 0);
    CHECK(dust_cpe_build(&p, &m, &rng, &s, &rep, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, ".cut must be centre (0) or whole (1), got 2") != NULL);
}

/* ------------------------------------------------------ the hcp lattice */

/* setup.aggregate.lattice = "hcp" (issue 19): the lattice before extraction.  Every site
 * whose neighbourhood lies inside the cut has exactly 12 sites at d_nn, 6 at sqrt(2) d_nn
 * and none closer; the next shell tells the stackings apart: hcp (ABAB) has the 2 sites
 * straight above and below two layers away at sqrt(8/3) d_nn, fcc (ABC) none there.  The
 * integer neighbour table's bonds are exactly the pairs at d_nn, and there is a site at the
 * centre. */
TEST(hcp_lattice_neighbours)
{
    dust_material m = dust_material_ice();
    for (int lt = 0; lt < 2; lt++) {
        for (int sp = 0; sp < 2; sp++) {
            dust_aggregate_params p = {.radius_over_r1 = 7.3, .filling_factor = 0.4, .spacing = (dust_spacing)sp,
                                       .lattice = (dust_cpe_lattice)lt};
            const double dnn = nn_distance(&m, (dust_spacing)sp), R = p.radius_over_r1 * m.radius;
            double *x = NULL;
            int32_t *b = NULL;
            size_t n = 0, nb = 0;
            char err[256];
            CHECK(dust_cpe_sites(&p, &m, &x, &n, &b, &nb, err, sizeof err) == DUST_OK);
            CHECK(n == dust_cpe_count_sites(&p, &m));
            size_t *deg = calloc(n, sizeof *deg), *geo = calloc(n, sizeof *geo);
            int bonds_ok = 1, centre = 0, near_ok = 1, interior_ok = 1;
            size_t n_interior = 0, pairs_at_d = 0;
            for (size_t c = 0; c < nb; c++) {
                int32_t i = b[2 * c], j = b[2 * c + 1];
                double d2 = 0.0;
                for (int q = 0; q < 3; q++)
                    d2 += (x[3 * (size_t)i + q] - x[3 * (size_t)j + q]) * (x[3 * (size_t)i + q] - x[3 * (size_t)j + q]);
                bonds_ok &= i < j && fabs(sqrt(d2) / dnn - 1.0) < 1e-12;
                deg[i]++;
                deg[j]++;
            }
            for (size_t i = 0; i < n; i++) {
                const double *xi = x + 3 * i;
                double ri = sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
                centre += ri == 0.0;
                size_t at1 = 0, at2 = 0, at83 = 0;
                for (size_t j = 0; j < n; j++) {
                    if (j == i)
                        continue;
                    double d2 = 0.0;
                    for (int q = 0; q < 3; q++)
                        d2 += (xi[q] - x[3 * j + q]) * (xi[q] - x[3 * j + q]);
                    double u = d2 / (dnn * dnn);
                    near_ok &= u > 1.0 - 1e-9;
                    at1 += fabs(u - 1.0) < 1e-9;
                    at2 += fabs(u - 2.0) < 1e-9;
                    at83 += fabs(u - 8.0 / 3.0) < 1e-9;
                }
                geo[i] = at1;
                if (ri + 1.7 * dnn <= R) {
                    n_interior++;
                    interior_ok &= at1 == 12 && at2 == 6 && at83 == (lt == DUST_LATTICE_HCP ? 2u : 0u);
                }
                pairs_at_d += at1;
            }
            int deg_ok = 1;
            for (size_t i = 0; i < n; i++)
                deg_ok &= deg[i] == geo[i] && deg[i] <= 12;
            printf("%s, spacing %s, R/r1 = 7.3: %zu sites, %zu bonds, %zu interior sites\n", lt ? "hcp" : "fcc",
                   sp ? "2 r1" : "2 r1 - delta_0", n, nb, n_interior);
            CHECK(n_interior >= 20);
            CHECK(centre == 1);
            CHECK(bonds_ok);
            CHECK(near_ok);
            CHECK(interior_ok);
            CHECK(deg_ok);
            CHECK(2 * nb == pairs_at_d);
            free(deg);
            free(geo);
            free(x);
            free(b);
        }
    }
}

/* The hcp site count against a direct count of the hexagonal lattice built another way
 * (Bravais vectors a1 = d (1, 0, 0), a2 = d (1/2, sqrt 3/2, 0), a3 = d (0, 0, sqrt(8/3))
 * with the two-site basis 0 and (a1 + a2)/3 + a3/2), inside R (1 + 1e-9), for both
 * spacings and both cuts; and hcp and fcc, two close packings, hold the same number of
 * sites to within the surface's share. */
TEST(hcp_site_count_direct)
{
    dust_material m = dust_material_ice();
    const double radii[4] = {3, 7.5, 10, 22};
    for (int k = 0; k < 4; k++)
        for (int sp = 0; sp < 2; sp++)
            for (int cut = 0; cut < 2; cut++) {
                dust_aggregate_params p = {.radius_over_r1 = radii[k], .filling_factor = 0.4,
                                           .spacing = (dust_spacing)sp, .cut = (dust_cpe_cut)cut,
                                           .lattice = DUST_LATTICE_HCP};
                const double d = nn_distance(&m, (dust_spacing)sp);
                const double rc = (cut ? radii[k] - 1.0 : radii[k]) * m.radius * (1.0 + 1e-9);
                const long M = (long)ceil(2.0 * rc / d) + 2;
                const double c3 = d * sqrt(8.0 / 3.0);
                size_t direct = 0;
                for (long n1 = -M; n1 <= M; n1++)
                    for (long n2 = -M; n2 <= M; n2++)
                        for (long n3 = -M; n3 <= M; n3++)
                            for (int basis = 0; basis < 2; basis++) {
                                double f = basis ? 1.0 / 3.0 : 0.0;
                                double x = d * ((double)n1 + f) + 0.5 * d * ((double)n2 + f);
                                double y = 0.5 * sqrt(3.0) * d * ((double)n2 + f);
                                double z = c3 * ((double)n3 + 0.5 * (double)basis);
                                direct += x * x + y * y + z * z <= rc * rc;
                            }
                size_t got = dust_cpe_count_sites(&p, &m);
                if (got != direct)
                    printf("R/r1 = %g spacing %d cut %d: counted %zu, direct %zu\n", radii[k], sp, cut, got, direct);
                CHECK(got == direct);
                if (k == 3 && cut == 0) {
                    p.lattice = DUST_LATTICE_FCC;
                    size_t fcc = dust_cpe_count_sites(&p, &m);
                    printf("R/r1 = 22, spacing %s: hcp %zu sites, fcc %zu\n", sp ? "2 r1" : "2 r1 - delta_0", got, fcc);
                    CHECK(fabs((double)got / (double)fcc - 1.0) < 0.01);
                }
            }
}

/* hcp aggregates: the structural checks of every CPE aggregate (N exact, one component,
 * the contacts exactly the bonds at d_nn, sorted; centre of mass at the origin), for both
 * spacings and cuts; bitwise reproducible per seed; phi(R_c) near phi; a uniform random
 * orientation; the whole-grain cut is the centre cut at R_agg - r1; a bad value refused
 * naming the field. */
TEST(hcp_aggregates)
{
    dust_material m = dust_material_ice();
    dust_aggregate_report rep;
    check_aggregate_on(DUST_LATTICE_HCP, 10, 0.52, DUST_SPACING_EQUILIBRIUM, 1, 0, &rep);
    printf("hcp R/r1 = 10, phi 0.52: N %zu, sites %zu, C %.3f, phi(R_c) %.3f\n", rep.n, rep.sites, rep.coordination,
           rep.filling_factor);
    check_aggregate_on(DUST_LATTICE_HCP, 12, 0.4, DUST_SPACING_TOUCHING, 2, 0, NULL);
    check_aggregate_on(DUST_LATTICE_HCP, 5, 0.6, DUST_SPACING_TOUCHING, 3, 0, NULL);
    check_aggregate_on(DUST_LATTICE_HCP, 3, 0.4, DUST_SPACING_EQUILIBRIUM, 4, 0, NULL);
    check_aggregate_on(DUST_LATTICE_HCP, 30, 0.4, DUST_SPACING_EQUILIBRIUM, 5, 0, &rep);
    printf("hcp R/r1 = 30, phi 0.4: N %zu, sites %zu, C %.3f, C_interior %.3f, phi(R_c) %.3f\n", rep.n, rep.sites,
           rep.coordination, rep.coordination_interior, rep.filling_factor);
    CHECK(rep.coordination >= 5.9 && rep.coordination <= 6.5);
    CHECK_NEAR(rep.coordination_interior, 12.0 * (double)rep.n / (double)rep.sites, 0.15);
    CHECK(fabs(rep.filling_factor - 0.4) <= 0.02);

    /* reproducible, and another seed gives another aggregate */
    dust_system a, b, c;
    dust_aggregate_report ra, rb, rc;
    CHECK(build_seed_on(DUST_LATTICE_HCP, 9, 0, 15, &a, &ra));
    CHECK(build_seed_on(DUST_LATTICE_HCP, 9, 0, 15, &b, &rb));
    CHECK(build_seed_on(DUST_LATTICE_HCP, 10, 0, 15, &c, &rc));
    CHECK(a.n == b.n && a.n_contacts == b.n_contacts && a.n == c.n);
    CHECK(memcmp(a.x, b.x, 3 * a.n * sizeof *a.x) == 0);
    CHECK(memcmp(a.contacts, b.contacts, 2 * a.n_contacts * sizeof *a.contacts) == 0);
    CHECK(memcmp(&ra, &rb, sizeof ra) == 0);
    CHECK(memcmp(a.x, c.x, 3 * a.n * sizeof *a.x) != 0);
    /* not the fcc aggregate of the same seed */
    dust_system f;
    CHECK(build_seed(9, 0, 15, &f, NULL));
    CHECK(f.n == a.n && (f.n_contacts != a.n_contacts || memcmp(f.x, a.x, 3 * a.n * sizeof *a.x) != 0));
    dust_system_free(&a);
    dust_system_free(&b);
    dust_system_free(&c);
    dust_system_free(&f);

    /* phi(R_c) near phi: the mean over 16 seeds at R/r1 = 12, phi = 0.4 */
    double phic = 0.0;
    for (int seed = 1; seed <= 16; seed++) {
        dust_system s;
        dust_aggregate_report r;
        CHECK(build_seed_on(DUST_LATTICE_HCP, (uint64_t)seed, 0, 12, &s, &r));
        phic += r.filling_factor / 16.0;
        dust_system_free(&s);
    }
    printf("hcp R/r1 = 12, phi 0.4: mean phi(R_c) %.4f over 16 seeds\n", phic);
    CHECK(fabs(phic - 0.4) <= 0.02);

    check_isotropic(DUST_LATTICE_HCP);

    /* the whole-grain cut */
    dust_aggregate_params whole = {.radius_over_r1 = 10, .filling_factor = 0.5, .cut = DUST_CUT_WHOLE,
                                   .lattice = DUST_LATTICE_HCP};
    dust_aggregate_params inner = {.radius_over_r1 = 9, .filling_factor = 0.5, .lattice = DUST_LATTICE_HCP};
    CHECK(dust_cpe_count_sites(&whole, &m) == dust_cpe_count_sites(&inner, &m));
    dust_rng rng;
    dust_rng_seed(&rng, 7, 0);
    dust_system s;
    char err[256];
    CHECK(dust_cpe_build(&whole, &m, &rng, &s, &rep, err, sizeof err) == DUST_OK);
    CHECK(rep.n == 500 && rep.components == 1 && rep.sites == dust_cpe_count_sites(&inner, &m));
    dust_system_free(&s);

    /* a value that is neither is refused, naming the field, and builds nothing */
    whole.lattice = (dust_cpe_lattice)2;
    CHECK(dust_cpe_build(&whole, &m, &rng, &s, &rep, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "aggregate.lattice must be fcc (0) or hcp (1), got 2") != NULL);
    CHECK(dust_cpe_params_check(&whole, "scene.setup.projectile", err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "scene.setup.projectile.lattice must be") != NULL);
}

TEST(build_times)
{
    dust_material m = dust_material_ice();
    const double radii[2] = {30, 70};
    for (int k = 0; k < 2; k++) {
        dust_aggregate_params p = {.radius_over_r1 = radii[k], .filling_factor = 0.4, .spacing = DUST_SPACING_EQUILIBRIUM};
        dust_rng rng;
        dust_rng_seed(&rng, 1, 0);
        dust_system s;
        dust_aggregate_report rep;
        double t0 = now_s();
        dust_status st = dust_cpe_build(&p, &m, &rng, &s, &rep, NULL, 0);
        double t1 = now_s();
        CHECK(st == DUST_OK);
        if (st != DUST_OK)
            continue;
        printf("build R/r1 = %g: %.3f s (N %zu, sites %zu, contacts %zu, C %.4f, skips %zu)\n", radii[k], t1 - t0,
               rep.n, rep.sites, rep.contacts, rep.coordination, rep.removal_skips);
        CHECK(rep.components == 1);
        CHECK(rep.n == (size_t)llround(0.4 * radii[k] * radii[k] * radii[k]));
        CHECK(t1 - t0 < 20.0); /* seconds, not minutes (measured: well below 1 s) */
        dust_system_free(&s);
    }
}

int main(void)
{
    RUN(rng_reproducible_and_streams_differ);
    RUN(rng_uniform_moments);
    RUN(rng_below_unbiased);
    RUN(site_counts_regression);
    RUN(aggregate_r30_equilibrium);
    RUN(aggregate_r30_touching);
    RUN(aggregate_r40_both_spacings);
    RUN(aggregate_small_and_dense_cases);
    RUN(aggregate_reproducible_bitwise);
    RUN(orientation_isotropic);
    RUN(parameter_checks);
    RUN(coordination_target_keeps_radial_profile);
    RUN(cut_whole_grain);
    RUN(hcp_lattice_neighbours);
    RUN(hcp_site_count_direct);
    RUN(hcp_aggregates);
    RUN(hcp_coordination_target);
    RUN(build_times);
    return test_summary();
}
