/*
 * proc.c -- posix_spawnp with captured output and a time limit (proc.h).
 *
 * Layout: the child's set-up (file actions, attributes), the read loop
 * (poll on both pipes until both close or the deadline passes), reaping.
 */
#define _GNU_SOURCE

#include "proc.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "progress.h"

extern char **environ;

static void close_pair(int p[2])
{
    for (int i = 0; i < 2; i++)
        if (p[i] >= 0) {
            close(p[i]);
            p[i] = -1;
        }
}

/* The child: stdin /dev/null, stdout and stderr the pipes' write ends,
 * every signal at its default and none blocked. */
static int child_setup(posix_spawn_file_actions_t *fa, posix_spawnattr_t *at, int out_w, int err_w)
{
    if (posix_spawn_file_actions_init(fa) != 0)
        return -1;
    if (posix_spawnattr_init(at) != 0) {
        posix_spawn_file_actions_destroy(fa);
        return -1;
    }
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    int rc = posix_spawn_file_actions_addopen(fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    rc = rc ? rc : posix_spawn_file_actions_adddup2(fa, out_w, STDOUT_FILENO);
    rc = rc ? rc : posix_spawn_file_actions_adddup2(fa, err_w, STDERR_FILENO);
    rc = rc ? rc : posix_spawnattr_setsigmask(at, &none);
    rc = rc ? rc : posix_spawnattr_setsigdefault(at, &all);
    rc = rc ? rc : posix_spawnattr_setflags(at, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    if (rc != 0) {
        posix_spawn_file_actions_destroy(fa);
        posix_spawnattr_destroy(at);
        errno = rc;
        return -1;
    }
    return 0;
}

/* Appends what fd has to buf (up to cap bytes kept); false at EOF or error. */
static bool drain(int fd, char *buf, size_t cap, size_t *len, bool *truncated)
{
    char chunk[8192];
    ssize_t n = read(fd, chunk, sizeof chunk);
    if (n < 0 && (errno == EINTR || errno == EAGAIN))
        return true;
    if (n <= 0)
        return false;
    size_t take = (size_t)n;
    if (*len + take > cap) {
        take = cap - *len;
        *truncated = true;
    }
    memcpy(buf + *len, chunk, take);
    *len += take;
    return true;
}

int proc_run(const char *const *argv, double timeout_s, size_t max_out, proc_result *res, char *err,
              size_t errlen)
{
    memset(res, 0, sizeof *res);
    res->status = -1;
    int po[2] = {-1, -1}, pe[2] = {-1, -1};
    char *out = malloc(max_out + 1);
    char ebuf[PROC_ERR_MAX];
    size_t elen = 0;
    bool etrunc = false;
    if (out == NULL || pipe2(po, O_CLOEXEC) != 0 || pipe2(pe, O_CLOEXEC) != 0) {
        snprintf(err, errlen, "cannot run %s: %s", argv[0], out == NULL ? "out of memory" : strerror(errno));
        free(out);
        close_pair(po);
        close_pair(pe);
        return -1;
    }
    posix_spawn_file_actions_t fa;
    posix_spawnattr_t at;
    if (child_setup(&fa, &at, po[1], pe[1]) != 0) {
        snprintf(err, errlen, "cannot run %s: %s", argv[0], strerror(errno));
        free(out);
        close_pair(po);
        close_pair(pe);
        return -1;
    }
    pid_t pid;
    int rc = posix_spawnp(&pid, argv[0], &fa, &at, (char *const *)argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&at);
    close(po[1]);
    close(pe[1]);
    po[1] = pe[1] = -1;
    if (rc != 0) {
        snprintf(err, errlen, "cannot run %s: %s", argv[0], strerror(rc));
        free(out);
        close_pair(po);
        close_pair(pe);
        return -1;
    }

    double deadline = progress_now() + timeout_s;
    bool open_o = true, open_e = true;
    size_t olen = 0;
    while (open_o || open_e) {
        double left = deadline - progress_now();
        if (left <= 0) {
            kill(pid, SIGKILL);
            res->timed_out = true;
            break;
        }
        struct pollfd fds[2] = {{open_o ? po[0] : -1, POLLIN, 0}, {open_e ? pe[0] : -1, POLLIN, 0}};
        int ms = left > 1.0 ? 1000 : (int)(left * 1000.0) + 1;
        int n = poll(fds, 2, ms);
        if (n < 0 && errno != EINTR)
            break;
        if (n <= 0)
            continue;
        if (open_o && (fds[0].revents & (POLLIN | POLLHUP | POLLERR)))
            open_o = drain(po[0], out, max_out, &olen, &res->out_truncated);
        if (open_e && (fds[1].revents & (POLLIN | POLLHUP | POLLERR)))
            open_e = drain(pe[0], ebuf, sizeof ebuf - 1, &elen, &etrunc);
    }
    close_pair(po);
    close_pair(pe);
    int ws = 0;
    while (waitpid(pid, &ws, 0) < 0 && errno == EINTR)
        ;
    if (WIFEXITED(ws))
        res->status = WEXITSTATUS(ws);
    else if (WIFSIGNALED(ws))
        res->signal = WTERMSIG(ws);
    out[olen] = '\0';
    res->out = out;
    res->out_len = olen;
    ebuf[elen] = '\0';
    /* one line for messages */
    while (elen > 0 && (ebuf[elen - 1] == '\n' || ebuf[elen - 1] == '\r'))
        ebuf[--elen] = '\0';
    size_t o = 0;
    for (size_t i = 0; i < elen && o + 3 < sizeof res->err; i++) {
        char c = ebuf[i];
        if (c == '\n') {
            res->err[o++] = ';';
            res->err[o++] = ' ';
        } else {
            res->err[o++] = (c >= 32 && c < 127) ? c : '?';
        }
    }
    res->err[o] = '\0';
    return 0;
}

void proc_result_free(proc_result *res)
{
    free(res->out);
    res->out = NULL;
    res->out_len = 0;
}

char *proc_describe(char *buf, size_t cap, const char *what, const proc_result *res)
{
    if (res->timed_out)
        snprintf(buf, cap, "%s took too long and was killed", what);
    else if (res->signal != 0)
        snprintf(buf, cap, "%s was killed by signal %d%s%s", what, res->signal, res->err[0] ? ": " : "", res->err);
    else
        snprintf(buf, cap, "%s exited %d%s%s", what, res->status, res->err[0] ? ": " : "", res->err);
    return buf;
}
