/*
 * slurm_cmd.h -- the Slurm executor's words with Slurm: the commands
 * (squeue, scontrol, scancel, sbatch) run through proc.h, never a shell,
 * their output parsed; and the job folder's record of its Slurm job,
 * DIR/slurm.json.
 *
 * Only Slurm's client commands are used, no library and no slurmdbd:
 * `squeue -t all` lists pending, running and recently ended jobs (ended
 * ones for the cluster's MinJobAge, 300 s by default); `scontrol show job`
 * adds the exit code and reason of an ended one.  Slurm job ids are kept
 * only when they are of digits (and '_' for array tasks).
 *
 * DIR/slurm.json (written by the server only, atomically):
 *   {"slurm_job_id": "123" | null, "token": "dustdem:<instance>:<id>",
 *    "state": "submitting" | "submitted", "attempt": 2, "strikes": 0,
 *    "step_at_submit": 1200, "submitted": 1797000000.5}
 * "submitting" is written before sbatch runs and "submitted" with the id
 * after, so a daemon killed in between finds the job by its token (sbatch
 * --comment) when it starts again, instead of submitting it twice.
 */
#ifndef DAEMON_SLURM_CMD_H
#define DAEMON_SLURM_CMD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define SLURM_ID_MAX 24
#define SLURM_TOKEN_MAX 160
#define SLURM_RECORD_NAME "slurm.json"
#define SLURM_CMD_TIMEOUT_S 60.0

typedef struct slurm_job_entry {
    char id[SLURM_ID_MAX];
    char state[32];      /* PENDING, RUNNING, COMPLETED, ... */
    char host[64];       /* batch host, or "n/a" */
    char comment[SLURM_TOKEN_MAX];
    char reason[160];
} slurm_job_entry;

typedef struct slurm_listing {
    slurm_job_entry *v;
    size_t n;
} slurm_listing;

/* Every job of user uid (digits) that squeue knows, in every state.  0 or
 * -1 with err (Slurm unreachable: then nothing may be concluded). */
int slurm_list(const char *uid, slurm_listing *out, char *err, size_t errlen);
/* The listing in text (squeue --noheader --format=%A|%T|%B|%k|%r; text is
 * cut up in place); lines that are not of that form are skipped.  0 or -1
 * with err (out of memory). */
int slurm_listing_parse(char *text, slurm_listing *out, char *err, size_t errlen);
void slurm_listing_free(slurm_listing *l);
const slurm_job_entry *slurm_listing_find(const slurm_listing *l, const char *id);
/* The entry of Slurm job id only when its comment is token: a listed job
 * under that id with another comment is not ours (Slurm reuses ids) and
 * counts as not listed.  NULL otherwise. */
const slurm_job_entry *slurm_listing_find_ours(const slurm_listing *l, const char *id, const char *token);

/* A state in which the job will never run again (COMPLETED, FAILED,
 * CANCELLED, TIMEOUT, NODE_FAIL, PREEMPTED, OUT_OF_MEMORY, BOOT_FAIL,
 * DEADLINE); PENDING, RUNNING, COMPLETING, REQUEUED, SUSPENDED ... are not. */
bool slurm_state_terminal(const char *state);

/* What `scontrol show job ID` says (each field "" when absent; comment is
 * the whole rest of its line, uid the digits of UserId=NAME(UID)). */
typedef struct slurm_job_detail {
    char id[SLURM_ID_MAX], state[32], exit_code[16], reason[160], host[64];
    char comment[SLURM_TOKEN_MAX], uid[24];
    int64_t restarts;
} slurm_job_detail;
/* 0 when Slurm knows the job (d filled), 1 when it says there is no such
 * job ("Invalid job id"), -1 with err when scontrol did not answer (then
 * nothing may be concluded). */
int slurm_show(const char *id, slurm_job_detail *d, char *err, size_t errlen);
/* The first job record of scontrol's multi-line output text into d. */
void slurm_show_parse(const char *text, slurm_job_detail *d);

/* scancel ID; 0 or -1 with err. */
int slurm_cancel(const char *id, char *err, size_t errlen);

/* Runs argv (an sbatch --parsable command) and reads the job id.  0, or -1
 * with err; *transient tells a controller that did not answer (try again)
 * from a refusal (the options are wrong).  A submission that timed out may
 * still have been accepted: look for the token before submitting again. */
int slurm_submit(const char *const *argv, char *id, size_t idcap, bool *transient, char *err, size_t errlen);

/* The extra sbatch arguments (--slurm-sbatch-args): buf split at blanks
 * into words[] (pointers into buf, at most cap).  Only an allow-list of
 * sbatch's long options passes, each written out in full (--qos=normal:
 * never an abbreviation, never a short option, which getopt_long would
 * resolve to options the executor sets itself, e.g. --parti= or -Qpzz),
 * with its value after '=' when it takes one.  0, or -1 with err naming
 * the word (nothing of it is used). */
int slurm_sbatch_args_split(char *buf, const char **words, int cap, int *n, char *err, size_t errlen);

/* true when s is a Slurm job id this code accepts ([0-9_], 1..23 chars). */
bool slurm_id_valid(const char *s);

typedef struct slurm_record {
    char job_id[SLURM_ID_MAX];   /* "" before sbatch answered */
    char token[SLURM_TOKEN_MAX];
    bool submitted;
    int attempt, strikes;
    int64_t step_at_submit;      /* newest checkpoint when submitted; -1 none */
    double submitted_at;         /* Unix s */
} slurm_record;

/* 0, 1 when there is no record, -1 with err when it is unreadable. */
int slurm_record_read(const char *dir, slurm_record *r, char *err, size_t errlen);
int slurm_record_write(const char *dir, const slurm_record *r, char *err, size_t errlen);

#endif /* DAEMON_SLURM_CMD_H */
