/*
 * run.c -- `dustdemd run`: one scene in the foreground, with checkpoints,
 * snapshots and resume (usage: run_args.c; exit statuses: run.h).
 *
 * run_main reads as the design:
 *   prolog  parse the arguments; then either
 *           start: read and validate the scene and its run options
 *             (proto/scene.c) and build the job (dust_job_new); a refused
 *             scene costs nothing and writes nothing (exit 2); only then is
 *             DIR created and locked (files.h), and the first checkpoint
 *             (step 0) written, so that every run can be resumed; or
 *           resume: lock DIR and take its newest checkpoint that passes
 *             every check of ckpt_read and the engine's import
 *             (dust_job_import); each file that fails is reported on stderr
 *             and skipped, never deleted.
 *   loop    dust_job_advance in chunks sized to take about RUN_CHUNK_S of
 *           wall time and to end exactly on the steps of step-based
 *           checkpoints and snapshots; the engine's trajectory does not
 *           depend on the slicing (core/job/job.c).  Between chunks: a snapshot
 *           when due, then a checkpoint when due (every N steps and/or every
 *           T wall seconds), and the stop conditions -- SIGTERM, SIGINT or
 *           SIGUSR1 (the handler only sets a flag), --max-wall-seconds,
 *           --stop-at-step -- which write a checkpoint and exit 4.
 *   epilog  the last snapshot and checkpoint, then dust_job_result ->
 *           proto_result_to_json -> DIR/result.json (atomic) and a summary.
 *
 * Checkpoint rotation: after a successful write, the newest `keep`
 * checkpoints of a step up to the current one are kept (the new one and
 * the one resumed from are the newest) and older ones are removed; nothing
 * is removed before the new checkpoint is in place.  Files of later steps
 * are the ones that failed their checks at resume: they are never removed,
 * and one whose step the run reaches is renamed aside (*.rejected) before
 * the new checkpoint takes its name.  A failed write is
 * reported and the run goes on (the earlier checkpoints are intact), or
 * stops with exit 1 under --stop-on-checkpoint-error.
 *
 * One writer per directory: DIR/.dustdemd.lock (files_lock_dir) is taken
 * before anything in DIR is read or written -- with --resume-or-start on an
 * existing DIR before even deciding whether to resume, so that a second
 * copy (a Slurm job requeued while the old copy still runs on a node Slurm
 * believes dead) waits (--wait-lock) and then resumes from what the first
 * one left, or gives up with exit 5 having done nothing.
 *
 * DIR/progress.json (progress_file.h) is the run's report on itself for
 * watchers of the folder (the Slurm executor): written while the lock is
 * held, at the start, every --progress-every seconds, after each checkpoint
 * and at the end with the exit status and the last message said (also for
 * a run that was refused, under --resume-or-start: a batch job's watcher
 * wants to know why).
 *
 * wall_seconds in the result covers set-up and stepping of every process
 * of the run: the wall time stored in the checkpoint resumed from, plus
 * this process's (CLOCK_MONOTONIC).  It is the only field of result.json
 * that differs between an interrupted and an uninterrupted run.
 */
#define _POSIX_C_SOURCE 200809L

#include "run.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "checkpoint.h"
#include "diagnostics.h"
#include "dust.h"
#include "dustcli.h"
#include "fault.h"
#include "hold.h"
#include "files.h"
#include "final.h"
#include "json.h"
#include "progress.h"
#include "progress_file.h"
#include "particles.h"
#include "result.h"
#include "run_args.h"
#include "scene.h"
#include "snapshot.h"

#define RUN_CHUNK_S 0.2         /* wall time aimed at per dust_job_advance call, s */
#define RUN_PRINT_TTY_S 1.0     /* progress period on a terminal, s */
#define RUN_PRINT_PIPE_S 2.0    /* progress period otherwise, s */
#define RUN_SMALL_SCENE 10000.0 /* particles below which the default is 1 thread */
#define RUN_RESULT_NAME "result.json"
#define RUN_PREVIOUS_DIR "previous"
#define RUN_DEFAULT_EVERY_SECONDS 900.0
#define RUN_DEFAULT_KEEP 2
#define RUN_DEFAULT_PROGRESS_S 10.0 /* progress.json period, s */

#if defined(__GNUC__)
#define RUN_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define RUN_PRINTF(a, b)
#endif

/* ------------------------------------------------------------ signals */

static volatile sig_atomic_t g_stop_signal; /* the signal that asked to stop, or 0 */

static void on_stop_signal(int sig)
{
    g_stop_signal = sig;
}

static int install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    const int sigs[3] = {SIGTERM, SIGINT, SIGUSR1};
    for (int i = 0; i < 3; i++)
        if (sigaction(sigs[i], &sa, NULL) != 0)
            return -1;
    return 0;
}

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGTERM:
        return "SIGTERM";
    case SIGINT:
        return "SIGINT";
    case SIGUSR1:
        return "SIGUSR1";
    default:
        return "a signal";
    }
}

/* -------------------------------------------------------- the runner */

/* Progress output on stderr: in place on a terminal, lines otherwise. */
typedef struct run_meter {
    bool enabled, tty, dirty; /* dirty: an in-place line is on screen */
    double period, last;
    size_t last_len;
    progress_rate rate;
} run_meter;

typedef struct runner {
    run_args a;
    const char *dir;            /* the run directory */
    const char *label;          /* scene file or directory, for messages */
    proto_run_options opts;     /* run options in force (stored in checkpoints) */
    int64_t every_steps;        /* 0: off */
    double every_seconds;       /* 0: off */
    int64_t keep;
    int64_t snap_every;         /* 0: off */
    int64_t diag_every;         /* diagnostics.csv rows every this many steps; 0: off */
    diag_file *diag;            /* DIR/diagnostics.csv, NULL when off */
    int threads;
    dust_job *job;
    snap_series *snaps;
    bool have_good;             /* a checkpoint of this run is known good */
    int64_t last_ckpt_step;     /* -1: none yet */
    double t_start;             /* process start, s */
    int64_t start_step;         /* step this process started from */
    double wall_before;         /* wall time of the run before this process, s */
    double last_ckpt_t;         /* when the last checkpoint was written (or tried), s */
    double last_write_s;        /* duration of the last checkpoint write, s */
    int lock_fd;
    run_meter meter;
    bool resumed;               /* this process continues a checkpoint */
    double progress_every;      /* progress.json period, s (0: events only) */
    double next_progress;       /* when it is due next, monotonic s */
    double last_ckpt_unix;      /* Unix time of the newest checkpoint; NaN none */
    bool progress_warned;       /* a failed progress.json write was reported */
    bool progress_written;      /* this process has written progress.json */
    char last_msg[PROGRESS_MESSAGE_MAX + 1]; /* the last line said (for progress.json) */
} runner;

/* A line on stderr that does not collide with an in-place progress line. */
static void say(runner *r, const char *fmt, ...) RUN_PRINTF(2, 3);
static void say(runner *r, const char *fmt, ...)
{
    if (r->meter.dirty) {
        fputc('\n', stderr);
        r->meter.dirty = false;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->last_msg, sizeof r->last_msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "dustdemd run: %s\n", r->last_msg);
    fflush(stderr);
}

static int64_t job_step(const runner *r)
{
    return dust_sim_steps(dust_job_sim(r->job));
}

/* Default thread count: one thread for small scenes, where OpenMP gains
 * little and loses much on shared CPUs (measured for examples/
 * collision_small.json, N = 800, on 2 cores: 13.4 s on 1 thread, 12.3 s on
 * 2 when idle, 75 s on 2 while another job used both cores), else every
 * online CPU (at most 64).  Results do not depend on the choice. */
static int default_threads(const dust_scene *sc)
{
    double n = dust_scene_particle_estimate(sc);
    if (n < RUN_SMALL_SCENE)
        return 1;
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    if (cpus < 1)
        return 1;
    return cpus > 64 ? 64 : (int)cpus;
}

/* Command-line run options override those of the scene or checkpoint. */
static void merge_options(runner *r)
{
    const run_args *a = &r->a;
    proto_run_options *o = &r->opts;
    if (a->every_steps >= 0)
        o->checkpoint_every_steps = (uint64_t)a->every_steps;
    if (!isnan(a->every_seconds))
        o->checkpoint_every_seconds = a->every_seconds;
    if (a->keep >= 0)
        o->checkpoint_keep = (uint64_t)a->keep;
    if (a->stop_on_error)
        o->checkpoint_stop_on_error = true;
    if (a->snapshot_every >= 0)
        o->snapshot_every_steps = (uint64_t)a->snapshot_every;
    r->every_steps = (int64_t)o->checkpoint_every_steps;
    r->every_seconds = isnan(o->checkpoint_every_seconds) ? RUN_DEFAULT_EVERY_SECONDS : o->checkpoint_every_seconds;
    r->keep = o->checkpoint_keep ? (int64_t)o->checkpoint_keep : RUN_DEFAULT_KEEP;
    r->snap_every = (int64_t)o->snapshot_every_steps;
}

/* DIR/diagnostics.csv (diagnostics.h), once the job exists; up_to_step as
 * diag_open.  The row of the start step when it is due and not there. */
static int open_diagnostics(runner *r, int64_t up_to_step)
{
    r->diag_every = diag_every_steps(&r->opts, dust_job_scene(r->job), dust_sim_dt(dust_job_sim(r->job)));
    if (r->diag_every <= 0)
        return DUSTDEMD_EXIT_OK;
    char err[2048];
    if (diag_open(&r->diag, r->dir, up_to_step, err, sizeof err) != 0) {
        say(r, "%s", err);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    return DUSTDEMD_EXIT_OK;
}

static void write_diagnostics(runner *r)
{
    char err[2048];
    if (r->diag != NULL && diag_sample(r->diag, r->job, err, sizeof err) != 0) {
        say(r, "%s (no more diagnostics rows)", err);
        diag_close(&r->diag);
    }
}

/* Reads and decodes the scene file and its run options. */
static int load_scene(runner *r, const char *path, dust_scene *sc, proto_run_options *opts)
{
    char err[1024];
    char *text = NULL;
    size_t len = 0;
    if (files_read_all(path, PROTO_SCENE_MAX_BYTES, &text, &len, err, sizeof err) != 0) {
        say(r, "%s", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    dust_status st = proto_scene_parse_run(text, len, sc, opts, err, sizeof err);
    free(text);
    if (st != DUST_OK) {
        say(r, "%s: %s", path, err);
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
    case DUST_EUNSUPPORTED:
        return DUSTDEMD_EXIT_USAGE;
    case DUST_ENOMEM:
        return DUSTDEMD_EXIT_SYSTEM;
    default:
        return DUSTDEMD_EXIT_SIMULATION;
    }
}

/* ----------------------------------------------------- progress.json */

/* Writes DIR/progress.json (only while DIR is locked: one writer).  exit_rc
 * is -1 while running.  A failed write is reported once; the run goes on. */
static void write_progress(runner *r, progress_state state, int exit_rc)
{
    if (r->lock_fd < 0)
        return;
    progress_record pr;
    progress_record_init(&pr);
    pr.state = state;
    pr.exit_status = exit_rc;
    if (state != PROGRESS_RUNNING)
        snprintf(pr.message, sizeof pr.message, "%s", r->last_msg);
    if (r->job != NULL) {
        dust_progress p;
        dust_job_progress(r->job, &p);
        pr.n_particles = (int64_t)dust_sim_n(dust_job_sim(r->job));
        pr.step = p.step;
        pr.max_steps = p.max_steps;
        pr.time = p.time;
        pr.max_time = p.max_time;
        pr.contacts = p.contacts;
        pr.n_largest = (int64_t)p.n_largest;
        pr.decidable_step = progress_decidable_step(&p);
        pr.decidable_time = pr.decidable_step >= 0 ? p.decidable_time : NAN;
        if (state == PROGRESS_RUNNING) {
            pr.steps_per_s = r->meter.rate.ema;
            pr.eta_s = progress_eta(&r->meter.rate, &p);
            pr.eta_decidable_s = progress_eta_decidable(&r->meter.rate, &p);
        }
    }
    pr.checkpoint_step = r->last_ckpt_step;
    pr.checkpoint_time = r->last_ckpt_step >= 0 ? r->last_ckpt_unix : NAN;
    pr.resumed_step = r->resumed ? r->start_step : -1;
    pr.wall_seconds = r->wall_before + (progress_now() - r->t_start);
    char err[1024];
    r->progress_written = true;
    if (progress_file_write(r->dir, &pr, err, sizeof err) != 0 && !r->progress_warned) {
        r->progress_warned = true;
        char keep[sizeof r->last_msg];
        memcpy(keep, r->last_msg, sizeof keep); /* a warning is not why the run ends */
        say(r, "warning: %s (the run goes on)", err);
        memcpy(r->last_msg, keep, sizeof keep);
    }
    r->next_progress = progress_now() + r->progress_every;
}

static double unix_time(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ------------------------------------------------------- checkpoints */

/* Keeps the newest `keep` checkpoints of a step up to the current one (the
 * one just written among them); files of later steps -- ones that failed
 * their checks at resume -- are left alone. */
static void prune(runner *r)
{
    char err[1024];
    ckpt_entry *list = NULL;
    size_t n = 0;
    if (ckpt_list(r->dir, &list, &n, err, sizeof err) != 0) {
        say(r, "warning: pruning old checkpoints: %s", err);
        return;
    }
    int64_t now = job_step(r), kept = 0, below = -1;
    for (size_t i = 0; i < n; i++) {
        if (list[i].step > now)
            continue;
        if (++kept == r->keep)
            below = list[i].step;
    }
    free(list);
    int removed = 0;
    if (below >= 0 && ckpt_prune(r->dir, below, &removed, err, sizeof err) != 0)
        say(r, "warning: pruning old checkpoints: %s", err);
}

/* Writes a checkpoint of the current state unless one of this step exists
 * already.  Returns 0, or -1 after reporting the failure (the earlier
 * checkpoints are intact). */
static int write_checkpoint(runner *r, const char *why)
{
    int64_t step = job_step(r);
    if (step == r->last_ckpt_step)
        return 0;
    double t0 = progress_now();
    r->last_ckpt_t = t0;
    char name[CKPT_NAME_MAX], path[4096], err[2048], aside[4096];
    ckpt_file_name(name, sizeof name, step);
    char *existing = files_join(r->dir, name);
    struct stat sb;
    bool taken = existing != NULL && lstat(existing, &sb) == 0;
    free(existing);
    if (taken) {
        /* not one of ours: it failed its checks when this run resumed */
        if (ckpt_set_aside(r->dir, name, aside, sizeof aside, err, sizeof err) != 0) {
            say(r, "checkpoint at step %" PRId64 " not written: %s", step, err);
            return -1;
        }
        say(r, "%s/%s had failed its checks; kept as %s", r->dir, name, aside);
    }
    dust_job_state js;
    dust_status st = dust_job_export(r->job, &js);
    if (st != DUST_OK) {
        say(r, "checkpoint at step %" PRId64 " not written: cannot export the state (%s)", step, dust_strerror(st));
        return -1;
    }
    ckpt_meta meta;
    meta.run = r->opts;
    meta.wall_seconds = r->wall_before + (t0 - r->t_start);
    meta.threads = r->threads;
    ckpt_stats stats;
    memset(&stats, 0, sizeof stats);
    ckpt_status cs = ckpt_write(r->dir, &js, &meta, path, sizeof path, &stats, err, sizeof err);
    dust_job_state_free(&js);
    r->last_write_s = progress_now() - t0;
    if (cs != CKPT_OK) {
        const char *prev = r->have_good ? "" : " (there is no earlier checkpoint)";
        say(r, "%s; the earlier checkpoints are kept%s", err, prev);
        char *final = files_join(r->dir, name);
        if (final != NULL && lstat(final, &sb) == 0)
            r->last_ckpt_step = step; /* in place (only its directory entry may not be durable): never set aside */
        free(final);
        return -1;
    }
    r->last_ckpt_step = step;
    r->last_ckpt_unix = unix_time();
    r->have_good = true;
    write_progress(r, PROGRESS_RUNNING, -1);
    if (!r->a.quiet)
        say(r, "checkpoint step %" PRId64 " (%s) -> %s, %.2f MB in %.3f s", step, why, path,
            (double)stats.bytes / 1e6, r->last_write_s);
    prune(r);
    return 0;
}

/* A checkpoint that must succeed before the run stops (signal, limits). */
static int checkpoint_and_stop(runner *r, const char *why)
{
    if (write_checkpoint(r, why) != 0) {
        say(r, "stopping without a checkpoint of step %" PRId64 " (%s)", job_step(r), why);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    say(r, "stopped at step %" PRId64 " (%s); continue with: dustdemd run --resume %s", job_step(r), why, r->dir);
    return DUSTDEMD_EXIT_STOPPED;
}

/* A hold point of DUSTDEM_HOLD (hold.h): progress.json says where the run
 * is, then the run waits for the test.  Returns DUSTDEMD_EXIT_OK to go on,
 * or the exit status of the stop a signal asked for while held. */
static int hold_here(runner *r, hold_kind kind)
{
    int64_t step = job_step(r);
    if (!hold_wanted(r->dir, kind, step))
        return DUSTDEMD_EXIT_OK;
    write_progress(r, PROGRESS_RUNNING, -1);
    char err[1024];
    int h = hold_wait(r->dir, kind, step, &g_stop_signal, err, sizeof err);
    if (h < 0) {
        say(r, "DUSTDEM_HOLD: %s", err);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (h > 0 && kind != HOLD_END)
        return checkpoint_and_stop(r, signal_name(g_stop_signal));
    return DUSTDEMD_EXIT_OK;
}

static void write_snapshot(runner *r)
{
    if (r->snaps == NULL || snap_last_step(r->snaps) == job_step(r))
        return;
    char err[2048];
    uint64_t bytes = 0;
    if (snap_write(r->snaps, dust_job_sim(r->job), &bytes, err, sizeof err) != 0)
        say(r, "%s", err);
}

/* --------------------------------------------------------- progress */

static void meter_print(run_meter *m, const dust_job *job, bool final)
{
    dust_progress p;
    char line[384];
    dust_job_progress(job, &p);
    progress_line(line, sizeof line, &p, &m->rate);
    size_t len = strlen(line);
    if (m->tty) {
        int pad = m->last_len > len ? (int)(m->last_len - len) : 0;
        fprintf(stderr, "\r%s%*s%s", line, pad, "", final ? "\n" : "");
        m->last_len = len;
        m->dirty = !final;
    } else {
        fprintf(stderr, "%s\n", line);
    }
    fflush(stderr);
}

static void announce(runner *r)
{
    const dust_scene *sc = dust_job_scene(r->job);
    const dust_sim *sim = dust_job_sim(r->job);
    dust_progress p;
    dust_job_progress(r->job, &p);
    char steps[32], n[32], every[96] = "";
    cli_thousands(steps, sizeof steps, p.max_steps);
    cli_thousands(n, sizeof n, (int64_t)dust_sim_n(sim));
    size_t k = 0;
    if (r->every_steps > 0)
        k += (size_t)snprintf(every + k, sizeof every - k, "every %" PRId64 " steps", r->every_steps);
    if (r->every_seconds > 0)
        k += (size_t)snprintf(every + k, sizeof every - k, "%severy %g s", k ? ", " : "", r->every_seconds);
    if (k == 0)
        snprintf(every, sizeof every, "at start and end only");
    dust_engine eng = dust_sim_engine(sim);
    say(r,
        "%s: %s, N = %s, dt = %.4g s (h = %g t_c), at most %s steps (t_max %.4g s), %s engine (%s), %d thread%s -> "
        "%s/%s; checkpoints %s, keep %" PRId64,
        r->label, sc->kind == DUST_SETUP_COLLISION ? "collision" : "pair", n, dust_sim_dt(sim), sc->time_step, steps,
        sc->stop.max_time, dust_engine_name(eng), dust_engine_device(eng), r->threads, r->threads == 1 ? "" : "s",
        r->dir, RUN_RESULT_NAME, every, r->keep);
}

static void print_summary(const runner *r, const dust_result *res, const dust_scene *sc, double wall)
{
    char steps[32], nlar[32], ntot[32];
    cli_thousands(steps, sizeof steps, res->steps);
    cli_thousands(nlar, sizeof nlar, (int64_t)res->n_largest);
    cli_thousands(ntot, sizeof ntot, (int64_t)res->n_total);
    printf("outcome       %s (N_lar %s of %s, f_gro %.6g)\n", dust_outcome_name(res->outcome), nlar, ntot,
           res->f_gro);
    if (sc->kind == DUST_SETUP_PAIR)
        printf("pair          %s (relative velocity after %.6g m/s, restitution %.6g)\n",
               res->stuck ? "stuck" : "separated", res->relative_velocity_after, res->restitution);
    printf("stopped       %s at t = %.6g s after %s steps\n", dust_stop_reason_name(res->stopped_because), res->time,
           steps);
    if (res->stopped_because != DUST_STOP_DECIDED) {
        if (res->decision.reached) {
            char dsteps[32], dnlar[32];
            cli_thousands(dsteps, sizeof dsteps, res->decision.step);
            cli_thousands(dnlar, sizeof dnlar, (int64_t)res->decision.n_largest);
            printf("decided       at t = %.6g s after %s steps (%s, N_lar %s, f_gro %.6g); ran on\n", res->decision.time,
                   dsteps, dust_outcome_name(res->decision.outcome), dnlar, res->decision.f_gro);
        } else {
            printf("decided       never\n");
        }
    }
    double here = progress_now() - r->t_start;
    char rate[32];
    cli_thousands(rate, sizeof rate, here > 0 ? (int64_t)llround((double)(res->steps - r->start_step) / here) : 0);
    printf("wall time     %.3f s%s (%s steps/s%s, %d thread%s)\n", wall, r->wall_before > 0 ? " over all processes" : "",
           rate, r->wall_before > 0 ? " in this one" : "", r->threads, r->threads == 1 ? "" : "s");
    double drift = res->energy_final.total - res->energy_initial.total;
    double ekin = res->energy_initial.kin_trans + res->energy_initial.kin_rot;
    if (ekin > 0)
        printf("energy drift  %.4g J (%.3g of the initial kinetic energy)\n", drift, drift / ekin);
    else
        printf("energy drift  %.4g J\n", drift);
    printf("result        %s/%s\n", r->dir, RUN_RESULT_NAME);
    fflush(stdout);
}

/* ----------------------------------------------------------- starting */

/* Reads the checkpoints of dir, newest first, until one passes every check
 * and imports.  *found tells whether dir holds checkpoint files at all.
 * Returns an exit status; on success *job, *meta and *name are set. */
static int pick_checkpoint(runner *r, const char *dir, int threads, bool report, dust_job **job, ckpt_meta *meta,
                           dust_job_state *keep_js, char *name, size_t namecap, bool *found)
{
    char err[2048], why[1024];
    ckpt_entry *list = NULL;
    size_t n = 0;
    *job = NULL;
    *found = false;
    if (ckpt_list(dir, &list, &n, err, sizeof err) != 0) {
        say(r, "%s", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    *found = n > 0;
    int rc = DUSTDEMD_EXIT_USAGE;
    size_t refused = 0;
    for (size_t i = 0; i < n; i++) {
        char *path = files_join(dir, list[i].name);
        if (path == NULL) {
            rc = DUSTDEMD_EXIT_SYSTEM;
            break;
        }
        dust_job_state js;
        ckpt_status cs = ckpt_read(path, &js, meta, NULL, err, sizeof err);
        if (cs != CKPT_OK) {
            refused++;
            if (report)
                say(r, "skipping %s", err);
            free(path);
            continue;
        }
        int t = threads > 0 ? threads : default_threads(&js.scene);
        dust_status st = dust_job_import(job, &js, t, why, sizeof why);
        if (st != DUST_OK) {
            refused++;
            if (report)
                say(r, "skipping %s: the engine refuses its state (%s): %s", path, dust_strerror(st), why);
            dust_job_state_free(&js);
            free(path);
            continue;
        }
        free(path);
        snprintf(name, namecap, "%s", list[i].name);
        if (keep_js != NULL)
            *keep_js = js;
        else
            dust_job_state_free(&js);
        rc = DUSTDEMD_EXIT_OK;
        break;
    }
    if (rc != DUSTDEMD_EXIT_OK && report) {
        if (n == 0)
            say(r, "%s holds no checkpoint (checkpoint-<step>.h5) to resume", dir);
        else
            say(r, "%s holds no valid checkpoint: all %zu refused (see above); nothing was changed", dir, refused);
    }
    free(list);
    return rc;
}

/* Moves the checkpoint files of dir into dir/previous (a finished earlier
 * run being replaced by a new one; nothing is deleted). */
static int move_previous(runner *r)
{
    char err[2048];
    char *sub = files_join(r->dir, RUN_PREVIOUS_DIR);
    if (sub == NULL || files_mkdir_p(sub, err, sizeof err) != 0) {
        say(r, "%s", sub ? err : "out of memory");
        free(sub);
        return -1;
    }
    ckpt_entry *list = NULL;
    size_t n = 0;
    if (ckpt_list(r->dir, &list, &n, err, sizeof err) != 0) {
        say(r, "%s", err);
        free(sub);
        return -1;
    }
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++) {
        char *from = files_join(r->dir, list[i].name), *to = files_join(sub, list[i].name);
        if (from == NULL || to == NULL || rename(from, to) != 0) {
            say(r, "cannot move %s/%s to %s: %s", r->dir, list[i].name, sub, from && to ? strerror(errno) : "no memory");
            rc = -1;
        }
        free(from);
        free(to);
    }
    free(list);
    if (rc == 0 && (files_fsync_dir(sub, err, sizeof err) != 0 || files_fsync_dir(r->dir, err, sizeof err) != 0)) {
        say(r, "%s", err);
        rc = -1;
    }
    if (rc == 0 && n > 0)
        say(r, "%s held the checkpoints of a finished earlier run: moved to %s", r->dir, sub);
    free(sub);
    return rc;
}

/* A new run in a directory that already holds checkpoints: replaces a
 * finished run (its checkpoints moved aside), refuses otherwise. */
static int check_existing(runner *r)
{
    dust_job *old = NULL;
    ckpt_meta meta;
    char name[CKPT_NAME_MAX];
    bool found = false;
    int rc = pick_checkpoint(r, r->dir, 1, false, &old, &meta, NULL, name, sizeof name, &found);
    if (!found)
        return DUSTDEMD_EXIT_OK;
    if (rc != DUSTDEMD_EXIT_OK) {
        say(r, "%s holds checkpoint files that fail their checks (dustdemd inspect tells why); remove them or "
               "choose another --out",
            r->dir);
        return DUSTDEMD_EXIT_USAGE;
    }
    dust_progress p;
    dust_job_progress(old, &p);
    dust_job_destroy(&old);
    if (!p.finished) {
        say(r, "%s holds the checkpoints of an unfinished run (newest: %s, step %" PRId64
               "); continue it with: dustdemd run --resume %s (or remove them, or choose another --out)",
            r->dir, name, p.step, r->dir);
        return DUSTDEMD_EXIT_USAGE;
    }
    return move_previous(r) == 0 ? DUSTDEMD_EXIT_OK : DUSTDEMD_EXIT_SYSTEM;
}

/* Takes DIR's lock (once per process), waiting up to --wait-lock seconds
 * for another holder; a stop signal ends the wait. */
static int lock_dir(runner *r)
{
    if (r->lock_fd >= 0)
        return DUSTDEMD_EXIT_OK;
    char err[2048];
    double wait = isnan(r->a.wait_lock) ? 0.0 : r->a.wait_lock;
    int rc = files_lock_dir(r->dir, &r->lock_fd, err, sizeof err);
    if (rc == 1 && wait > 0) {
        say(r, "%s; waiting up to %g s for it to end", err, wait);
        double t0 = progress_now();
        rc = files_lock_dir_wait(r->dir, wait, &g_stop_signal, &r->lock_fd, err, sizeof err);
        if (rc == 0)
            say(r, "%s is free after %.1f s of waiting", r->dir, progress_now() - t0);
    }
    if (rc == 1) {
        say(r, "%s%s; nothing done (exit 5: try again once it has ended)", err,
            wait > 0 ? (g_stop_signal ? ", stopped while waiting" : ", waited --wait-lock seconds") : "");
        return DUSTDEMD_EXIT_BUSY;
    }
    if (rc != 0) {
        say(r, "%s", err);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    return DUSTDEMD_EXIT_OK;
}

static int open_snapshots(runner *r, int64_t up_to_step)
{
    if (r->snap_every <= 0)
        return DUSTDEMD_EXIT_OK;
    char err[2048], note[1024];
    int skipped = 0;
    if (snap_series_open(&r->snaps, r->dir, up_to_step, &skipped, note, sizeof note, err, sizeof err) != 0) {
        say(r, "%s", err);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (skipped > 0)
        say(r, "%d earlier snapshot file%s left out of the series (%s)", skipped, skipped == 1 ? "" : "s", note);
    return DUSTDEMD_EXIT_OK;
}

/* The particle sets of the scene's "file" aggregates, their paths relative
 * to the scene file's directory; with --state (the job server's mode) "job"
 * ids from the server's state folder and no paths (particles.h). */
static int load_sets(const runner *r, const char *scene_path, const dust_scene *sc, dust_particle_set sets[2],
                     const dust_particle_set *loaded[2], char *err, size_t errlen)
{
    if (r->a.state_dir != NULL)
        return particles_load_scene(sc, NULL, r->a.state_dir, sets, loaded, err, errlen);
    char *base = strdup(scene_path);
    if (base == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    char *slash = strrchr(base, '/');
    if (slash != NULL)
        slash[slash == base ? 1 : 0] = '\0'; /* "/x.json": the root */
    int rc = particles_load_scene(sc, slash ? base : NULL, NULL, sets, loaded, err, errlen);
    free(base);
    return rc;
}

static int start_fresh(runner *r)
{
    dust_scene scene;
    r->opts = proto_run_options_default();
    int rc = load_scene(r, r->a.scene_path, &scene, &r->opts);
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    merge_options(r);
    r->threads = r->a.threads > 0 ? r->a.threads : default_threads(&scene);
    if (r->a.engine >= 0)
        scene.engine = (dust_engine)r->a.engine;
    char err[2048] = "";
    double est = dust_scene_particle_estimate(&scene);
    if (r->a.max_particles > 0 && est > (double)r->a.max_particles) {
        say(r, "%s: scene refused: the scene has about %.0f particles, more than the limit of %lld (max-particles)",
            r->a.scene_path, est, (long long)r->a.max_particles);
        return DUSTDEMD_EXIT_USAGE;
    }
    dust_particle_set sets[2];
    const dust_particle_set *loaded[2];
    if (load_sets(r, r->a.scene_path, &scene, sets, loaded, err, sizeof err) != 0) {
        say(r, "%s: scene refused: %s", r->a.scene_path, err);
        return DUSTDEMD_EXIT_USAGE;
    }
    dust_status st = dust_job_new_loaded(&r->job, &scene, loaded, r->threads, err, sizeof err);
    particles_free_scene(sets);
    if (st != DUST_OK) {
        say(r, "%s: scene refused (%s): %s", r->a.scene_path, dust_strerror(st), err);
        return job_new_status(st);
    }
    /* a "file" aggregate's N is known only now: before any step or file */
    if (particles_check_limit(dust_sim_n(dust_job_sim(r->job)), r->a.max_particles, err, sizeof err) != 0) {
        say(r, "%s: scene refused: %s", r->a.scene_path, err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (files_mkdir_p(r->dir, err, sizeof err) != 0) {
        say(r, "%s", err);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if ((rc = lock_dir(r)) != DUSTDEMD_EXIT_OK || (rc = check_existing(r)) != DUSTDEMD_EXIT_OK ||
        (rc = open_snapshots(r, -1)) != DUSTDEMD_EXIT_OK || (rc = open_diagnostics(r, -1)) != DUSTDEMD_EXIT_OK)
        return rc;
    write_diagnostics(r);
    if (!r->a.quiet)
        announce(r);
    write_snapshot(r);
    if (write_checkpoint(r, "start") != 0 && r->opts.checkpoint_stop_on_error)
        return DUSTDEMD_EXIT_SYSTEM;
    if (r->last_ckpt_step < 0)
        write_progress(r, PROGRESS_RUNNING, -1);
    return DUSTDEMD_EXIT_OK;
}

static int start_resumed(runner *r, const char *dir)
{
    struct stat sb;
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
        say(r, "%s is not a directory", dir);
        return DUSTDEMD_EXIT_USAGE;
    }
    int rc = lock_dir(r);
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    dust_scene file_scene;
    proto_run_options file_opts = proto_run_options_default();
    if (r->a.scene_path != NULL && (rc = load_scene(r, r->a.scene_path, &file_scene, &file_opts)) != DUSTDEMD_EXIT_OK)
        return rc;
    ckpt_meta meta;
    dust_job_state js;
    char name[CKPT_NAME_MAX];
    bool found;
    rc = pick_checkpoint(r, dir, r->a.threads, true, &r->job, &meta, &js, name, sizeof name, &found);
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    {
        char err[256];
        if (particles_check_limit(dust_sim_n(dust_job_sim(r->job)), r->a.max_particles, err, sizeof err) != 0) {
            dust_job_state_free(&js);
            say(r, "%s: %s", dir, err);
            return DUSTDEMD_EXIT_USAGE;
        }
    }
    if (r->a.scene_path != NULL) {
        /* --resume-or-start: the checkpoint must be of this scene */
        char err[2048];
        dust_particle_set sets[2];
        const dust_particle_set *loaded[2];
        dust_status st = load_sets(r, r->a.scene_path, &file_scene, sets, loaded, err, sizeof err) == 0
                             ? dust_scene_resolve_loaded(&file_scene, loaded, err, sizeof err)
                             : DUST_EINVAL;
        particles_free_scene(sets);
        bool same = false;
        if (st == DUST_OK && proto_scene_same_run(&file_scene, &js.scene, &same) != DUST_OK) {
            dust_job_state_free(&js);
            say(r, "%s: out of memory comparing scenes", dir);
            return DUSTDEMD_EXIT_SYSTEM;
        }
        if (!same) {
            dust_job_state_free(&js);
            say(r, "%s holds checkpoints of another scene than %s%s%s; refusing to mix them", dir, r->a.scene_path,
                st != DUST_OK ? ": " : "", st != DUST_OK ? err : "");
            return DUSTDEMD_EXIT_USAGE;
        }
        r->opts = file_opts; /* a scene file given now says how to run */
    } else {
        r->opts = meta.run;
    }
    merge_options(r);
    r->threads = r->a.threads > 0 ? r->a.threads : default_threads(&js.scene);
    if (r->a.engine >= 0 || (r->a.scene_path != NULL && file_scene.engine != js.scene.engine)) {
        /* --engine, or the engine the scene file asks for now */
        dust_engine e = r->a.engine >= 0 ? (dust_engine)r->a.engine : file_scene.engine;
        char err[1024] = "";
        dust_status st = dust_job_set_engine(r->job, e, err, sizeof err);
        if (st != DUST_OK) {
            dust_job_state_free(&js);
            say(r, "cannot continue on the %s engine (%s): %s", dust_engine_name(e), dust_strerror(st), err);
            return st == DUST_EUNSUPPORTED ? DUSTDEMD_EXIT_USAGE : DUSTDEMD_EXIT_SYSTEM;
        }
    }
    r->wall_before = meta.wall_seconds;
    int64_t step = js.sim.step;
    double t = js.sim.time;
    dust_job_state_free(&js);
    r->last_ckpt_step = step;
    r->start_step = step;
    r->resumed = true;
    r->last_ckpt_t = progress_now();
    r->have_good = true;
    {
        char *path = files_join(dir, name);
        struct stat cs;
        r->last_ckpt_unix = path != NULL && stat(path, &cs) == 0 ? (double)cs.st_mtime : NAN;
        free(path);
    }
    if ((rc = open_snapshots(r, step)) != DUSTDEMD_EXIT_OK || (rc = open_diagnostics(r, step)) != DUSTDEMD_EXIT_OK)
        return rc;
    if (r->diag_every > 0 && step % r->diag_every == 0)
        write_diagnostics(r); /* the checkpoint's row, if a kill lost it */
    say(r, "resuming %s from %s (step %" PRId64 ", t = %.6g s)", dir, name, step, t);
    if (!r->a.quiet)
        announce(r);
    write_progress(r, PROGRESS_RUNNING, -1);
    return DUSTDEMD_EXIT_OK;
}

/* -------------------------------------------------------------- loop */

#define LOOP_FINISHED (-1)

/* Steps until the next multiple of every (every > 0), at least 1. */
static int64_t steps_to_multiple(int64_t step, int64_t every)
{
    return every - step % every;
}

static int run_loop(runner *r)
{
    int64_t chunk = 16;
    bool finished = false;
    dust_progress p;
    dust_job_progress(r->job, &p);
    finished = p.finished;
    progress_rate_init(&r->meter.rate, progress_now(), p.step);
    r->meter.last = progress_now();
    bool printed = false;
    double last_chunk_s = 0.0;
    char err[1024];
    while (!finished) {
        int64_t step = job_step(r);
        if (g_stop_signal != 0)
            return checkpoint_and_stop(r, signal_name(g_stop_signal));
        if (r->a.stop_at >= 0 && step >= r->a.stop_at)
            return checkpoint_and_stop(r, "--stop-at-step");
        if (!isnan(r->a.max_wall)) {
            double used = progress_now() - r->t_start;
            if (used + last_chunk_s + 2.0 * r->last_write_s >= r->a.max_wall)
                return checkpoint_and_stop(r, "--max-wall-seconds");
        }

        /* the chunk: about RUN_CHUNK_S, ending on the steps due */
        int64_t n = chunk;
        if (r->every_steps > 0 && steps_to_multiple(step, r->every_steps) < n)
            n = steps_to_multiple(step, r->every_steps);
        if (r->snap_every > 0 && steps_to_multiple(step, r->snap_every) < n)
            n = steps_to_multiple(step, r->snap_every);
        if (r->diag != NULL && steps_to_multiple(step, r->diag_every) < n)
            n = steps_to_multiple(step, r->diag_every);
        if (r->a.stop_at >= 0 && r->a.stop_at - step < n)
            n = r->a.stop_at - step;
        int64_t hold_at = hold_next_step(r->dir, step);
        if (hold_at > 0 && hold_at - step < n)
            n = hold_at - step;
        double t0 = progress_now();
        dust_status st = dust_job_advance(r->job, n, &finished, err, sizeof err);
        double t1 = progress_now();
        if (st != DUST_OK) {
            dust_job_progress(r->job, &p);
            say(r, "simulation failed at step %" PRId64 " (%s): %s", p.step, dust_strerror(st), err);
            return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_SIMULATION;
        }
        step = job_step(r);
        progress_rate_sample(&r->meter.rate, t1, step);
        last_chunk_s = t1 - t0;
        /* aim the next call at RUN_CHUNK_S, changing by at most 4x per call */
        if (n == chunk) {
            double scale = last_chunk_s > 0 ? RUN_CHUNK_S / last_chunk_s : 4.0;
            scale = scale > 4.0 ? 4.0 : (scale < 0.25 ? 0.25 : scale);
            double next = (double)chunk * scale;
            chunk = next < 1.0 ? 1 : (next > 1e9 ? 1000000000 : (int64_t)next);
        }
        if (finished)
            break;

        /* before the checkpoint of this step: a resume from it keeps the row */
        if (r->diag != NULL && step % r->diag_every == 0)
            write_diagnostics(r);
        if (r->snap_every > 0 && step % r->snap_every == 0)
            write_snapshot(r);
        bool due = (r->every_steps > 0 && step % r->every_steps == 0) ||
                   (r->every_seconds > 0 && t1 - r->last_ckpt_t >= r->every_seconds);
        if (due && write_checkpoint(r, r->every_steps > 0 && step % r->every_steps == 0 ? "every_steps"
                                                                                        : "every_seconds") != 0 &&
            r->opts.checkpoint_stop_on_error) {
            say(r, "stopping (--stop-on-checkpoint-error); continue with: dustdemd run --resume %s", r->dir);
            return DUSTDEMD_EXIT_SYSTEM;
        }

        if (hold_at == step) {
            int hr = hold_here(r, HOLD_STEP);
            if (hr != DUSTDEMD_EXIT_OK)
                return hr;
        }
        if (r->progress_every > 0 && t1 >= r->next_progress)
            write_progress(r, PROGRESS_RUNNING, -1);
        if (r->meter.enabled && t1 - r->meter.last >= r->meter.period) {
            meter_print(&r->meter, r->job, false);
            r->meter.last = t1;
            printed = true;
        }
    }
    if (r->meter.enabled && printed)
        meter_print(&r->meter, r->job, true);
    return LOOP_FINISHED;
}

/* ------------------------------------------------------------ epilog */

/* --keep-finished (final.h): the final snapshot before the result, the
 * checkpoints the policy does not keep removed after it. */
static void final_state(runner *r)
{
    if (r->a.keep_finished < 0 || !final_wants_snapshot((final_policy)r->a.keep_finished) || r->snaps != NULL)
        return; /* a snapshot series already holds the final state (write_snapshot) */
    char err[2048];
    if (final_snapshot(r->dir, dust_job_sim(r->job), NULL, err, sizeof err) != 0)
        say(r, "final snapshot not written: %s", err);
}

static void drop_checkpoints(runner *r)
{
    if (r->a.keep_finished < 0)
        return;
    char err[2048];
    int removed = 0;
    if (final_prune(r->dir, (final_policy)r->a.keep_finished, &removed, err, sizeof err) != 0)
        say(r, "warning: removing checkpoints (--keep-finished): %s", err);
}

static int finish(runner *r)
{
    char err[1024] = "";
    write_diagnostics(r); /* the last row: the state result.json reports */
    write_snapshot(r);
    final_state(r);
    int ck = write_checkpoint(r, "end");
    dust_result res;
    memset(&res, 0, sizeof res);
    dust_status st = dust_job_result(r->job, &res, err, sizeof err);
    if (st != DUST_OK) {
        say(r, "cannot compute the result (%s): %s", dust_strerror(st), err);
        return st == DUST_ENOMEM ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_SIMULATION;
    }
    double wall = r->wall_before + (progress_now() - r->t_start);
    char *text = proto_result_to_json(&res, dust_job_scene(r->job), wall);
    int rc;
    if (text == NULL) {
        say(r, "out of memory encoding the result");
        rc = DUSTDEMD_EXIT_SYSTEM;
    } else if (files_write_atomic(r->dir, RUN_RESULT_NAME, text, strlen(text), err, sizeof err) != 0) {
        say(r, "%s", err);
        rc = DUSTDEMD_EXIT_SYSTEM;
    } else {
        print_summary(r, &res, dust_job_scene(r->job), wall);
        /* the one-line outcome of progress.json (as the server's workers say it) */
        snprintf(r->last_msg, sizeof r->last_msg, "%s: N_lar %zu of %zu, f_gro %.6g, %" PRId64 " steps",
                 dust_outcome_name(res.outcome), res.n_largest, res.n_total, res.f_gro, res.steps);
        rc = ck != 0 && r->opts.checkpoint_stop_on_error ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_OK;
        drop_checkpoints(r);
    }
    free(text);
    dust_result_free(&res);
    return rc;
}

/* --resume-or-start in a directory without checkpoints whose result.json
 * is that of this scene (its checkpoints removed by --keep-finished): the
 * run is done, nothing to repeat. */
static bool already_finished(runner *r)
{
    char err[1024], *text = NULL, *path = files_join(r->dir, RUN_RESULT_NAME);
    size_t len = 0;
    struct stat sb;
    bool done = false;
    if (path != NULL && stat(path, &sb) == 0 && files_read_all(path, 64u << 20, &text, &len, err, sizeof err) == 0) {
        dust_scene sc;
        proto_run_options o = proto_run_options_default();
        cJSON *doc = cJSON_ParseWithLength(text, len);
        cJSON *got = cJSON_GetObjectItemCaseSensitive(doc, "scene");
        if (cJSON_IsObject(got) && load_scene(r, r->a.scene_path, &sc, &o) == DUSTDEMD_EXIT_OK) {
            /* the scene file resolved as a run resolves it (with the particle
             * sets of its "file" aggregates), against the result's echo */
            dust_particle_set sets[2];
            const dust_particle_set *loaded[2];
            bool ok = load_sets(r, r->a.scene_path, &sc, sets, loaded, err, sizeof err) == 0 &&
                      dust_scene_resolve_loaded(&sc, loaded, err, sizeof err) == DUST_OK;
            particles_free_scene(sets);
            char *g = ok ? proto_json_exact_text(got, false) : NULL;
            dust_scene gs;
            if (g != NULL && proto_scene_parse(g, strlen(g), &gs, err, sizeof err) == DUST_OK &&
                proto_scene_same_run(&sc, &gs, &done) != DUST_OK)
                done = false;
            free(g);
        }
        cJSON_Delete(doc);
    }
    free(text);
    free(path);
    if (done && !r->a.quiet)
        say(r, "%s/%s holds the result of this scene already; nothing to do", r->dir, RUN_RESULT_NAME);
    return done;
}

int run_main(int argc, char **argv)
{
    /* ---- prolog */
    runner r;
    memset(&r, 0, sizeof r);
    r.lock_fd = -1;
    r.last_ckpt_step = -1;
    r.last_ckpt_unix = NAN;
    r.t_start = progress_now();
    int rc = run_args_parse(argc, argv, &r.a);
    if (rc < 0)
        return DUSTDEMD_EXIT_OK;
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    char err[512];
    if (fault_check(err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd run: %s\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (hold_check(err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd run: %s\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (install_signals() != 0) {
        fprintf(stderr, "dustdemd run: cannot install signal handlers: %s\n", strerror(errno));
        return DUSTDEMD_EXIT_SYSTEM;
    }
    r.meter.enabled = !r.a.quiet;
    r.meter.tty = isatty(STDERR_FILENO) != 0;
    r.meter.period = r.meter.tty ? RUN_PRINT_TTY_S : RUN_PRINT_PIPE_S;
    r.last_ckpt_t = r.t_start;
    r.progress_every = isnan(r.a.progress_every) ? RUN_DEFAULT_PROGRESS_S : r.a.progress_every;

    bool resume = r.a.resume_dir != NULL;
    r.dir = resume ? r.a.resume_dir : r.a.out_dir;
    r.label = resume ? r.a.resume_dir : r.a.scene_path;
    rc = DUSTDEMD_EXIT_OK;
    if (!resume && r.a.resume_or_start) {
        /* lock first, then look: a copy that waited for the lock resumes
         * from what the holder left */
        struct stat sb;
        if (stat(r.dir, &sb) == 0 && S_ISDIR(sb.st_mode) && (rc = lock_dir(&r)) == DUSTDEMD_EXIT_OK) {
            ckpt_entry *list = NULL;
            size_t n = 0;
            if (ckpt_list(r.dir, &list, &n, err, sizeof err) == 0 && n > 0)
                resume = true;
            free(list);
            if (!resume && already_finished(&r)) {
                /* its checkpoints removed by --keep-finished: nothing to repeat */
                close(r.lock_fd);
                return DUSTDEMD_EXIT_OK;
            }
        }
    }
    if (rc == DUSTDEMD_EXIT_OK)
        rc = resume ? start_resumed(&r, r.dir) : start_fresh(&r);

    /* ---- loop and epilog */
    if (rc == DUSTDEMD_EXIT_OK)
        rc = hold_here(&r, HOLD_START);
    if (rc == DUSTDEMD_EXIT_OK) {
        rc = run_loop(&r);
        if (rc == LOOP_FINISHED)
            rc = finish(&r);
        if (rc == DUSTDEMD_EXIT_OK)
            rc = hold_here(&r, HOLD_END);
    }
    /* The last word: from a run that reported before, and from a refused
     * batch run (--resume-or-start: its watcher wants the reason); a plain
     * refused command changes nothing.  A busy run never held the lock. */
    if (rc != DUSTDEMD_EXIT_BUSY && (r.progress_written || r.a.resume_or_start))
        write_progress(&r, rc == DUSTDEMD_EXIT_OK       ? PROGRESS_DONE
                           : rc == DUSTDEMD_EXIT_STOPPED ? PROGRESS_STOPPED
                                                         : PROGRESS_FAILED,
                       rc);
    snap_series_destroy(&r.snaps);
    diag_close(&r.diag);
    dust_job_destroy(&r.job);
    if (r.lock_fd >= 0)
        close(r.lock_fd);
    return rc;
}
