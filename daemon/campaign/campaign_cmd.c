/*
 * campaign_cmd.c -- `dustdemd campaign expand|report` (campaign_cmd.h).
 *
 * expand: parse the file (proto_campaign_parse checks every point), check
 * that nothing already in DIR contradicts it (another campaign.json, a
 * scene.json of another scene), and only then write: campaign.json, every
 * run's scene.json, runs.txt; each file atomically (files.h).
 * report: read the campaign and the runs' results, hand them to
 * report_write.
 */
#define _POSIX_C_SOURCE 200809L

#include "campaign_cmd.h"

#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "campaign.h"
#include "checkpoint.h"
#include "diagnostics.h"
#include "files.h"
#include "json.h"
#include "report.h"
#include "search_next.h"

#define CAMPAIGN_FILE "campaign.json"
#define RUNS_FILE "runs.txt"

static void usage(FILE *f)
{
    fprintf(f, "usage: dustdemd campaign expand FILE.json --out DIR\n"
               "       dustdemd campaign report DIR --out REPORT [--no-figures]\n"
               "       dustdemd campaign next FILE.json --runs DIR [--out OUT]\n\n"
               "expand: one scene per run, DIR/<run-id>/scene.json (and DIR/campaign.json, DIR/runs.txt);\n"
               "        run each with: dustdemd run DIR/<id>/scene.json --out DIR/<id> --resume-or-start\n"
               "report: runs.csv, summary.csv, report.md and the figures f_gro_vs_v.png and\n"
               "        f_gro_mean_vs_R.png (gnuplot) from DIR/<id>/result.json, into REPORT; of a threshold\n"
               "        search: runs.csv, threshold.csv, report.md, search_p<group>.png, threshold.png\n"
               "next:   a threshold search (\"search\" block) one round at a time: reads DIR/<id>/result.json\n"
               "        (and DIR/<id>/void: a run given up on), writes the next runs' OUT/<id>/scene.json\n"
               "        (OUT = DIR by default; their ids in OUT/next.txt), or says the search is done\n"
               "        (docs/search.md)\n\n"
               "Campaign files: examples/campaigns/; the format and the report: docs/campaigns.md.\n"
               "exit status: 0 done, 1 system error or no figures (gnuplot missing; the tables are written),\n"
               "2 usage error, campaign refused, or a result that is not its run's\n");
}

/* Reads and parses a campaign file; prints why not. */
static int load(const char *path, char **text, size_t *len, proto_campaign **c)
{
    char err[2048];
    if (files_read_all(path, PROTO_CAMPAIGN_MAX_BYTES, text, len, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd campaign: %s\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    dust_status st = proto_campaign_parse(*text, *len, c, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "dustdemd campaign: %s: %s\n", path, err);
        free(*text);
        *text = NULL;
        return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}

/* The scene.json text of a run: its exact scene, indented, with a newline. */
static char *scene_file_text(const proto_campaign_run *r)
{
    char err[200];
    cJSON *o = proto_json_parse_document(r->scene_json, strlen(r->scene_json), "scene", err, sizeof err);
    char *t = o != NULL ? proto_json_file_text(o) : NULL;
    cJSON_Delete(o);
    return t;
}

/* 1: the file exists with other content; 0: absent or the same; -1: error. */
static int differs(const char *dir, const char *name, const char *want, char *err, size_t errlen)
{
    char *path = files_join(dir, name);
    if (path == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    struct stat sb;
    if (stat(path, &sb) != 0) {
        free(path);
        return 0;
    }
    char *text = NULL;
    size_t len = 0;
    int rc = files_read_all(path, PROTO_CAMPAIGN_MAX_BYTES, &text, &len, err, errlen);
    free(path);
    if (rc != 0)
        return -1;
    rc = strlen(want) == len && memcmp(text, want, len) == 0 ? 0 : 1;
    free(text);
    return rc;
}

static int expand(const char *file, const char *out)
{
    char *text = NULL;
    size_t len = 0;
    proto_campaign *c = NULL;
    int rc = load(file, &text, &len, &c);
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    if (c->search.on) {
        fprintf(stderr, "dustdemd campaign expand: %s is a threshold search: its runs are chosen as results come "
                        "in; write each round with: dustdemd campaign next %s --runs %s\n",
                file, file, out);
        free(text);
        proto_campaign_destroy(&c);
        return DUSTDEMD_EXIT_USAGE;
    }
    char err[2048];
    char **scenes = calloc(c->n_runs + 1, sizeof *scenes);
    char *dirs = NULL;
    rc = DUSTDEMD_EXIT_OK;
    if (scenes == NULL)
        rc = DUSTDEMD_EXIT_SYSTEM;
    for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++)
        if ((scenes[i] = scene_file_text(&c->runs[i])) == NULL)
            rc = DUSTDEMD_EXIT_SYSTEM;
    if (rc != DUSTDEMD_EXIT_OK)
        fprintf(stderr, "dustdemd campaign expand: out of memory\n");

    /* 1. nothing in DIR may contradict the campaign */
    struct stat sb;
    if (rc == DUSTDEMD_EXIT_OK && stat(out, &sb) == 0) {
        char *have = NULL;
        size_t hlen = 0;
        char *cpath = files_join(out, CAMPAIGN_FILE);
        if (cpath != NULL && stat(cpath, &sb) == 0) {
            proto_campaign *old = NULL;
            if (files_read_all(cpath, PROTO_CAMPAIGN_MAX_BYTES, &have, &hlen, err, sizeof err) != 0 ||
                proto_campaign_parse(have, hlen, &old, err, sizeof err) != DUST_OK) {
                fprintf(stderr, "dustdemd campaign expand: %s holds a campaign.json that does not read (%s); "
                                "choose another --out\n",
                        out, err);
                rc = DUSTDEMD_EXIT_USAGE;
            } else if (strcmp(old->text, c->text) != 0) {
                fprintf(stderr, "dustdemd campaign expand: %s holds another campaign ('%s'); choose another --out\n",
                        out, old->name);
                rc = DUSTDEMD_EXIT_USAGE;
            }
            proto_campaign_destroy(&old);
        }
        free(have);
        free(cpath);
        for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++) {
            char *rdir = files_join(out, c->runs[i].id);
            int d = rdir != NULL ? differs(rdir, "scene.json", scenes[i], err, sizeof err) : -1;
            if (d != 0) {
                fprintf(stderr, "dustdemd campaign expand: %s/scene.json %s; nothing was written\n",
                        rdir != NULL ? rdir : c->runs[i].id,
                        d > 0 ? "holds another scene than this campaign gives the run" : err);
                rc = d > 0 ? DUSTDEMD_EXIT_USAGE : DUSTDEMD_EXIT_SYSTEM;
            }
            free(rdir);
        }
    }

    /* 2. write */
    size_t cap = 1;
    for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++)
        cap += strlen(c->runs[i].id) + 1;
    if (rc == DUSTDEMD_EXIT_OK && (dirs = malloc(cap)) == NULL)
        rc = DUSTDEMD_EXIT_SYSTEM;
    if (rc == DUSTDEMD_EXIT_OK && (files_mkdir_p(out, err, sizeof err) != 0 ||
                                   files_write_atomic(out, CAMPAIGN_FILE, text, len, err, sizeof err) != 0)) {
        fprintf(stderr, "dustdemd campaign expand: %s\n", err);
        rc = DUSTDEMD_EXIT_SYSTEM;
    }
    size_t n = 0;
    for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++) {
        char *rdir = files_join(out, c->runs[i].id);
        if (rdir == NULL || files_mkdir_p(rdir, err, sizeof err) != 0 ||
            files_write_atomic(rdir, "scene.json", scenes[i], strlen(scenes[i]), err, sizeof err) != 0) {
            fprintf(stderr, "dustdemd campaign expand: %s\n", rdir != NULL ? err : "out of memory");
            rc = DUSTDEMD_EXIT_SYSTEM;
        }
        free(rdir);
        n += (size_t)snprintf(dirs + n, cap - n, "%s\n", c->runs[i].id);
    }
    if (rc == DUSTDEMD_EXIT_OK && files_write_atomic(out, RUNS_FILE, dirs, n, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd campaign expand: %s\n", err);
        rc = DUSTDEMD_EXIT_SYSTEM;
    }
    if (rc == DUSTDEMD_EXIT_OK) {
        printf("campaign %s: %zu runs (%zu points x %zu) in %s\n", c->name, c->n_runs, c->n_points, c->runs_per_point,
               out);
        printf("run each: dustdemd run %s/<id>/scene.json --out %s/<id> --resume-or-start   (ids: %s/%s)\n", out, out,
               out, RUNS_FILE);
        printf("then:     dustdemd campaign report %s --out REPORT\n", out);
    }
    for (size_t i = 0; scenes != NULL && i < c->n_runs; i++)
        free(scenes[i]);
    free(scenes);
    free(dirs);
    free(text);
    proto_campaign_destroy(&c);
    return rc;
}

/* rdir/diagnostics.csv into *text and the run's report entry, when it reads
 * (the report leaves its columns empty otherwise). */
static void read_diagnostics(const char *rdir, char **text, report_run *run)
{
    char *p = files_join(rdir, DIAG_FILE_NAME);
    size_t len = 0;
    char err[512];
    if (p != NULL && files_read_all(p, 1u << 30, text, &len, err, sizeof err) == 0) {
        run->diagnostics_csv = *text;
        run->diagnostics_len = len;
    }
    free(p);
}

static int report(const char *dir, const char *out, bool figures)
{
    char *cpath = files_join(dir, CAMPAIGN_FILE);
    if (cpath == NULL)
        return DUSTDEMD_EXIT_SYSTEM;
    char *text = NULL;
    size_t len = 0;
    proto_campaign *c = NULL;
    int rc = load(cpath, &text, &len, &c);
    free(cpath);
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    report_run *runs = calloc(c->n_runs + 1, sizeof *runs);
    char **results = calloc(c->n_runs + 1, sizeof *results);
    char **diags = calloc(c->n_runs + 1, sizeof *diags);
    char err[2048];
    size_t done = 0;
    if (runs == NULL || results == NULL || diags == NULL)
        rc = DUSTDEMD_EXIT_SYSTEM;
    for (size_t i = 0; rc == DUSTDEMD_EXIT_OK && i < c->n_runs; i++) {
        char *rdir = files_join(dir, c->runs[i].id);
        char *rpath = rdir != NULL ? files_join(rdir, "result.json") : NULL;
        struct stat sb;
        if (rpath == NULL) {
            rc = DUSTDEMD_EXIT_SYSTEM;
        } else if (c->search.on && strcmp(campaign_search_slot_state(c, dir, i), "done") != 0) {
            runs[i].state = campaign_search_slot_state(c, dir, i); /* static strings */
        } else if (stat(rpath, &sb) == 0) {
            size_t rl = 0;
            if (files_read_all(rpath, 64u << 20, &results[i], &rl, err, sizeof err) != 0) {
                fprintf(stderr, "dustdemd campaign report: %s\n", err);
                rc = DUSTDEMD_EXIT_SYSTEM;
            } else {
                runs[i].state = "done";
                runs[i].result_json = results[i];
                runs[i].result_len = rl;
                done++;
                read_diagnostics(rdir, &diags[i], &runs[i]);
            }
        } else {
            ckpt_entry *list = NULL;
            size_t n = 0;
            bool started = ckpt_list(rdir, &list, &n, err, sizeof err) == 0 && n > 0;
            free(list);
            runs[i].state = started ? "started" : "pending";
        }
        free(rpath);
        free(rdir);
    }
    if (rc == DUSTDEMD_EXIT_OK) {
        report_options o = report_options_default();
        o.figures = figures;
        report_status st = report_write(c, runs, out, &o, err, sizeof err);
        if (st == REPORT_OK || st == REPORT_ENOPLOT)
            printf("campaign %s: %zu of %zu runs finished; report in %s (report.md, runs.csv, %s%s)\n", c->name, done,
                   c->n_runs, out, c->search.on ? "threshold.csv" : "summary.csv",
                   st == REPORT_OK && figures
                       ? (c->search.on ? ", search_p<group>.png, threshold.png" : ", f_gro_vs_v.png, f_gro_mean_vs_R.png")
                       : "");
        if (st != REPORT_OK) {
            fprintf(stderr, "dustdemd campaign report: %s\n", err);
            rc = st == REPORT_EINVAL ? DUSTDEMD_EXIT_USAGE : DUSTDEMD_EXIT_SYSTEM;
        }
    }
    for (size_t i = 0; results != NULL && i < c->n_runs; i++)
        free(results[i]);
    free(results);
    for (size_t i = 0; diags != NULL && i < c->n_runs; i++)
        free(diags[i]);
    free(diags);
    free(runs);
    free(text);
    proto_campaign_destroy(&c);
    return rc;
}

int campaign_main(int argc, char **argv)
{
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        usage(stdout);
        return DUSTDEMD_EXIT_OK;
    }
    if (argc < 2) {
        usage(stderr);
        return DUSTDEMD_EXIT_USAGE;
    }
    const char *sub = argv[1], *operand = NULL, *out = NULL, *runs_dir = NULL;
    bool figures = true;
    for (int i = 2; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return DUSTDEMD_EXIT_OK;
        } else if (strcmp(a, "--out") == 0 && i + 1 < argc) {
            out = argv[++i];
        } else if (strncmp(a, "--out=", 6) == 0) {
            out = a + 6;
        } else if (strcmp(a, "--runs") == 0 && i + 1 < argc && strcmp(sub, "next") == 0) {
            runs_dir = argv[++i];
        } else if (strncmp(a, "--runs=", 7) == 0 && strcmp(sub, "next") == 0) {
            runs_dir = a + 7;
        } else if (strcmp(a, "--no-figures") == 0 && strcmp(sub, "report") == 0) {
            figures = false;
        } else if (a[0] == '-') {
            fprintf(stderr, "dustdemd campaign %s: %s '%s'\n", sub,
                    strcmp(a, "--out") == 0 || strcmp(a, "--runs") == 0 ? "a value is needed after" : "unknown option",
                    a);
            usage(stderr);
            return DUSTDEMD_EXIT_USAGE;
        } else if (operand == NULL) {
            operand = a;
        } else {
            fprintf(stderr, "dustdemd campaign %s: unexpected argument '%s'\n", sub, a);
            return DUSTDEMD_EXIT_USAGE;
        }
    }
    bool known = strcmp(sub, "expand") == 0 || strcmp(sub, "report") == 0 || strcmp(sub, "next") == 0;
    if (known && strcmp(sub, "next") == 0) {
        if (operand == NULL || runs_dir == NULL) {
            usage(stderr);
            return DUSTDEMD_EXIT_USAGE;
        }
        return campaign_search_next(operand, runs_dir, out);
    }
    if (!known || operand == NULL || out == NULL) {
        if (!known)
            fprintf(stderr, "dustdemd campaign: unknown sub-command '%s' (expand, report, next)\n", sub);
        usage(stderr);
        return DUSTDEMD_EXIT_USAGE;
    }
    return strcmp(sub, "expand") == 0 ? expand(operand, out) : report(operand, out, figures);
}
