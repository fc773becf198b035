/*
 * hold.c -- DUSTDEM_HOLD parsing and the hold points of a run (hold.h).
 *
 * State is process-global: parsed by the first call (hold_check), then only
 * read, so a program with threads (the server's workers) calls hold_check
 * once before it starts them.
 */
#define _POSIX_C_SOURCE 200809L

#include "hold.h"

#include "files.h"

#include <errno.h>
#include <inttypes.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define HOLD_MAX_SPECS 16
#define HOLD_NAME_MAX 128
#define HOLD_POLL_NS 20000000L /* 20 ms */

typedef struct hold_spec {
    char name[HOLD_NAME_MAX]; /* "" = every run */
    hold_kind kind;
    int64_t step;
} hold_spec;

static struct {
    bool parsed, valid;
    int n;
    hold_spec specs[HOLD_MAX_SPECS];
    char msg[320];
} g_hold;

static int parse_one(const char *s, size_t len, hold_spec *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    const char *slash = memchr(s, '/', len);
    const char *point = s;
    size_t plen = len;
    if (slash != NULL) {
        size_t nlen = (size_t)(slash - s);
        if (nlen == 0 || nlen >= HOLD_NAME_MAX) {
            snprintf(err, errlen, "DUSTDEM_HOLD: '%.*s': NAME must have 1 to %d characters", (int)len, s,
                     HOLD_NAME_MAX - 1);
            return -1;
        }
        for (size_t i = 0; i < nlen; i++) {
            char c = s[i];
            bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                      c == '-' || c == '.';
            if (!ok) {
                snprintf(err, errlen, "DUSTDEM_HOLD: '%.*s': NAME may hold [A-Za-z0-9_.-] only", (int)len, s);
                return -1;
            }
        }
        memcpy(out->name, s, nlen);
        out->name[nlen] = '\0';
        point = slash + 1;
        plen = len - nlen - 1;
    }
    if (plen == 5 && strncmp(point, "start", 5) == 0) {
        out->kind = HOLD_START;
        return 0;
    }
    if (plen == 3 && strncmp(point, "end", 3) == 0) {
        out->kind = HOLD_END;
        return 0;
    }
    if (plen > 5 && strncmp(point, "step:", 5) == 0) {
        char num[32];
        size_t dl = plen - 5;
        if (dl < sizeof num) {
            memcpy(num, point + 5, dl);
            num[dl] = '\0';
            char *end = NULL;
            errno = 0;
            long long v = strtoll(num, &end, 10);
            if (errno == 0 && end != num && *end == '\0' && v >= 1) {
                out->kind = HOLD_STEP;
                out->step = (int64_t)v;
                return 0;
            }
        }
        snprintf(err, errlen, "DUSTDEM_HOLD: '%.*s': step:N needs a positive integer N", (int)len, s);
        return -1;
    }
    snprintf(err, errlen, "DUSTDEM_HOLD: '%.*s': unknown point (step:N, start, end)", (int)len, s);
    return -1;
}

static int parse(const char *spec, char *err, size_t errlen)
{
    const char *p = spec;
    while (*p != '\0') {
        const char *comma = strchr(p, ',');
        size_t len = comma ? (size_t)(comma - p) : strlen(p);
        if (len == 0) {
            snprintf(err, errlen, "DUSTDEM_HOLD='%s': empty SPEC", spec);
            return -1;
        }
        if (g_hold.n == HOLD_MAX_SPECS) {
            snprintf(err, errlen, "DUSTDEM_HOLD='%s': at most %d SPECs", spec, HOLD_MAX_SPECS);
            return -1;
        }
        if (parse_one(p, len, &g_hold.specs[g_hold.n], err, errlen) != 0)
            return -1;
        g_hold.n++;
        p = comma ? comma + 1 : p + len;
    }
    return 0;
}

int hold_check(char *err, size_t errlen)
{
    if (!g_hold.parsed) {
        g_hold.parsed = true;
        g_hold.valid = true;
        g_hold.n = 0;
        const char *spec = getenv("DUSTDEM_HOLD");
        if (spec != NULL && spec[0] != '\0' && parse(spec, g_hold.msg, sizeof g_hold.msg) != 0) {
            g_hold.valid = false;
            g_hold.n = 0;
        }
    }
    if (!g_hold.valid) {
        if (err != NULL && errlen > 0)
            snprintf(err, errlen, "%s", g_hold.msg);
        return -1;
    }
    return 0;
}

/* Whether spec names the run folder dir (its last component). */
static bool names_dir(const hold_spec *h, const char *dir)
{
    if (h->name[0] == '\0')
        return true;
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/')
        len--;
    size_t start = len;
    while (start > 0 && dir[start - 1] != '/')
        start--;
    size_t blen = len - start;
    return blen == strlen(h->name) && strncmp(dir + start, h->name, blen) == 0;
}

int64_t hold_next_step(const char *dir, int64_t step)
{
    hold_check(NULL, 0);
    int64_t best = -1;
    for (int i = 0; i < g_hold.n; i++) {
        const hold_spec *h = &g_hold.specs[i];
        if (h->kind == HOLD_STEP && h->step > step && names_dir(h, dir) && (best < 0 || h->step < best))
            best = h->step;
    }
    return best;
}

int hold_wanted(const char *dir, hold_kind kind, int64_t step)
{
    hold_check(NULL, 0);
    for (int i = 0; i < g_hold.n; i++) {
        const hold_spec *h = &g_hold.specs[i];
        if (h->kind == kind && (kind != HOLD_STEP || h->step == step) && names_dir(h, dir))
            return 1;
    }
    return 0;
}

static int signal_stopped(void *arg)
{
    volatile sig_atomic_t *stop = arg;
    return stop != NULL && *stop != 0;
}

int hold_wait(const char *dir, hold_kind kind, int64_t step, volatile sig_atomic_t *stop, char *err,
              size_t errlen)
{
    return hold_wait_fn(dir, kind, step, signal_stopped, (void *)stop, err, errlen);
}

int hold_wait_fn(const char *dir, hold_kind kind, int64_t step, int (*stopped)(void *), void *arg, char *err,
                 size_t errlen)
{
    char name[64], body[64];
    if (kind == HOLD_STEP)
        snprintf(name, sizeof name, "hold.step-%" PRId64, step);
    else
        snprintf(name, sizeof name, "hold.%s", kind == HOLD_START ? "start" : "end");
    snprintf(body, sizeof body, "%" PRId64 "\n", step);
    if (files_write_atomic(dir, name, body, strlen(body), err, errlen) != 0)
        return -1;
    char *path = files_join(dir, name);
    if (path == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    int rc = 0;
    for (;;) {
        if (stopped != NULL && stopped(arg)) {
            rc = 1;
            break;
        }
        if (access(path, F_OK) != 0 && errno == ENOENT)
            break;
        struct timespec ts = {0, HOLD_POLL_NS};
        nanosleep(&ts, NULL);
    }
    unlink(path);
    free(path);
    return rc;
}
