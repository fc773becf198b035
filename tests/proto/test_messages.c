/*
 * test_messages.c -- the protocol codec (proto/messages.c).
 *
 * What it proves, without sockets:
 *   - every message (each op, request and reply) survives encode -> decode
 *     with every field equal, and re-encodes to the same text;
 *   - a submitted scene arrives bit for bit (numbers that cJSON would print
 *     lossily), and the result document travels verbatim;
 *   - malformed input of every kind is refused with the right status and a
 *     message naming the field: not JSON, not an object, trailing bytes,
 *     wrong or missing version and op, unknown and duplicate keys, wrong
 *     types, out-of-range and non-integral numbers, 2^53, too long strings,
 *     control characters, invalid UTF-8, path-like job ids, deep nesting;
 *   - the encoder refuses what the decoder refuses (a bad job id);
 *   - random bytes and random mutations of valid messages never crash the
 *     decoder and always give a message;
 *   - the optional keys of the stopping rule's ETA (jobs[].decidable_step,
 *     decidable_time, eta_decidable_s) read when absent or null, are left
 *     out when unknown, and are refused with a bad value; the ETA text;
 *   - proto/PROTOCOL.md names every field of the table.
 *
 * Layout: helpers, round trips, exactness, malformed input, fuzz, docs, main.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign.h"
#include "json.h"
#include "messages.h"
#include "result.h"
#include "scene.h"
#include "testlib.h"

#ifndef DUST_SOURCE_DIR
#define DUST_SOURCE_DIR "."
#endif

static const char *scene_text = "{\"setup\": {\"kind\": \"collision\", \"relative_velocity\": 5, \"seed\": 3,"
                                " \"aggregate\": {\"radius_over_r1\": 4, \"filling_factor\": 0.4}}}";

/* Encodes m, decodes it into out; returns the encoded text (caller frees). */
static char *round_trip(const proto_msg *m, proto_msg *out)
{
    char err[512];
    size_t len = 0;
    char *text = proto_encode(m, &len, err, sizeof err);
    if (text == NULL) {
        fprintf(stderr, "encode failed: %s\n", err);
        proto_msg_init(out, m->op, m->reply);
        return NULL;
    }
    proto_status st = proto_decode(text, len, m->reply, out, err, sizeof err);
    if (st != PROTO_OK)
        fprintf(stderr, "decode of %s failed: %s\n", text, err);
    CHECK(st == PROTO_OK);
    return text;
}

/* Re-encoding the decoded message gives the same text. */
static void check_same_text(const char *text, const proto_msg *decoded)
{
    char err[512];
    size_t len;
    char *again = proto_encode(decoded, &len, err, sizeof err);
    CHECK(again != NULL);
    if (again != NULL && text != NULL) {
        if (strcmp(again, text) != 0)
            fprintf(stderr, "first:  %s\nsecond: %s\n", text, again);
        CHECK(strcmp(again, text) == 0);
    }
    free(again);
}

static void fill_status(proto_job_status *s, int i)
{
    proto_job_status_init(s);
    snprintf(s->job, sizeof s->job, "job-%d_x", i);
    snprintf(s->name, sizeof s->name, "sweep v=%d m/s \xc3\xa9", i);
    s->state = (proto_job_state)(i % PROTO_STATE_COUNT);
    s->priority = -3 + i;
    s->n_particles = 52;
    s->step = 123456789012LL + i;
    s->max_steps = 9007199254740991LL;
    s->time = 1.0000000000000002e-7;
    s->max_time = 1e-6;
    s->fraction = 0.1;
    s->steps_per_s = i == 0 ? NAN : 41234.5;
    s->eta_s = i == 0 ? NAN : 17.25;
    s->decidable_step = i == 0 ? PROTO_NONE : 4000000 + i;  /* 0: the keys are left out */
    s->decidable_time = i == 0 ? NAN : 2.0000000000000004e-7;
    s->eta_decidable_s = i == 1 ? 3.125 : NAN;               /* 2: passed */
    s->contacts = 77;
    s->n_largest = i == 0 ? PROTO_NONE : 26;
    s->checkpoint_step = i == 0 ? PROTO_NONE : 1000;
    s->checkpoint_time = i == 0 ? NAN : 1.7e9 + 0.125;
    s->submitted = 1.7e9;
    s->started = 1.7e9 + 1;
    s->finished = NAN;
    s->wall_seconds = 3.5;
    s->resumed_step = PROTO_NONE;
    snprintf(s->message, sizeof s->message, "note %d", i);
}

static void check_status_equal(const proto_job_status *a, const proto_job_status *b)
{
    CHECK(strcmp(a->job, b->job) == 0);
    CHECK(strcmp(a->name, b->name) == 0);
    CHECK(a->state == b->state);
    CHECK(a->priority == b->priority);
    CHECK(a->n_particles == b->n_particles);
    CHECK(a->step == b->step);
    CHECK(a->max_steps == b->max_steps);
    CHECK(memcmp(&a->time, &b->time, sizeof a->time) == 0);
    CHECK(a->max_time == b->max_time && a->fraction == b->fraction);
    CHECK((isnan(a->steps_per_s) && isnan(b->steps_per_s)) || a->steps_per_s == b->steps_per_s);
    CHECK((isnan(a->eta_s) && isnan(b->eta_s)) || a->eta_s == b->eta_s);
    CHECK(a->decidable_step == b->decidable_step);
    CHECK((isnan(a->decidable_time) && isnan(b->decidable_time)) ||
          memcmp(&a->decidable_time, &b->decidable_time, sizeof a->decidable_time) == 0);
    CHECK((isnan(a->eta_decidable_s) && isnan(b->eta_decidable_s)) || a->eta_decidable_s == b->eta_decidable_s);
    CHECK(a->contacts == b->contacts && a->n_largest == b->n_largest);
    CHECK(a->checkpoint_step == b->checkpoint_step);
    CHECK((isnan(a->checkpoint_time) && isnan(b->checkpoint_time)) || a->checkpoint_time == b->checkpoint_time);
    CHECK(a->submitted == b->submitted && a->started == b->started);
    CHECK(isnan(a->finished) && isnan(b->finished));
    CHECK(a->wall_seconds == b->wall_seconds && a->resumed_step == b->resumed_step);
    CHECK(strcmp(a->message, b->message) == 0);
}

/* ----------------------------------------------------------- round trips */

TEST(round_trip_requests)
{
    proto_msg m, d;
    char *t;

    proto_msg_init(&m, PROTO_OP_PING, false);
    snprintf(m.req, sizeof m.req, "r-1");
    t = round_trip(&m, &d);
    CHECK(d.op == PROTO_OP_PING && !d.reply && strcmp(d.req, "r-1") == 0);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);

    proto_msg_init(&m, PROTO_OP_SUBMIT, false);
    char err[256];
    CHECK(proto_scene_parse(scene_text, strlen(scene_text), &m.scene, err, sizeof err) == DUST_OK);
    snprintf(m.job, sizeof m.job, "A1_b-2");
    snprintf(m.name, sizeof m.name, "first");
    m.priority = 7;
    t = round_trip(&m, &d);
    CHECK(d.op == PROTO_OP_SUBMIT && strcmp(d.job, "A1_b-2") == 0 && strcmp(d.name, "first") == 0);
    CHECK(d.priority == 7);
    CHECK(d.scene.collision.aggregate.radius_over_r1 == 4 && d.scene.collision.seed == 3);
    CHECK(d.scene_json != NULL);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);

    /* submit without optional fields: they come back as defaults */
    proto_msg_init(&m, PROTO_OP_SUBMIT, false);
    m.scene_json = (char *)scene_text;
    t = round_trip(&m, &d);
    CHECK(d.job[0] == '\0' && d.name[0] == '\0' && d.priority == 0);
    free(t);
    proto_msg_free(&d);

    proto_op ops[] = {PROTO_OP_STATUS, PROTO_OP_RESULT, PROTO_OP_CANCEL};
    for (size_t i = 0; i < 3; i++) {
        proto_msg_init(&m, ops[i], false);
        snprintf(m.job, sizeof m.job, "j%zu", i);
        t = round_trip(&m, &d);
        CHECK(d.op == ops[i] && strcmp(d.job, m.job) == 0);
        check_same_text(t, &d);
        free(t);
        proto_msg_free(&d);
    }

    proto_msg_init(&m, PROTO_OP_LIST, false);
    m.states = (1u << PROTO_STATE_DONE) | (1u << PROTO_STATE_QUEUED);
    snprintf(m.name_prefix, sizeof m.name_prefix, "sweep");
    m.limit = 5;
    t = round_trip(&m, &d);
    CHECK(d.states == m.states && strcmp(d.name_prefix, "sweep") == 0 && d.limit == 5);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);
}

TEST(round_trip_replies)
{
    proto_msg m, d;
    char *t;

    proto_msg_init(&m, PROTO_OP_PING, true);
    snprintf(m.version, sizeof m.version, "0.1.0");
    m.uptime = 12.5;
    m.workers = 2;
    m.threads_per_job = 1;
    m.running = 1;
    m.queued = 3;
    m.jobs_total = 9;
    m.max_queued = 1000;
    m.max_particles = 400000;
    t = round_trip(&m, &d);
    CHECK(d.ok && d.protocol == PROTO_VERSION && strcmp(d.version, "0.1.0") == 0 && d.uptime == 12.5);
    CHECK(d.workers == 2 && d.running == 1 && d.queued == 3 && d.jobs_total == 9 && d.max_particles == 400000);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);

    proto_msg_init(&m, PROTO_OP_SUBMIT, true);
    snprintf(m.job, sizeof m.job, "abc");
    m.existing = true;
    m.state = PROTO_STATE_RUNNING;
    t = round_trip(&m, &d);
    CHECK(d.existing && d.state == PROTO_STATE_RUNNING && strcmp(d.job, "abc") == 0);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);

    proto_job_status js[3];
    for (int i = 0; i < 3; i++)
        fill_status(&js[i], i);
    proto_op jops[] = {PROTO_OP_STATUS, PROTO_OP_LIST};
    for (int k = 0; k < 2; k++) {
        proto_msg_init(&m, jops[k], true);
        m.jobs = js;
        m.n_jobs = 3;
        m.more = 4;
        t = round_trip(&m, &d);
        CHECK(d.n_jobs == 3 && d.more == 4);
        /* optional keys: written when known, left out (not null) when not */
        CHECK(t != NULL && strstr(t, "\"decidable_step\":4000001") != NULL &&
              strstr(t, "\"eta_decidable_s\":3.125") != NULL);
        CHECK(t != NULL && strstr(t, "\"decidable_step\":null") == NULL &&
              strstr(t, "\"eta_decidable_s\":null") == NULL && strstr(t, "\"decidable_time\":null") == NULL);
        for (size_t i = 0; i < d.n_jobs && i < 3; i++)
            check_status_equal(&js[i], &d.jobs[i]);
        check_same_text(t, &d);
        free(t);
        proto_msg_free(&d);
    }

    proto_msg_init(&m, PROTO_OP_CANCEL, true);
    snprintf(m.job, sizeof m.job, "x");
    m.state = PROTO_STATE_CANCELLED;
    t = round_trip(&m, &d);
    CHECK(d.state == PROTO_STATE_CANCELLED);
    free(t);
    proto_msg_free(&d);

    proto_msg_init(&m, PROTO_OP_ERROR, true);
    snprintf(m.req, sizeof m.req, "q");
    proto_msg_error(&m, PROTO_E_NOT_FOUND, "no job '%s'\n", "zz");
    t = round_trip(&m, &d);
    CHECK(!d.ok && d.code == PROTO_E_NOT_FOUND && strcmp(d.message, "no job 'zz'?") == 0);
    CHECK(strcmp(d.req, "q") == 0);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);
}

/* The campaign messages: every field round-trips; the definition arrives
 * parsed and expanded, its numbers exact. */
TEST(campaign_messages)
{
    const char *def = "{\"name\":\"v-scan\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"aggregate\":"
                      "{\"radius_over_r1\":4,\"filling_factor\":0.4}}},\"vary\":{\"setup.relative_velocity\":"
                      "[5,10.000000000000002],\"runs\":2}}";
    proto_msg m, d;
    char err[512], *t;
    proto_msg_init(&m, PROTO_OP_CAMPAIGN_SUBMIT, false);
    CHECK(proto_campaign_parse(def, strlen(def), &m.definition, err, sizeof err) == DUST_OK);
    m.priority = -7;
    t = round_trip(&m, &d);
    CHECK(d.definition != NULL && d.definition->n_runs == 4 && d.priority == -7);
    CHECK(d.definition != NULL && d.definition->runs[3].scene.collision.relative_velocity == 10.000000000000002);
    CHECK(d.definition_json != NULL && m.definition != NULL && strcmp(d.definition_json, m.definition->text) == 0);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);
    proto_msg_free(&m);

    /* a status reply with the definition passed as text, and every run field */
    proto_msg r;
    proto_msg_init(&r, PROTO_OP_CAMPAIGN_STATUS, true);
    snprintf(r.campaign, sizeof r.campaign, "v-scan");
    r.state = PROTO_STATE_RUNNING;
    r.submitted = 1.7e9 + 0.5;
    proto_campaign *pc = NULL;
    CHECK(proto_campaign_parse(def, strlen(def), &pc, err, sizeof err) == DUST_OK);
    const char *canon = pc != NULL ? pc->text : def; /* exact: numbers as "%.17g", as a decode keeps them */
    r.definition_json = malloc(strlen(canon) + 1);
    if (r.definition_json != NULL)
        memcpy(r.definition_json, canon, strlen(canon) + 1);
    proto_campaign_destroy(&pc);
    r.workers = 2;
    r.eta_s = 12.5;
    r.remaining_s = 25;
    r.cost_per_particle_step = 2.5e-7;
    r.calibrated_on = 3;
    proto_run_status runs[2];
    proto_run_status_init(&runs[0]);
    proto_run_status_init(&runs[1]);
    snprintf(runs[0].job, sizeof runs[0].job, "v-scan-p0-r1");
    runs[0].state = PROTO_STATE_DONE;
    runs[0].point = 0;
    runs[0].run = 1;
    runs[0].n_largest = 52;
    runs[0].f_gro = 1;
    snprintf(runs[0].outcome, sizeof runs[0].outcome, "sticking");
    runs[0].predicted_s = 3.25;
    snprintf(runs[1].job, sizeof runs[1].job, "v-scan-p0-r2");
    runs[1].run = 2;
    r.runs = runs;
    r.n_runs = 2;
    t = round_trip(&r, &d);
    CHECK(d.n_runs == 2 && d.runs != NULL && strcmp(d.runs[0].job, "v-scan-p0-r1") == 0 && d.runs[0].f_gro == 1);
    CHECK(d.runs != NULL && strcmp(d.runs[0].outcome, "sticking") == 0 && d.runs[0].predicted_s == 3.25);
    CHECK(d.runs != NULL && isnan(d.runs[1].f_gro) && d.runs[1].n_largest == PROTO_NONE && d.runs[1].outcome[0] == 0);
    CHECK(d.cost_per_particle_step == 2.5e-7 && d.calibrated_on == 3 && d.eta_s == 12.5 && d.workers == 2);
    CHECK(d.definition != NULL && strcmp(d.definition->name, "v-scan") == 0 && d.state == PROTO_STATE_RUNNING);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);
    r.runs = NULL;
    r.n_runs = 0;
    proto_msg_free(&r);

    proto_msg_init(&r, PROTO_OP_CAMPAIGN_LIST, true);
    proto_campaign_summary sum;
    proto_campaign_summary_init(&sum);
    snprintf(sum.campaign, sizeof sum.campaign, "v-scan");
    sum.runs = 4;
    sum.done = 1;
    sum.queued = 3;
    r.campaigns = &sum;
    r.n_campaigns = 1;
    t = round_trip(&r, &d);
    CHECK(d.n_campaigns == 1 && d.campaigns != NULL && d.campaigns[0].runs == 4 && d.campaigns[0].queued == 3);
    check_same_text(t, &d);
    free(t);
    proto_msg_free(&d);

    proto_msg_init(&r, PROTO_OP_CAMPAIGN_CANCEL, true);
    snprintf(r.campaign, sizeof r.campaign, "v-scan");
    r.state = PROTO_STATE_CANCELLED;
    r.cancelled = 3;
    r.n_campaign_runs = 4;
    t = round_trip(&r, &d);
    CHECK(d.cancelled == 3 && d.n_campaign_runs == 4 && d.state == PROTO_STATE_CANCELLED && strcmp(d.campaign, "v-scan") == 0);
    free(t);
    proto_msg_free(&d);

    /* the encoder refuses a definition the decoder would refuse */
    proto_msg_init(&r, PROTO_OP_CAMPAIGN_STATUS, true);
    snprintf(r.campaign, sizeof r.campaign, "x");
    r.definition_json = malloc(64);
    if (r.definition_json != NULL)
        snprintf(r.definition_json, 64, "{\"name\":\"x\"}");
    size_t len;
    t = proto_encode(&r, &len, err, sizeof err);
    CHECK(t == NULL && strstr(err, "definition: campaign.vary is required") != NULL);
    free(t);
    proto_msg_free(&r);
}

/* A result document as dustdemd run writes it, carried verbatim. */
TEST(result_verbatim)
{
    const char *doc = "{\n\t\"version\":\t\"0.1.0\",\n\t\"n_total\":\t52,\n\t\"n_largest\":\t52,\n"
                      "\t\"f_gro\":\t1,\n\t\"outcome\":\t\"sticking\",\n\t\"n_fragments\":\t1,\n"
                      "\t\"fragments\":\t[52],\n\t\"steps\":\t38430,\n\t\"time\":\t2.1030213906585459e-07,\n"
                      "\t\"wall_seconds\":\t0.86199999999999999,\n"
                      "\t\"energy\":\t{\n\t\t\"initial\":\t{\n"
                      "\t\t\t\"kinetic_translational\":\t0.25,\n\t\t\t\"kinetic_rotational\":\t0,\n\t\t\t\"u_normal\":\t-1.25,\n\t\t\t\"u_sliding\":\t0,\n\t\t\t\"u_rolling\":\t0,\n\t\t\t\"u_twisting\":\t0,\n\t\t\t\"formed\":\t0,\n\t\t\t\"broken\":\t0,\n\t\t\t\"inelastic_sliding\":\t0,\n\t\t\t\"inelastic_rolling\":\t0,\n\t\t\t\"inelastic_twisting\":\t0,\n\t\t\t\"damping\":\t0,\n\t\t\t\"total\":\t1.0000000000000002\n\t\t},\n"
                      "\t\t\"final\":\t{\n"
                      "\t\t\t\"kinetic_translational\":\t0.125,\n\t\t\t\"kinetic_rotational\":\t0,\n\t\t\t\"u_normal\":\t-3,\n\t\t\t\"u_sliding\":\t0,\n\t\t\t\"u_rolling\":\t0,\n\t\t\t\"u_twisting\":\t0,\n\t\t\t\"formed\":\t0,\n\t\t\t\"broken\":\t0,\n\t\t\t\"inelastic_sliding\":\t0,\n\t\t\t\"inelastic_rolling\":\t0,\n\t\t\t\"inelastic_twisting\":\t0,\n\t\t\t\"damping\":\t0,\n\t\t\t\"total\":\t0.99999999999999978\n\t\t},\n"
                      "\t\t\"drift\":\t-1.998e-17\n\t},\n"
                      "\t\"scene\":\t{\n\t\t\"setup\":\t{\n\t\t\t\"kind\":\t\"pair\",\n"
                      "\t\t\t\"relative_velocity\":\t8\n\t\t}\n\t},\n\t\"extra\":\t[1, 2]\n}";
    proto_msg m, d;
    proto_msg_init(&m, PROTO_OP_RESULT, true);
    snprintf(m.job, sizeof m.job, "r");
    m.result_json = (char *)doc;
    char *t = round_trip(&m, &d);
    CHECK(d.result_json != NULL && d.result.n_largest == 52 && d.result.outcome == DUST_OUTCOME_STICKING);
    CHECK(d.result.n_fragment_sizes == 1 && d.result.fragments != NULL && d.result.fragments[0] == 52);
    CHECK(d.result.energy_drift == -1.998e-17 && d.result.steps == 38430);
    CHECK(d.result.energy_initial.kin_trans == 0.25 && d.result.energy_final.u_normal == -3);
    /* the largest energy scale is the largest |term| but the totals: |U_N| at the end */
    CHECK(proto_energy_scale(&d.result.energy_initial, &d.result.energy_final) == 3);
    CHECK(d.result.scene.kind == DUST_SETUP_PAIR && d.result.scene.pair.relative_velocity == 8);
    if (d.result_json != NULL) {
        if (strcmp(d.result_json, doc) != 0)
            fprintf(stderr, "sent:\n%s\ngot:\n%s\n", doc, d.result_json);
        CHECK(strcmp(d.result_json, doc) == 0);
    }
    free(t);
    proto_msg_free(&d);
}

/* result request "diagnostics": sent only when true (a plain request is
 * an earlier client's), must be a boolean; the reply's diagnostics text
 * travels exactly and is absent unless set. */
TEST(result_diagnostics)
{
    proto_msg m, d;
    proto_msg_init(&m, PROTO_OP_RESULT, false);
    snprintf(m.job, sizeof m.job, "r");
    char *t = round_trip(&m, &d);
    CHECK(t != NULL && strstr(t, "diagnostics") == NULL && !d.diagnostics);
    free(t);
    proto_msg_free(&d);
    m.diagnostics = true;
    t = round_trip(&m, &d);
    CHECK(t != NULL && strstr(t, "\"diagnostics\":true") != NULL && d.diagnostics);
    free(t);
    proto_msg_free(&d);
    char err[512];
    const char *bad = "{\"v\":1,\"op\":\"result\",\"job\":\"r\",\"diagnostics\":1}";
    CHECK(proto_decode(bad, strlen(bad), false, &d, err, sizeof err) != PROTO_OK && strstr(err, "diagnostics"));
    proto_msg_free(&d);

    const char *doc = "{\"n_total\":2,\"n_largest\":2,\"f_gro\":null,\"outcome\":\"sticking\",\"n_fragments\":1,"
                      "\"fragments\":[2],\"steps\":10,\"time\":1e-9,\"wall_seconds\":0.5,"
                      "\"energy\":{\"drift\":0},\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":8}}}";
    const char *csv = "step,t\n0,0\n10,1.0000000000000001e-09\n";
    proto_msg_init(&m, PROTO_OP_RESULT, true);
    snprintf(m.job, sizeof m.job, "r");
    m.result_json = (char *)doc;
    t = round_trip(&m, &d);
    CHECK(t != NULL && d.diagnostics_csv == NULL);
    free(t);
    proto_msg_free(&d);
    m.diagnostics_csv = (char *)csv;
    t = round_trip(&m, &d);
    CHECK(d.diagnostics_csv != NULL && strcmp(d.diagnostics_csv, csv) == 0);
    free(t);
    proto_msg_free(&d);
}

/* ------------------------------------------------------------ exactness */

TEST(scene_numbers_exact)
{
    /* 1.0000000000000002 is printed "1" by cJSON; it must arrive intact. */
    const char *msg = "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\","
                      "\"relative_velocity\":8.0000000000000018,\"offset\":1.0000000000000002e-9}},"
                      "\"job\":\"e\"}";
    proto_msg d;
    char err[256];
    CHECK(proto_decode(msg, strlen(msg), false, &d, err, sizeof err) == PROTO_OK);
    CHECK(d.scene.pair.relative_velocity == strtod("8.0000000000000018", NULL));
    CHECK(d.scene.pair.offset == strtod("1.0000000000000002e-9", NULL));
    CHECK(d.scene.pair.relative_velocity != 8.0);
    /* and the kept text re-parses to the same scene */
    dust_scene again;
    CHECK(d.scene_json != NULL &&
          proto_scene_parse(d.scene_json, strlen(d.scene_json), &again, err, sizeof err) == DUST_OK);
    CHECK(again.pair.relative_velocity == d.scene.pair.relative_velocity);
    CHECK(again.pair.offset == d.scene.pair.offset);
    proto_msg_free(&d);
}

/* ------------------------------------------------------ malformed input */

typedef struct bad_case {
    const char *text;
    proto_status st;
    const char *needle; /* must appear in the message */
} bad_case;

static const bad_case bad_requests[] = {
    {"", PROTO_EBADMSG, "empty"},
    {"{", PROTO_EBADMSG, "not valid JSON"},
    {"{\"v\":1,\"op\":\"ping\"", PROTO_EBADMSG, "not valid JSON"},
    {"[1,2]", PROTO_EBADMSG, "must be a JSON object"},
    {"\"ping\"", PROTO_EBADMSG, "must be a JSON object"},
    {"{\"v\":1,\"op\":\"ping\"} x", PROTO_EBADMSG, "trailing"},
    {"{\"op\":\"ping\"}", PROTO_EVERSION, "v (the protocol version"},
    {"{\"v\":2,\"op\":\"ping\"}", PROTO_EVERSION, "v must be 1"},
    {"{\"v\":\"1\",\"op\":\"ping\"}", PROTO_EVERSION, "got a string"},
    {"{\"v\":1}", PROTO_EUNKNOWN_OP, "op is required"},
    {"{\"v\":1,\"op\":7}", PROTO_EUNKNOWN_OP, "op must be a string"},
    {"{\"v\":1,\"op\":\"launch\"}", PROTO_EUNKNOWN_OP, "op 'launch'"},
    {"{\"v\":1,\"op\":\"error\"}", PROTO_EUNKNOWN_OP, "not a request"},
    {"{\"v\":1,\"op\":\"ping\",\"x\":1}", PROTO_EBADMSG, "unknown key 'x'"},
    {"{\"v\":1,\"op\":\"ping\",\"op\":\"ping\"}", PROTO_EBADMSG, "duplicate key 'op'"},
    {"{\"v\":1,\"op\":\"ping\",\"ok\":true}", PROTO_EBADMSG, "unknown key 'ok'"},
    {"{\"v\":1,\"op\":\"status\",\"job\":\"../etc\"}", PROTO_EBADMSG, "status: job must start with"},
    {"{\"v\":1,\"op\":\"status\",\"job\":\"a/b\"}", PROTO_EBADMSG, "may hold only letters"},
    {"{\"v\":1,\"op\":\"status\",\"job\":\"a.b\"}", PROTO_EBADMSG, "may hold only letters"},
    {"{\"v\":1,\"op\":\"status\",\"job\":\"\"}", PROTO_EBADMSG, "status: job must be 1 to 64 bytes"},
    {"{\"v\":1,\"op\":\"status\",\"job\":\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\"}",
     PROTO_EBADMSG, "1 to 64 bytes"},
    {"{\"v\":1,\"op\":\"status\",\"job\":5}", PROTO_EBADMSG, "status: job must be a string, got a number"},
    {"{\"v\":1,\"op\":\"result\"}", PROTO_EBADMSG, "result: job is required"},
    {"{\"v\":1,\"op\":\"cancel\",\"job\":null}", PROTO_EBADMSG, "cancel: job must be a string, got null"},
    {"{\"v\":1,\"op\":\"submit\"}", PROTO_EBADMSG, "submit: scene is required"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":\"x\"}", PROTO_EBADMSG, "scene must be an object"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{}}", PROTO_EBADMSG, "submit: scene.setup is required"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":-1}}}",
     PROTO_EBADMSG, "scene.setup.relative_velocity must be in"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1e999}}}",
     PROTO_EBADMSG, "scene.setup.relative_velocity must be finite"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1,"
     "\"relative_velocity\":2}}}",
     PROTO_EBADMSG, "duplicate key"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},\"priority\":1000}",
     PROTO_EBADMSG, "submit: priority must be an integer in [-100, 100], got 1000"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},\"priority\":1.5}",
     PROTO_EBADMSG, "priority must be an integer"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},"
     "\"priority\":\"high\"}",
     PROTO_EBADMSG, "priority must be an integer, got a string"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},"
     "\"name\":\"a\\nb\"}",
     PROTO_EBADMSG, "submit: name may not hold control characters"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},"
     "\"name\":\"\xff\xfe\"}",
     PROTO_EBADMSG, "not valid UTF-8"},
    {"{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},"
     "\"name\":\"\xc0\xaf\"}",
     PROTO_EBADMSG, "not valid UTF-8"},
    {"{\"v\":1,\"op\":\"list\",\"limit\":0}", PROTO_EBADMSG, "list: limit must be an integer in [1, 10000]"},
    {"{\"v\":1,\"op\":\"list\",\"limit\":9007199254740992}", PROTO_EBADMSG, "limit must be an integer"},
    {"{\"v\":1,\"op\":\"list\",\"states\":[]}", PROTO_EBADMSG, "states must be an array of 1 to 5"},
    {"{\"v\":1,\"op\":\"list\",\"states\":[\"sleeping\"]}", PROTO_EBADMSG, "list: states[0] must be one of"},
    {"{\"v\":1,\"op\":\"list\",\"states\":\"done\"}", PROTO_EBADMSG, "states must be an array"},
    {"{\"v\":1,\"op\":\"ping\",\"req\":\"\\u0001\"}", PROTO_EBADMSG, "req may hold only printable ASCII"},
    {"{\"v\":1,\"op\":\"campaign_submit\"}", PROTO_EBADMSG, "campaign_submit: definition is required"},
    {"{\"v\":1,\"op\":\"campaign_submit\",\"definition\":[1]}", PROTO_EBADMSG,
     "campaign_submit: definition must be an object (a campaign file), got an array"},
    {"{\"v\":1,\"op\":\"campaign_submit\",\"definition\":{\"name\":\"c\",\"scene\":{\"setup\":{\"kind\":\"pair\"}},"
     "\"vary\":{\"setup.relative_velocity\":[]}}}",
     PROTO_EBADMSG, "campaign_submit: definition: campaign.vary.setup.relative_velocity is an empty list"},
    {"{\"v\":1,\"op\":\"campaign_submit\",\"definition\":{\"name\":\"c\",\"scene\":{\"setup\":{\"kind\":\"pair\"}},"
     "\"vary\":{\"setup.relative_velocity\":[-3]}}}",
     PROTO_EBADMSG, "definition: campaign point 0 (setup.relative_velocity = -3): scene.setup.relative_velocity must be in"},
    {"{\"v\":1,\"op\":\"campaign_status\"}", PROTO_EBADMSG, "campaign_status: campaign is required"},
    {"{\"v\":1,\"op\":\"campaign_status\",\"campaign\":\"../x\"}", PROTO_EBADMSG, "campaign must start with"},
    {"{\"v\":1,\"op\":\"campaign_cancel\",\"campaign\":\"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\"}", PROTO_EBADMSG,
     "campaign_cancel: campaign must be 1 to 40 bytes"},
    {"{\"v\":1,\"op\":\"campaign_list\",\"campaign\":\"x\"}", PROTO_EBADMSG, "unknown key 'campaign'"},
};

TEST(malformed_requests)
{
    for (size_t i = 0; i < sizeof bad_requests / sizeof bad_requests[0]; i++) {
        const bad_case *b = &bad_requests[i];
        proto_msg d;
        char err[512];
        proto_status st = proto_decode(b->text, strlen(b->text), false, &d, err, sizeof err);
        bool ok = st == b->st && strstr(err, b->needle) != NULL;
        if (!ok)
            fprintf(stderr, "case %zu: %s\n  status %s (want %s), message: %s\n  wanted: %s\n", i, b->text,
                    proto_strerror(st), proto_strerror(b->st), err, b->needle);
        CHECK(ok);
        proto_msg_free(&d);
    }
}

TEST(request_id_echoed_on_error)
{
    const char *msg = "{\"v\":1,\"op\":\"status\",\"req\":\"abc\",\"job\":\"../x\"}";
    proto_msg d;
    char err[256];
    CHECK(proto_decode(msg, strlen(msg), false, &d, err, sizeof err) == PROTO_EBADMSG);
    CHECK(strcmp(d.req, "abc") == 0 && d.op == PROTO_OP_STATUS);
    proto_msg_error(&d, proto_status_code(PROTO_EBADMSG), "%s", err);
    size_t len;
    char *t = proto_encode(&d, &len, err, sizeof err);
    CHECK(t != NULL && strstr(t, "\"req\":\"abc\"") != NULL && strstr(t, "\"code\":\"bad_request\"") != NULL);
    free(t);
    proto_msg_free(&d);
}

TEST(oversized_and_deep)
{
    size_t n = PROTO_MAX_REQUEST + 10;
    char *big = malloc(n);
    CHECK(big != NULL);
    if (big == NULL)
        return;
    memset(big, ' ', n);
    big[0] = '{';
    big[n - 1] = '}';
    proto_msg d;
    char err[256];
    CHECK(proto_decode(big, n, false, &d, err, sizeof err) == PROTO_ETOOBIG);
    CHECK(proto_status_code(PROTO_ETOOBIG) == PROTO_E_LIMIT);
    /* nesting far past cJSON's limit of 1000 */
    size_t depth = 5000, k = 0;
    k += (size_t)snprintf(big, n, "{\"v\":1,\"op\":\"ping\",\"x\":");
    for (size_t i = 0; i < depth; i++)
        big[k++] = '[';
    for (size_t i = 0; i < depth; i++)
        big[k++] = ']';
    big[k++] = '}';
    CHECK(proto_decode(big, k, false, &d, err, sizeof err) == PROTO_EBADMSG);
    /* nesting under cJSON's limit inside the scene: refused by key, no deep walk */
    k = (size_t)snprintf(big, n, "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":");
    for (size_t i = 0; i < 900; i++)
        k += (size_t)snprintf(big + k, n - k, "{\"a\":");
    k += (size_t)snprintf(big + k, n - k, "1");
    for (size_t i = 0; i < 900; i++)
        big[k++] = '}';
    k += (size_t)snprintf(big + k, n - k, "}}");
    CHECK(proto_decode(big, k, false, &d, err, sizeof err) == PROTO_EBADMSG);
    free(big);
}

TEST(encoder_refuses_bad_fields)
{
    proto_msg m;
    char err[256];
    size_t len;
    proto_msg_init(&m, PROTO_OP_STATUS, false);
    snprintf(m.job, sizeof m.job, "../../etc/passwd");
    CHECK(proto_encode(&m, &len, err, sizeof err) == NULL);
    CHECK(strstr(err, "status: job") != NULL);
    proto_msg_init(&m, PROTO_OP_SUBMIT, false);
    m.scene_json = (char *)"{\"setup\": 5}";
    CHECK(proto_encode(&m, &len, err, sizeof err) == NULL);
    CHECK(strstr(err, "scene.setup must be an object") != NULL);
    m.scene_json = (char *)"{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}} {";
    CHECK(proto_encode(&m, &len, err, sizeof err) == NULL);
    proto_msg_init(&m, PROTO_OP_SUBMIT, false);
    m.priority = 101;
    CHECK(proto_encode(&m, &len, err, sizeof err) == NULL);
    CHECK(strstr(err, "priority") != NULL);
    CHECK(proto_job_id_valid("abc-1_2", err, sizeof err));
    CHECK(!proto_job_id_valid("..", err, sizeof err));
    CHECK(!proto_job_id_valid("-x", err, sizeof err));
    CHECK(!proto_job_id_valid("", err, sizeof err));
}

TEST(bad_replies)
{
    const char *cases[] = {
        "{\"v\":1,\"op\":\"ping\",\"ok\":false,\"version\":\"x\",\"protocol\":1,\"uptime\":1,\"load\":{"
        "\"workers\":1,\"threads_per_job\":1,\"running\":0,\"queued\":0,\"jobs\":0,\"max_queued\":1,"
        "\"max_particles\":1}}",
        "{\"v\":1,\"op\":\"error\",\"ok\":false,\"error\":{\"code\":\"nope\",\"message\":\"\"}}",
        "{\"v\":1,\"op\":\"status\",\"ok\":true,\"jobs\":[{\"job\":\"a\"}],\"more\":0}",
        "{\"v\":1,\"op\":\"result\",\"ok\":true,\"job\":\"a\",\"result\":{\"n_total\":1}}",
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        proto_msg d;
        char err[256];
        CHECK(proto_decode(cases[i], strlen(cases[i]), true, &d, err, sizeof err) == PROTO_EBADMSG);
        proto_msg_free(&d);
    }
}

/* The optional job-status keys of the stopping rule (decidable_step,
 * decidable_time, eta_decidable_s): a reply without them (an older daemon,
 * an older status.json) reads as unknown, null reads as unknown, and a
 * value of the wrong kind or out of range is refused naming the key. */
TEST(optional_decidable_keys)
{
    const char *head = "{\"v\":1,\"op\":\"status\",\"ok\":true,\"jobs\":[{\"job\":\"a\",\"state\":\"running\","
                       "\"priority\":0,\"n_particles\":2,\"step\":10,\"max_steps\":100,\"time\":1e-9,"
                       "\"max_time\":1e-8,\"fraction\":0.1,\"steps_per_s\":null,\"eta_s\":null,\"contacts\":1,"
                       "\"n_largest\":2,\"checkpoint_step\":null,\"checkpoint_time\":null,\"submitted\":1,"
                       "\"started\":2,\"finished\":null,\"wall_seconds\":0.5,\"resumed_step\":null";
    struct {
        const char *extra;
        bool ok;
        int64_t step;
        double time, eta;
        const char *names;
    } c[] = {
        {"", true, PROTO_NONE, NAN, NAN, NULL},
        {",\"decidable_step\":null,\"decidable_time\":null,\"eta_decidable_s\":null", true, PROTO_NONE, NAN, NAN, NULL},
        {",\"decidable_step\":40,\"decidable_time\":4e-9,\"eta_decidable_s\":2.5", true, 40, 4e-9, 2.5, NULL},
        {",\"decidable_step\":40,\"decidable_time\":4e-9", true, 40, 4e-9, NAN, NULL},
        {",\"decidable_step\":-1", false, 0, 0, 0, "jobs[0].decidable_step"},
        {",\"decidable_step\":40.5", false, 0, 0, 0, "jobs[0].decidable_step"},
        {",\"decidable_step\":\"40\"", false, 0, 0, 0, "jobs[0].decidable_step"},
        {",\"decidable_step\":9007199254740992", false, 0, 0, 0, "jobs[0].decidable_step"},
        {",\"decidable_time\":-1e-9", false, 0, 0, 0, "jobs[0].decidable_time"},
        {",\"decidable_time\":true", false, 0, 0, 0, "jobs[0].decidable_time"},
        {",\"eta_decidable_s\":-2", false, 0, 0, 0, "jobs[0].eta_decidable_s"},
        {",\"eta_decidable_s\":[1]", false, 0, 0, 0, "jobs[0].eta_decidable_s"},
        {",\"decidable_step\":40,\"decidable_step\":41", false, 0, 0, 0, "decidable_step"},
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        char text[2048], err[512] = "";
        snprintf(text, sizeof text, "%s%s}],\"more\":0}", head, c[i].extra);
        proto_msg d;
        proto_status st = proto_decode(text, strlen(text), true, &d, err, sizeof err);
        if ((st == PROTO_OK) != c[i].ok)
            fprintf(stderr, "case %zu (%s): %s\n", i, c[i].extra, st == PROTO_OK ? "decoded" : err);
        CHECK((st == PROTO_OK) == c[i].ok);
        if (st == PROTO_OK && d.n_jobs == 1) {
            const proto_job_status *j = &d.jobs[0];
            CHECK(j->decidable_step == c[i].step);
            CHECK((isnan(c[i].time) && isnan(j->decidable_time)) || j->decidable_time == c[i].time);
            CHECK((isnan(c[i].eta) && isnan(j->eta_decidable_s)) || j->eta_decidable_s == c[i].eta);
        } else if (st != PROTO_OK) {
            CHECK(st == PROTO_EBADMSG && strstr(err, c[i].names) != NULL);
        }
        proto_msg_free(&d);
    }

    /* the encoder refuses what the decoder refuses */
    proto_job_status js;
    fill_status(&js, 1);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_STATUS, true);
    m.jobs = &js;
    m.n_jobs = 1;
    char err[256];
    size_t len;
    js.decidable_step = -7;
    CHECK(proto_encode(&m, &len, err, sizeof err) == NULL && strstr(err, "decidable_step") != NULL);
    js.decidable_step = 10;
    js.eta_decidable_s = -1.0;
    CHECK(proto_encode(&m, &len, err, sizeof err) == NULL && strstr(err, "eta_decidable_s") != NULL);
}

/* Forward compatibility: a reply may carry keys added after this side was
 * built (a newer daemon); they are skipped and the known ones read, at the
 * top level and inside nested objects.  A request with an unknown key is
 * still refused, naming it, and a repeated known key in a reply too. */
TEST(reply_skips_unknown_keys)
{
    const char *reply = "{\"v\":1,\"op\":\"status\",\"ok\":true,\"added_later\":{\"x\":[1,2]},\"jobs\":[{"
                        "\"job\":\"a\",\"state\":\"running\",\"priority\":0,\"n_particles\":2,\"step\":10,"
                        "\"max_steps\":100,\"time\":1e-9,\"max_time\":1e-8,\"fraction\":0.1,\"steps_per_s\":null,"
                        "\"eta_s\":null,\"contacts\":1,\"n_largest\":2,\"checkpoint_step\":null,"
                        "\"checkpoint_time\":null,\"submitted\":1,\"started\":2,\"finished\":null,"
                        "\"wall_seconds\":0.5,\"resumed_step\":null,\"gpu_seconds\":3.5}],\"more\":0}";
    proto_msg d;
    char err[512] = "";
    proto_status st = proto_decode(reply, strlen(reply), true, &d, err, sizeof err);
    if (st != PROTO_OK)
        fprintf(stderr, "reply with unknown keys: %s\n", err);
    CHECK(st == PROTO_OK);
    if (st == PROTO_OK) {
        CHECK(d.op == PROTO_OP_STATUS && d.n_jobs == 1);
        CHECK(d.n_jobs == 1 && d.jobs[0].step == 10 && d.jobs[0].n_particles == 2 && d.jobs[0].wall_seconds == 0.5);
    }
    proto_msg_free(&d);

    const char *request = "{\"v\":1,\"op\":\"status\",\"added_later\":1}";
    CHECK(proto_decode(request, strlen(request), false, &d, err, sizeof err) == PROTO_EBADMSG);
    CHECK(strstr(err, "unknown key 'added_later'") != NULL);
    proto_msg_free(&d);

    const char *twice = "{\"v\":1,\"op\":\"ping\",\"ok\":true,\"ok\":true,\"version\":\"x\"}";
    CHECK(proto_decode(twice, strlen(twice), true, &d, err, sizeof err) == PROTO_EBADMSG);
    proto_msg_free(&d);
}

/* The ETA text of `dustdem status`/`watch` and `dustdemd run`. */
TEST(eta_text_knows_the_rule)
{
    char buf[160];
    CHECK(strcmp(proto_format_eta(buf, sizeof buf, 10, PROTO_NONE, NAN, NAN, 965.0), "ETA 16m05s") == 0);
    CHECK(strcmp(proto_format_eta(buf, sizeof buf, 10, 400, 2.106e-8, 190.0, 965.0),
                 "decidable from t 2.106e-08 s (ETA 3m10s), at the latest ETA 16m05s") == 0);
    CHECK(strcmp(proto_format_eta(buf, sizeof buf, 10, 400, 2.106e-8, NAN, NAN),
                 "decidable from t 2.106e-08 s (ETA --), at the latest ETA --") == 0);
    CHECK(strcmp(proto_format_eta(buf, sizeof buf, 400, 400, 2.106e-8, NAN, 965.0),
                 "rule checking since t 2.106e-08 s, at the latest ETA 16m05s") == 0);
    CHECK(strcmp(proto_format_eta(buf, sizeof buf, 401, 400, 2.106e-8, 5.0, 965.0),
                 "rule checking since t 2.106e-08 s, at the latest ETA 16m05s") == 0);
}

/* ----------------------------------------------------------------- fuzz */

static uint64_t rng_state = 0x9e3779b97f4a7c15ULL;
static uint64_t next_rand(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return rng_state;
}

TEST(random_input_never_crashes)
{
    const char *seeds[] = {
        "{\"v\":1,\"op\":\"submit\",\"job\":\"a\",\"name\":\"n\",\"priority\":3,\"scene\":{\"setup\":{\"kind\":"
        "\"collision\",\"relative_velocity\":5,\"aggregate\":{\"radius_over_r1\":4,\"filling_factor\":0.4}}}}",
        "{\"v\":1,\"op\":\"list\",\"states\":[\"done\",\"queued\"],\"limit\":3,\"name_prefix\":\"x\"}",
        "{\"v\":1,\"op\":\"status\",\"job\":\"abc\",\"req\":\"1\"}",
    };
    char buf[512];
    int decoded_ok = 0, refused = 0;
    for (int it = 0; it < 60000; it++) {
        size_t n;
        if (it % 3 == 0) {
            n = next_rand() % sizeof buf;
            for (size_t i = 0; i < n; i++)
                buf[i] = (char)(next_rand() & 0xff);
        } else {
            const char *s = seeds[next_rand() % 3];
            n = strlen(s);
            memcpy(buf, s, n);
            int edits = 1 + (int)(next_rand() % 4);
            for (int e = 0; e < edits && n > 0; e++) {
                size_t at = next_rand() % n;
                switch (next_rand() % 3) {
                case 0:
                    buf[at] = (char)(next_rand() & 0xff);
                    break;
                case 1:
                    n = at; /* truncate */
                    break;
                default:
                    buf[at] = "{}[]\",:0123456789.e-tfn"[next_rand() % 23];
                }
            }
        }
        proto_msg d;
        char err[512];
        err[0] = 'x';
        proto_status st = proto_decode(buf, n, false, &d, err, sizeof err);
        if (st == PROTO_OK) {
            decoded_ok++;
        } else {
            refused++;
            CHECK(err[0] != '\0' && err[0] != 'x');
        }
        proto_msg_free(&d);
    }
    fprintf(stderr, "random_input_never_crashes: %d decoded, %d refused\n", decoded_ok, refused);
    CHECK(refused > 40000);
}

/* ----------------------------------------------------------------- docs */

typedef struct doc_ctx {
    const char *doc;
    int missing;
} doc_ctx;

static void doc_check(const char *messages, const char *path, void *arg)
{
    doc_ctx *d = arg;
    char needle[128];
    snprintf(needle, sizeof needle, "`%s`", path);
    if (strstr(d->doc, needle) == NULL) {
        fprintf(stderr, "PROTOCOL.md does not name %s (%s)\n", needle, messages);
        d->missing++;
    }
}

TEST(protocol_md_names_every_field)
{
    const char *path = DUST_SOURCE_DIR "/proto/PROTOCOL.md";
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL);
    if (f == NULL)
        return;
    static char doc[1 << 17];
    size_t n = fread(doc, 1, sizeof doc - 1, f);
    fclose(f);
    doc[n] = '\0';
    doc_ctx d = {doc, 0};
    proto_messages_each_field(doc_check, &d);
    CHECK(d.missing == 0);
}

int main(void)
{
    RUN(round_trip_requests);
    RUN(round_trip_replies);
    RUN(result_verbatim);
    RUN(campaign_messages);
    RUN(scene_numbers_exact);
    RUN(malformed_requests);
    RUN(request_id_echoed_on_error);
    RUN(oversized_and_deep);
    RUN(encoder_refuses_bad_fields);
    RUN(bad_replies);
    RUN(optional_decidable_keys);
    RUN(reply_skips_unknown_keys);
    RUN(eta_text_knows_the_rule);
    RUN(random_input_never_crashes);
    RUN(protocol_md_names_every_field);
    RUN(result_diagnostics);
    return test_summary();
}
