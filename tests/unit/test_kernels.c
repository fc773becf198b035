/*
 * test_kernels.c -- the contact pass gives bitwise the same results at every
 * instruction-set level (core/engine/isa.h) as the per-slot reference path.
 *
 * The vector loops of core/engine/contact_pass.c must do, for each slot, the same
 * IEEE operations in the same order as slot_update(); then a run is bitwise
 * the same whichever level the CPU picks, and a checkpoint written on an
 * AVX-512 machine resumes bitwise on an SSE2 one.  Each case runs the
 * determinism scene of tests/physics (two 400-particle clusters with random
 * velocities and spins meeting at 10 m/s, 1500 steps at h = 0.05: contacts
 * created and broken, all three springs clipped, the list rebuilt) at
 * DUST_SIMD = reference and at every other level this build and CPU have,
 * on 2 threads, and compares positions, velocities, spins, energies,
 * counters and the contact list with memcmp.  Effect sets: the full model
 * with viscoelastic damping; JKR alone with viscous damping; JKR with
 * sliding and twisting but no rolling; JKR with rolling alone; and the full
 * model with one particle spun so fast (omega dt = 0.2 rad) that its
 * rotations leave the series range of v3_rotate and take the per-slot path.
 * A level the CPU lacks, and a bad DUST_SIMD, are refused with a message.
 * v3_rotate itself is checked against the exact rotation in long double on
 * both sides of its series range.
 */
#define _POSIX_C_SOURCE 200809L /* setenv */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cluster_util.h"
#include "pair_util.h"
#include "testlib.h"
#include "vec3.h"

static const char *levels[] = {"reference", "sse2", "avx2", "avx512"};
#define N_LEVELS 4

typedef struct run_out {
    dust_status st;
    char simd[16];
    size_t n, nc;
    double *x, *v, *w;
    int32_t *pairs;
    dust_energy e;
    dust_counters c;
} run_out;

static void out_free(run_out *o)
{
    free(o->x);
    free(o->v);
    free(o->w);
    free(o->pairs);
    memset(o, 0, sizeof *o);
}

/* Spin given to particle 0 before the run, as a multiple of 1/dt (0: none). */
static double g_spin_dt;

static void run(const char *level, const dust_effects *e, run_out *o)
{
    memset(o, 0, sizeof *o);
    setenv("DUST_SIMD", level, 1);
    dust_system sys;
    o->st = DUST_EINTERNAL;
    if (pu_two_clusters(&sys, 10.0, 21u, 1.0, 1e7, 10.0, 0.2e-7))
        return;
    dust_sim *s = NULL;
    o->st = pu_sim_new(&s, &sys, e, 0.05, 2);
    dust_system_free(&sys);
    if (o->st != DUST_OK)
        return;
    snprintf(o->simd, sizeof o->simd, "%s", dust_sim_simd(s));
    if (g_spin_dt > 0.0)
        dust_sim_spins_mut(s)[2] = g_spin_dt / dust_sim_dt(s);
    if (pu_step(s, g_spin_dt > 0.0 ? 50 : 1500)) {
        o->st = DUST_EINTERNAL;
        dust_sim_destroy(&s);
        return;
    }
    o->n = dust_sim_n(s);
    size_t bytes = 3 * o->n * sizeof(double);
    o->x = malloc(bytes);
    o->v = malloc(bytes);
    o->w = malloc(bytes);
    memcpy(o->x, dust_sim_positions(s), bytes);
    memcpy(o->v, dust_sim_velocities(s), bytes);
    memcpy(o->w, dust_sim_spins(s), bytes);
    o->nc = dust_sim_contacts(s, NULL, 0);
    o->pairs = malloc((2 * o->nc + 2) * sizeof(int32_t));
    dust_sim_contacts(s, o->pairs, o->nc);
    dust_sim_energy(s, &o->e);
    dust_sim_counters(s, &o->c);
    dust_sim_destroy(&s);
}

static int same(const run_out *a, const run_out *b)
{
    size_t bytes = 3 * a->n * sizeof(double);
    return a->n == b->n && a->nc == b->nc && !memcmp(a->x, b->x, bytes) && !memcmp(a->v, b->v, bytes) &&
           !memcmp(a->w, b->w, bytes) && !memcmp(a->pairs, b->pairs, 2 * a->nc * sizeof(int32_t)) &&
           !memcmp(&a->e, &b->e, sizeof a->e) && !memcmp(&a->c, &b->c, sizeof a->c);
}

/* Runs every level against the reference; returns how many levels ran. */
static int compare_levels(const char *label, const dust_effects *e, int need_events)
{
    run_out ref;
    run("reference", e, &ref);
    CHECK(ref.st == DUST_OK);
    CHECK(!strcmp(ref.simd, "reference"));
    if (ref.st != DUST_OK)
        return 0;
    if (need_events) {
        /* the scene must reach every event path, or the comparison proves little */
        CHECK(ref.c.created > 0 && ref.c.deleted > 0);
        CHECK(ref.c.inel_sliding > 0 && ref.c.inel_rolling > 0 && ref.c.inel_twisting > 0);
        CHECK(ref.c.nlist_builds > 2);
    }
    int ran = 0;
    for (int l = 1; l < N_LEVELS; l++) {
        run_out o;
        run(levels[l], e, &o);
        if (o.st == DUST_EINVAL) { /* not in this build or on this CPU */
            printf("%s: %s not available here\n", label, levels[l]);
            continue;
        }
        CHECK(o.st == DUST_OK);
        if (o.st == DUST_OK) {
            CHECK(!strcmp(o.simd, levels[l]) || (l == 1 && !strcmp(o.simd, "baseline")));
            int eq = same(&ref, &o);
            CHECK(eq);
            printf("%s: %s %s the reference (%zu contacts, created %lld, deleted %lld, clips s/r/t %lld/%lld/%lld)\n",
                   label, o.simd, eq ? "bitwise equals" : "DIFFERS FROM", o.nc, (long long)o.c.created,
                   (long long)o.c.deleted, (long long)o.c.inel_sliding, (long long)o.c.inel_rolling,
                   (long long)o.c.inel_twisting);
            ran++;
        }
        out_free(&o);
    }
    out_free(&ref);
    return ran;
}

TEST(full_model_viscoelastic)
{
    dust_effects e = pu_effects("viscoelastic", 1e-13);
    CHECK(compare_levels("full+viscoelastic", &e, 1) >= 1);
}

TEST(jkr_viscous)
{
    dust_effects e = pu_effects("viscous", 0.05);
    strcpy(e.name[DUST_KIND_SLIDING], "none");
    strcpy(e.name[DUST_KIND_ROLLING], "none");
    strcpy(e.name[DUST_KIND_TWISTING], "none");
    CHECK(compare_levels("jkr+viscous", &e, 0) >= 1);
}

TEST(sliding_twisting_without_rolling)
{
    dust_effects e = pu_effects("none", 0.0);
    strcpy(e.name[DUST_KIND_ROLLING], "none");
    CHECK(compare_levels("jkr+sliding+twisting", &e, 0) >= 1);
}

TEST(rolling_alone)
{
    dust_effects e = pu_effects("none", 0.0);
    strcpy(e.name[DUST_KIND_SLIDING], "none");
    strcpy(e.name[DUST_KIND_TWISTING], "none");
    CHECK(compare_levels("jkr+rolling", &e, 0) >= 1);
}

TEST(fast_spin_takes_the_per_slot_path)
{
    dust_effects e = pu_effects("none", 0.0);
    g_spin_dt = 0.2; /* (omega dt)^2 = 0.04 > 1e-2: beyond the series of v3_rotate */
    CHECK(compare_levels("full, omega dt = 0.2", &e, 0) >= 1);
    g_spin_dt = 0.0;
}

/* v3_rotate against the exact rotation (long double), |n| = 1. */
TEST(rotation_matches_exact)
{
    double worst_series = 0.0, worst_sin = 0.0;
    uint64_t st = 12345u;
    for (int it = 0; it < 200000; it++) {
        double t = pow(10.0, -8.0 + 8.0 * pu_rand(&st)); /* 1e-8 .. 1 rad */
        double k[3], n[3], th[3], out[3];
        pu_rand_unit(&st, k);
        pu_rand_unit(&st, n);
        for (int c = 0; c < 3; c++)
            th[c] = t * k[c];
        v3_rotate(th, n, out);
        long double T = sqrtl((long double)th[0] * th[0] + (long double)th[1] * th[1] + (long double)th[2] * th[2]);
        long double kk[3] = {th[0] / T, th[1] / T, th[2] / T}, kn = kk[0] * n[0] + kk[1] * n[1] + kk[2] * n[2];
        long double x[3] = {kk[1] * n[2] - kk[2] * n[1], kk[2] * n[0] - kk[0] * n[2], kk[0] * n[1] - kk[1] * n[0]};
        for (int c = 0; c < 3; c++) {
            long double ex = cosl(T) * n[c] + sinl(T) * x[c] + (1.0L - cosl(T)) * kk[c] * kn;
            double d = (double)fabsl((long double)out[c] - ex);
            if (t * t < V3_ROTATE_SERIES_MAX)
                worst_series = fmax(worst_series, d);
            else
                worst_sin = fmax(worst_sin, d);
        }
    }
    printf("v3_rotate: largest error %.3g (series), %.3g (sin) for unit vectors\n", worst_series, worst_sin);
    /* a few ulps of 1: the series is exact to round-off; the sin branch
     * inherits libm's (< 1 ulp) error */
    CHECK(worst_series < 4.5e-16);
    CHECK(worst_sin < 8.9e-16);
}

TEST(bad_level_refused)
{
    dust_system sys;
    CHECK(pu_pair_system(&sys, 2e-7, 1.0, 0) == 0);
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = pu_effects("none", 0.0);
    p.time_step = 0.05;
    p.threads = 1;
    char err[256] = "";
    dust_sim *s = NULL;
    setenv("DUST_SIMD", "avx1024", 1);
    CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_EINVAL);
    CHECK(s == NULL && strstr(err, "DUST_SIMD") != NULL);
    for (int l = 0; l < N_LEVELS; l++) {
        setenv("DUST_SIMD", levels[l], 1);
        err[0] = '\0';
        dust_status st = dust_sim_new(&s, &sys, &p, err, sizeof err);
        CHECK(st == DUST_OK || (st == DUST_EINVAL && strstr(err, "does not have that level")));
        dust_sim_destroy(&s);
    }
    unsetenv("DUST_SIMD");
    CHECK(dust_sim_new(&s, &sys, &p, err, sizeof err) == DUST_OK); /* unset: the best level */
    if (s)
        printf("default level here: %s\n", dust_sim_simd(s));
    dust_sim_destroy(&s);
    dust_system_free(&sys);
}

int main(void)
{
    RUN(full_model_viscoelastic);
    RUN(jkr_viscous);
    RUN(sliding_twisting_without_rolling);
    RUN(rolling_alone);
    RUN(fast_spin_takes_the_per_slot_path);
    RUN(rotation_matches_exact);
    RUN(bad_level_refused);
    return test_summary();
}
