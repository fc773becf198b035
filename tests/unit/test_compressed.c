/*
 * test_compressed.c -- the relaxation to rest (dust_aggregate_relax, the
 * "relax" key) and the "compressed" aggregate method
 * (core/aggregates/relax.c, compressed.c; issue 24).
 *
 * Proves:
 *  - compressed: exactly N, one connected cluster, phi(R_c) within 0.01 of
 *    the target (recomputed here from the positions), centred, at rest,
 *    contacts i < j ascending, more contacts than the tree it came from
 *    (C > 2 (N-1)/N: the compression closes loops), accepted by the engine;
 *    bitwise reproducible (two builds, same hash; another seed differs);
 *  - its P(phi) table: phi_wall increasing, P non-decreasing at every
 *    fourth row (rows 0, 4, 8, 12, 15: the single 20-step averages are noisy
 *    at N = 400), rising by more than 100 over the table, and within a
 *    factor of LIT_FACTOR of the relation of Tatsuuma et al. (2023),
 *    P = (E_roll / r1^3) (1/phi - 1/0.74)^-3, E_roll = 6 pi^2 gamma R xi_crit,
 *    at phi = phi(R_c) for the rows with phi(R_c) >= 0.25 (measured ratio
 *    0.46-0.80 at N = 400 and the default 2 m/s, docs/aggregates.md);
 *  - relax: a BPCA aggregate with touching bonds (every contact starts at
 *    -(8/9) F_c) ends with kinetic energy per grain below 1e-6 F_c delta_c,
 *    N unchanged, one cluster, at rest; the step cap fails with a message
 *    and leaves the system unchanged; "relax" through dust_aggregate_build
 *    records relax_steps;
 *  - every bad parameter refused naming its field, the target not above
 *    the fluffy aggregate's own phi(R_c) refused once that is known;
 *  - the scene keys: a compressed scene decodes, encodes and decodes to the
 *    same text, and a tiny collision of a compressed aggregate runs;
 *  - scenes without the new keys are unchanged: their encoding has no
 *    relax / from / wall_speed, and the state hash of cpe, bpca and bcca
 *    collisions after 3000 steps equals the one main's build gave before
 *    issue 24 (PINNED_*; measured with the same program linked against the
 *    earlier libdustcore).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "scene.h"
#include "testlib.h"

#define LIT_FACTOR 3.0
#define LIT_FROM 0.25 /* phi(R_c) from which the rows are compared */

static dust_aggregate_params compressed(const char *from, uint64_t n, double phi)
{
    dust_aggregate_params p;
    memset(&p, 0, sizeof p);
    snprintf(p.method, sizeof p.method, "compressed");
    snprintf(p.from_method, sizeof p.from_method, "%s", from);
    p.from_n_particles = n;
    p.filling_factor = phi;
    p.coordination_number = NAN;
    p.contact_tolerance = NAN;
    p.wall_speed = NAN;
    return p;
}

static dust_status build(const dust_aggregate_params *p, uint64_t seed, dust_system *s, dust_aggregate_report *rep,
                         char *err, size_t errlen)
{
    dust_material m = dust_material_ice();
    dust_rng rng;
    dust_rng_seed(&rng, seed, 0);
    return dust_aggregate_build(p, &m, NULL, &rng, s, rep, err, errlen);
}

static uint64_t sys_hash(const dust_system *s)
{
    uint64_t h = dust_fnv1a(DUST_FNV1A_BASIS, &s->n, sizeof s->n);
    h = dust_fnv1a(h, s->x, 3 * s->n * sizeof *s->x);
    h = dust_fnv1a(h, &s->n_contacts, sizeof s->n_contacts);
    return dust_fnv1a(h, s->contacts, 2 * s->n_contacts * sizeof *s->contacts);
}

/* phi(R_c) recomputed from the positions (equal grains). */
static double phi_rc(const dust_system *s, double r1)
{
    double c[3] = {0, 0, 0}, s2 = 0.0;
    for (size_t i = 0; i < s->n; i++)
        for (int d = 0; d < 3; d++)
            c[d] += s->x[3 * i + d] / (double)s->n;
    for (size_t i = 0; i < s->n; i++)
        for (int d = 0; d < 3; d++)
            s2 += (s->x[3 * i + d] - c[d]) * (s->x[3 * i + d] - c[d]);
    double rc = sqrt(5.0 / 3.0) * sqrt(s2 / (double)s->n);
    return (double)s->n * pow(r1 / rc, 3);
}

static size_t components(const dust_system *s)
{
    dust_fragments f;
    if (dust_fragments_compute(s->n, s->contacts, s->n_contacts, &f) != DUST_OK)
        return 0;
    size_t k = f.n_fragments;
    dust_fragments_free(&f);
    return k;
}

static void check_at_rest_centred_sorted(const dust_system *s)
{
    double c[3] = {0, 0, 0}, vmax = 0.0;
    for (size_t i = 0; i < s->n; i++)
        for (int d = 0; d < 3; d++) {
            c[d] += s->x[3 * i + d] / (double)s->n;
            vmax = fmax(vmax, fabs(s->v[3 * i + d]) + fabs(s->w[3 * i + d]));
        }
    CHECK(vmax == 0.0);
    CHECK(fabs(c[0]) + fabs(c[1]) + fabs(c[2]) < 1e-18);
    bool sorted = true;
    for (size_t k = 0; k < s->n_contacts; k++) {
        const int32_t *p = s->contacts + 2 * k;
        sorted = sorted && p[0] < p[1];
        if (k > 0) {
            const int32_t *q = p - 2;
            sorted = sorted && (q[0] < p[0] || (q[0] == p[0] && q[1] < p[1]));
        }
    }
    CHECK(sorted);
}

/* The relation of Tatsuuma et al. (2023) for the material m, Pa. */
static double p_literature(const dust_material *m, double phi)
{
    const double pi = 3.14159265358979323846;
    double e_roll = 6.0 * pi * pi * m->surface_energy * (0.5 * m->radius) * m->critical_rolling_displacement;
    double r3 = m->radius * m->radius * m->radius;
    return e_roll / r3 * pow(1.0 / phi - 1.0 / 0.74, -3.0);
}

/* ------------------------------------------------------------ compressed */

TEST(compressed_reaches_the_target_exactly_n_one_cluster)
{
    dust_aggregate_params p = compressed("bpca", 400, 0.35);
    dust_system s;
    dust_aggregate_report rep;
    char err[400] = "";
    dust_status st = build(&p, 1, &s, &rep, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "build: %s\n", err);
    CHECK(st == DUST_OK);
    if (st != DUST_OK)
        return;
    dust_material m = dust_material_ice();
    fprintf(stderr, "compressed bpca N = 400 -> 0.35: phi_0 %.4f, phi(R_c) %.4f (recomputed %.4f), C %.3f, passes %zu, "
                    "steps %zu, relax %zu (E_kin %.2g F_c delta_c), profile %zu %zu %zu %zu %zu\n",
            rep.source_filling_factor, rep.filling_factor, phi_rc(&s, m.radius), rep.coordination, rep.compress_passes,
            rep.compress_steps, rep.relax_steps, rep.relax_kinetic, rep.profile[0], rep.profile[1], rep.profile[2],
            rep.profile[3], rep.profile[4]);
    CHECK(s.n == 400 && rep.n == 400);
    CHECK(components(&s) == 1 && rep.components == 1);
    CHECK_NEAR(rep.filling_factor, 0.35, 0.01);
    CHECK_NEAR(phi_rc(&s, m.radius), rep.filling_factor, 1e-9);
    CHECK(rep.source_filling_factor < 0.2);
    CHECK(rep.coordination > 2.5); /* the BPCA tree had 2 (N-1)/N */
    CHECK(rep.relax_kinetic < 1e-6);
    check_at_rest_centred_sorted(&s);
    /* the engine takes it as it is */
    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = dust_effects_default();
    sp.time_step = 0.05;
    sp.threads = 1;
    dust_sim *sim = NULL;
    CHECK(dust_sim_new(&sim, &s, &sp, err, sizeof err) == DUST_OK);
    dust_sim_destroy(&sim);

    /* the P(phi) table */
    CHECK(rep.compress_rows >= 12 && rep.compress_rows <= DUST_COMPRESS_ROWS);
    for (size_t k = 0; k < rep.compress_rows; k++) {
        double lit = p_literature(&m, rep.compress_phi_rc[k]);
        fprintf(stderr, "  phi_wall %.4f phi(R_c) %.4f P %9.4g Pa  literature at phi(R_c) %9.4g Pa (ratio %.2f)\n",
                rep.compress_phi[k], rep.compress_phi_rc[k], rep.compress_pressure[k], lit,
                rep.compress_pressure[k] / lit);
        if (k > 0)
            CHECK(rep.compress_phi[k] > rep.compress_phi[k - 1]);
        if (rep.compress_phi_rc[k] >= LIT_FROM)
            CHECK(rep.compress_pressure[k] > lit / LIT_FACTOR && rep.compress_pressure[k] < lit * LIT_FACTOR);
    }
    size_t last = rep.compress_rows - 1;
    for (size_t k = 4; k <= last; k += 4)
        CHECK(rep.compress_pressure[k] >= rep.compress_pressure[k - 4]);
    CHECK(rep.compress_pressure[last] >= rep.compress_pressure[last - (last % 4 ? last % 4 : 4)]);
    CHECK(rep.compress_pressure[last] > 100.0 * rep.compress_pressure[0]);
    dust_system_free(&s);
}

TEST(compressed_is_reproducible_bit_for_bit)
{
    dust_aggregate_params p = compressed("bcca", 256, 0.30);
    dust_system a, b, c;
    dust_aggregate_report ra, rb, rc;
    char err[400] = "";
    CHECK(build(&p, 5, &a, &ra, err, sizeof err) == DUST_OK);
    CHECK(build(&p, 5, &b, &rb, err, sizeof err) == DUST_OK);
    CHECK(build(&p, 6, &c, &rc, err, sizeof err) == DUST_OK);
    fprintf(stderr, "compressed bcca N = 256 -> 0.30: phi_0 %.4f, phi %.4f, C %.3f, hashes %016llx %016llx %016llx\n",
            ra.source_filling_factor, ra.filling_factor, ra.coordination, (unsigned long long)sys_hash(&a),
            (unsigned long long)sys_hash(&b), (unsigned long long)sys_hash(&c));
    CHECK(sys_hash(&a) == sys_hash(&b));
    CHECK(memcmp(&ra, &rb, sizeof ra) == 0);
    CHECK(sys_hash(&a) != sys_hash(&c));
    CHECK(a.n == 256 && c.n == 256);
    CHECK_NEAR(ra.filling_factor, 0.30, 0.01);
    CHECK_NEAR(rc.filling_factor, 0.30, 0.01);
    dust_system_free(&a);
    dust_system_free(&b);
    dust_system_free(&c);
}

/* ------------------------------------------------------------------ relax */

TEST(relax_brings_a_tense_aggregate_to_rest)
{
    dust_aggregate_params p;
    memset(&p, 0, sizeof p);
    snprintf(p.method, sizeof p.method, "bpca");
    p.n_particles = 300;
    p.spacing = DUST_SPACING_TOUCHING; /* every bond starts at -(8/9) F_c */
    p.coordination_number = NAN;
    p.contact_tolerance = NAN;
    dust_system s;
    dust_aggregate_report rep;
    char err[400] = "";
    CHECK(build(&p, 2, &s, &rep, err, sizeof err) == DUST_OK);
    uint64_t h0 = sys_hash(&s);

    /* the step cap: a clear failure, the system unchanged */
    dust_relax_params rp = dust_relax_defaults();
    rp.max_steps = 100;
    rp.check_every = 50;
    dust_relax_report rr;
    CHECK(dust_aggregate_relax(&s, &rp, &rr, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "not at rest after 100 steps") != NULL);
    CHECK(sys_hash(&s) == h0);

    CHECK(dust_aggregate_relax(&s, NULL, &rr, err, sizeof err) == DUST_OK);
    fprintf(stderr, "relax bpca N = 300 touching: %lld steps, E_kin per grain %.3g F_c delta_c, contacts %zu -> %zu\n",
            (long long)rr.steps, rr.kinetic_per_grain / rr.energy_scale, rr.contacts_before, rr.contacts_after);
    CHECK(rr.steps > 0);
    CHECK(rr.kinetic_per_grain < 1e-6 * rr.energy_scale);
    CHECK(s.n == 300 && components(&s) == 1 && s.n_contacts >= 299);
    check_at_rest_centred_sorted(&s);
    dust_system_free(&s);

    /* the "relax" key of a method: the build relaxes and records it */
    p.relax = true;
    CHECK(build(&p, 2, &s, &rep, err, sizeof err) == DUST_OK);
    CHECK(rep.relax_steps > 0 && rep.relax_kinetic < 1e-6 && rep.n == 300 && rep.components == 1);
    dust_system_free(&s);
}

/* --------------------------------------------------------- bad parameters */

static void refused(dust_aggregate_params p, const char *field)
{
    dust_material m = dust_material_ice();
    char err[400] = "";
    CHECK(dust_aggregate_check(&p, &m, "setup.aggregate", err, sizeof err) == DUST_EINVAL);
    char want[120];
    snprintf(want, sizeof want, "setup.aggregate.%s", field);
    if (strstr(err, want) == NULL)
        fprintf(stderr, "message without '%s': %s\n", want, err);
    CHECK(strstr(err, want) != NULL);
}

TEST(bad_parameters_are_refused_naming_the_field)
{
    dust_aggregate_params p = compressed("cpe", 300, 0.3);
    refused(p, "from.method");
    p = compressed("compressed", 300, 0.3);
    refused(p, "from.method");
    p = compressed("file", 300, 0.3);
    refused(p, "from.method");
    p = compressed("", 300, 0.3);
    refused(p, "from.method");
    p = compressed("bpca", 1, 0.3);
    refused(p, "from.n_particles");
    p = compressed("bpca", 300, 0.3);
    p.from_spacing = (dust_spacing)7;
    refused(p, "from.spacing");
    p = compressed("bpca", 300, 0.65);
    refused(p, "filling_factor");
    p = compressed("bpca", 300, 0.0);
    refused(p, "filling_factor");
    p = compressed("bpca", 300, NAN);
    refused(p, "filling_factor");
    p = compressed("bpca", 300, 0.3);
    p.wall_speed = -1.0;
    refused(p, "wall_speed");
    p.wall_speed = 1000.0;
    refused(p, "wall_speed");
    p.wall_speed = 1e-3;
    refused(p, "wall_speed");

    /* the fluffy aggregate's own phi is known only once built */
    p = compressed("bpca", 300, 0.11);
    dust_system s;
    dust_aggregate_report rep;
    char err[400] = "";
    CHECK(build(&p, 1, &s, &rep, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "aggregate.filling_factor 0.11 is not above the filling factor of the uncompressed bpca") !=
          NULL);
    fprintf(stderr, "refused: %s\n", err);
}

/* -------------------------------------------------------------- the scene */

static const char *scene_json =
    "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"seed\": 2,"
    " \"aggregate\": {\"method\": \"compressed\", \"from\": {\"method\": \"bpca\", \"n_particles\": 120},"
    " \"filling_factor\": 0.3},"
    " \"projectile\": {\"method\": \"cpe\", \"radius_over_r1\": 5, \"filling_factor\": 0.4, \"relax\": true}},"
    " \"stop\": {\"max_time\": 1e-9}}";

static char *encode(const dust_scene *sc)
{
    cJSON *j = proto_scene_to_json(sc);
    char *t = j ? cJSON_PrintUnformatted(j) : NULL;
    cJSON_Delete(j);
    return t;
}

TEST(a_compressed_scene_decodes_encodes_and_collides)
{
    dust_scene sc;
    char err[400] = "";
    dust_status st = proto_scene_parse(scene_json, strlen(scene_json), &sc, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "parse: %s\n", err);
    CHECK(st == DUST_OK);
    CHECK(strcmp(sc.collision.aggregate.method, "compressed") == 0 &&
          strcmp(sc.collision.aggregate.from_method, "bpca") == 0 && sc.collision.aggregate.from_n_particles == 120);
    CHECK(sc.collision.projectile.relax && !sc.collision.aggregate.relax);
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_OK);
    CHECK(sc.collision.aggregate.wall_speed == DUST_COMPRESS_WALL_SPEED);
    char *t1 = encode(&sc);
    dust_scene back;
    CHECK(t1 != NULL && proto_scene_parse(t1, strlen(t1), &back, err, sizeof err) == DUST_OK);
    char *t2 = encode(&back);
    CHECK(t1 && t2 && strcmp(t1, t2) == 0);
    CHECK(t1 && strstr(t1, "\"relax\":true") != NULL && strstr(t1, "\"from\":{\"method\":\"bpca\"") != NULL);
    free(t1);
    free(t2);

    dust_job *j = NULL;
    st = dust_job_new(&j, &sc, 1, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "job: %s\n", err);
    CHECK(st == DUST_OK);
    if (st != DUST_OK)
        return;
    bool fin = false;
    CHECK(dust_job_advance(j, 200, &fin, err, sizeof err) == DUST_OK);
    dust_result r;
    CHECK(dust_job_result(j, &r, err, sizeof err) == DUST_OK);
    CHECK(r.n_target == 120 && r.aggregates[0].compress_passes >= 1 && r.aggregates[1].relax_steps >= 400);
    CHECK_NEAR(r.aggregates[0].filling_factor, 0.3, 0.01);
    dust_result_free(&r);
    dust_job_destroy(&j);
}

/* Measured with this program's run_pinned linked against main's
 * libdustcore before issue 24 (commit 0abc4d2): 6671719a56437b21,
 * ea847590eb0e0666, fff5a4e37566fb8b.  Pinned again when the engine came to
 * sum each particle's slots in slot order (the slots where it is j first;
 * issue 22, docs/performance.md "Slot outputs added in slot order"), which
 * moves results at round-off; nothing of the set-up changed then. */
#define PINNED_CPE 0x68d5a332ed20446aull
#define PINNED_BPCA 0x59599b6be1b49631ull
#define PINNED_BCCA 0xc60054e9e8bb9d39ull

static uint64_t run_pinned(const char *method)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = 5.0;
    sc.collision.seed = 7;
    snprintf(sc.collision.aggregate.method, sizeof sc.collision.aggregate.method, "%s", method);
    sc.collision.aggregate.n_particles = 128;
    sc.collision.aggregate.radius_over_r1 = 6;
    char err[300];
    dust_job *j = NULL;
    if (dust_job_new(&j, &sc, 1, err, sizeof err) != DUST_OK)
        return 0;
    bool fin = false;
    uint64_t h = 0;
    if (dust_job_advance(j, 3000, &fin, err, sizeof err) == DUST_OK) {
        dust_job_state st;
        if (dust_job_export(j, &st) == DUST_OK)
            h = dust_state_hash(&st.sim);
        dust_job_state_free(&st);
    }
    dust_job_destroy(&j);
    return h;
}

static int pinned_is(const char *method, uint64_t want)
{
    uint64_t got = run_pinned(method);
    if (got != want)
        fprintf(stderr, "%s: state hash %016llx, pinned %016llx\n", method, (unsigned long long)got,
                (unsigned long long)want);
    return got == want;
}

TEST(scenes_without_the_new_keys_are_unchanged)
{
    CHECK(pinned_is("cpe", PINNED_CPE));
    CHECK(pinned_is("bpca", PINNED_BPCA));
    CHECK(pinned_is("bcca", PINNED_BCCA));
    const char *js = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5,"
                     " \"aggregate\": {\"method\": \"bpca\", \"n_particles\": 64}}}";
    dust_scene sc;
    char err[300];
    CHECK(proto_scene_parse(js, strlen(js), &sc, err, sizeof err) == DUST_OK);
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_OK);
    char *t = encode(&sc);
    CHECK(t && !strstr(t, "relax") && !strstr(t, "from") && !strstr(t, "wall_speed"));
    free(t);
}

int main(void)
{
    RUN(bad_parameters_are_refused_naming_the_field);
    RUN(scenes_without_the_new_keys_are_unchanged);
    RUN(relax_brings_a_tense_aggregate_to_rest);
    RUN(compressed_reaches_the_target_exactly_n_one_cluster);
    RUN(compressed_is_reproducible_bit_for_bit);
    RUN(a_compressed_scene_decodes_encodes_and_collides);
    return test_summary();
}
