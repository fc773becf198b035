/*
 * config.c -- the options of `dustdemd serve`: the table `opts` (name,
 * type, range, default, help), parsing the command line over the --config
 * file over the defaults, the checks across options (state directory,
 * executor, CURVE, thread budget, ipc path length, engines) and --help,
 * which prints the table.  Used by serve_main (serve.c) through parse_args
 * and parse_engines (serve_internal.h); the options are documented in
 * README.md ("The job server") and by --help.
 */
#define _GNU_SOURCE

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/un.h>
#include <unistd.h>

#include "serve_internal.h"

#include "dustcli.h"
#include "files.h"
#include "log.h"
#include "exit_status.h"

/* Tags of the rows: what a message calls the number (OT_PLAIN: an integer
 * for CLI_INT; OT_SECONDS: a number of seconds; OT_NUMBER: a number), and
 * the two kinds this file checks itself (CLI_CUSTOM, kept as their text). */
enum { OT_PLAIN = 0, OT_SECONDS, OT_NUMBER, OT_LEVEL, OT_KEEP };

#define OPT(n, k, t, lo, hi, m, d, h)                                                                         \
    {.name = n, .kind = k, .tag = t, .min = lo, .max = hi, .off = offsetof(serve_config, m),                   \
     .size = sizeof(((serve_config *)0)->m), .dflt = d, .help = h}

static const cli_opt opts[] = {
    OPT("state", CLI_CHARS, OT_PLAIN, 0, 0, state, "",
        "state directory (default $STATE_DIRECTORY, else $XDG_STATE_HOME/dustdemd or ~/.local/state/dustdemd)"),
    OPT("bind", CLI_CHARS, OT_PLAIN, 0, 0, bind, "tcp://127.0.0.1:5601",
        "endpoint: tcp://HOST:PORT (PORT * picks a free one) or ipc://PATH; beyond loopback CURVE is required"),
    OPT("workers", CLI_INT, OT_PLAIN, 1, 256, workers, "1", "jobs that run at once"),
    OPT("threads-per-job", CLI_INT, OT_PLAIN, 0, 1024, threads_per_job, "0",
        "threads per job; 0: 1 below 10,000 particles, else the CPUs shared among the workers; workers x threads "
        "may not exceed the CPUs (results do not depend on it)"),
    OPT("max-queued", CLI_INT, OT_PLAIN, 1, 1000000, max_queued, "1000", "queued jobs beyond which submit is refused"),
    OPT("max-particles", CLI_INT, OT_PLAIN, 2, 100000000, max_particles, "400000", "largest job accepted, particles"),
    OPT("checkpoint-every", CLI_DOUBLE, OT_SECONDS, 0, 1e7, checkpoint_every, "900",
        "wall seconds between checkpoints of a running job (0: none) unless its scene sets a cadence"),
    OPT("checkpoint-keep", CLI_INT, OT_PLAIN, 1, 1000, checkpoint_keep, "2",
        "checkpoints kept per job unless its scene says"),
    OPT("stop-timeout", CLI_DOUBLE, OT_SECONDS, 1, 86400, stop_timeout, "60",
        "seconds a SIGTERM waits for running jobs to checkpoint before exiting anyway"),
    OPT("status-every", CLI_DOUBLE, OT_SECONDS, 0.1, 3600, status_every, "10",
        "wall seconds between status.json updates of a running job"),
    OPT("curve-secret", CLI_CHARS, OT_PLAIN, 0, 0, curve_secret, "",
        "server secret key file (dustdem keygen): turns CURVE on"),
    OPT("curve-clients", CLI_CHARS, OT_PLAIN, 0, 0, curve_clients, "",
        "directory of allowed client public keys (*.pub)"),
    OPT("log-level", CLI_CUSTOM, OT_LEVEL, 0, 0, log_level, "info", "error, warning, notice, info or debug"),
    OPT("keep-finished", CLI_CUSTOM, OT_KEEP, 0, 0, keep_finished, "snapshot",
        "what a finished job keeps: snapshot (its final state for ParaView; checkpoints removed), checkpoint (the "
        "final one only) or all (the final checkpoint and snapshot, and the intermediate checkpoints)"),
    OPT("retain-finished-count", CLI_INT, OT_PLAIN, 0, 100000000, retain_count, "0",
        "finished jobs (done, failed, cancelled) kept in the job table; beyond it the longest finished are purged: "
        "moved to STATE/archive/<id>/ with their scene, status, result and log (checkpoints and snapshots deleted); "
        "jobs of campaigns are never purged; 0: keep every one"),
    OPT("retain-finished-seconds", CLI_DOUBLE, OT_SECONDS, 0, 1e10, retain_seconds, "0",
        "seconds a finished job is kept before it is purged likewise; 0: forever"),
    OPT("executor", CLI_CHARS, OT_PLAIN, 0, 0, exec.kind, "local",
        "where jobs run: local (worker threads here) or slurm (one Slurm batch job each; the slurm-* options)"),
    OPT("slurm-partition", CLI_CHARS, OT_PLAIN, 0, 0, exec.partition, "",
        "sbatch --partition (default: the cluster's)"),
    OPT("slurm-account", CLI_CHARS, OT_PLAIN, 0, 0, exec.account, "", "sbatch --account (default: the user's)"),
    OPT("slurm-time", CLI_CHARS, OT_PLAIN, 0, 0, exec.time, "auto",
        "time limit of each Slurm job, minutes, or auto: 1.5 x the job's particles x steps to max_time over the "
        "rate measured on this server's finished jobs (particle-steps per wall second, as the campaign cost model "
        "measures it; the fixed slurm-rate x slurm-cpus until 3 jobs have finished), plus twice "
        "slurm-signal-margin and 5 minutes, capped by slurm-time-max; each submission logs the rate it used; a run "
        "longer than its limit checkpoints and requeues itself"),
    OPT("slurm-time-max", CLI_INT, OT_PLAIN, 1, 5256000, exec.time_max, "1440", "cap of an auto time limit, minutes"),
    OPT("slurm-cpus", CLI_INT, OT_PLAIN, 1, 1024, exec.cpus, "1", "sbatch --cpus-per-task, and the run's --threads"),
    OPT("slurm-sbatch-args", CLI_CHARS, OT_PLAIN, 0, 0, exec.sbatch_args, "",
        "more sbatch long options, written out in full, split at blanks, passed as they are (no shell), e.g. "
        "\"--qos=long --mem=4G\"; only resource, scheduling, mail and environment options (README)"),
    OPT("slurm-dustdemd", CLI_CHARS, OT_PLAIN, 0, 0, exec.dustdemd, "",
        "absolute path of dustdemd on the nodes (default: this program)"),
    OPT("slurm-max-jobs", CLI_INT, OT_PLAIN, 1, 100000, exec.max_jobs, "1000", "jobs handed to Slurm at once"),
    OPT("slurm-poll", CLI_DOUBLE, OT_SECONDS, 0.1, 3600, exec.poll, "10",
        "seconds between looks at squeue and the runs' progress"),
    OPT("slurm-retries", CLI_INT, OT_PLAIN, 0, 1000, exec.retries, "3",
        "Slurm jobs of one job that may end without a result and without progress before it fails"),
    OPT("slurm-signal-margin", CLI_DOUBLE, OT_SECONDS, 10, 86400, exec.signal_margin, "300",
        "seconds before the time limit at which Slurm sends USR1 (the run checkpoints, the job requeues itself)"),
    OPT("slurm-rate", CLI_DOUBLE_WHOLE, OT_NUMBER, 1, 1e12, exec.rate, "3e6",
        "particle-steps per second per CPU, for slurm-time auto until 3 jobs have finished (docs/performance.md)"),
    OPT("engines", CLI_CHARS, OT_PLAIN, 0, 0, engines, "cpu",
        "engines jobs may ask for with the scene key \"engine\", comma-separated: cpu, cuda (a GPU), gpu-host"),
};

#define N_OPTS (sizeof opts / sizeof opts[0])

static const cli_opt *find_opt(const char *name, size_t len)
{
    return cli_opt_find(opts, N_OPTS, name, len);
}

/* Sets one option from text; -1 with err when the value is bad. */
static int set_opt(serve_config *cfg, const cli_opt *o, const char *val, char *err, size_t errlen)
{
    if (o->tag == OT_KEEP) {
        final_policy p;
        if (!final_policy_parse(val, &p)) {
            snprintf(err, errlen, "keep-finished must be snapshot, checkpoint or all, got '%s'", val);
            return -1;
        }
    } else if (o->tag == OT_LEVEL) {
        log_level l;
        if (!log_level_parse(val, &l)) {
            snprintf(err, errlen, "log-level must be error, warning, notice, info or debug, got '%s'", val);
            return -1;
        }
    }
    if (o->kind == CLI_CUSTOM) { /* checked above: kept as its text */
        snprintf((char *)cfg + o->off, o->size, "%s", val);
        return 0;
    }
    int rc = cli_opt_set(o, cfg, val);
    if (rc == CLI_E_LONG)
        snprintf(err, errlen, "%s is too long (at most %zu bytes)", o->name, o->size - 1);
    else if (rc != CLI_OK)
        snprintf(err, errlen, "%s must be %s in [%g, %g], got '%s'", o->name,
                 o->kind == CLI_INT ? "an integer" : o->tag == OT_NUMBER ? "a number" : "a number of seconds", o->min,
                 o->max, val);
    return rc == CLI_OK ? 0 : -1;
}

static void print_help(FILE *f)
{
    fprintf(f, "usage: dustdemd serve [--state DIR] [--bind ENDPOINT] [--config FILE] [--OPTION VALUE ...]\n\n"
               "Runs the job server: clients (dustdem) submit scenes, watch them and fetch results\n"
               "over ZeroMQ (protocol: proto/PROTOCOL.md).  Jobs survive restarts: each lives in\n"
               "DIR/jobs/<id>/ with its scene, status, checkpoints, result and log.\n\n"
               "Where jobs run (--executor): local, worker threads of this process (--workers at\n"
               "once); or slurm, one Slurm batch job per job: sbatch of a fixed script that runs\n"
               "`dustdemd run --resume-or-start` in the job's folder, checkpoints when Slurm's\n"
               "USR1 warns of the time limit and requeues itself.  The daemon learns each job's\n"
               "state from squeue and scontrol and its progress from the run's progress.json,\n"
               "cancel is scancel, and a daemon started again adopts the Slurm jobs it finds.\n"
               "With slurm, DIR must be on a filesystem every node mounts at the same path,\n"
               "with working flock (NFS, Lustre -o flock, GPFS, BeeGFS, CephFS), and dustdemd\n"
               "must exist on the nodes (--slurm-dustdemd).  README: \"Running on a Slurm cluster\".\n\n"
               "options (also `name = value` lines of the --config file; the command line wins):\n");
    for (size_t i = 0; i < N_OPTS; i++)
        fprintf(f, "  --%-19s %s%s%s%s\n", opts[i].name, opts[i].help, opts[i].dflt[0] ? " [" : "", opts[i].dflt,
                opts[i].dflt[0] ? "]" : "");
    fprintf(f, "\nsignals: TERM/INT checkpoint running jobs and stop; USR1 checkpoint now\n"
               "exit status: 0 clean stop, 1 system error, 2 usage error\n");
}

/* Reads `name = value` lines ('#' comments). */
static int read_config_file(serve_config *cfg, const char *path, char *err, size_t errlen)
{
    char *text = NULL;
    size_t len = 0;
    if (files_read_all(path, 1 << 20, &text, &len, err, errlen) != 0)
        return -1;
    int rc = 0, lineno = 0;
    for (char *line = text; line != NULL && rc == 0;) {
        char *next = strchr(line, '\n');
        if (next != NULL)
            *next++ = '\0';
        lineno++;
        char *hash = strchr(line, '#');
        if (hash != NULL)
            *hash = '\0';
        char *eq = strchr(line, '=');
        char *a = line;
        while (*a == ' ' || *a == '\t')
            a++;
        if (*a == '\0' || *a == '\r') {
            line = next;
            continue;
        }
        if (eq == NULL) {
            snprintf(err, errlen, "%s:%d: expected `name = value`", path, lineno);
            rc = -1;
            break;
        }
        char *ke = eq;
        while (ke > a && (ke[-1] == ' ' || ke[-1] == '\t'))
            ke--;
        char *v = eq + 1;
        while (*v == ' ' || *v == '\t')
            v++;
        char *ve = v + strlen(v);
        while (ve > v && (ve[-1] == ' ' || ve[-1] == '\t' || ve[-1] == '\r'))
            *--ve = '\0';
        const cli_opt *o = find_opt(a, (size_t)(ke - a));
        char msg[512];
        if (o == NULL) {
            snprintf(err, errlen, "%s:%d: unknown option '%.*s'", path, lineno, (int)(ke - a), a);
            rc = -1;
        } else if (set_opt(cfg, o, v, msg, sizeof msg) != 0) {
            snprintf(err, errlen, "%s:%d: %s", path, lineno, msg);
            rc = -1;
        }
        line = next;
    }
    free(text);
    return rc;
}

/* Returns -1 after --help, else an exit status (0: go on). */
/* Never more simulation threads than CPUs (those this process may run on):
 * workers x threads per job.  More only time-slices the jobs against each
 * other, and a job whose threads wait on a descheduled one runs slower than
 * on fewer threads.  "auto" with several workers shares the CPUs out. */
static int check_thread_budget(serve_config *cfg)
{
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0)
        cpus = CPU_COUNT(&set);
    if (cpus < 1)
        cpus = 1;
    if (cfg->threads_per_job == 0 && cfg->workers > cpus) {
        fprintf(stderr, "dustdemd serve: --workers %d is more than the %ld CPUs this server may use\n",
                cfg->workers, cpus);
        return -1;
    }
    if ((long)cfg->workers * cfg->threads_per_job > cpus) {
        fprintf(stderr,
                "dustdemd serve: --workers %d x --threads-per-job %d = %ld threads, more than the %ld CPUs this "
                "server may use; lower --workers or --threads-per-job\n",
                cfg->workers, cfg->threads_per_job, (long)cfg->workers * cfg->threads_per_job, cpus);
        return -1;
    }
    if (cfg->threads_per_job == 0 && cfg->workers > 1)
        cfg->threads_per_job = (int)(cpus / cfg->workers);
    return 0;
}

/* The engine list of --engines: each a known engine that can run here. */
int serve_parse_engines(serve_config *cfg, char *err, size_t errlen)
{
    char list[sizeof cfg->engines];
    snprintf(list, sizeof list, "%s", cfg->engines);
    cfg->engine_mask = 0;
    char *save = NULL;
    for (char *tok = strtok_r(list, ", ", &save); tok != NULL; tok = strtok_r(NULL, ", ", &save)) {
        int e = dust_engine_parse(tok);
        if (e < 0) {
            snprintf(err, errlen, "engines: unknown engine '%s' (cpu, cuda or gpu-host)", tok);
            return -1;
        }
        char why[256] = "";
        if (!dust_engine_available((dust_engine)e, why, sizeof why)) {
            snprintf(err, errlen, "engines: the %s engine cannot run here: %s", tok, why);
            return -1;
        }
        cfg->engine_mask |= 1u << e;
    }
    if (cfg->engine_mask == 0) {
        snprintf(err, errlen, "engines: give at least one engine (cpu, cuda or gpu-host)");
        return -1;
    }
    return 0;
}

int serve_parse_args(int argc, char **argv, serve_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    char err[1024];
    for (size_t i = 0; i < N_OPTS; i++)
        if (opts[i].dflt[0] != '\0')
            set_opt(cfg, &opts[i], opts[i].dflt, err, sizeof err);
    /* the config file first, so that the command line wins */
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            print_help(stdout);
            return -1;
        }
        const char *path = NULL;
        if (strncmp(a, "--config=", 9) == 0)
            path = a + 9;
        else if (strcmp(a, "--config") == 0 && i + 1 < argc)
            path = argv[i + 1];
        if (path != NULL && read_config_file(cfg, path, err, sizeof err) != 0) {
            fprintf(stderr, "dustdemd serve: %s\n", err);
            return DUSTDEMD_EXIT_USAGE;
        }
    }
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strncmp(a, "--", 2) != 0) {
            fprintf(stderr, "dustdemd serve: unexpected argument '%s' (see dustdemd serve --help)\n", a);
            return DUSTDEMD_EXIT_USAGE;
        }
        const char *name = a + 2, *eq = strchr(name, '=');
        size_t nlen = eq ? (size_t)(eq - name) : strlen(name);
        const char *val;
        if (eq != NULL)
            val = eq + 1;
        else if (i + 1 < argc)
            val = argv[++i];
        else {
            fprintf(stderr, "dustdemd serve: %s needs a value\n", a);
            return DUSTDEMD_EXIT_USAGE;
        }
        if (nlen == 6 && strncmp(name, "config", 6) == 0)
            continue;
        const cli_opt *o = find_opt(name, nlen);
        if (o == NULL) {
            fprintf(stderr, "dustdemd serve: unknown option '--%.*s' (see dustdemd serve --help)\n", (int)nlen, name);
            return DUSTDEMD_EXIT_USAGE;
        }
        if (set_opt(cfg, o, val, err, sizeof err) != 0) {
            fprintf(stderr, "dustdemd serve: %s\n", err);
            return DUSTDEMD_EXIT_USAGE;
        }
    }
    if (cfg->state[0] == '\0') {
        const char *sd = getenv("STATE_DIRECTORY"), *xdg = getenv("XDG_STATE_HOME"), *home = getenv("HOME");
        if (sd != NULL && sd[0] != '\0')
            snprintf(cfg->state, sizeof cfg->state, "%.*s", (int)strcspn(sd, ":"), sd);
        else if (xdg != NULL && xdg[0] != '\0')
            snprintf(cfg->state, sizeof cfg->state, "%s/dustdemd", xdg);
        else if (home != NULL && home[0] != '\0')
            snprintf(cfg->state, sizeof cfg->state, "%s/.local/state/dustdemd", home);
        else {
            fprintf(stderr, "dustdemd serve: --state DIR is required (no STATE_DIRECTORY or HOME)\n");
            return DUSTDEMD_EXIT_USAGE;
        }
    }
    if (executor_config_check(&cfg->exec, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd serve: %s\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if ((cfg->curve_secret[0] != '\0') != (cfg->curve_clients[0] != '\0')) {
        fprintf(stderr, "dustdemd serve: --curve-secret and --curve-clients go together\n");
        return DUSTDEMD_EXIT_USAGE;
    }
    if (check_thread_budget(cfg) != 0)
        return DUSTDEMD_EXIT_USAGE;
    if (strncmp(cfg->bind, "ipc://", 6) == 0 && strlen(cfg->bind + 6) >= sizeof(((struct sockaddr_un *)0)->sun_path)) {
        fprintf(stderr, "dustdemd serve: the ipc path of %s is longer than %zu bytes\n", cfg->bind,
                sizeof(((struct sockaddr_un *)0)->sun_path) - 1);
        return DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}
