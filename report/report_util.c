/*
 * report_util.c -- what the files of libdustreport share (report_util.h):
 * the text buffer, table numbers and fields, whole-file writes, gnuplot.
 */
#define _GNU_SOURCE /* posix_spawn_file_actions_addchdir_np */

#include "report_util.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "json.h"
#include "scene.h"
#include "watch.h"

extern char **environ;

/* --------------------------------------------------------------- text */

void report_sb_printf(sbuf *b, const char *fmt, ...)
{
    if (b->failed)
        return;
    for (;;) {
        size_t room = b->cap - b->n;
        va_list ap;
        va_start(ap, fmt);
        int w = b->s != NULL ? vsnprintf(b->s + b->n, room, fmt, ap) : -2;
        va_end(ap);
        if (w >= 0 && (size_t)w < room) {
            b->n += (size_t)w;
            return;
        }
        if (w == -1) {
            b->failed = true;
            return;
        }
        size_t need = b->n + (w > 0 ? (size_t)w : 0) + 1;
        size_t cap = b->cap ? 2 * b->cap : 4096;
        while (cap < need)
            cap *= 2;
        char *ns = realloc(b->s, cap);
        if (ns == NULL) {
            b->failed = true;
            return;
        }
        b->s = ns;
        b->cap = cap;
    }
}

/* A double as the shortest text that reads back the same; "" for NaN. */
const char *report_num(char *buf, size_t cap, double v)
{
    if (isnan(v)) {
        snprintf(buf, cap, "%s", "");
        return buf;
    }
    return proto_json_format_double(buf, cap, v);
}

/* A CSV field: as is, or quoted (doubling quotes) when it holds , " or a newline. */
void report_csv_field(sbuf *b, const char *s, bool last)
{
    if (strpbrk(s, ",\"\n\r") == NULL) {
        report_sb_printf(b, "%s%s", s, last ? "\n" : ",");
        return;
    }
    report_sb_printf(b, "\"");
    for (const char *p = s; *p; p++)
        report_sb_printf(b, "%s", *p == '"' ? "\"\"" : (char[2]){*p, '\0'});
    report_sb_printf(b, "\"%s", last ? "\n" : ",");
}

/* The value of key k at point p for a table: a number as the shortest
 * round-trip text, a JSON string without its quotes, anything else as JSON. */
const char *report_value_text(const proto_campaign *c, size_t p, size_t k, char *buf, size_t cap)
{
    double d = proto_campaign_number(c, p, k);
    if (!isnan(d))
        return proto_json_format_double(buf, cap, d);
    const char *t = proto_campaign_value(c, p, k);
    size_t n = strlen(t);
    if (n >= 2 && t[0] == '"' && t[n - 1] == '"' && strchr(t + 1, '"') == t + n - 1 && strchr(t, '\\') == NULL)
        snprintf(buf, cap, "%.*s", (int)(n - 2), t + 1);
    else
        snprintf(buf, cap, "%s", t);
    return buf;
}

/* --------------------------------------------------------------- files */

report_status report_fail(char *err, size_t errlen, report_status st, const char *fmt, ...)
{
    if (err != NULL && errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return st;
}

int report_mkdir_p(const char *dir)
{
    char buf[PATH_MAX];
    if (snprintf(buf, sizeof buf, "%s", dir) >= (int)sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/')
            continue;
        *p = '\0';
        if (mkdir(buf, 0755) != 0 && errno != EEXIST)
            return -1;
        *p = '/';
    }
    if (mkdir(buf, 0755) != 0 && errno != EEXIST)
        return -1;
    struct stat st;
    if (stat(buf, &st) != 0 || !S_ISDIR(st.st_mode)) {
        errno = ENOTDIR;
        return -1;
    }
    return 0;
}

/* dir/name written whole: a temporary file, then a rename. */
report_status report_write_file(const char *dir, const char *name, const sbuf *b, char *err, size_t errlen)
{
    if (b->failed)
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory building %s", name);
    char tmp[PATH_MAX], path[PATH_MAX];
    if (snprintf(tmp, sizeof tmp, "%s/.%s.tmp", dir, name) >= (int)sizeof tmp ||
        snprintf(path, sizeof path, "%s/%s", dir, name) >= (int)sizeof path)
        return report_fail(err, errlen, REPORT_EIO, "the path of %s/%s is too long", dir, name);
    FILE *f = fopen(tmp, "wb");
    if (f == NULL)
        return report_fail(err, errlen, REPORT_EIO, "cannot create %s: %s", tmp, strerror(errno));
    bool ok = (b->n == 0 || fwrite(b->s, 1, b->n, f) == b->n);
    ok = (fclose(f) == 0) && ok;
    if (!ok || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        return report_fail(err, errlen, REPORT_EIO, "cannot write %s: %s", path, strerror(e));
    }
    return REPORT_OK;
}

bool report_json_int(const cJSON *o, const char *key, int64_t *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble != floor(v->valuedouble) ||
        fabs(v->valuedouble) > 9007199254740991.0)
        return false;
    *out = (int64_t)v->valuedouble;
    return true;
}

bool report_json_num(const cJSON *o, const char *key, double *out, bool nullable)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (nullable && cJSON_IsNull(v)) {
        *out = NAN;
        return true;
    }
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
        return false;
    *out = v->valuedouble;
    return true;
}

report_status report_scene_is(const cJSON *scene, const dust_scene *resolved, bool *same, char *err, size_t errlen)
{
    *same = false;
    char *got = proto_json_exact_text(scene, false);
    if (got == NULL)
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory reading a result's scene");
    /* read back by this build and compared by proto_scene_same_run: a key
     * added since the result was written takes its default, as it did then */
    dust_scene sc;
    char perr[256];
    if (proto_scene_parse(got, strlen(got), &sc, perr, sizeof perr) != DUST_OK) {
        free(got);
        return REPORT_OK; /* not a scene this build reads: not the same */
    }
    free(got);
    if (proto_scene_same_run(&sc, resolved, same) != DUST_OK)
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory reading a result's scene");
    return REPORT_OK;
}

void report_gp_quote(sbuf *b, const char *s)
{
    report_sb_printf(b, "'");
    for (const char *p = s; *p; p++)
        report_sb_printf(b, "%s", *p == '\'' ? "''" : (char[2]){*p, '\0'});
    report_sb_printf(b, "'");
}

/* Runs gnuplot on the script; REPORT_ENOPLOT with the reason on failure. */
report_status report_gnuplot_run(const char *program, const char *absdir, const char *script,
                                 const char *const *pngs, size_t n, char *err, size_t errlen)
{
    char log[PATH_MAX + 16];
    snprintf(log, sizeof log, "%s/gnuplot.log", absdir);
    for (size_t i = 0; i < n; i++) { /* a figure left from an earlier call must not pass for a new one */
        char p[PATH_MAX + 64];
        snprintf(p, sizeof p, "%s/%s", absdir, pngs[i]);
        unlink(p);
    }
    posix_spawn_file_actions_t fa;
    if (posix_spawn_file_actions_init(&fa) != 0)
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory starting gnuplot");
    posix_spawn_file_actions_addchdir_np(&fa, absdir);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, log, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    char *argv[] = {(char *)program, (char *)script, NULL};
    pid_t pid;
    int rc = posix_spawnp(&pid, program, &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return report_fail(err, errlen, REPORT_ENOPLOT, "cannot run %s (%s): install gnuplot (Debian: gnuplot-nox)", program,
                     strerror(rc));
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            return report_fail(err, errlen, REPORT_ENOPLOT, "waiting for gnuplot: %s", strerror(errno));
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
        return report_fail(err, errlen, REPORT_ENOPLOT, "%s was not found: install gnuplot (Debian: gnuplot-nox)", program);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        char line[300] = "";
        FILE *f = fopen(log, "r");
        if (f != NULL) {
            char buf[300];
            while (fgets(buf, sizeof buf, f) != NULL)
                if (strspn(buf, " \t\r\n") < strlen(buf))
                    snprintf(line, sizeof line, "%s", buf);
            fclose(f);
        }
        line[strcspn(line, "\r\n")] = '\0';
        return report_fail(err, errlen, REPORT_ENOPLOT, "gnuplot failed (%s): %s (see %s)",
                           WIFEXITED(status) ? "exit status" : "killed", line, log);
    }
    for (size_t i = 0; i < n; i++) {
        char p[PATH_MAX + 64];
        struct stat st;
        snprintf(p, sizeof p, "%s/%s", absdir, pngs[i]);
        if (stat(p, &st) != 0 || st.st_size == 0)
            return report_fail(err, errlen, REPORT_ENOPLOT, "gnuplot wrote no %s (see %s)", p, log);
    }
    unlink(log);
    return REPORT_OK;
}
