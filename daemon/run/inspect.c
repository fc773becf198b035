/*
 * inspect.c -- `dustdemd inspect FILE [--dump]` (inspect.h).
 *
 * Layout: arguments; the checks (ckpt_read, then dust_job_import on one
 * thread); the summary or the dump.
 */
#define _POSIX_C_SOURCE 200809L

#include "inspect.h"

#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>

#include "checkpoint.h"
#include "dust.h"
#include "dustcli.h"
#include "progress.h"
#include "run.h"

static const char usage_text[] = "usage: dustdemd inspect FILE [--dump]\n"
                                 "\n"
                                 "Checks a checkpoint as a resume would and prints a summary (or, with --dump,\n"
                                 "the whole state as text, doubles in hex, for diff).  Exit status: 0 every check\n"
                                 "passed, 2 a check failed or usage error, 1 system error.\n";

static void print_effects(const dust_effects *e)
{
    printf("effects       ");
    for (int k = 0; k < DUST_KIND_COUNT; k++) {
        printf("%s%s %s", k ? ", " : "", dust_effect_kind_name((dust_effect_kind)k), e->name[k]);
        if (k == DUST_KIND_DAMPING && strcmp(e->name[k], "viscous") == 0)
            printf(" (ratio %g)", e->damping_ratio);
        if (k == DUST_KIND_DAMPING && strcmp(e->name[k], "viscoelastic") == 0)
            printf(" (t_vis %g s)", e->t_vis);
    }
    printf("\n");
}

static void print_summary(const char *path, const dust_job_state *js, const ckpt_meta *meta, const ckpt_info *info,
                          const dust_job *job)
{
    const dust_state *st = &js->sim;
    char n[32], m[32], step[32], max[32];
    cli_thousands(n, sizeof n, (int64_t)st->n);
    cli_thousands(m, sizeof m, (int64_t)st->n_contacts);
    cli_thousands(step, sizeof step, st->step);
    cli_thousands(max, sizeof max, js->max_steps);
    const dust_sim *sim = dust_job_sim(job);
    printf("file          %s (%.3f MB)\n", path, (double)info->file_bytes / 1e6);
    printf("format        dustdem checkpoint schema %d.%d, H5MD 1.1\n", (int)info->schema[0], (int)info->schema[1]);
    printf("written by    dustdem %s, model %s (%s), at %s, %d thread%s\n", info->dust_version, info->model_id,
           info->build, info->written_at, meta->threads, meta->threads == 1 ? "" : "s");
    printf("step          %s of at most %s, t = %.6g s, dt = %.6g s (h = %g t_c)\n", step, max, st->time,
           dust_sim_dt(sim), st->time_step);
    printf("particles     %s (target %zu, projectile %zu), %d material%s\n", n, js->n_target, js->n_projectile,
           st->n_materials, st->n_materials == 1 ? "" : "s");
    printf("contacts      %s (created %" PRId64 ", deleted %" PRId64 " so far; %" PRId64 " neighbour-list builds)\n",
           m, st->counters.created, st->counters.deleted, st->counters.nlist_builds);
    print_effects(&st->effects);
    printf("job           %s; at the last outcome check N_lar %zu, %zu fragment%s\n",
           js->finished ? (js->reason == DUST_STOP_DECIDED ? "finished (outcome decided)" : "finished (max_time)")
                        : "running",
           js->n_largest, js->n_fragments, js->n_fragments == 1 ? "" : "s");
    const proto_run_options *o = &meta->run;
    printf("run options   checkpoint every %" PRIu64 " steps%s, every ", o->checkpoint_every_steps,
           o->checkpoint_every_steps ? "" : " (off)");
    if (isnan(o->checkpoint_every_seconds))
        printf("900 s (default)");
    else
        printf("%g s%s", o->checkpoint_every_seconds, o->checkpoint_every_seconds > 0 ? "" : " (off)");
    printf(", keep %" PRIu64 "%s; snapshots every %" PRIu64 " steps%s\n", o->checkpoint_keep ? o->checkpoint_keep : 2,
           o->checkpoint_stop_on_error ? ", stop on error" : "", o->snapshot_every_steps,
           o->snapshot_every_steps ? "" : " (off)");
    printf("wall time     %.3f s of the run up to this checkpoint\n", meta->wall_seconds);
    printf("state hash    %016" PRIx64 " (recomputed: equal)\n", info->state_hash);
    printf("job hash      %016" PRIx64 " (recomputed: equal)\n", info->job_hash);
    printf("checks        passed: opens as HDF5, H5MD, schema %d.x, build, every dataset present with its shape and "
           "type, fletcher32 on every dataset, scene round trip, ids, state hash, job hash, engine import\n",
           CKPT_SCHEMA_MAJOR);
}

int inspect_main(int argc, char **argv)
{
    const char *path = NULL;
    bool dump = false;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(usage_text, stdout);
            return DUSTDEMD_EXIT_OK;
        }
        if (strcmp(argv[i], "--dump") == 0) {
            dump = true;
            continue;
        }
        if (argv[i][0] == '-' || path != NULL) {
            fprintf(stderr, "dustdemd inspect: unexpected argument '%s'\n%s", argv[i], usage_text);
            return DUSTDEMD_EXIT_USAGE;
        }
        path = argv[i];
    }
    if (path == NULL) {
        fprintf(stderr, "dustdemd inspect: a checkpoint file is required\n%s", usage_text);
        return DUSTDEMD_EXIT_USAGE;
    }

    dust_job_state js;
    ckpt_meta meta;
    ckpt_info info;
    char err[2048];
    ckpt_status cs = ckpt_read(path, &js, &meta, &info, err, sizeof err);
    if (cs != CKPT_OK) {
        printf("file          %s\nchecks        FAILED: %s\n", path, err);
        fprintf(stderr, "dustdemd inspect: %s\n", err);
        return cs == CKPT_ESYS ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
    }
    dust_job *job = NULL;
    dust_status st = dust_job_import(&job, &js, 1, err, sizeof err);
    if (st != DUST_OK) {
        printf("file          %s\nchecks        FAILED: the engine refuses the state (%s): %s\n", path,
               dust_strerror(st), err);
        fprintf(stderr, "dustdemd inspect: %s: the engine refuses the state: %s\n", path, err);
        dust_job_state_free(&js);
        return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
    }
    int rc = DUSTDEMD_EXIT_OK;
    if (dump) {
        if (ckpt_dump(stdout, &js) != 0) {
            fprintf(stderr, "dustdemd inspect: cannot write the dump\n");
            rc = DUSTDEMD_EXIT_SYSTEM;
        }
    } else {
        print_summary(path, &js, &meta, &info, job);
    }
    fflush(stdout);
    dust_job_destroy(&job);
    dust_job_state_free(&js);
    return rc;
}
