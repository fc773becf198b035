/*
 * serve.c -- `dustdemd serve`: options, start-up, the event loop and the
 * request handlers (overview: serve.h; protocol: proto/PROTOCOL.md).
 *
 * serve_main reads as the design:
 *   prolog  options (table `opts`: command line over config file over
 *           defaults); signals blocked in every thread and read through a
 *           signalfd; the state directory locked (before any bind: a second
 *           daemon on an ipc:// path would steal the first one's socket);
 *           a non-loopback endpoint refused without CURVE; jobs recovered
 *           (jobs.h); the ZAP handler, the ROUTER socket (ZMQ_MAXMSGSIZE,
 *           ZMQ_SNDHWM with ZMQ_ROUTER_MANDATORY),
 *           the mailbox, the store and the workers; READY=1 to systemd.
 *   loop    zmq_poll on the socket, the signalfd and the mailbox's eventfd,
 *           with a 250 ms tick (cron: periodic status files, the stop
 *           deadline, the retention purge once a second).  Requests are answered at once from the loop's own
 *           state, except those that must reach the disk first (submit,
 *           cancel) or read it (result): they wait as "waiters" on a store
 *           task and are answered when its EV_STORE event arrives.
 *   stop    SIGTERM/SIGINT: no new jobs; every running job checkpoints and
 *           stops at its next chunk; requests are still served; once the
 *           workers and the store are idle the daemon exits 0, or 1 at the
 *           --stop-timeout deadline (jobs then resume from their previous
 *           checkpoint).  A second signal exits at once.
 *
 * Every request message gets exactly one reply: a request of several body
 * frames, an empty one, or one that fails to decode gets an error reply
 * (proto_decode names the field), and a reply that cannot be encoded is
 * replaced by an internal error.  Only a peer that exceeds ZMQ_MAXMSGSIZE
 * gets no reply: libzmq disconnects it before the daemon sees anything; and
 * a peer that leaves SERVE_SNDHWM replies unread loses the replies beyond
 * them (dropped, never queued without bound nor waited for).
 */
#define _GNU_SOURCE

#include "serve.h"

#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <zmq.h>

#include "campaign.h"
#include "campaigns.h"
#include "curve.h"
#include "dust.h"
#include "events.h"
#include "executor.h"
#include "files.h"
#include "final.h"
#include "hold.h"
#include "jobs.h"
#include "json.h"
#include "log.h"
#include "messages.h"
#include "particles.h"
#include "progress.h"
#include "exit_status.h"
#include "scene.h"
#include "store.h"
#include "workers.h"

#define SERVE_TICK_MS 250
#define SERVE_MAX_SOCKET_MSG (4 << 20) /* ZMQ_MAXMSGSIZE: larger peers are disconnected */
#define SERVE_BATCH 64                 /* requests handled per poll before looking at events */
#define SERVE_CREATE_CHUNK 256         /* campaign jobs created per turn of the loop */
/* Replies queued per peer; beyond them a peer's replies are dropped.  Not
 * lower: libzmq 4.3's count of a peer's unread messages lags (it learns of
 * reads in batches of half the mark), and at 8 or 16 a REQ client that reads
 * every reply at once still saw one dropped in some 20,000 exchanges. */
#define SERVE_SNDHWM 64
#define ROUTE_MAX 8                    /* envelope frames kept for a reply */
#define ROUTE_FRAME_MAX 255
#define FRAMES_KEPT 12

/* ------------------------------------------------------------- options */

typedef struct serve_config {
    char state[STORE_PATH_MAX];
    char bind[1024];
    int workers;
    int threads_per_job;
    int max_queued;
    int max_particles;
    double checkpoint_every;
    int checkpoint_keep;
    double stop_timeout;
    double status_every;
    char curve_secret[STORE_PATH_MAX];
    char curve_clients[STORE_PATH_MAX];
    char log_level[16];
    char keep_finished[16];
    int retain_count;      /* finished jobs kept (retain-finished-count); 0: every one */
    double retain_seconds; /* seconds a finished job is kept (retain-finished-seconds); 0: forever */
    executor_config exec;
    char engines[64];
    unsigned engine_mask; /* bit e: jobs may ask for dust_engine e (from engines) */
} serve_config;

typedef enum opt_type { OT_PATH, OT_TEXT, OT_INT, OT_SECONDS, OT_NUMBER, OT_LEVEL, OT_KEEP } opt_type;

typedef struct opt_def {
    const char *name;
    opt_type type;
    double min, max;
    size_t off, size;
    const char *dflt;
    const char *help;
} opt_def;

#define C(m) offsetof(serve_config, m), sizeof(((serve_config *)0)->m)

static const opt_def opts[] = {
    {"state", OT_PATH, 0, 0, C(state), "",
     "state directory (default $STATE_DIRECTORY, else $XDG_STATE_HOME/dustdemd or ~/.local/state/dustdemd)"},
    {"bind", OT_TEXT, 0, 0, C(bind), "tcp://127.0.0.1:5601",
     "endpoint: tcp://HOST:PORT (PORT * picks a free one) or ipc://PATH; beyond loopback CURVE is required"},
    {"workers", OT_INT, 1, 256, C(workers), "1", "jobs that run at once"},
    {"threads-per-job", OT_INT, 0, 1024, C(threads_per_job), "0",
     "threads per job; 0: 1 below 10,000 particles, else the CPUs shared among the workers; workers x threads "
     "may not exceed the CPUs (results do not depend on it)"},
    {"max-queued", OT_INT, 1, 1000000, C(max_queued), "1000", "queued jobs beyond which submit is refused"},
    {"max-particles", OT_INT, 2, 100000000, C(max_particles), "400000", "largest job accepted, particles"},
    {"checkpoint-every", OT_SECONDS, 0, 1e7, C(checkpoint_every), "900",
     "wall seconds between checkpoints of a running job (0: none) unless its scene sets a cadence"},
    {"checkpoint-keep", OT_INT, 1, 1000, C(checkpoint_keep), "2", "checkpoints kept per job unless its scene says"},
    {"stop-timeout", OT_SECONDS, 1, 86400, C(stop_timeout), "60",
     "seconds a SIGTERM waits for running jobs to checkpoint before exiting anyway"},
    {"status-every", OT_SECONDS, 0.1, 3600, C(status_every), "10",
     "wall seconds between status.json updates of a running job"},
    {"curve-secret", OT_PATH, 0, 0, C(curve_secret), "", "server secret key file (dustdem keygen): turns CURVE on"},
    {"curve-clients", OT_PATH, 0, 0, C(curve_clients), "", "directory of allowed client public keys (*.pub)"},
    {"log-level", OT_LEVEL, 0, 0, C(log_level), "info", "error, warning, notice, info or debug"},
    {"keep-finished", OT_KEEP, 0, 0, C(keep_finished), "snapshot",
     "what a finished job keeps: snapshot (its final state for ParaView; checkpoints removed), checkpoint (the "
     "final one only) or all (the final checkpoint and snapshot, and the intermediate checkpoints)"},
    {"retain-finished-count", OT_INT, 0, 100000000, C(retain_count), "0",
     "finished jobs (done, failed, cancelled) kept in the job table; beyond it the longest finished are purged: "
     "moved to STATE/archive/<id>/ with their scene, status, result and log (checkpoints and snapshots deleted); "
     "jobs of campaigns are never purged; 0: keep every one"},
    {"retain-finished-seconds", OT_SECONDS, 0, 1e10, C(retain_seconds), "0",
     "seconds a finished job is kept before it is purged likewise; 0: forever"},
    {"executor", OT_TEXT, 0, 0, C(exec.kind), "local",
     "where jobs run: local (worker threads here) or slurm (one Slurm batch job each; the slurm-* options)"},
    {"slurm-partition", OT_TEXT, 0, 0, C(exec.partition), "", "sbatch --partition (default: the cluster's)"},
    {"slurm-account", OT_TEXT, 0, 0, C(exec.account), "", "sbatch --account (default: the user's)"},
    {"slurm-time", OT_TEXT, 0, 0, C(exec.time), "auto",
     "time limit of each Slurm job, minutes, or auto: 1.5 x the cost model's estimate (slurm-rate), capped by "
     "slurm-time-max; a run longer than its limit checkpoints and requeues itself"},
    {"slurm-time-max", OT_INT, 1, 5256000, C(exec.time_max), "1440", "cap of an auto time limit, minutes"},
    {"slurm-cpus", OT_INT, 1, 1024, C(exec.cpus), "1", "sbatch --cpus-per-task, and the run's --threads"},
    {"slurm-sbatch-args", OT_TEXT, 0, 0, C(exec.sbatch_args), "",
     "more sbatch long options, written out in full, split at blanks, passed as they are (no shell), e.g. "
     "\"--qos=long --mem=4G\"; only resource, scheduling, mail and environment options (README)"},
    {"slurm-dustdemd", OT_PATH, 0, 0, C(exec.dustdemd), "", "absolute path of dustdemd on the nodes (default: this program)"},
    {"slurm-max-jobs", OT_INT, 1, 100000, C(exec.max_jobs), "1000", "jobs handed to Slurm at once"},
    {"slurm-poll", OT_SECONDS, 0.1, 3600, C(exec.poll), "10", "seconds between looks at squeue and the runs' progress"},
    {"slurm-retries", OT_INT, 0, 1000, C(exec.retries), "3",
     "Slurm jobs of one job that may end without a result and without progress before it fails"},
    {"slurm-signal-margin", OT_SECONDS, 10, 86400, C(exec.signal_margin), "300",
     "seconds before the time limit at which Slurm sends USR1 (the run checkpoints, the job requeues itself)"},
    {"slurm-rate", OT_NUMBER, 1, 1e12, C(exec.rate), "3e6",
     "particle-steps per second per CPU, for slurm-time auto (docs/performance.md)"},
    {"engines", OT_TEXT, 0, 0, C(engines), "cpu",
     "engines jobs may ask for with the scene key \"engine\", comma-separated: cpu, cuda (a GPU), gpu-host"},
};

#define N_OPTS (sizeof opts / sizeof opts[0])

static const opt_def *find_opt(const char *name, size_t len)
{
    for (size_t i = 0; i < N_OPTS; i++)
        if (strlen(opts[i].name) == len && strncmp(opts[i].name, name, len) == 0)
            return &opts[i];
    return NULL;
}

/* Sets one option from text; -1 with err when the value is bad. */
static int set_opt(serve_config *cfg, const opt_def *o, const char *val, char *err, size_t errlen)
{
    char *at = (char *)cfg + o->off;
    switch (o->type) {
    case OT_PATH:
    case OT_TEXT:
        if (strlen(val) >= o->size) {
            snprintf(err, errlen, "%s is too long (at most %zu bytes)", o->name, o->size - 1);
            return -1;
        }
        memcpy(at, val, strlen(val) + 1);
        return 0;
    case OT_KEEP: {
        final_policy p;
        if (!final_policy_parse(val, &p)) {
            snprintf(err, errlen, "keep-finished must be snapshot, checkpoint or all, got '%s'", val);
            return -1;
        }
        snprintf(at, o->size, "%s", val);
        return 0;
    }
    case OT_LEVEL: {
        log_level l;
        if (!log_level_parse(val, &l)) {
            snprintf(err, errlen, "log-level must be error, warning, notice, info or debug, got '%s'", val);
            return -1;
        }
        snprintf(at, o->size, "%s", val);
        return 0;
    }
    case OT_INT:
    case OT_NUMBER:
    case OT_SECONDS: {
        char *end = NULL;
        errno = 0;
        double v = strtod(val, &end);
        bool whole = o->type == OT_SECONDS || v == floor(v);
        if (errno != 0 || end == val || *end != '\0' || !isfinite(v) || !whole || v < o->min || v > o->max) {
            snprintf(err, errlen, "%s must be %s in [%g, %g], got '%s'", o->name,
                     o->type == OT_INT ? "an integer" : o->type == OT_NUMBER ? "a number" : "a number of seconds",
                     o->min, o->max, val);
            return -1;
        }
        if (o->type == OT_INT) {
            int iv = (int)v;
            memcpy(at, &iv, sizeof iv);
        } else {
            memcpy(at, &v, sizeof v);
        }
        return 0;
    }
    }
    return -1;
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
        const opt_def *o = find_opt(a, (size_t)(ke - a));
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
static int parse_engines(serve_config *cfg, char *err, size_t errlen)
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

static int parse_args(int argc, char **argv, serve_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    char err[1024];
    for (size_t i = 0; i < N_OPTS; i++)
        if (opts[i].dflt[0] != '\0' || opts[i].type == OT_PATH)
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
        const opt_def *o = find_opt(name, nlen);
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

/* ----------------------------------------------------- server and routes */

/* The envelope of a request (frames up to its body), kept to reply later. */
typedef struct route {
    int n;
    size_t len[ROUTE_MAX];
    unsigned char data[ROUTE_MAX][ROUTE_FRAME_MAX];
    char req[PROTO_REQ_ID_MAX + 1];
} route;

typedef struct waiter {
    route r;
    proto_op op;
    bool existing; /* submit, campaign_submit: it existed before this request */
    struct waiter *next;
} waiter;

typedef struct server {
    serve_config cfg;
    void *ctx, *router;
    curve_zap *zap;
    events *ev;
    store *st;
    executor *wk;              /* where the jobs run: local workers or Slurm (executor.h) */
    jobs jobs;
    campaigns camps;
    job **slot_job;
    int sigfd, lock_fd;
    bool stopping, done;
    int exit_code;
    double t_start, stop_deadline, next_status, next_extend, next_purge;
    size_t store_inflight;
    uint64_t requests, bad_requests;
    uint64_t dropped_replies; /* to peers with SERVE_SNDHWM replies unread */
} server;

/* sd_notify(3) without libsystemd: one datagram to $NOTIFY_SOCKET (a no-op
 * when it is unset, as in tests and under Slurm). */
static void notify_systemd(const char *state)
{
    const char *path = getenv("NOTIFY_SOCKET");
    if (path == NULL || (path[0] != '/' && path[0] != '@') || strlen(path) >= sizeof(((struct sockaddr_un *)0)->sun_path))
        return;
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0)
        return;
    struct sockaddr_un sa;
    memset(&sa, 0, sizeof sa);
    sa.sun_family = AF_UNIX;
    size_t n = strlen(path);
    memcpy(sa.sun_path, path, n);
    if (sa.sun_path[0] == '@')
        sa.sun_path[0] = '\0';
    sendto(fd, state, strlen(state), MSG_NOSIGNAL, (struct sockaddr *)&sa,
           (socklen_t)(offsetof(struct sockaddr_un, sun_path) + n));
    close(fd);
}

static void send_reply(server *s, const route *r, proto_msg *reply)
{
    memcpy(reply->req, r->req, sizeof reply->req);
    char err[512];
    size_t len = 0;
    char *text = proto_encode(reply, &len, err, sizeof err);
    if (text == NULL) {
        log_msg(LOG_LEVEL_ERROR, "cannot encode a %s reply: %s", proto_op_name(reply->op), err);
        proto_msg_error(reply, PROTO_E_INTERNAL, "the daemon could not encode its reply: %s", err);
        text = proto_encode(reply, &len, err, sizeof err);
    }
    static const char last_resort[] =
        "{\"v\":1,\"op\":\"error\",\"ok\":false,\"error\":{\"code\":\"internal\",\"message\":\"out of memory\"}}";
    const char *body = text != NULL ? text : last_resort;
    if (text == NULL)
        len = sizeof last_resort - 1;
    bool sent = true;
    for (int i = 0; i < r->n && sent; i++)
        sent = zmq_send(s->router, r->data[i], r->len[i], ZMQ_SNDMORE | ZMQ_DONTWAIT) >= 0;
    if (sent)
        sent = zmq_send(s->router, body, len, ZMQ_DONTWAIT) >= 0;
    if (!sent) {
        int e = zmq_errno();
        if (e == EAGAIN) {
            /* the peer has SERVE_SNDHWM replies unread: said at 1, 10, 100, ... drops */
            uint64_t n = ++s->dropped_replies;
            uint64_t p = 1;
            while (p <= n / 10)
                p *= 10;
            log_msg(n == p ? LOG_LEVEL_WARNING : LOG_LEVEL_DEBUG,
                    "a %s reply was dropped: its client has %d replies unread (%" PRIu64 " dropped so far)",
                    proto_op_name(reply->op), SERVE_SNDHWM, n);
        } else {
            log_msg(LOG_LEVEL_DEBUG, "a %s reply was dropped: %s", proto_op_name(reply->op), zmq_strerror(e));
        }
    }
    free(text);
}

static void reply_error(server *s, const route *r, proto_error_code code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void reply_error(server *s, const route *r, proto_error_code code, const char *fmt, ...)
{
    char msg[PROTO_TEXT_MAX + 1];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_ERROR, true);
    proto_msg_error(&m, code, "%s", msg);
    send_reply(s, r, &m);
    proto_msg_free(&m);
}

static waiter *waiter_new(const route *r, proto_op op, bool existing)
{
    waiter *w = calloc(1, sizeof *w);
    if (w != NULL) {
        w->r = *r;
        w->op = op;
        w->existing = existing;
    }
    return w;
}

static void waiters_free(waiter *w)
{
    while (w != NULL) {
        waiter *next = w->next;
        free(w);
        w = next;
    }
}

/* --------------------------------------------------------- job helpers */

/* Copies a worker's snapshot into the job's status. */
static void apply_progress(job *j, const job_progress *p)
{
    if (!p->built)
        return;
    proto_job_status *st = &j->st;
    st->n_particles = p->n_particles;
    st->step = p->step;
    st->max_steps = p->max_steps;
    st->time = p->time;
    if (p->max_time > 0)
        st->max_time = p->max_time;
    double f = st->max_time > 0 ? st->time / st->max_time : 0.0;
    st->fraction = f < 0 ? 0 : (f > 1 ? 1 : f);
    st->steps_per_s = p->steps_per_s;
    st->eta_s = p->eta_s;
    st->decidable_step = p->decidable_step;
    st->decidable_time = p->decidable_time;
    st->eta_decidable_s = p->eta_decidable_s;
    st->contacts = p->contacts;
    st->n_largest = p->n_largest;
    if (p->checkpoint_step != PROTO_NONE) {
        st->checkpoint_step = p->checkpoint_step;
        st->checkpoint_time = p->checkpoint_time;
    }
    st->resumed_step = p->resumed_step;
    st->wall_seconds = p->wall_seconds;
    if (p->note[0] != '\0')
        snprintf(st->message, sizeof st->message, "%s", p->note);
}

static void refresh(server *s, job *j)
{
    job_progress p;
    if (j->slot >= 0 && executor_progress(s->wk, j->slot, &p))
        apply_progress(j, &p);
}

/* Queues a status.json write (with an optional waiter and log line). */
static void write_status(server *s, job *j, waiter *w, const char *log_line)
{
    char err[512];
    char *text = jobs_status_json(j, err, sizeof err);
    store_task *t = text != NULL ? store_task_new(STORE_WRITE_STATUS, j->dir, j->st.job) : NULL;
    if (t == NULL) {
        log_msg(LOG_LEVEL_ERROR, "job=%s cannot write its status: %s", j->st.job, text == NULL ? err : "out of memory");
        free(text);
        if (w != NULL)
            reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not save the job's status");
        waiters_free(w);
        return;
    }
    t->status_json = text;
    t->log_line = log_line != NULL ? strdup(log_line) : NULL;
    t->waiters = w;
    if (j->creating != NULL)
        store_promote(s->st, j->creating); /* its folder first, and soon (store.h) */
    j->tasks++;
    store_push(s->st, t);
    s->store_inflight++;
}

static void start_job(server *s, int slot, job *j)
{
    worker_job wj;
    memset(&wj, 0, sizeof wj);
    snprintf(wj.job, sizeof wj.job, "%s", j->st.job);
    snprintf(wj.dir, sizeof wj.dir, "%s", j->dir);
    wj.scene = j->scene;
    wj.run = j->run;
    wj.threads = s->cfg.threads_per_job;
    wj.resume = j->resume;
    wj.checkpoint_every_s = s->cfg.checkpoint_every;
    wj.checkpoint_keep = s->cfg.checkpoint_keep;
    wj.wall_before = j->st.wall_seconds;
    final_policy_parse(s->cfg.keep_finished, &wj.keep_finished);
    wj.max_particles = s->cfg.max_particles;
    char err[256];
    if (executor_start(s->wk, slot, &wj, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "job=%s cannot start: %s", j->st.job, err);
        return;
    }
    j->slot = slot;
    s->slot_job[slot] = j;
    j->resume = true; /* from now on a restart looks for checkpoints */
    j->st.state = PROTO_STATE_RUNNING;
    if (isnan(j->st.started))
        j->st.started = progress_unix_now();
    j->st.message[0] = '\0';
    char line[128];
    snprintf(line, sizeof line, "job=%s running (%s executor, slot %d)", j->st.job, executor_kind(s->wk), slot);
    log_msg(LOG_LEVEL_INFO, "%s", line);
    write_status(s, j, NULL, line);
}

static void schedule(server *s)
{
    if (s->stopping)
        return;
    for (int i = 0; i < executor_count(s->wk); i++) {
        if (s->slot_job[i] != NULL)
            continue;
        job *j = jobs_next(&s->jobs);
        if (j == NULL)
            return;
        start_job(s, i, j);
        if (j->slot < 0)
            return; /* could not start: try again at the next tick */
    }
}

/* ------------------------------------------------------------ handlers */

static void on_ping(server *s, const route *r)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_PING, true);
    snprintf(m.version, sizeof m.version, "%s", DUST_VERSION);
    m.uptime = progress_now() - s->t_start;
    m.workers = executor_count(s->wk);
    m.threads_per_job = s->cfg.threads_per_job;
    m.running = (int64_t)jobs_count(&s->jobs, PROTO_STATE_RUNNING);
    m.queued = (int64_t)jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    m.jobs_total = (int64_t)s->jobs.n;
    m.max_queued = s->cfg.max_queued;
    m.max_particles = s->cfg.max_particles;
    send_reply(s, r, &m);
}

static void reply_submit(server *s, const route *r, const job *j, bool existing)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_SUBMIT, true);
    snprintf(m.job, sizeof m.job, "%s", j->st.job);
    m.existing = existing;
    m.state = j->st.state;
    send_reply(s, r, &m);
}

/* 12 characters of [a-z0-9] from the kernel's random source. */
static void new_job_id(const jobs *js, char *id, size_t cap)
{
    do
        jobs_random_token(id, cap < 13 ? cap : 13);
    while (jobs_find(js, id) != NULL);
}

/* Creates a queued job: in the table at once, its folder through the store
 * (it is scheduled once that is on disk).  Takes scene_json (freed on
 * failure); w (may be NULL) is answered when the folder is written; a
 * campaign job names its campaign, so that the campaign learns of it too.
 * NULL with err on failure. */
/* Whether jobs here may ask for engine e (--engines). */
static bool engine_served(const server *s, dust_engine e)
{
    return (unsigned)e < 32 && (s->cfg.engine_mask & (1u << e)) != 0;
}

static job *create_job(server *s, const char *id, const dust_scene *scene, char *scene_json, const char *name,
                       int64_t priority, double submitted, waiter *w, const char *campaign_id, const char *note,
                       char *err, size_t errlen)
{
    proto_run_options run = proto_run_options_default();
    dust_scene check, resolved = *scene;
    if (proto_scene_parse_run(scene_json, strlen(scene_json), &check, &run, err, errlen) != DUST_OK ||
        dust_scene_resolve(&resolved, err, errlen) != DUST_OK) {
        free(scene_json);
        return NULL;
    }
    char *scene_copy = strdup(scene_json);
    store_task *t = scene_copy != NULL ? store_task_new(STORE_CREATE_JOB, "", id) : NULL;
    job *j = t != NULL ? jobs_add(&s->jobs, id, scene, scene_json, &run) : NULL;
    if (j == NULL) {
        free(scene_copy);
        store_task_free(t);
        free(scene_json);
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    snprintf(j->st.name, sizeof j->st.name, "%s", name);
    j->st.priority = priority;
    j->st.submitted = submitted;
    /* unknown (0) until the job runs when its target is read from a file (dust_scene_resolve) */
    j->st.max_time = isfinite(resolved.stop.max_time) ? resolved.stop.max_time : 0.0;
    j->st.state = PROTO_STATE_QUEUED;
    j->st.n_particles = PROTO_NONE;
    t->status_json = jobs_status_json(j, err, errlen);
    if (t->status_json == NULL) {
        log_msg(LOG_LEVEL_ERROR, "job=%s cannot encode its status: %s", id, err);
        store_task_free(t);
        jobs_remove(&s->jobs, j);
        free(scene_copy);
        snprintf(err, errlen, "the daemon could not encode the job's status");
        return NULL;
    }
    snprintf(t->dir, sizeof t->dir, "%s", j->dir);
    snprintf(t->campaign, sizeof t->campaign, "%s", campaign_id);
    t->scene_json = scene_copy;
    char line[PROTO_NAME_MAX + 256];
    snprintf(line, sizeof line, "job=%s submitted (name '%s', priority %" PRId64 ", %s)", id, j->st.name,
             j->st.priority, note);
    t->log_line = strdup(line);
    t->waiters = w;
    j->creating = t;
    j->tasks++;
    if (campaign_id[0] != '\0')
        store_push_bulk(s->st, t); /* a campaign's folders: behind every other write (store.h) */
    else
        store_push(s->st, t);
    s->store_inflight++;
    return j;
}

/* Cancels a queued or running job; w (may be NULL) is answered once its
 * status is written. */
static void cancel_job(server *s, job *j, waiter *w)
{
    refresh(s, j);
    if (j->slot >= 0)
        executor_cancel(s->wk, j->slot);
    else /* queued: slurm still cancels a Slurm job of it (left running while the daemon was down) */
        executor_forget(s->wk, j->st.job, j->dir);
    j->st.state = PROTO_STATE_CANCELLED;
    j->st.finished = progress_unix_now();
    j->st.steps_per_s = NAN;
    j->st.eta_s = NAN;
    j->st.eta_decidable_s = NAN;
    snprintf(j->st.message, sizeof j->st.message, "cancelled at step %" PRId64, j->st.step);
    char line[128];
    snprintf(line, sizeof line, "job=%s cancelled at step %" PRId64, j->st.job, j->st.step);
    log_msg(LOG_LEVEL_INFO, "%s", line);
    write_status(s, j, w, line);
}

/* The particles a "job" remnant brings, from what this server knows of the
 * source job: its N once built (a final state has the N it started with),
 * for "select": "largest" the N_lar of a done job; NaN when unknown (the
 * run checks N once built, particles_check_limit). */
static double remnant_n(const server *s, const dust_aggregate_params *p)
{
    const job *src = p->job[0] != '\0' ? jobs_find(&s->jobs, p->job) : NULL;
    if (src == NULL || src->st.n_particles <= 0)
        return NAN;
    if (p->select != DUST_SELECT_LARGEST)
        return (double)src->st.n_particles;
    if (src->st.state == PROTO_STATE_DONE && src->st.n_largest > 0 && src->st.n_largest <= src->st.n_particles)
        return (double)src->st.n_largest;
    return NAN;
}

/* The submit-time particle estimate, "job" remnants included. */
static double submit_estimate(const server *s, const dust_scene *sc)
{
    double file_n[2] = {NAN, NAN};
    for (int k = 0; sc->kind == DUST_SETUP_COLLISION && k < 2; k++) {
        const dust_aggregate_params *p = dust_scene_aggregate(sc, k);
        if (dust_aggregate_needs_file(p))
            file_n[k] = remnant_n(s, p);
    }
    return dust_scene_particle_estimate_files(sc, file_n);
}

static void on_submit(server *s, const route *r, proto_msg *req)
{
    if (s->stopping) {
        reply_error(s, r, PROTO_E_SHUTTING_DOWN, "the daemon is stopping and takes no new jobs; submit again later");
        return;
    }
    char id[PROTO_JOB_ID_MAX + 1];
    if (req->job[0] != '\0')
        snprintf(id, sizeof id, "%s", req->job);
    else
        new_job_id(&s->jobs, id, sizeof id);

    job *j = jobs_find(&s->jobs, id);
    if (j != NULL) {
        if (j->scene_json == NULL || req->scene_json == NULL || strcmp(j->scene_json, req->scene_json) != 0) {
            reply_error(s, r, PROTO_E_CONFLICT, "job id '%s' is taken by another scene", id);
            return;
        }
        if (j->creating != NULL) {
            waiter *w = waiter_new(r, PROTO_OP_SUBMIT, true);
            if (w == NULL) {
                reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
                return;
            }
            w->next = j->creating->waiters;
            j->creating->waiters = w;
            store_promote(s->st, j->creating); /* a run of a campaign being written: answer soon */
            return;
        }
        reply_submit(s, r, j, true);
        return;
    }
    size_t queued = jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    if (queued >= (size_t)s->cfg.max_queued) {
        reply_error(s, r, PROTO_E_LIMIT, "the queue is full: %zu jobs are queued (max-queued %d)", queued,
                    s->cfg.max_queued);
        return;
    }
    char err[PROTO_TEXT_MAX];
    /* the server reads no file a scene names, whatever runs the job */
    if (particles_refuse_paths(&req->scene, err, sizeof err) != 0) {
        reply_error(s, r, PROTO_E_INVALID_SCENE, "scene refused: %s", err);
        return;
    }
    double est = submit_estimate(s, &req->scene);
    if (est > (double)s->cfg.max_particles) {
        reply_error(s, r, PROTO_E_LIMIT, "the scene has about %.0f particles, more than this daemon's limit of %d "
                                         "(max-particles)", est, s->cfg.max_particles);
        return;
    }
    dust_scene resolved = req->scene;
    dust_status ds = dust_scene_resolve(&resolved, err, sizeof err);
    if (ds != DUST_OK) {
        reply_error(s, r, PROTO_E_INVALID_SCENE, "scene refused (%s): %s", dust_strerror(ds), err);
        return;
    }
    if (!engine_served(s, resolved.engine)) {
        reply_error(s, r, PROTO_E_INVALID_SCENE,
                    "engine: the scene asks for the %s engine, but this server runs only: %s (dustdemd serve "
                    "--engines)",
                    dust_engine_name(resolved.engine), s->cfg.engines);
        return;
    }
    if (req->scene_json == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "the daemon could not re-read the scene");
        return;
    }
    waiter *w = waiter_new(r, PROTO_OP_SUBMIT, false);
    if (w == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    char *scene_json = req->scene_json;
    req->scene_json = NULL; /* the job owns it now */
    char extra[64];
    snprintf(extra, sizeof extra, "about %.0f particles", est);
    if (create_job(s, id, &req->scene, scene_json, req->name, req->priority, progress_unix_now(), w, "", extra, err,
                   sizeof err) == NULL) {
        free(w);
        reply_error(s, r, PROTO_E_INTERNAL, "%s", err);
    }
}

static void on_status(server *s, const route *r, const proto_msg *req)
{
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_STATUS, true);
    if (req->job[0] != '\0') {
        job *j = jobs_find(&s->jobs, req->job);
        if (j == NULL) {
            reply_error(s, r, PROTO_E_NOT_FOUND, "no job '%s'", req->job);
            return;
        }
        refresh(s, j);
        m.jobs = &j->st;
        m.n_jobs = 1;
        send_reply(s, r, &m);
        return;
    }
    size_t n = s->jobs.n < PROTO_MAX_JOBS ? s->jobs.n : PROTO_MAX_JOBS;
    proto_job_status *all = calloc(n + 1, sizeof *all);
    if (all == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    for (size_t k = 0; k < n; k++) {
        job *j = s->jobs.v[s->jobs.n - 1 - k];
        refresh(s, j);
        all[k] = j->st;
    }
    m.jobs = all;
    m.n_jobs = n;
    m.more = (int64_t)(s->jobs.n - n);
    send_reply(s, r, &m);
    free(all);
}

static void on_list(server *s, const route *r, const proto_msg *req)
{
    size_t cap = (size_t)req->limit;
    proto_job_status *sel = calloc(cap + 1, sizeof *sel);
    if (sel == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    size_t n = 0, matched = 0, plen = strlen(req->name_prefix);
    for (size_t k = 0; k < s->jobs.n; k++) {
        job *j = s->jobs.v[s->jobs.n - 1 - k];
        if (req->states != 0 && !(req->states & (1u << j->st.state)))
            continue;
        if (plen > 0 && strncmp(j->st.name, req->name_prefix, plen) != 0)
            continue;
        matched++;
        if (n < cap) {
            refresh(s, j);
            sel[n++] = j->st;
        }
    }
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_LIST, true);
    m.jobs = sel;
    m.n_jobs = n;
    m.more = (int64_t)(matched - n);
    send_reply(s, r, &m);
    free(sel);
}

static void on_result(server *s, const route *r, const proto_msg *req)
{
    job *j = jobs_find(&s->jobs, req->job);
    if (j == NULL) {
        reply_error(s, r, PROTO_E_NOT_FOUND, "no job '%s'", req->job);
        return;
    }
    refresh(s, j);
    switch (j->st.state) {
    case PROTO_STATE_QUEUED:
    case PROTO_STATE_RUNNING:
        reply_error(s, r, PROTO_E_NOT_FINISHED, "job '%s' is %s (step %" PRId64 ", %.1f%% of the maximum time)",
                    j->st.job, proto_state_name(j->st.state), j->st.step, 100.0 * j->st.fraction);
        return;
    case PROTO_STATE_FAILED:
        reply_error(s, r, PROTO_E_CONFLICT, "job '%s' failed: %s", j->st.job, j->st.message);
        return;
    case PROTO_STATE_CANCELLED:
        reply_error(s, r, PROTO_E_CONFLICT, "job '%s' was cancelled", j->st.job);
        return;
    case PROTO_STATE_DONE:
    case PROTO_STATE_COUNT:
        break;
    }
    store_task *t = store_task_new(STORE_READ_RESULT, j->dir, j->st.job);
    waiter *w = waiter_new(r, PROTO_OP_RESULT, false);
    if (t == NULL || w == NULL) {
        store_task_free(t);
        free(w);
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    t->want_diagnostics = req->diagnostics;
    t->waiters = w;
    j->tasks++;
    store_push(s->st, t);
    s->store_inflight++;
}

static void on_cancel(server *s, const route *r, const proto_msg *req)
{
    job *j = jobs_find(&s->jobs, req->job);
    if (j == NULL) {
        reply_error(s, r, PROTO_E_NOT_FOUND, "no job '%s'", req->job);
        return;
    }
    proto_msg m;
    switch (j->st.state) {
    case PROTO_STATE_CANCELLED:
        proto_msg_init(&m, PROTO_OP_CANCEL, true);
        snprintf(m.job, sizeof m.job, "%s", j->st.job);
        m.state = j->st.state;
        send_reply(s, r, &m);
        return;
    case PROTO_STATE_DONE:
    case PROTO_STATE_FAILED:
        reply_error(s, r, PROTO_E_CONFLICT, "job '%s' has already ended (%s)", j->st.job,
                    proto_state_name(j->st.state));
        return;
    case PROTO_STATE_QUEUED:
    case PROTO_STATE_RUNNING:
    case PROTO_STATE_COUNT:
        break;
    }
    waiter *w = waiter_new(r, PROTO_OP_CANCEL, false);
    if (w == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    cancel_job(s, j, w);
}

/* ----------------------------------------------------------- campaigns */

/* Answers the requests that waited for a campaign's store tasks. */
static void campaign_reply(server *s, campaign *c)
{
    waiter *ws = c->waiters;
    c->waiters = NULL;
    for (waiter *w = ws; w != NULL; w = w->next) {
        if (c->error[0] != '\0') {
            if (w->op == PROTO_OP_CAMPAIGN_CANCEL)
                reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not store campaign '%s': %s (its jobs are "
                                                        "cancelled; cancel it again to record the cancel)",
                            c->def->name, c->error);
            else
                reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not store campaign '%s': %s (submit it "
                                                        "again to finish)",
                            c->def->name, c->error);
            continue;
        }
        proto_msg m;
        proto_msg_init(&m, w->op, true);
        snprintf(m.campaign, sizeof m.campaign, "%s", c->def->name);
        m.state = campaigns_state(c);
        m.existing = w->existing;
        m.n_campaign_runs = (int64_t)c->def->n_runs;
        for (size_t i = 0; i < c->def->n_runs; i++)
            m.cancelled += campaigns_run_state(c, i) == PROTO_STATE_CANCELLED;
        send_reply(s, &w->r, &m);
    }
    waiters_free(ws);
}

/* A campaign file (campaign.json, state.json) through the store. */
static void write_campaign_file(server *s, campaign *c, const char *name, char *data)
{
    store_task *t = data != NULL ? store_task_new(STORE_WRITE_FILE, c->dir, c->def->name) : NULL;
    if (t == NULL) {
        free(data);
        if (c->error[0] == '\0')
            snprintf(c->error, sizeof c->error, "out of memory writing %s", name);
        return;
    }
    snprintf(t->file_name, sizeof t->file_name, "%s", name);
    snprintf(t->campaign, sizeof t->campaign, "%s", c->def->name);
    t->data = data;
    c->pending++;
    store_push(s->st, t);
    s->store_inflight++;
}

/* campaign.json and state.json of a new campaign (again after a failure). */
static void store_campaign(server *s, campaign *c)
{
    size_t tl = strlen(c->def->text);
    char *text = malloc(tl + 2);
    if (text != NULL) {
        memcpy(text, c->def->text, tl);
        memcpy(text + tl, "\n", 2);
    }
    write_campaign_file(s, c, "campaign.json", text);
    write_campaign_file(s, c, "state.json", campaigns_state_json(c));
    c->stored = c->error[0] == '\0'; /* confirmed, or undone, when the writes end */
}

/* "size-study p07 r2: radius_over_r1=30 relative_velocity=1.2589" (a label). */
static void run_name(const campaign *c, size_t i, char *buf, size_t cap)
{
    const proto_campaign_run *r = &c->def->runs[i];
    size_t n = (size_t)snprintf(buf, cap, "%s p%zu r%u:", c->def->name, r->point, r->run);
    for (size_t k = 0; k < c->def->n_keys && n < cap; k++) {
        const char *path = c->def->keys[k].path, *dot = strrchr(path, '.');
        double v = proto_campaign_number(c->def, r->point, k);
        char num[40];
        const char *text = isnan(v) ? proto_campaign_value(c->def, r->point, k)
                                    : proto_json_format_double(num, sizeof num, v);
        int w = snprintf(buf + n, cap - n, " %s=%s", dot ? dot + 1 : path, text);
        n += w > 0 ? (size_t)w : 0;
    }
}

/* Ties or creates the job of every run that has none (all at submission;
 * only the missing ones on a repeated submit or after a restart).  The
 * reply to a submit does not wait for the job folders: once campaign.json
 * is on disk the campaign is safe, since a restart creates the jobs still
 * missing from it (recover_campaigns); a job folder that cannot be written
 * is logged and its run waits for that.  The folders go to the store's
 * bulk lane (create_job), written in groups behind every other write. */
static void ensure_jobs(server *s, campaign *c)
{
    /* in the order the runs are to run (round, then cost): each job is
     * scheduled as soon as its folder is written, so the first written must
     * be the first due */
    if (c->create_order == NULL) {
        c->create_order = campaigns_order(c);
        c->create_at = c->create_made = 0;
        if (c->create_order == NULL) {
            if (c->error[0] == '\0')
                snprintf(c->error, sizeof c->error, "out of memory");
            return;
        }
    }
    /* a chunk per call, so that a campaign of 10 000 runs does not hold the loop for seconds: the loop
     * calls again at once (more_jobs) until every run has its job */
    size_t made = 0;
    while (c->create_at < c->def->n_runs && made < SERVE_CREATE_CHUNK && !c->cancelled && !s->stopping) {
        size_t i = c->create_order[c->create_at++];
        if (c->jobs[i] != NULL)
            continue;
        const proto_campaign_run *r = &c->def->runs[i];
        job *j = jobs_find(&s->jobs, r->id);
        if (j != NULL) {
            if (j->scene_json != NULL && strcmp(j->scene_json, r->scene_json) == 0)
                campaigns_tie(c, i, j);
            else
                log_msg(LOG_LEVEL_WARNING, "campaign=%s: job %s holds another scene; the run has no job",
                        c->def->name, r->id);
            continue;
        }
        char name[PROTO_NAME_MAX + 1], err[PROTO_TEXT_MAX], note[96];
        run_name(c, i, name, sizeof name);
        snprintf(note, sizeof note, "campaign %s, run %zu of %zu", c->def->name, i + 1, c->def->n_runs);
        char *text = strdup(r->scene_json);
        j = text != NULL ? create_job(s, r->id, &r->scene, text, name, c->priority, c->submitted, NULL, c->def->name,
                                      note, err, sizeof err)
                         : NULL;
        made++;
        if (j == NULL) {
            if (c->error[0] == '\0')
                snprintf(c->error, sizeof c->error, "job %s: %.400s", r->id, text != NULL ? err : "out of memory");
            continue;
        }
        campaigns_tie(c, i, j);
        c->create_made++;
    }
    if (c->create_at < c->def->n_runs && !c->cancelled && !s->stopping)
        return; /* more at the next turn of the loop */
    /* the pass is over (or cut short: a cancel, a stop; a restart creates what is missing) */
    free(c->create_order);
    c->create_order = NULL;
    if (c->create_made > 0)
        log_msg(LOG_LEVEL_INFO, "campaign=%s: %zu job%s created", c->def->name, c->create_made,
                c->create_made == 1 ? "" : "s");
}

/* Goes on creating the jobs of campaigns that still lack some (a chunk
 * each); whether any is left for the next turn. */
static bool more_jobs(server *s)
{
    bool left = false;
    for (size_t i = 0; i < s->camps.n; i++) {
        campaign *c = s->camps.v[i];
        if (c->create_order == NULL)
            continue;
        ensure_jobs(s, c);
        left |= c->create_order != NULL;
    }
    return left;
}

/* Asks the store for the numbers of a done campaign job's result. */
static void read_summary(server *s, job *j)
{
    store_task *t = store_task_new(STORE_READ_RESULT, j->dir, j->st.job);
    if (t == NULL)
        return;
    snprintf(t->campaign, sizeof t->campaign, "%s", j->campaign->def->name);
    j->tasks++;
    store_push(s->st, t);
    s->store_inflight++;
}

static void on_campaign_submit(server *s, const route *r, proto_msg *req)
{
    if (s->stopping) {
        reply_error(s, r, PROTO_E_SHUTTING_DOWN, "the daemon is stopping and takes no new campaigns; submit again later");
        return;
    }
    proto_campaign *def = req->definition;
    campaign *c = campaigns_find(&s->camps, def->name);
    if (c != NULL) {
        if (strcmp(c->def->text, def->text) != 0) {
            reply_error(s, r, PROTO_E_CONFLICT, "campaign '%s' exists with another definition; submit this one "
                                                "under another name",
                        def->name);
            return;
        }
        waiter *w = waiter_new(r, PROTO_OP_CAMPAIGN_SUBMIT, true);
        if (w == NULL) {
            reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
            return;
        }
        w->next = c->waiters;
        c->waiters = w;
        if (c->pending == 0) {
            c->error[0] = '\0';
            if (!c->stored)
                store_campaign(s, c);
            if (!c->cancelled)
                ensure_jobs(s, c);
            if (c->pending == 0)
                campaign_reply(s, c);
        }
        return;
    }
    /* every check before anything is created */
    size_t fresh = 0;
    for (size_t i = 0; i < def->n_runs; i++) {
        const proto_campaign_run *run = &def->runs[i];
        job *j = jobs_find(&s->jobs, run->id);
        if (j != NULL && (j->scene_json == NULL || strcmp(j->scene_json, run->scene_json) != 0)) {
            reply_error(s, r, PROTO_E_CONFLICT, "job id '%s' (run %zu of the campaign) is taken by another scene",
                        run->id, i);
            return;
        }
        fresh += j == NULL;
        if (!engine_served(s, run->scene.engine)) {
            reply_error(s, r, PROTO_E_INVALID_SCENE,
                        "run %s: engine: the scene asks for the %s engine, but this server runs only: %s (dustdemd "
                        "serve --engines)",
                        run->id, dust_engine_name(run->scene.engine), s->cfg.engines);
            return;
        }
        char perr[PROTO_TEXT_MAX];
        if (particles_refuse_paths(&run->scene, perr, sizeof perr) != 0) {
            reply_error(s, r, PROTO_E_INVALID_SCENE, "run %s (run %zu of the campaign): scene refused: %s", run->id, i,
                        perr);
            return;
        }
        double est = submit_estimate(s, &run->scene);
        if (est > (double)s->cfg.max_particles) {
            reply_error(s, r, PROTO_E_LIMIT, "run %s has about %.0f particles, more than this daemon's limit of %d "
                                             "(max-particles)",
                        run->id, est, s->cfg.max_particles);
            return;
        }
    }
    size_t queued = jobs_count(&s->jobs, PROTO_STATE_QUEUED);
    if (queued + fresh > (size_t)s->cfg.max_queued) {
        reply_error(s, r, PROTO_E_LIMIT, "the campaign's %zu new jobs would make %zu queued, more than max-queued %d",
                    fresh, queued + fresh, s->cfg.max_queued);
        return;
    }
    waiter *w = waiter_new(r, PROTO_OP_CAMPAIGN_SUBMIT, false);
    req->definition = NULL; /* the campaign owns it now (or campaigns_add destroyed it) */
    c = w != NULL ? campaigns_add(&s->camps, def, progress_unix_now(), req->priority) : NULL;
    if (c == NULL) {
        if (w == NULL)
            proto_campaign_destroy(&def);
        free(w);
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    c->waiters = w;
    store_campaign(s, c);
    ensure_jobs(s, c);
    log_msg(LOG_LEVEL_NOTICE, "campaign=%s submitted: %zu runs (%zu points x %zu), priority %" PRId64, c->def->name,
            c->def->n_runs, c->def->n_points, c->def->runs_per_point, c->priority);
    if (c->pending == 0)
        campaign_reply(s, c);
}

static void on_campaign_status(server *s, const route *r, const proto_msg *req)
{
    campaign *c = campaigns_find(&s->camps, req->campaign);
    if (c == NULL) {
        reply_error(s, r, PROTO_E_NOT_FOUND, "no campaign '%s'", req->campaign);
        return;
    }
    for (size_t i = 0; i < c->def->n_runs; i++)
        if (c->jobs[i] != NULL)
            refresh(s, c->jobs[i]);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_CAMPAIGN_STATUS, true);
    if (campaigns_status(c, &s->jobs, executor_count(s->wk), &m) != 0) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    snprintf(m.campaign, sizeof m.campaign, "%s", c->def->name);
    m.state = campaigns_state(c);
    m.submitted = c->submitted;
    m.definition = c->def; /* lent: sent as its canonical text */
    send_reply(s, r, &m);
    m.definition = NULL;
    proto_msg_free(&m);
}

static void on_campaign_list(server *s, const route *r)
{
    proto_campaign_summary *all = calloc(s->camps.n + 1, sizeof *all);
    if (all == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    size_t n = s->camps.n < PROTO_MAX_JOBS ? s->camps.n : PROTO_MAX_JOBS;
    for (size_t k = 0; k < n; k++)
        campaigns_summary(s->camps.v[s->camps.n - 1 - k], &all[k]);
    proto_msg m;
    proto_msg_init(&m, PROTO_OP_CAMPAIGN_LIST, true);
    m.campaigns = all;
    m.n_campaigns = n;
    send_reply(s, r, &m);
    proto_msg_free(&m);
}

static void on_campaign_cancel(server *s, const route *r, const proto_msg *req)
{
    campaign *c = campaigns_find(&s->camps, req->campaign);
    if (c == NULL) {
        reply_error(s, r, PROTO_E_NOT_FOUND, "no campaign '%s'", req->campaign);
        return;
    }
    if (!c->cancelled && campaigns_state(c) == PROTO_STATE_DONE) {
        reply_error(s, r, PROTO_E_CONFLICT, "campaign '%s' has already ended (every run done, failed or cancelled)",
                    c->def->name);
        return;
    }
    waiter *w = waiter_new(r, PROTO_OP_CAMPAIGN_CANCEL, false);
    if (w == NULL) {
        reply_error(s, r, PROTO_E_INTERNAL, "out of memory");
        return;
    }
    w->next = c->waiters;
    c->waiters = w;
    /* state.json first: the reply waits for it alone, and a restart cancels again whatever job of a
     * cancelled campaign is still queued (recover_campaigns), so the jobs' own status files may follow.
     * A new store forgets the error of the last one (the reply tells of this one's); a campaign whose
     * last write failed (not stored) is written whole again, so a retried cancel records itself. */
    bool first = !c->cancelled;
    c->cancelled = true;
    if (c->pending == 0)
        c->error[0] = '\0';
    if (!c->stored)
        store_campaign(s, c);
    else if (first)
        write_campaign_file(s, c, "state.json", campaigns_state_json(c));
    size_t n = 0;
    for (size_t i = 0; i < c->def->n_runs; i++) {
        job *j = c->jobs[i];
        if (j != NULL && (j->st.state == PROTO_STATE_QUEUED || j->st.state == PROTO_STATE_RUNNING)) {
            cancel_job(s, j, NULL);
            n++;
        }
    }
    if (first || n > 0)
        log_msg(LOG_LEVEL_NOTICE, "campaign=%s cancelled: %zu job(s) stopped or dequeued", c->def->name, n);
    if (c->pending == 0)
        campaign_reply(s, c);
}

/* What a finished store task means for its campaign. */
static void campaign_task_done(server *s, const store_task *t)
{
    campaign *c = campaigns_find(&s->camps, t->campaign);
    if (c == NULL)
        return;
    if (t->op == STORE_READ_RESULT) {
        job *j = jobs_find(&s->jobs, t->job);
        if (t->rc == 0 && j != NULL && j->campaign == c) {
            campaign_result *res = &c->results[j->run_index];
            res->known = true;
            res->n_largest = t->summary.n_largest;
            res->f_gro = t->summary.f_gro;
            snprintf(res->outcome, sizeof res->outcome, "%s", t->summary.outcome);
        } else if (t->rc != 0) {
            log_msg(LOG_LEVEL_WARNING, "campaign=%s: the result of %s cannot be read: %s", c->def->name, t->job,
                    t->err);
        }
        return;
    }
    if (t->op == STORE_CREATE_JOB) {
        job *j = jobs_find(&s->jobs, t->job);
        if (t->rc != 0 && j != NULL) {
            campaigns_untie(j);
            log_msg(LOG_LEVEL_ERROR, "campaign=%s: job %s not created (%s); submit the campaign again, or restart "
                                     "the daemon, to create it",
                    c->def->name, t->job, t->err);
        }
        return;
    }
    if (t->op != STORE_WRITE_FILE && t->op != STORE_WRITE_STATUS)
        return;
    if (t->rc != 0) {
        c->stored = false;
        if (c->error[0] == '\0')
            snprintf(c->error, sizeof c->error, "%s", t->err);
    }
    if (c->pending > 0 && --c->pending == 0)
        campaign_reply(s, c);
}

/* ----------------------------------------------------- receiving */

/* Reads one message (all its frames) from the router and answers it. */
static bool handle_one(server *s)
{
    zmq_msg_t frames[FRAMES_KEPT];
    int kept = 0, total = 0;
    bool more = true;
    while (more) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, s->router, ZMQ_DONTWAIT) < 0) {
            zmq_msg_close(&m);
            if (total == 0)
                return false; /* nothing waiting */
            break;            /* cannot happen: the frames of a message arrive together */
        }
        more = zmq_msg_more(&m) != 0;
        total++;
        if (kept < FRAMES_KEPT)
            frames[kept++] = m;
        else
            zmq_msg_close(&m);
    }

    /* The envelope: the identity, and up to the first empty frame if any. */
    route r;
    memset(&r, 0, sizeof r);
    int body_at = 1;
    for (int i = 1; i < kept; i++)
        if (zmq_msg_size(&frames[i]) == 0) {
            body_at = i + 1;
            break;
        }
    if (body_at > ROUTE_MAX)
        body_at = 1;
    for (int i = 0; i < body_at; i++)
        if (zmq_msg_size(&frames[i]) > ROUTE_FRAME_MAX)
            body_at = 1;
    for (int i = 0; i < body_at && i < kept; i++) {
        r.len[i] = zmq_msg_size(&frames[i]);
        memcpy(r.data[i], zmq_msg_data(&frames[i]), r.len[i]);
        r.n++;
    }
    int bodies = total - body_at;
    s->requests++;

    if (bodies != 1) {
        s->bad_requests++;
        if (bodies == 0)
            reply_error(s, &r, PROTO_E_BAD_REQUEST, "empty request: a request is one frame holding a JSON object");
        else
            reply_error(s, &r, PROTO_E_BAD_REQUEST, "a request is one frame, got %d frames after the envelope",
                        bodies);
    } else {
        const zmq_msg_t *body = &frames[body_at];
        proto_msg req;
        char err[PROTO_TEXT_MAX];
        proto_status ps = proto_decode(zmq_msg_data((zmq_msg_t *)body), zmq_msg_size((zmq_msg_t *)body), false,
                                       &req, err, sizeof err);
        memcpy(r.req, req.req, sizeof r.req);
        if (ps != PROTO_OK) {
            s->bad_requests++;
            log_msg(LOG_LEVEL_DEBUG, "bad request (%zu bytes): %s", zmq_msg_size((zmq_msg_t *)body), err);
            reply_error(s, &r, proto_status_code(ps), "%s", err);
        } else {
            switch (req.op) {
            case PROTO_OP_PING:
                on_ping(s, &r);
                break;
            case PROTO_OP_SUBMIT:
                on_submit(s, &r, &req);
                break;
            case PROTO_OP_STATUS:
                on_status(s, &r, &req);
                break;
            case PROTO_OP_RESULT:
                on_result(s, &r, &req);
                break;
            case PROTO_OP_CANCEL:
                on_cancel(s, &r, &req);
                break;
            case PROTO_OP_LIST:
                on_list(s, &r, &req);
                break;
            case PROTO_OP_CAMPAIGN_SUBMIT:
                on_campaign_submit(s, &r, &req);
                break;
            case PROTO_OP_CAMPAIGN_STATUS:
                on_campaign_status(s, &r, &req);
                break;
            case PROTO_OP_CAMPAIGN_LIST:
                on_campaign_list(s, &r);
                break;
            case PROTO_OP_CAMPAIGN_CANCEL:
                on_campaign_cancel(s, &r, &req);
                break;
            case PROTO_OP_ERROR:
            case PROTO_OP_COUNT:
                reply_error(s, &r, PROTO_E_UNKNOWN_OP, "not a request");
                break;
            }
        }
        proto_msg_free(&req);
    }
    for (int i = 0; i < kept; i++)
        zmq_msg_close(&frames[i]);
    return true;
}

/* --------------------------------------------------------- events */

static void on_store_done(server *s, store_task *t)
{
    s->store_inflight--;
    if (t->campaign[0] != '\0')
        campaign_task_done(s, t);
    waiter *ws = t->waiters;
    t->waiters = NULL;
    job *j = t->op != STORE_ARCHIVE_JOB ? jobs_find(&s->jobs, t->job) : NULL;
    if (j != NULL && j->tasks > 0)
        j->tasks--;
    switch (t->op) {
    case STORE_ARCHIVE_JOB:
        if (t->rc == 0)
            log_msg(LOG_LEVEL_INFO, "job=%s purged: archived in %s", t->job, t->archive_dir);
        else
            log_msg(LOG_LEVEL_ERROR, "job=%s purged from the table, but its folder stays (a restart purges it "
                                     "again): %s", t->job, t->err);
        break;
    case STORE_WRITE_FILE:
        if (t->rc != 0)
            log_msg(LOG_LEVEL_ERROR, "%s/%s: %s", t->dir, t->file_name, t->err);
        break;
    case STORE_CREATE_JOB:
        if (j != NULL)
            j->creating = NULL;
        if (t->rc == 0 && j != NULL) {
            j->persisted = true;
            log_msg(LOG_LEVEL_INFO, "%s", t->log_line != NULL ? t->log_line : "job submitted");
            for (waiter *w = ws; w != NULL; w = w->next)
                reply_submit(s, &w->r, j, w->existing);
            schedule(s);
        } else {
            for (waiter *w = ws; w != NULL; w = w->next)
                reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not store the job: %s", t->err);
            if (j != NULL && j->slot < 0) {
                campaigns_untie(j);
                jobs_remove(&s->jobs, j);
            }
        }
        break;
    case STORE_WRITE_STATUS:
        for (waiter *w = ws; w != NULL; w = w->next) {
            if (t->rc != 0) {
                reply_error(s, &w->r, PROTO_E_INTERNAL, "the daemon could not save the job's status: %s", t->err);
            } else if (j == NULL) {
                reply_error(s, &w->r, PROTO_E_NOT_FOUND, "no job '%s'", t->job);
            } else {
                proto_msg m;
                proto_msg_init(&m, w->op, true);
                snprintf(m.job, sizeof m.job, "%s", j->st.job);
                m.state = j->st.state;
                send_reply(s, &w->r, &m);
            }
        }
        break;
    case STORE_READ_RESULT:
        for (waiter *w = ws; w != NULL; w = w->next) {
            if (t->rc != 0) {
                reply_error(s, &w->r, PROTO_E_INTERNAL, "cannot read the result of job '%s': %s", t->job, t->err);
                continue;
            }
            proto_msg m;
            proto_msg_init(&m, PROTO_OP_RESULT, true);
            snprintf(m.job, sizeof m.job, "%s", t->job);
            m.result_json = t->result_json;
            m.diagnostics_csv = t->diagnostics_csv;
            send_reply(s, &w->r, &m);
            m.result_json = NULL;
            m.diagnostics_csv = NULL;
        }
        break;
    }
    waiters_free(ws);
    store_task_free(t);
}

static void on_worker_end(server *s, const event *ev)
{
    job *j = NULL;
    if (ev->slot >= 0 && ev->slot < executor_count(s->wk)) {
        j = s->slot_job[ev->slot];
        s->slot_job[ev->slot] = NULL;
    }
    if (j == NULL || strcmp(j->st.job, ev->job) != 0)
        j = jobs_find(&s->jobs, ev->job);
    if (j == NULL)
        return;
    j->slot = -1;
    apply_progress(j, &ev->progress);
    j->st.steps_per_s = NAN;
    j->st.eta_s = NAN;
    j->st.eta_decidable_s = NAN;
    bool cancelled = j->st.state == PROTO_STATE_CANCELLED;
    char line[PROTO_TEXT_MAX + PROTO_JOB_ID_MAX + 128];
    switch (ev->end) {
    case WORKER_DONE:
        /* A done end has its result on disk: it wins over a cancel that
         * reached the run after it had finished (the cancel came too late). */
        j->st.state = PROTO_STATE_DONE;
        j->st.finished = progress_unix_now();
        snprintf(j->st.message, sizeof j->st.message, "%.*s%s", cancelled ? PROTO_TEXT_MAX - 64 : PROTO_TEXT_MAX,
                 ev->message, cancelled ? " (cancel too late: the run had already finished)" : "");
        snprintf(line, sizeof line, "job=%s done: %s%s", j->st.job, ev->message,
                 cancelled ? " (the cancel came too late: the run had finished; its result stands)" : "");
        if (cancelled)
            log_msg(LOG_LEVEL_NOTICE, "%s", line);
        break;
    case WORKER_FAILED:
        if (!cancelled) {
            j->st.state = PROTO_STATE_FAILED;
            j->st.finished = progress_unix_now();
            snprintf(j->st.message, sizeof j->st.message, "%s", ev->message);
        }
        snprintf(line, sizeof line, "job=%s failed: %s", j->st.job, ev->message);
        break;
    case WORKER_CANCELLED:
        snprintf(line, sizeof line, "job=%s stopped: %s", j->st.job, ev->message);
        break;
    case WORKER_STOPPED:
        if (!cancelled) {
            j->st.state = PROTO_STATE_QUEUED;
            snprintf(j->st.message, sizeof j->st.message, "%s", ev->message);
        }
        j->resume = true;
        snprintf(line, sizeof line, "job=%s %s", j->st.job, ev->message);
        break;
    }
    log_msg(LOG_LEVEL_DEBUG, "%s", line); /* the worker has logged it (daemon log and job.log) */
    write_status(s, j, NULL, NULL);
    if (j->campaign != NULL && j->st.state == PROTO_STATE_DONE)
        read_summary(s, j);
    schedule(s);
}

static void on_events(server *s)
{
    event *list = events_pop_all(s->ev);
    while (list != NULL) {
        event *ev = list;
        list = ev->next;
        switch (ev->kind) {
        case EV_STORE:
            on_store_done(s, ev->task);
            break;
        case EV_CHECKPOINT: {
            job *j = jobs_find(&s->jobs, ev->job);
            if (j != NULL) {
                apply_progress(j, &ev->progress);
                write_status(s, j, NULL, NULL);
            }
            break;
        }
        case EV_WORKER_END:
            on_worker_end(s, ev);
            break;
        }
        events_free(ev);
    }
}

/* --------------------------------------------------------- signals, cron */

static size_t running_count(const server *s)
{
    size_t n = 0;
    for (int i = 0; i < executor_count(s->wk); i++)
        n += s->slot_job[i] != NULL;
    return n;
}

static void begin_stop(server *s, const char *why)
{
    s->stopping = true;
    s->stop_deadline = progress_now() + s->cfg.stop_timeout;
    size_t n = running_count(s);
    for (int i = 0; i < executor_count(s->wk); i++)
        if (s->slot_job[i] != NULL)
            executor_stop(s->wk, i);
    log_msg(LOG_LEVEL_NOTICE, "%s: stopping; %zu running job%s checkpoint and stop (at most %g s)", why, n,
            n == 1 ? "" : "s", s->cfg.stop_timeout);
    notify_systemd("STOPPING=1\nSTATUS=checkpointing running jobs");
}

static void on_signal(server *s)
{
    struct signalfd_siginfo si;
    while (read(s->sigfd, &si, sizeof si) == (ssize_t)sizeof si) {
        int sig = (int)si.ssi_signo;
        if (sig == SIGTERM || sig == SIGINT) {
            if (!s->stopping) {
                begin_stop(s, sig == SIGTERM ? "SIGTERM" : "SIGINT");
            } else {
                log_msg(LOG_LEVEL_WARNING, "second %s while stopping: exiting now; running jobs resume from "
                                           "their previous checkpoint", sig == SIGTERM ? "SIGTERM" : "SIGINT");
                s->done = true;
                s->exit_code = DUSTDEMD_EXIT_SYSTEM;
            }
        } else if (sig == SIGUSR1) {
            log_msg(LOG_LEVEL_NOTICE, "SIGUSR1: checkpointing %zu running job(s)", running_count(s));
            for (int i = 0; i < executor_count(s->wk); i++)
                if (s->slot_job[i] != NULL)
                    executor_checkpoint(s->wk, i);
        } else if (sig == SIGHUP) {
            log_msg(LOG_LEVEL_NOTICE, "SIGHUP: nothing to reload (allowed CURVE keys are read at each connection)");
        }
    }
}

/* ------------------------------------------------------------ retention */

static bool finished_state(proto_job_state st)
{
    return st == PROTO_STATE_DONE || st == PROTO_STATE_FAILED || st == PROTO_STATE_CANCELLED;
}

/* When a job finished, for retention: its finish time, else (a status file
 * without one) its submission. */
static double finished_at(const job *j)
{
    return isfinite(j->st.finished) ? j->st.finished : j->st.submitted;
}

static int by_finished(const void *a, const void *b)
{
    const job *x = *(job *const *)a, *y = *(job *const *)b;
    double fx = finished_at(x), fy = finished_at(y);
    if (fx != fy)
        return fx < fy ? -1 : 1;
    return strcmp(x->st.job, y->st.job);
}

/* Purges the finished jobs beyond --retain-finished-count or older than
 * --retain-finished-seconds: out of the table now, their folders moved to
 * STATE/archive/<id>/ by the store (a restart no longer loads them).  A job
 * of a campaign is never purged (its campaign's status, report and restart
 * read it), nor one with a store task in flight (a status write, a result
 * read) or still on a worker: those go at a later pass. */
static void purge_finished(server *s)
{
    if (s->cfg.retain_count <= 0 && !(s->cfg.retain_seconds > 0))
        return;
    size_t n = 0;
    for (size_t i = 0; i < s->jobs.n; i++)
        n += finished_state(s->jobs.v[i]->st.state) && s->jobs.v[i]->campaign == NULL;
    size_t over = s->cfg.retain_count > 0 && n > (size_t)s->cfg.retain_count ? n - (size_t)s->cfg.retain_count : 0;
    double now = progress_unix_now(), cutoff = s->cfg.retain_seconds > 0 ? now - s->cfg.retain_seconds : -INFINITY;
    job **fin = NULL;
    if (over > 0) { /* the longest finished first */
        fin = malloc((n + 1) * sizeof *fin);
        if (fin == NULL) {
            log_msg(LOG_LEVEL_WARNING, "retention: out of memory; trying again later");
            return;
        }
        size_t k = 0;
        for (size_t i = 0; i < s->jobs.n; i++)
            if (finished_state(s->jobs.v[i]->st.state) && s->jobs.v[i]->campaign == NULL)
                fin[k++] = s->jobs.v[i];
        qsort(fin, n, sizeof *fin, by_finished);
        for (size_t k2 = 0; k2 < over; k2++)
            fin[k2]->doomed = true; /* wanted; whether it can go now is looked at below */
    }
    size_t purged = 0, busy = 0;
    for (size_t i = 0; i < s->jobs.n; i++) {
        job *j = s->jobs.v[i];
        bool want = j->doomed || (finished_state(j->st.state) && j->campaign == NULL && finished_at(j) < cutoff);
        j->doomed = false;
        if (!want || j->campaign != NULL || !finished_state(j->st.state))
            continue;
        if (j->slot >= 0 || j->tasks > 0 || j->creating != NULL || !j->persisted) {
            busy++;
            continue;
        }
        store_task *t = store_task_new(STORE_ARCHIVE_JOB, j->dir, j->st.job);
        if (t == NULL)
            break;
        size_t need = strlen(s->cfg.state) + strlen(j->st.job) + 16;
        t->archive_dir = malloc(need);
        if (t->archive_dir == NULL) {
            store_task_free(t);
            break;
        }
        snprintf(t->archive_dir, need, "%s/archive/%s", s->cfg.state, j->st.job);
        store_push(s->st, t);
        s->store_inflight++;
        if (j->st.state == PROTO_STATE_CANCELLED)
            executor_forget(s->wk, j->st.job, j->dir);
        log_msg(LOG_LEVEL_DEBUG, "job=%s purged (%s, finished %.0f s ago)", j->st.job, proto_state_name(j->st.state),
                now - finished_at(j));
        j->doomed = true;
        purged++;
    }
    free(fin);
    if (purged > 0) {
        jobs_remove_marked(&s->jobs);
        log_msg(LOG_LEVEL_INFO, "retention: %zu finished job(s) purged to %s/archive%s", purged, s->cfg.state,
                busy > 0 ? " (more once their writes end)" : "");
    }
}

static void cron(server *s)
{
    double now = progress_now();
    if (now >= s->next_purge) {
        s->next_purge = now + 1.0;
        purge_finished(s);
    }
    if (now >= s->next_status) {
        s->next_status = now + s->cfg.status_every;
        for (int i = 0; i < executor_count(s->wk); i++) {
            job *j = s->slot_job[i];
            if (j != NULL && j->st.state == PROTO_STATE_RUNNING) {
                refresh(s, j);
                write_status(s, j, NULL, NULL);
            }
        }
        schedule(s);
    }
    if (!s->stopping)
        return;
    if (running_count(s) == 0 && s->store_inflight == 0) {
        log_msg(LOG_LEVEL_NOTICE, "stopped cleanly (%" PRIu64 " requests served, %" PRIu64 " refused)", s->requests,
                s->bad_requests);
        s->done = true;
        s->exit_code = DUSTDEMD_EXIT_OK;
    } else if (now >= s->stop_deadline) {
        log_msg(LOG_LEVEL_ERROR, "stop timeout (%g s): exiting with %zu job(s) still running; they resume from "
                                 "their previous checkpoint", s->cfg.stop_timeout, running_count(s));
        s->done = true;
        s->exit_code = DUSTDEMD_EXIT_SYSTEM;
    } else if (now >= s->next_extend) {
        s->next_extend = now + 5.0;
        char msg[96];
        snprintf(msg, sizeof msg, "EXTEND_TIMEOUT_USEC=%.0f", 1e6 * (s->stop_deadline - now + 10.0));
        notify_systemd(msg);
    }
}

/* --------------------------------------------------------- start-up */

static int setup_signals(server *s)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    sigaddset(&set, SIGUSR1);
    /* Blocked here, before any thread exists, so every thread inherits it
     * and the signals only ever arrive through the signalfd. */
    if (pthread_sigmask(SIG_BLOCK, &set, NULL) != 0)
        return -1;
    signal(SIGPIPE, SIG_IGN);
    s->sigfd = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
    return s->sigfd < 0 ? -1 : 0;
}

static int open_socket(server *s, char *err, size_t errlen)
{
    s->router = zmq_socket(s->ctx, ZMQ_ROUTER);
    if (s->router == NULL) {
        snprintf(err, errlen, "cannot create the socket: %s", zmq_strerror(zmq_errno()));
        return -1;
    }
    int linger = 1000, hwm = SERVE_SNDHWM, mandatory = 1;
    int64_t maxmsg = SERVE_MAX_SOCKET_MSG;
    zmq_setsockopt(s->router, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s->router, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    /* A peer that does not read its replies holds at most SERVE_SNDHWM of them here; with
     * ROUTER_MANDATORY a send to a full (or gone) peer fails at once (the sends are ZMQ_DONTWAIT)
     * and the reply is dropped, so such a peer neither grows the daemon nor stalls it. */
    if (zmq_setsockopt(s->router, ZMQ_SNDHWM, &hwm, sizeof hwm) != 0 ||
        zmq_setsockopt(s->router, ZMQ_ROUTER_MANDATORY, &mandatory, sizeof mandatory) != 0) {
        snprintf(err, errlen, "cannot set the socket's send limits: %s", zmq_strerror(zmq_errno()));
        return -1;
    }
    if (s->cfg.curve_secret[0] != '\0') {
        char secret[CURVE_KEY_LEN + 1];
        if (curve_read_key(s->cfg.curve_secret, secret, err, errlen) != 0)
            return -1;
        int rc = curve_server_setup(s->router, secret, err, errlen);
        memset(secret, 0, sizeof secret);
        if (rc != 0)
            return -1;
    }
    if (zmq_bind(s->router, s->cfg.bind) != 0) {
        snprintf(err, errlen, "cannot bind %.900s: %s", s->cfg.bind, zmq_strerror(zmq_errno()));
        return -1;
    }
    char ep[1024];
    size_t eplen = sizeof ep;
    if (zmq_getsockopt(s->router, ZMQ_LAST_ENDPOINT, ep, &eplen) != 0)
        snprintf(ep, sizeof ep, "%s", s->cfg.bind);
    char line[1100];
    int n = snprintf(line, sizeof line, "%s\n", ep);
    char werr[512];
    if (files_write_atomic(s->cfg.state, "endpoint", line, (size_t)n, werr, sizeof werr) != 0)
        log_msg(LOG_LEVEL_WARNING, "cannot record the endpoint: %s", werr);
    log_msg(LOG_LEVEL_NOTICE, "listening on %s%s", ep, s->cfg.curve_secret[0] ? " (CURVE)" : "");
    return 0;
}

static void log_recovery(server *s, size_t loaded)
{
    log_msg(LOG_LEVEL_NOTICE, "state %s: %zu job(s): %zu queued, %zu done, %zu failed, %zu cancelled", s->cfg.state,
            loaded, jobs_count(&s->jobs, PROTO_STATE_QUEUED), jobs_count(&s->jobs, PROTO_STATE_DONE),
            jobs_count(&s->jobs, PROTO_STATE_FAILED), jobs_count(&s->jobs, PROTO_STATE_CANCELLED));
}

static void teardown(server *s, bool join_workers)
{
    if (s->router != NULL)
        zmq_close(s->router);
    curve_zap_stop(&s->zap);
    if (join_workers) {
        executor_destroy(&s->wk);
        store_destroy(&s->st);
        if (s->ev != NULL) {
            event *list = events_pop_all(s->ev);
            while (list != NULL) {
                event *next = list->next;
                if (list->kind == EV_STORE) {
                    waiters_free(list->task->waiters);
                    store_task_free(list->task);
                }
                events_free(list);
                list = next;
            }
            events_destroy(&s->ev);
        }
        if (s->ctx != NULL)
            zmq_ctx_term(s->ctx);
        campaigns_free(&s->camps);
        jobs_free(&s->jobs);
        free(s->slot_job);
    }
    if (s->sigfd >= 0)
        close(s->sigfd);
    if (s->lock_fd >= 0)
        close(s->lock_fd);
}

/* A done job still holding checkpoints its policy drops (a crash between its
 * result and their removal) loses them now (final.h). */
static void apply_keep_finished(server *s)
{
    final_policy p = FINAL_SNAPSHOT;
    final_policy_parse(s->cfg.keep_finished, &p);
    for (size_t i = 0; i < s->jobs.n; i++) {
        job *j = s->jobs.v[i];
        char err[512];
        int removed = 0;
        if (j->st.state == PROTO_STATE_DONE && final_prune(j->dir, p, &removed, err, sizeof err) != 0)
            log_msg(LOG_LEVEL_WARNING, "job=%s: %s", j->st.job, err);
        else if (removed > 0)
            log_msg(LOG_LEVEL_INFO, "job=%s: %d checkpoint(s) of the finished job removed (keep-finished %s)",
                    j->st.job, removed, final_policy_name(p));
    }
}

/* After a restart: the jobs campaigns still lack are created, those of
 * cancelled campaigns still queued are cancelled, and the results of done
 * jobs read for the status. */
static void recover_campaigns(server *s)
{
    for (size_t i = 0; i < s->camps.n; i++) {
        campaign *c = s->camps.v[i];
        if (!c->cancelled)
            ensure_jobs(s, c);
        for (size_t k = 0; c->cancelled && k < c->def->n_runs; k++)
            if (c->jobs[k] != NULL && c->jobs[k]->st.state == PROTO_STATE_QUEUED)
                cancel_job(s, c->jobs[k], NULL); /* cancelled before its status file was written */
        for (size_t k = 0; k < c->def->n_runs; k++)
            if (c->jobs[k] != NULL && c->jobs[k]->st.state == PROTO_STATE_DONE)
                read_summary(s, c->jobs[k]);
    }
}

int serve_main(int argc, char **argv)
{
    /* ---- prolog */
    server sv;
    memset(&sv, 0, sizeof sv);
    server *s = &sv;
    s->sigfd = s->lock_fd = -1;
    int rc = parse_args(argc, argv, &s->cfg);
    if (rc < 0)
        return DUSTDEMD_EXIT_OK;
    if (rc != DUSTDEMD_EXIT_OK)
        return rc;
    log_level level = LOG_LEVEL_INFO;
    log_level_parse(s->cfg.log_level, &level);
    log_init("dustdemd", level);
    s->t_start = progress_now();

    char err[1024];
    if (parse_engines(&s->cfg, err, sizeof err) != 0 || store_hold_check(err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (hold_check(err, sizeof err) != 0) { /* parsed here, before the worker threads read it */
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (!curve_endpoint_is_local(s->cfg.bind) && s->cfg.curve_secret[0] == '\0') {
        log_msg(LOG_LEVEL_ERROR, "refusing to listen on %s without CURVE: give --curve-secret FILE and "
                                 "--curve-clients DIR (see the README), or bind to 127.0.0.1 or ipc://",
                s->cfg.bind);
        return DUSTDEMD_EXIT_USAGE;
    }
    if (setup_signals(s) != 0) {
        log_msg(LOG_LEVEL_ERROR, "cannot set up signal handling: %s", strerror(errno));
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (files_mkdir_p(s->cfg.state, err, sizeof err) != 0 || files_lock_dir(s->cfg.state, &s->lock_fd, err,
                                                                             sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    char abs_state[PATH_MAX];
    if (realpath(s->cfg.state, abs_state) != NULL && strlen(abs_state) < sizeof s->cfg.state)
        snprintf(s->cfg.state, sizeof s->cfg.state, "%s", abs_state); /* job folders by absolute path (Slurm) */
    if (jobs_init(&s->jobs, s->cfg.state, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    size_t loaded = jobs_load(&s->jobs);
    log_recovery(s, loaded);
    apply_keep_finished(s);
    if (campaigns_init(&s->camps, s->cfg.state, err, sizeof err) != 0) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    size_t camps = campaigns_load(&s->camps, &s->jobs);
    if (camps > 0)
        log_msg(LOG_LEVEL_NOTICE, "state %s: %zu campaign(s)", s->cfg.state, camps);

    s->ctx = zmq_ctx_new();
    /* the executor before the socket: a daemon that cannot reach Slurm never listens */
    if ((s->ev = events_new(err, sizeof err)) == NULL ||
        (s->wk = executor_new(&s->cfg.exec, s->cfg.workers, s->cfg.state, s->ev, err, sizeof err)) == NULL) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    for (size_t i = 0; i < s->jobs.n; i++)
        if (s->jobs.v[i]->st.state == PROTO_STATE_CANCELLED)
            executor_forget(s->wk, s->jobs.v[i]->st.job, s->jobs.v[i]->dir); /* cancelled while nobody watched */
    s->slot_job = calloc((size_t)executor_count(s->wk), sizeof *s->slot_job);
    if (s->ctx == NULL || s->slot_job == NULL) {
        log_msg(LOG_LEVEL_ERROR, "cannot create the ZeroMQ context");
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (s->cfg.curve_secret[0] != '\0' && (s->zap = curve_zap_start(s->ctx, s->cfg.curve_clients, err, sizeof err)) ==
                                              NULL) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    if (open_socket(s, err, sizeof err) != 0 || (s->st = store_new(s->ev, s->cfg.state, err, sizeof err)) == NULL) {
        log_msg(LOG_LEVEL_ERROR, "%s", err);
        teardown(s, true);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    char where[1024];
    executor_describe(s->wk, where, sizeof where);
    log_msg(LOG_LEVEL_NOTICE, "dustdemd %s serving: %s, threads per job %s, max-queued %d, "
                              "max-particles %d, checkpoint every %g s, engines %s",
            DUST_VERSION, where, s->cfg.threads_per_job > 0 ? "fixed" : "auto", s->cfg.max_queued,
            s->cfg.max_particles, s->cfg.checkpoint_every, s->cfg.engines);
    recover_campaigns(s);
    purge_finished(s); /* what the retention drops of the jobs recovered */
    schedule(s);
    notify_systemd("READY=1\nSTATUS=serving");

    /* ---- loop */
    s->next_status = progress_now() + s->cfg.status_every;
    s->next_purge = progress_now() + 1.0;
    bool creating = false; /* a campaign's jobs are still being created: do not sleep in the poll */
    while (!s->done) {
        zmq_pollitem_t items[3] = {
            {s->router, 0, ZMQ_POLLIN, 0},
            {NULL, s->sigfd, ZMQ_POLLIN, 0},
            {NULL, events_fd(s->ev), ZMQ_POLLIN, 0},
        };
        int p = zmq_poll(items, 3, creating ? 0 : SERVE_TICK_MS);
        if (p < 0 && zmq_errno() != EINTR) {
            log_msg(LOG_LEVEL_ERROR, "zmq_poll: %s", zmq_strerror(zmq_errno()));
            s->exit_code = DUSTDEMD_EXIT_SYSTEM;
            break;
        }
        if (items[1].revents & ZMQ_POLLIN)
            on_signal(s);
        if (items[2].revents & ZMQ_POLLIN)
            on_events(s);
        if (items[0].revents & ZMQ_POLLIN)
            for (int k = 0; k < SERVE_BATCH && handle_one(s); k++)
                ;
        creating = more_jobs(s);
        cron(s);
    }

    /* ---- epilog */
    bool clean = running_count(s) == 0 && s->store_inflight == 0;
    rc = s->exit_code;
    teardown(s, clean);
    return rc;
}
