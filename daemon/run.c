/*
 * run.c -- `dustdemd run`: one scene in the foreground (usage: run.h).
 *
 * run_main reads as the design:
 *   prolog  parse the arguments; read and validate the scene (proto/scene.c)
 *           and build the job (dust_job_new, which resolves the defaults and
 *           checks the physics).  A scene that is refused costs nothing and
 *           writes nothing: exit 2.  Only then is DIR created.
 *   loop    dust_job_advance in chunks sized to take about RUN_CHUNK_S of
 *           wall time, so the progress line stays live whatever the cost of
 *           a step; the engine's trajectory does not depend on the slicing
 *           (core/job.c).  Progress goes to stderr: in place ('\r') about
 *           every second on a terminal, otherwise one line about every two
 *           seconds (ecosystem.md §7).  A simulation error: exit 3, no result.
 *   epilog  dust_job_result -> proto_result_to_json -> DIR/result.json,
 *           written atomically (daemon/files.c), and a short summary on
 *           stdout.
 *
 * wall_seconds in the result covers set-up and stepping (CLOCK_MONOTONIC).
 */
#define _POSIX_C_SOURCE 200809L

#include "run.h"

#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dust.h"
#include "files.h"
#include "progress.h"
#include "result.h"
#include "scene.h"

#define RUN_CHUNK_S 0.2         /* wall time aimed at per dust_job_advance call, s */
#define RUN_PRINT_TTY_S 1.0     /* progress period on a terminal, s */
#define RUN_PRINT_PIPE_S 2.0    /* progress period otherwise, s */
#define RUN_MAX_THREADS 1024
#define RUN_SMALL_SCENE 10000.0 /* particles below which the default is 1 thread */
#define RUN_RESULT_NAME "result.json"

typedef struct run_opts {
    const char *scene_path;
    const char *out_dir;
    int threads;
    bool quiet;
} run_opts;

static const char usage_text[] =
    "usage: dustdemd run SCENE.json --out DIR [--threads N] [--quiet]\n"
    "\n"
    "Runs one scene in the foreground and writes DIR/result.json (atomically;\n"
    "an existing result.json is replaced).  Progress goes to stderr, a summary\n"
    "to stdout.\n"
    "\n"
    "options:\n"
    "  --out DIR      output directory, created if needed (required)\n"
    "  --threads N    OpenMP threads, 1..1024; results are bitwise identical for\n"
    "                 any N (default: 1 below 10,000 particles, else the online\n"
    "                 CPUs)\n"
    "  --quiet        no progress lines\n"
    "  --help         this text and the scene keys\n"
    "\n"
    "exit status: 0 done, 1 system error, 2 usage error or scene refused\n"
    "(nothing written), 3 simulation error (no result.json)\n";

const char *run_usage(void)
{
    return usage_text;
}

static void print_help(void)
{
    fputs(usage_text, stdout);
    size_t need = proto_scene_describe(NULL, 0);
    char *buf = malloc(need + 1);
    if (buf == NULL)
        return;
    proto_scene_describe(buf, need + 1);
    fputs("\nscene keys (SI units; time_step in units of t_c):\n", stdout);
    fputs(buf, stdout);
    free(buf);
}

/* Default thread count: one thread for small scenes, where OpenMP gains
 * little and loses much on shared CPUs (measured for examples/
 * collision_small.json, N = 800, on 2 cores: 13.4 s on 1 thread, 12.3 s on
 * 2 when idle, 75 s on 2 while another job used both cores), else every
 * online CPU (at most 64).  Results do not depend on the choice. */
static int default_threads(const dust_scene *sc)
{
    double n = 2.0;
    if (sc->kind == DUST_SETUP_COLLISION) {
        const dust_cpe_params *a = &sc->collision.aggregate;
        const dust_cpe_params *b = sc->collision.projectile_differs ? &sc->collision.projectile : a;
        n = a->filling_factor * pow(a->radius_over_r1, 3) + b->filling_factor * pow(b->radius_over_r1, 3);
    }
    if (n < RUN_SMALL_SCENE)
        return 1;
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    if (cpus < 1)
        return 1;
    return cpus > 64 ? 64 : (int)cpus;
}

/* Returns -1 when --help was printed, else an exit status (0: go on). */
static int parse_args(int argc, char **argv, run_opts *o)
{
    memset(o, 0, sizeof *o);
    o->threads = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_help();
            return -1;
        }
        if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            o->quiet = true;
            continue;
        }
        if (strncmp(a, "--out", 5) == 0 || strncmp(a, "--threads", 9) == 0) {
            const char *eq = strchr(a, '=');
            size_t nlen = eq ? (size_t)(eq - a) : strlen(a);
            bool is_out = nlen == 5 && strncmp(a, "--out", 5) == 0;
            bool is_thr = nlen == 9 && strncmp(a, "--threads", 9) == 0;
            if (!is_out && !is_thr) {
                fprintf(stderr, "dustdemd run: unknown option '%s' (see dustdemd run --help)\n", a);
                return DUSTDEMD_EXIT_USAGE;
            }
            if (eq)
                val = eq + 1;
            else if (i + 1 < argc)
                val = argv[++i];
            else {
                fprintf(stderr, "dustdemd run: %s needs a value\n", a);
                return DUSTDEMD_EXIT_USAGE;
            }
            if (is_out) {
                if (val[0] == '\0') {
                    fprintf(stderr, "dustdemd run: --out needs a directory\n");
                    return DUSTDEMD_EXIT_USAGE;
                }
                o->out_dir = val;
            } else {
                char *end = NULL;
                errno = 0;
                long t = strtol(val, &end, 10);
                if (errno != 0 || end == val || *end != '\0' || t < 1 || t > RUN_MAX_THREADS) {
                    fprintf(stderr, "dustdemd run: --threads must be an integer in [1, %d], got '%s'\n",
                            RUN_MAX_THREADS, val);
                    return DUSTDEMD_EXIT_USAGE;
                }
                o->threads = (int)t;
            }
            continue;
        }
        if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "dustdemd run: unknown option '%s' (see dustdemd run --help)\n", a);
            return DUSTDEMD_EXIT_USAGE;
        }
        if (o->scene_path != NULL) {
            fprintf(stderr, "dustdemd run: one scene file only (got '%s' and '%s')\n", o->scene_path, a);
            return DUSTDEMD_EXIT_USAGE;
        }
        o->scene_path = a;
    }
    if (o->scene_path == NULL || o->out_dir == NULL) {
        fprintf(stderr, "dustdemd run: %s\n%s", o->scene_path == NULL ? "a scene file is required"
                                                                      : "--out DIR is required",
                usage_text);
        return DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}

/* Reads and decodes the scene file; messages name the file and the field. */
static int load_scene(const char *path, dust_scene *sc)
{
    char err[1024];
    char *text = NULL;
    size_t len = 0;
    if (files_read_all(path, PROTO_SCENE_MAX_BYTES, &text, &len, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd run: %s\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    dust_status st = proto_scene_parse(text, len, sc, err, sizeof err);
    free(text);
    if (st != DUST_OK) {
        fprintf(stderr, "dustdemd run: %s: %s\n", path, err);
        return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}

/* Exit status for a failure of dust_job_new: the scene's fault, the
 * system's, or the simulation's. */
static int job_new_status(dust_status st)
{
    switch (st) {
    case DUST_EINVAL:
    case DUST_ESTABILITY:
    case DUST_EOVERLAP:
    case DUST_ECOINCIDENT:
        return DUSTDEMD_EXIT_USAGE;
    case DUST_ENOMEM:
        return DUSTDEMD_EXIT_SYSTEM;
    default:
        return DUSTDEMD_EXIT_SIMULATION;
    }
}

static void announce(const run_opts *o, const dust_job *job)
{
    const dust_scene *sc = dust_job_scene(job);
    const dust_sim *sim = dust_job_sim(job);
    dust_progress p;
    dust_job_progress(job, &p);
    char steps[32], n[32];
    progress_thousands(steps, sizeof steps, p.max_steps);
    progress_thousands(n, sizeof n, (int64_t)dust_sim_n(sim));
    fprintf(stderr,
            "dustdemd run: %s: %s, N = %s, dt = %.4g s (h = %g t_c), at most %s steps (t_max %.4g s), "
            "%d thread%s -> %s/%s\n",
            o->scene_path, sc->kind == DUST_SETUP_COLLISION ? "collision" : "pair", n, dust_sim_dt(sim),
            sc->time_step, steps, sc->stop.max_time, o->threads, o->threads == 1 ? "" : "s", o->out_dir,
            RUN_RESULT_NAME);
}

/* Progress output on stderr: in place on a terminal, lines otherwise. */
typedef struct run_meter {
    bool enabled, tty;
    double period, last;
    size_t last_len;
    progress_rate rate;
} run_meter;

static void meter_print(run_meter *m, const dust_job *job, bool final)
{
    dust_progress p;
    char line[256];
    dust_job_progress(job, &p);
    progress_line(line, sizeof line, &p, &m->rate);
    size_t len = strlen(line);
    if (m->tty) {
        int pad = m->last_len > len ? (int)(m->last_len - len) : 0;
        fprintf(stderr, "\r%s%*s%s", line, pad, "", final ? "\n" : "");
        m->last_len = len;
    } else {
        fprintf(stderr, "%s\n", line);
    }
    fflush(stderr);
}

/* Advances the job to its end.  Returns DUST_OK or the engine's error. */
static dust_status advance_all(dust_job *job, run_meter *m, char *err, size_t errlen)
{
    int64_t chunk = 16;
    bool finished = false;
    dust_progress p;
    dust_job_progress(job, &p);
    progress_rate_init(&m->rate, progress_now(), p.step);
    m->last = progress_now();
    bool printed = false;
    while (!finished) {
        double t0 = progress_now();
        dust_status st = dust_job_advance(job, chunk, &finished, err, errlen);
        double t1 = progress_now();
        if (st != DUST_OK) {
            if (m->enabled && m->tty && printed)
                fputc('\n', stderr);
            return st;
        }
        dust_job_progress(job, &p);
        progress_rate_sample(&m->rate, t1, p.step);

        /* Aim the next call at RUN_CHUNK_S, changing by at most 4x per call. */
        double took = t1 - t0;
        double scale = took > 0 ? RUN_CHUNK_S / took : 4.0;
        scale = scale > 4.0 ? 4.0 : (scale < 0.25 ? 0.25 : scale);
        double next = (double)chunk * scale;
        chunk = next < 1.0 ? 1 : (next > 1e9 ? 1000000000 : (int64_t)next);

        if (m->enabled && t1 - m->last >= m->period && !finished) {
            meter_print(m, job, false);
            m->last = t1;
            printed = true;
        }
    }
    if (m->enabled && printed)
        meter_print(m, job, true);
    return DUST_OK;
}

static void print_summary(const run_opts *o, const dust_result *r, const dust_scene *sc, double wall)
{
    char steps[32], nlar[32], ntot[32], rate[32];
    progress_thousands(steps, sizeof steps, r->steps);
    progress_thousands(nlar, sizeof nlar, (int64_t)r->n_largest);
    progress_thousands(ntot, sizeof ntot, (int64_t)r->n_total);
    progress_thousands(rate, sizeof rate, wall > 0 ? (int64_t)llround((double)r->steps / wall) : 0);
    printf("outcome       %s (N_lar %s of %s, f_gro %.6g)\n", dust_outcome_name(r->outcome), nlar, ntot, r->f_gro);
    if (sc->kind == DUST_SETUP_PAIR)
        printf("pair          %s (relative velocity after %.6g m/s, restitution %.6g)\n",
               r->stuck ? "stuck" : "separated", r->relative_velocity_after, r->restitution);
    printf("stopped       %s at t = %.6g s after %s steps\n", dust_stop_reason_name(r->stopped_because), r->time,
           steps);
    printf("wall time     %.3f s (%s steps/s, %d thread%s)\n", wall, rate, o->threads, o->threads == 1 ? "" : "s");
    double drift = r->energy_final.total - r->energy_initial.total;
    double ekin = r->energy_initial.kin_trans + r->energy_initial.kin_rot;
    if (ekin > 0)
        printf("energy drift  %.4g J (%.3g of the initial kinetic energy)\n", drift, drift / ekin);
    else
        printf("energy drift  %.4g J\n", drift);
    printf("result        %s/%s\n", o->out_dir, RUN_RESULT_NAME);
    fflush(stdout);
}

int run_main(int argc, char **argv)
{
    /* ---- prolog: arguments, scene, job */
    run_opts o;
    int rc = parse_args(argc, argv, &o);
    if (rc < 0)
        return DUSTDEMD_EXIT_OK;
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;

    double t_start = progress_now();
    dust_scene scene;
    rc = load_scene(o.scene_path, &scene);
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;

    if (o.threads == 0)
        o.threads = default_threads(&scene);

    char err[1024] = "";
    dust_job *job = NULL;
    dust_status st = dust_job_new(&job, &scene, o.threads, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "dustdemd run: %s: scene refused (%s): %s\n", o.scene_path, dust_strerror(st), err);
        return job_new_status(st);
    }
    if (files_mkdir_p(o.out_dir, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd run: %s\n", err);
        dust_job_destroy(&job);
        return DUSTDEMD_EXIT_SYSTEM;
    }

    /* ---- loop */
    run_meter meter;
    memset(&meter, 0, sizeof meter);
    meter.enabled = !o.quiet;
    meter.tty = isatty(STDERR_FILENO) != 0;
    meter.period = meter.tty ? RUN_PRINT_TTY_S : RUN_PRINT_PIPE_S;
    if (meter.enabled)
        announce(&o, job);
    st = advance_all(job, &meter, err, sizeof err);
    if (st != DUST_OK) {
        dust_progress p;
        dust_job_progress(job, &p);
        fprintf(stderr, "dustdemd run: simulation failed at step %" PRId64 " (%s): %s\n", p.step,
                dust_strerror(st), err);
        dust_job_destroy(&job);
        return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_SIMULATION;
    }

    /* ---- epilog: result */
    dust_result res;
    memset(&res, 0, sizeof res);
    st = dust_job_result(job, &res, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "dustdemd run: cannot compute the result (%s): %s\n", dust_strerror(st), err);
        dust_job_destroy(&job);
        return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_SIMULATION;
    }
    double wall = progress_now() - t_start;
    char *text = proto_result_to_json(&res, dust_job_scene(job), wall);
    if (text == NULL) {
        fprintf(stderr, "dustdemd run: out of memory encoding the result\n");
        rc = DUSTDEMD_EXIT_SYSTEM;
    } else if (files_write_atomic(o.out_dir, RUN_RESULT_NAME, text, strlen(text), err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd run: %s\n", err);
        rc = DUSTDEMD_EXIT_SYSTEM;
    } else {
        print_summary(&o, &res, dust_job_scene(job), wall);
        rc = DUSTDEMD_EXIT_OK;
    }
    free(text);
    dust_result_free(&res);
    dust_job_destroy(&job);
    return rc;
}
