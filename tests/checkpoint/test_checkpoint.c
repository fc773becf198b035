/*
 * test_checkpoint.c -- the checkpoint file in-process (daemon/state/checkpoint.c):
 * what is written is what is read, bit for bit, and every check refuses
 * what it should.
 *
 * Proves:
 *   - a mid-collision job (every effect on, viscous damping, contacts being
 *     created and broken) written and read back has the same state hash, job
 *     hash and dump, and the job imported from it continues exactly like the
 *     job that was never written (memcmp of the final exports); read from
 *     memory (ckpt_read_image) it is the same state, and half of it is
 *     refused;
 *   - a pair scene before its contact (M = 0: zero-length datasets) with the
 *     tangential effects off (their history arrays absent) round-trips;
 *   - a checkpoint is never replaced (ckpt_write refuses an existing name);
 *   - the directory functions: names, newest-first listing that ignores the
 *     temporary and rejected files, pruning, setting aside;
 *   - the run options of a scene file are parsed, range-checked with the
 *     field's path, stored with the checkpoint, and never part of the
 *     resolved scene;
 *   - a file that is not a checkpoint, or not HDF5 at all, is refused.
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "checkpoint.h"
#include "dust.h"
#include "scene.h"
#include "testlib.h"

static char g_dir[256];

static void make_dir(void)
{
    snprintf(g_dir, sizeof g_dir, "/tmp/dust_ckpt_unit_XXXXXX");
    if (mkdtemp(g_dir) == NULL)
        g_dir[0] = '\0';
}

static void clear_dir(void)
{
    ckpt_entry *list = NULL;
    size_t n = 0;
    char err[256], path[512];
    if (ckpt_list(g_dir, &list, &n, err, sizeof err) == 0)
        for (size_t i = 0; i < n; i++) {
            snprintf(path, sizeof path, "%s/%s", g_dir, list[i].name);
            unlink(path);
        }
    free(list);
}

static dust_job *make_job(const char *json)
{
    dust_scene sc;
    char err[512];
    if (proto_scene_parse(json, strlen(json), &sc, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "scene: %s\n", err);
        return NULL;
    }
    dust_job *j = NULL;
    if (dust_job_new(&j, &sc, 1, err, sizeof err) != DUST_OK)
        fprintf(stderr, "job: %s\n", err);
    return j;
}

static int dumps_equal(const dust_job_state *a, const dust_job_state *b)
{
    char *ta = NULL, *tb = NULL;
    size_t la = 0, lb = 0;
    FILE *fa = open_memstream(&ta, &la), *fb = open_memstream(&tb, &lb);
    int ok = fa && fb && ckpt_dump(fa, a) == 0 && ckpt_dump(fb, b) == 0;
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    ok = ok && la == lb && memcmp(ta, tb, la) == 0;
    free(ta);
    free(tb);
    return ok;
}

/* The two jobs are in the same state, every column and array. */
static void check_same_state(const dust_job *a, const dust_job *b)
{
    dust_job_state ea, eb;
    CHECK(dust_job_export(a, &ea) == DUST_OK);
    CHECK(dust_job_export(b, &eb) == DUST_OK);
    CHECK(dumps_equal(&ea, &eb));
    dust_job_state_free(&ea);
    dust_job_state_free(&eb);
}

static const char collision_json[] =
    "{\"effects\": {\"damping\": {\"model\": \"viscous\", \"ratio\": 0.05}},"
    " \"setup\": {\"kind\": \"collision\", \"relative_velocity\": 20, \"seed\": 3,"
    "             \"aggregate\": {\"radius_over_r1\": 7, \"filling_factor\": 0.4}},"
    " \"time_step\": 0.05, \"stop\": {\"max_time\": 1.5e-8, \"when_decided\": false}}";

TEST(collision_round_trip_and_continuation)
{
    dust_job *ref = make_job(collision_json), *a = make_job(collision_json);
    CHECK(ref != NULL && a != NULL);
    if (ref == NULL || a == NULL)
        return;
    char err[2048];
    bool fin;
    CHECK(dust_job_advance(ref, 1000, &fin, err, sizeof err) == DUST_OK);
    CHECK(dust_job_advance(a, 400, &fin, err, sizeof err) == DUST_OK);
    dust_job_state w;
    CHECK(dust_job_export(a, &w) == DUST_OK);
    CHECK(w.sim.counters.created > 0 && w.sim.counters.deleted > 0);
    CHECK(w.sim.f_damp != NULL && w.sim.phi != NULL && w.sim.ni != NULL && w.sim.sqrt_q != NULL);

    ckpt_meta meta = {proto_run_options_default(), 12.5, 1};
    meta.run.checkpoint_every_steps = 400;
    meta.run.checkpoint_keep = 3;
    char path[512];
    ckpt_stats stats;
    CHECK(ckpt_write(g_dir, &w, &meta, path, sizeof path, &stats, err, sizeof err) == CKPT_OK);
    CHECK(stats.bytes > 0 && stats.seconds >= stats.seconds_sync);
    CHECK(strstr(path, "checkpoint-000000000400.h5") != NULL);

    /* never replaced */
    CHECK(ckpt_write(g_dir, &w, &meta, NULL, 0, NULL, err, sizeof err) != CKPT_OK);
    CHECK(strstr(err, "never replaced") != NULL);

    dust_job_state r;
    ckpt_meta rm;
    ckpt_info info;
    CHECK(ckpt_read(path, &r, &rm, &info, err, sizeof err) == CKPT_OK);
    CHECK(info.state_hash == dust_state_hash(&w.sim));
    CHECK(dust_state_hash(&r.sim) == dust_state_hash(&w.sim));
    CHECK(info.schema[0] == CKPT_SCHEMA_MAJOR && strcmp(info.model_id, ckpt_model_id()) == 0);
    CHECK(rm.wall_seconds == 12.5 && rm.run.checkpoint_every_steps == 400 && rm.run.checkpoint_keep == 3 &&
          isnan(rm.run.checkpoint_every_seconds));
    CHECK(dumps_equal(&w, &r));
    CHECK(r.t_last_event == w.t_last_event && r.next_check == w.next_check && r.max_steps == w.max_steps);
    CHECK(memcmp(r.aggregates, w.aggregates, sizeof r.aggregates) == 0);
    CHECK(memcmp(&r.energy_initial, &w.energy_initial, sizeof r.energy_initial) == 0);

    /* the same file read from memory (the fuzz target's path) gives the same state */
    FILE *fp = fopen(path, "rb");
    CHECK(fp != NULL);
    void *image = fp ? malloc(stats.bytes) : NULL;
    size_t got = image ? fread(image, 1, stats.bytes, fp) : 0;
    if (fp)
        fclose(fp);
    CHECK(got == stats.bytes);
    dust_job_state im;
    ckpt_info iinfo;
    CHECK(ckpt_read_image(image, got, "image.h5", &im, NULL, &iinfo, err, sizeof err) == CKPT_OK);
    CHECK(dumps_equal(&w, &im) && iinfo.state_hash == info.state_hash && iinfo.file_bytes == stats.bytes);
    dust_job_state_free(&im);
    CHECK(ckpt_read_image(image, got / 2, "half.h5", &im, NULL, NULL, err, sizeof err) == CKPT_EBAD);
    CHECK(strstr(err, "half.h5 does not open as HDF5") != NULL && im.sim.x == NULL);
    free(image);

    /* the imported job continues exactly */
    dust_job *b = NULL;
    CHECK(dust_job_import(&b, &r, 2, err, sizeof err) == DUST_OK);
    if (b != NULL) {
        CHECK(dust_job_advance(b, 600, &fin, err, sizeof err) == DUST_OK);
        check_same_state(b, ref);
        dust_job_destroy(&b);
    }
    dust_job_state_free(&r);
    dust_job_state_free(&w);
    dust_job_destroy(&a);
    dust_job_destroy(&ref);
    clear_dir();
}

TEST(pair_without_contacts_or_history)
{
    dust_job *j = make_job("{\"effects\": {\"sliding\": \"none\", \"rolling\": \"none\", \"twisting\": \"none\"},"
                           " \"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}}");
    CHECK(j != NULL);
    if (j == NULL)
        return;
    dust_job_state w;
    CHECK(dust_job_export(j, &w) == DUST_OK);
    CHECK(w.sim.n == 2 && w.sim.n_contacts == 0 && w.sim.ni == NULL && w.sim.phi == NULL && w.sim.f_damp == NULL);
    ckpt_meta meta = {proto_run_options_default(), 0.0, 1};
    char path[512], err[2048];
    CHECK(ckpt_write(g_dir, &w, &meta, path, sizeof path, NULL, err, sizeof err) == CKPT_OK);
    dust_job_state r;
    CHECK(ckpt_read(path, &r, NULL, NULL, err, sizeof err) == CKPT_OK);
    CHECK(r.sim.n_contacts == 0 && r.sim.ni == NULL && r.sim.sqrt_q != NULL);
    CHECK(dumps_equal(&w, &r));
    dust_job *b = NULL;
    CHECK(dust_job_import(&b, &r, 1, err, sizeof err) == DUST_OK);
    dust_job_destroy(&b);
    dust_job_state_free(&r);
    dust_job_state_free(&w);
    dust_job_destroy(&j);
    clear_dir();
}

/* A job that runs on after its decision (when_decided false) keeps the
 * record of that decision and the stopping rule's state through a
 * checkpoint: the resumed job ends with the uninterrupted job's result,
 * decision included, and the same state. */
TEST(decision_survives_a_checkpoint)
{
    static const char json[] = "{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8},"
                               " \"stop\": {\"when_decided\": false}}";
    dust_job *ref = make_job(json), *a = make_job(json);
    CHECK(ref != NULL && a != NULL);
    if (ref == NULL || a == NULL)
        return;
    char err[2048];
    bool fin = false;
    while (!fin)
        CHECK(dust_job_advance(ref, -1, &fin, err, sizeof err) == DUST_OK);
    dust_result rr;
    CHECK(dust_job_result(ref, &rr, err, sizeof err) == DUST_OK);
    CHECK(rr.decision.reached && rr.stopped_because == DUST_STOP_MAX_TIME && rr.decision.step < rr.steps);
    /* stop halfway between the decision and the end */
    CHECK(dust_job_advance(a, (rr.decision.step + rr.steps) / 2, &fin, err, sizeof err) == DUST_OK);
    dust_job_state w;
    CHECK(dust_job_export(a, &w) == DUST_OK);
    CHECK(w.decision.reached && w.decision.step == rr.decision.step && !w.finished);
    ckpt_meta meta = {proto_run_options_default(), 0.0, 1};
    char path[512];
    CHECK(ckpt_write(g_dir, &w, &meta, path, sizeof path, NULL, err, sizeof err) == CKPT_OK);
    dust_job_state r;
    CHECK(ckpt_read(path, &r, NULL, NULL, err, sizeof err) == CKPT_OK);
    CHECK(dumps_equal(&w, &r));
    CHECK(r.decision.reached && r.decision.step == w.decision.step && r.decision.time == w.decision.time &&
          r.decision.n_largest == w.decision.n_largest && r.decision.n_fragments == w.decision.n_fragments &&
          r.decision.f_gro == w.decision.f_gro && r.decision.outcome == w.decision.outcome);
    CHECK(r.t_last_stretch == w.t_last_stretch && r.t_last_dissipation == w.t_last_dissipation &&
          r.inelastic_prev == w.inelastic_prev &&
          (r.stretch_low == w.stretch_low || (isnan(r.stretch_low) && isnan(w.stretch_low))));
    dust_job *b = NULL;
    CHECK(dust_job_import(&b, &r, 1, err, sizeof err) == DUST_OK);
    if (b != NULL) {
        fin = false;
        while (!fin)
            CHECK(dust_job_advance(b, -1, &fin, err, sizeof err) == DUST_OK);
        dust_result rb;
        CHECK(dust_job_result(b, &rb, err, sizeof err) == DUST_OK);
        CHECK(rb.steps == rr.steps && rb.decision.reached && rb.decision.step == rr.decision.step &&
              rb.decision.time == rr.decision.time && rb.decision.n_largest == rr.decision.n_largest &&
              rb.decision.n_fragments == rr.decision.n_fragments && rb.decision.outcome == rr.decision.outcome);
        check_same_state(b, ref);
        dust_result_free(&rb);
        dust_job_destroy(&b);
    }
    dust_result_free(&rr);
    dust_job_state_free(&r);
    dust_job_state_free(&w);
    dust_job_destroy(&a);
    dust_job_destroy(&ref);
    clear_dir();
}

TEST(directory_functions)
{
    char name[CKPT_NAME_MAX], path[512], err[512], aside[512];
    int64_t step = -1;
    ckpt_file_name(name, sizeof name, 1200);
    CHECK(strcmp(name, "checkpoint-000000001200.h5") == 0);
    CHECK(ckpt_parse_name(name, &step) && step == 1200);
    CHECK(!ckpt_parse_name("checkpoint-000000001200.h5.rejected", &step));
    CHECK(!ckpt_parse_name(CKPT_TMP_NAME, &step));
    CHECK(!ckpt_parse_name("checkpoint-00000000120x.h5", &step));
    const int64_t steps[4] = {300, 0, 1200, 600};
    for (int i = 0; i < 4; i++) {
        ckpt_file_name(name, sizeof name, steps[i]);
        snprintf(path, sizeof path, "%s/%s", g_dir, name);
        FILE *f = fopen(path, "w");
        if (f)
            fclose(f);
    }
    snprintf(path, sizeof path, "%s/%s", g_dir, CKPT_TMP_NAME);
    FILE *f = fopen(path, "w");
    if (f)
        fclose(f);
    ckpt_entry *list = NULL;
    size_t n = 0;
    CHECK(ckpt_list(g_dir, &list, &n, err, sizeof err) == 0);
    CHECK(n == 4 && list[0].step == 1200 && list[1].step == 600 && list[2].step == 300 && list[3].step == 0);
    free(list);
    int removed = 0;
    CHECK(ckpt_prune(g_dir, 600, &removed, err, sizeof err) == 0 && removed == 2);
    CHECK(ckpt_set_aside(g_dir, "checkpoint-000000001200.h5", aside, sizeof aside, err, sizeof err) == 0);
    CHECK(strstr(aside, "checkpoint-000000001200.h5.rejected") != NULL);
    CHECK(ckpt_list(g_dir, &list, &n, err, sizeof err) == 0);
    CHECK(n == 1 && list[0].step == 600);
    free(list);
    struct stat sb;
    CHECK(stat(aside, &sb) == 0 && stat(path, &sb) == 0); /* set aside and tmp are kept, not deleted */
    unlink(aside);
    unlink(path);
    clear_dir();
}

TEST(run_options_parse_and_stay_out_of_the_scene)
{
    const char *json = "{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8},"
                       " \"checkpoint\": {\"every_steps\": 500, \"every_seconds\": 60, \"keep\": 4,"
                       "                  \"stop_on_error\": true},"
                       " \"snapshots\": {\"every_steps\": 100}}";
    dust_scene sc;
    proto_run_options ro = proto_run_options_default();
    char err[512];
    CHECK(isnan(ro.checkpoint_every_seconds) && ro.checkpoint_keep == 0 && ro.checkpoint_every_steps == 0);
    CHECK(proto_scene_parse_run(json, strlen(json), &sc, &ro, err, sizeof err) == DUST_OK);
    CHECK(ro.checkpoint_every_steps == 500 && ro.checkpoint_every_seconds == 60 && ro.checkpoint_keep == 4 &&
          ro.checkpoint_stop_on_error && ro.snapshot_every_steps == 100);
    CHECK(proto_scene_parse(json, strlen(json), &sc, err, sizeof err) == DUST_OK); /* accepted, dropped */
    cJSON *j = proto_scene_to_json(&sc);
    CHECK(j != NULL && cJSON_GetObjectItemCaseSensitive(j, "checkpoint") == NULL &&
          cJSON_GetObjectItemCaseSensitive(j, "snapshots") == NULL);
    cJSON_Delete(j);

    static const struct {
        const char *json, *expect;
    } bad[] = {
        {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}, \"checkpoint\": {\"keep\": 0}}",
         "scene.checkpoint.keep must be an integer in [1, 1000]"},
        {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}, \"checkpoint\": {\"every_seconds\": -1}}",
         "scene.checkpoint.every_seconds must be in [0, 1e+09] s"},
        {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}, \"checkpoint\": {\"every\": 3}}",
         "scene.checkpoint: unknown key 'every'"},
        {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}, \"snapshots\": {\"every_steps\": 1.5}}",
         "scene.snapshots.every_steps must be an integer"},
        {"{\"setup\": {\"kind\": \"pair\", \"relative_velocity\": 8}, \"checkpoint\": 5}",
         "scene.checkpoint must be an object"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        proto_run_options before = proto_run_options_default(), got = before;
        got.checkpoint_keep = 7;
        before.checkpoint_keep = 7;
        dust_status st = proto_scene_parse_run(bad[i].json, strlen(bad[i].json), &sc, &got, err, sizeof err);
        int ok = st == DUST_EINVAL && strstr(err, bad[i].expect) != NULL && got.checkpoint_keep == 7;
        if (!ok)
            fprintf(stderr, "case %zu: %s\n  got: %s\n", i, bad[i].json, err);
        CHECK(ok);
    }
}

TEST(not_a_checkpoint_is_refused)
{
    char path[512], err[2048];
    dust_job_state js;
    snprintf(path, sizeof path, "%s/checkpoint-000000000007.h5", g_dir);
    FILE *f = fopen(path, "w");
    if (f) {
        fputs("this is not HDF5\n", f);
        fclose(f);
    }
    CHECK(ckpt_read(path, &js, NULL, NULL, err, sizeof err) == CKPT_EBAD);
    CHECK(strstr(err, "does not open as HDF5") != NULL);
    f = fopen(path, "w");
    if (f)
        fclose(f);
    CHECK(ckpt_read(path, &js, NULL, NULL, err, sizeof err) == CKPT_EBAD);
    CHECK(strstr(err, "empty") != NULL);
    unlink(path);
    snprintf(path, sizeof path, "%s/none.h5", g_dir);
    CHECK(ckpt_read(path, &js, NULL, NULL, err, sizeof err) == CKPT_EBAD);
    CHECK(strstr(err, "No such file") != NULL);
}

int main(void)
{
    make_dir();
    if (g_dir[0] == '\0') {
        fprintf(stderr, "cannot create a temporary directory\n");
        return 1;
    }
    RUN(collision_round_trip_and_continuation);
    RUN(pair_without_contacts_or_history);
    RUN(decision_survives_a_checkpoint);
    RUN(directory_functions);
    RUN(run_options_parse_and_stay_out_of_the_scene);
    RUN(not_a_checkpoint_is_refused);
    rmdir(g_dir);
    return test_summary();
}
