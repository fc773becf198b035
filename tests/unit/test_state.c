/*
 * test_state.c -- the state export/import of core/engine/state.c continues a run
 * bit for bit (the basis of checkpoint/restart).
 *
 * Proves: for a collision with every effect on (sliding, rolling and
 * twisting history, viscous damping) exported at a step while contacts are
 * created and broken, a simulation imported from the export -- with another
 * thread count -- ends after further steps in exactly the state (memcmp of
 * positions, velocities, spins, forces, torques, every contact's history
 * and outputs, energies and counters) of the run that never stopped; the content hash is
 * stable, changes with any bit, and a damaged state is refused.
 */
#include <stdlib.h>
#include <string.h>

#include "dust.h"
#include "testlib.h"

static dust_status make_sim(dust_sim **s, int threads, const char *damping)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = 20.0;
    sc.collision.seed = 3;
    sc.collision.aggregate.radius_over_r1 = 7;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.time_step = 0.05;
    strcpy(sc.effects.name[DUST_KIND_DAMPING], damping);
    sc.effects.damping_ratio = 0.05;
    sc.effects.t_vis = 1e-12;
    char err[256];
    if (dust_scene_resolve(&sc, err, sizeof err))
        return DUST_EINVAL;
    dust_system sys;
    dust_aggregate_report ra, rb;
    dust_status st = dust_collision_build(&sc, &sys, &ra, &rb, err, sizeof err);
    if (st)
        return st;
    dust_sim_params p = {.effects = sc.effects, .time_step = sc.time_step, .threads = threads, .parallel_min = 1};
    st = dust_sim_new(s, &sys, &p, err, sizeof err);
    dust_system_free(&sys);
    return st;
}

static int states_equal(const dust_state *a, const dust_state *b)
{
    return dust_state_hash(a) == dust_state_hash(b) && a->n == b->n && a->n_contacts == b->n_contacts &&
           !memcmp(a->x, b->x, 3 * a->n * sizeof(double)) && !memcmp(a->v, b->v, 3 * a->n * sizeof(double)) &&
           !memcmp(a->w, b->w, 3 * a->n * sizeof(double)) && !memcmp(a->f, b->f, 3 * a->n * sizeof(double)) &&
           !memcmp(a->pairs, b->pairs, 2 * a->n_contacts * sizeof(int32_t)) && a->step == b->step &&
           !memcmp(&a->counters, &b->counters, sizeof a->counters) && a->e_damping == b->e_damping &&
           a->e_inel_rolling == b->e_inel_rolling;
}

static void continuation(const char *damping)
{
    /* the aggregates (gap 0.5 r1 at 20 m/s) touch after ~180 steps */
    const int64_t k = 400, more = 600;
    dust_sim *ref = NULL, *a = NULL, *b = NULL;
    char err[256];
    CHECK(make_sim(&ref, 1, damping) == DUST_OK);
    CHECK(make_sim(&a, 2, damping) == DUST_OK);
    if (!ref || !a)
        return;
    CHECK(dust_sim_step(ref, k + more, err, sizeof err) == DUST_OK);
    CHECK(dust_sim_step(a, k, err, sizeof err) == DUST_OK);
    dust_counters c;
    dust_sim_counters(a, &c);
    CHECK(c.created > 0 && c.deleted > 0); /* exported while contacts are created and broken */
    CHECK(c.inel_rolling > 0 && c.inel_twisting > 0);
    dust_state mid;
    CHECK(dust_sim_export(a, &mid) == DUST_OK);
    dust_sim_destroy(&a);
    CHECK(dust_sim_import(&b, &mid, 3, err, sizeof err) == DUST_OK);
    if (!b) {
        fprintf(stderr, "import: %s\n", err);
        dust_state_free(&mid);
        dust_sim_destroy(&ref);
        return;
    }
    dust_state again;
    CHECK(dust_sim_export(b, &again) == DUST_OK);
    CHECK(states_equal(&mid, &again)); /* import + export is the identity */
    dust_state_free(&again);
    CHECK(dust_sim_step(b, more, err, sizeof err) == DUST_OK);
    dust_state sr, sb;
    CHECK(dust_sim_export(ref, &sr) == DUST_OK);
    CHECK(dust_sim_export(b, &sb) == DUST_OK);
    CHECK(states_equal(&sr, &sb));
    /* the per-contact outputs too: on one thread the contact pass adds the
     * slot forces into the sums and stores them only on the last step of a
     * call; on the team it stores them for the gather */
    size_t nct = dust_sim_contacts(ref, NULL, 0), bad_ci = 0;
    CHECK(nct > 0 && nct == dust_sim_contacts(b, NULL, 0));
    for (size_t q = 0; q < nct; q++) {
        dust_contact_info ca, cb;
        if (dust_sim_contact_info(ref, q, &ca) != DUST_OK || dust_sim_contact_info(b, q, &cb) != DUST_OK ||
            memcmp(&ca, &cb, sizeof ca) != 0)
            bad_ci++;
    }
    CHECK(bad_ci == 0);
    dust_energy er, eb;
    dust_sim_energy(ref, &er);
    dust_sim_energy(b, &eb);
    CHECK(memcmp(&er, &eb, sizeof er) == 0);
    dust_state_free(&sr);
    dust_state_free(&sb);
    dust_state_free(&mid);
    dust_sim_destroy(&ref);
    dust_sim_destroy(&b);
}

TEST(continuation_bitwise_undamped) { continuation("none"); }
TEST(continuation_bitwise_viscous) { continuation("viscous"); }
TEST(continuation_bitwise_viscoelastic) { continuation("viscoelastic"); }

TEST(hash_detects_changes_and_bad_states_are_refused)
{
    dust_sim *s = NULL;
    char err[256];
    CHECK(make_sim(&s, 1, "viscous") == DUST_OK);
    if (!s)
        return;
    CHECK(dust_sim_step(s, 300, err, sizeof err) == DUST_OK);
    dust_state st;
    CHECK(dust_sim_export(s, &st) == DUST_OK);
    uint64_t h0 = dust_state_hash(&st);
    CHECK(h0 == dust_state_hash(&st));
    unsigned char *bytes = (unsigned char *)st.v;
    bytes[5] ^= 1;
    CHECK(dust_state_hash(&st) != h0);
    bytes[5] ^= 1;
    st.phi[st.n_contacts / 2] += 1e-18;
    CHECK(dust_state_hash(&st) != h0);
    st.phi[st.n_contacts / 2] -= 1e-18;

    dust_sim *b = NULL;
    /* contacts out of canonical order */
    int32_t t0 = st.pairs[0], t1 = st.pairs[1];
    st.pairs[0] = st.pairs[2];
    st.pairs[1] = st.pairs[3];
    st.pairs[2] = t0;
    st.pairs[3] = t1;
    CHECK(dust_sim_import(&b, &st, 1, err, sizeof err) == DUST_EINVAL && b == NULL);
    CHECK(strstr(err, "canonical") != NULL);
    st.pairs[2] = st.pairs[0];
    st.pairs[3] = st.pairs[1];
    st.pairs[0] = t0;
    st.pairs[1] = t1;
    /* a non-finite history value */
    double keep = st.ni[0];
    st.ni[0] = NAN;
    CHECK(dust_sim_import(&b, &st, 1, err, sizeof err) == DUST_EINVAL && b == NULL);
    st.ni[0] = keep;
    /* history that does not match the effects */
    double *fd = st.f_damp;
    st.f_damp = NULL;
    CHECK(dust_sim_import(&b, &st, 1, err, sizeof err) == DUST_EINVAL && b == NULL);
    st.f_damp = fd;
    /* intact again: accepted */
    CHECK(dust_sim_import(&b, &st, 1, err, sizeof err) == DUST_OK);
    dust_sim_destroy(&b);
    dust_state_free(&st);
    dust_sim_destroy(&s);
}

/* A job exported mid-run and imported (another thread count) ends with the
 * same result as the job that never stopped, including the stopping rule. */
TEST(job_continuation_same_result)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = 15.0;
    sc.collision.seed = 5;
    sc.collision.aggregate.radius_over_r1 = 6;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.time_step = 0.05;
    strcpy(sc.effects.name[DUST_KIND_DAMPING], "viscous");
    sc.effects.damping_ratio = 0.02;
    char err[256];
    dust_job *ref = NULL, *a = NULL, *b = NULL;
    CHECK(dust_job_new(&ref, &sc, 1, err, sizeof err) == DUST_OK);
    CHECK(dust_job_new(&a, &sc, 1, err, sizeof err) == DUST_OK);
    if (!ref || !a)
        return;
    bool fin = false;
    CHECK(dust_job_advance(ref, -1, &fin, err, sizeof err) == DUST_OK && fin);
    CHECK(dust_job_advance(a, 1234, &fin, err, sizeof err) == DUST_OK && !fin);
    dust_job_state js;
    CHECK(dust_job_export(a, &js) == DUST_OK);
    dust_job_destroy(&a);
    CHECK(dust_job_import(&b, &js, 2, err, sizeof err) == DUST_OK);
    dust_job_state_free(&js);
    if (!b) {
        fprintf(stderr, "import: %s\n", err);
        dust_job_destroy(&ref);
        return;
    }
    CHECK(dust_job_advance(b, -1, &fin, err, sizeof err) == DUST_OK && fin);
    dust_result r1, r2;
    CHECK(dust_job_result(ref, &r1, err, sizeof err) == DUST_OK);
    CHECK(dust_job_result(b, &r2, err, sizeof err) == DUST_OK);
    CHECK(r1.steps == r2.steps && r1.n_largest == r2.n_largest && r1.stopped_because == r2.stopped_because);
    CHECK(memcmp(&r1.energy_final, &r2.energy_final, sizeof r1.energy_final) == 0);
    CHECK(memcmp(&r1.energy_initial, &r2.energy_initial, sizeof r1.energy_initial) == 0);
    CHECK(r1.n_fragments == r2.n_fragments &&
          memcmp(r1.fragments, r2.fragments, r1.n_fragments * sizeof *r1.fragments) == 0);
    dust_result_free(&r1);
    dust_result_free(&r2);
    dust_job_destroy(&ref);
    dust_job_destroy(&b);
}

/* The trajectory does not depend on the neighbour list's skin (hence not on
 * when the list is rebuilt, which is what lets a resumed run rebuild on its
 * own schedule): positions and velocities stay bitwise equal. */
TEST(trajectory_independent_of_skin)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = 20.0;
    sc.collision.seed = 2;
    sc.collision.aggregate.radius_over_r1 = 6;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.time_step = 0.05;
    char err[256];
    CHECK(dust_scene_resolve(&sc, err, sizeof err) == DUST_OK);
    dust_system sys;
    dust_aggregate_report ra, rb;
    CHECK(dust_collision_build(&sc, &sys, &ra, &rb, err, sizeof err) == DUST_OK);
    double skins[2] = {0.05e-7, 0.6e-7};
    dust_sim *s[2] = {NULL, NULL};
    for (int k = 0; k < 2; k++) {
        dust_sim_params p = {.effects = sc.effects, .time_step = sc.time_step, .threads = 1, .skin = skins[k]};
        CHECK(dust_sim_new(&s[k], &sys, &p, err, sizeof err) == DUST_OK);
        if (s[k])
            CHECK(dust_sim_step(s[k], 1500, err, sizeof err) == DUST_OK);
    }
    dust_system_free(&sys);
    if (!s[0] || !s[1])
        return;
    dust_counters c0, c1;
    dust_sim_counters(s[0], &c0);
    dust_sim_counters(s[1], &c1);
    CHECK(c0.nlist_builds > 2 * c1.nlist_builds); /* really different rebuild schedules */
    CHECK(c0.created > 0 && c0.created == c1.created && c0.deleted == c1.deleted);
    size_t n = dust_sim_n(s[0]);
    CHECK(memcmp(dust_sim_positions(s[0]), dust_sim_positions(s[1]), 3 * n * sizeof(double)) == 0);
    CHECK(memcmp(dust_sim_velocities(s[0]), dust_sim_velocities(s[1]), 3 * n * sizeof(double)) == 0);
    CHECK(memcmp(dust_sim_spins(s[0]), dust_sim_spins(s[1]), 3 * n * sizeof(double)) == 0);
    dust_sim_destroy(&s[0]);
    dust_sim_destroy(&s[1]);
}

int main(void)
{
    RUN(trajectory_independent_of_skin);
    RUN(job_continuation_same_result);
    RUN(continuation_bitwise_undamped);
    RUN(continuation_bitwise_viscous);
    RUN(continuation_bitwise_viscoelastic);
    RUN(hash_detects_changes_and_bad_states_are_refused);
    return test_summary();
}
