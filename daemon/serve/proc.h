/*
 * proc.h -- running a program with an argument vector and collecting what
 * it prints, with a time limit: how the Slurm executor calls sbatch,
 * squeue, scontrol and scancel.
 *
 * No shell is ever involved: argv goes to posix_spawnp(3) as it is (the
 * program is looked up in PATH), so no byte of any argument is interpreted
 * -- job ids, paths and extra sbatch arguments reach the program exactly.
 * The child starts with the default disposition of every signal and an
 * empty signal mask (the daemon blocks and ignores some; a child must not
 * inherit that), stdin from /dev/null, stdout and stderr into pipes that
 * only it holds (O_CLOEXEC everywhere else), so spawns from two threads
 * never share a pipe.  Past the time limit the child gets SIGKILL.
 */
#ifndef DAEMON_PROC_H
#define DAEMON_PROC_H

#include <stdbool.h>
#include <stddef.h>

#define PROC_ERR_MAX 1024

typedef struct proc_result {
    int status;             /* exit status; -1 when it did not exit normally */
    int signal;             /* the signal that ended it, or 0 */
    bool timed_out;         /* killed at the time limit */
    char *out;              /* stdout, NUL-terminated, malloc'd (NULL when it could not start) */
    size_t out_len;
    bool out_truncated;     /* stdout was longer than max_out; the rest was read and dropped */
    char err[PROC_ERR_MAX]; /* the start of stderr, NUL-terminated, newlines as "; " */
} proc_result;

/* Runs argv[0] (PATH lookup) with argv (NULL-terminated), waits at most
 * timeout_s seconds, keeps at most max_out bytes of stdout.  Returns 0 when
 * the program ran (whatever its exit status: see res), -1 with err when it
 * could not be started (not found, out of memory, no pipes). */
int proc_run(const char *const *argv, double timeout_s, size_t max_out, proc_result *res, char *err,
              size_t errlen);

void proc_result_free(proc_result *res);

/* "sbatch exited 1: sbatch: error: ..." / "... was killed by signal 9" /
 * "... took longer than 60 s" for messages; returns buf. */
char *proc_describe(char *buf, size_t cap, const char *what, const proc_result *res);

#endif /* DAEMON_PROC_H */
