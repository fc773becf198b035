/*
 * files.c -- bounded reads, mkdir -p and atomic file replacement (files.h).
 *
 * POSIX only (open/write/fsync/rename); writes retry on EINTR and short
 * writes.  Layout: error helper, files_read_all, files_mkdir_p,
 * files_write_atomic, the fsync helpers, files_lock_dir (and its waiting
 * variant).
 */
#define _POSIX_C_SOURCE 200809L

#include "files.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

#define FILES_LOCK_POLL_NS 200000000L /* 0.2 s between attempts of files_lock_dir_wait */

static int fail_errno(char *err, size_t errlen, const char *what, const char *path)
{
    int e = errno;
    if (err != NULL && errlen > 0)
        snprintf(err, errlen, "%s %s: %s", what, path, strerror(e));
    return -1;
}

int files_read_all(const char *path, size_t max_bytes, char **data, size_t *len, char *err, size_t errlen)
{
    *data = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return fail_errno(err, errlen, "cannot open", path);
    struct stat stt;
    if (fstat(fd, &stt) != 0) {
        fail_errno(err, errlen, "cannot stat", path);
        close(fd);
        return -1;
    }
    if (!S_ISREG(stt.st_mode)) {
        if (err != NULL && errlen > 0)
            snprintf(err, errlen, "%s is not a regular file", path);
        close(fd);
        return -1;
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    if (buf == NULL) {
        close(fd);
        errno = ENOMEM;
        return fail_errno(err, errlen, "cannot read", path);
    }
    for (;;) {
        if (n + 1 >= cap) {
            if (cap > max_bytes + 1) {
                if (err != NULL && errlen > 0)
                    snprintf(err, errlen, "%s is larger than %zu bytes", path, max_bytes);
                free(buf);
                close(fd);
                return -1;
            }
            char *nb = realloc(buf, cap * 2);
            if (nb == NULL) {
                free(buf);
                close(fd);
                errno = ENOMEM;
                return fail_errno(err, errlen, "cannot read", path);
            }
            buf = nb;
            cap *= 2;
        }
        ssize_t r = read(fd, buf + n, cap - 1 - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            fail_errno(err, errlen, "cannot read", path);
            free(buf);
            close(fd);
            return -1;
        }
        if (r == 0)
            break;
        n += (size_t)r;
    }
    close(fd);
    if (n > max_bytes) {
        if (err != NULL && errlen > 0)
            snprintf(err, errlen, "%s is larger than %zu bytes", path, max_bytes);
        free(buf);
        return -1;
    }
    buf[n] = '\0';
    *data = buf;
    *len = n;
    return 0;
}

int files_mkdir_p(const char *dir, char *err, size_t errlen)
{
    size_t n = strlen(dir);
    char *p = malloc(n + 1);
    if (p == NULL) {
        errno = ENOMEM;
        return fail_errno(err, errlen, "cannot create directory", dir);
    }
    memcpy(p, dir, n + 1);
    /* Create each prefix ending before a '/', then the whole path. */
    for (size_t i = 1; i <= n; i++) {
        if (i < n && p[i] != '/')
            continue;
        char saved = p[i];
        p[i] = '\0';
        if (mkdir(p, 0755) != 0 && errno != EEXIST) {
            fail_errno(err, errlen, "cannot create directory", p);
            free(p);
            return -1;
        }
        p[i] = saved;
    }
    struct stat stt;
    if (stat(dir, &stt) != 0 || !S_ISDIR(stt.st_mode)) {
        if (err != NULL && errlen > 0)
            snprintf(err, errlen, "%s exists and is not a directory", dir);
        free(p);
        return -1;
    }
    free(p);
    return 0;
}

int files_write_all(int fd, const void *buf, size_t len)
{
    const char *data = buf;
    while (len > 0) {
        ssize_t w = write(fd, data, len);
        if (w < 0 && errno == EINTR)
            continue;
        if (w < 0)
            return -1;
        data += w;
        len -= (size_t)w;
    }
    return 0;
}

int files_write_atomic(const char *dir, const char *name, const void *data, size_t len, char *err, size_t errlen)
{
    size_t need = strlen(dir) + strlen(name) + 8;
    char *tmp = malloc(need), *final = malloc(need);
    if (tmp == NULL || final == NULL) {
        free(tmp);
        free(final);
        errno = ENOMEM;
        return fail_errno(err, errlen, "cannot write", name);
    }
    snprintf(tmp, need, "%s/.%s.tmp", dir, name);
    snprintf(final, need, "%s/%s", dir, name);

    int rc = -1;
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        fail_errno(err, errlen, "cannot create", tmp);
        goto out;
    }
    if (files_write_all(fd, data, len) != 0) {
        fail_errno(err, errlen, "cannot write", tmp);
        close(fd);
        unlink(tmp);
        goto out;
    }
    if (fsync(fd) != 0) {
        fail_errno(err, errlen, "cannot fsync", tmp);
        close(fd);
        unlink(tmp);
        goto out;
    }
    if (close(fd) != 0) {
        fail_errno(err, errlen, "cannot close", tmp);
        unlink(tmp);
        goto out;
    }
    if (rename(tmp, final) != 0) {
        fail_errno(err, errlen, "cannot rename to", final);
        unlink(tmp);
        goto out;
    }
    int dfd = open(dir, O_RDONLY | O_CLOEXEC);
    if (dfd < 0) {
        fail_errno(err, errlen, "cannot open directory", dir);
        goto out;
    }
    if (fsync(dfd) != 0 && errno != EINVAL) { /* some file systems cannot fsync a directory */
        fail_errno(err, errlen, "cannot fsync directory", dir);
        close(dfd);
        goto out;
    }
    close(dfd);
    rc = 0;
out:
    free(tmp);
    free(final);
    return rc;
}

char *files_join(const char *dir, const char *name)
{
    size_t need = strlen(dir) + strlen(name) + 2;
    char *p = malloc(need);
    if (p != NULL)
        snprintf(p, need, "%s/%s", dir, name);
    return p;
}

int files_fsync_path(const char *path, char *err, size_t errlen)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return fail_errno(err, errlen, "cannot open", path);
    if (fsync(fd) != 0) {
        fail_errno(err, errlen, "cannot fsync", path);
        close(fd);
        return -1;
    }
    close(fd);
    return 0;
}

int files_fsync_dir(const char *dir, char *err, size_t errlen)
{
    int dfd = open(dir, O_RDONLY | O_CLOEXEC);
    if (dfd < 0)
        return fail_errno(err, errlen, "cannot open directory", dir);
    if (fsync(dfd) != 0 && errno != EINVAL) {
        fail_errno(err, errlen, "cannot fsync directory", dir);
        close(dfd);
        return -1;
    }
    close(dfd);
    return 0;
}

/* One attempt at the lock of dir: 0 (held now), 1 (another process holds
 * it: err says who), -1 (error). */
static int lock_once(const char *dir, int *fd, char *err, size_t errlen)
{
    *fd = -1;
    size_t need = strlen(dir) + 32;
    char *path = malloc(need);
    if (path == NULL) {
        errno = ENOMEM;
        return fail_errno(err, errlen, "cannot lock", dir);
    }
    snprintf(path, need, "%s/.dustdemd.lock", dir);
    int lfd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lfd < 0) {
        fail_errno(err, errlen, "cannot open lock file", path);
        free(path);
        return -1;
    }
    if (flock(lfd, LOCK_EX | LOCK_NB) != 0) {
        int rc = -1;
        if (errno == EWOULDBLOCK) {
            /* "PID HOST": who holds it, for people (a cluster has many hosts) */
            char who[160] = "";
            ssize_t r = pread(lfd, who, sizeof who - 1, 0);
            who[r > 0 ? r : 0] = '\0';
            who[strcspn(who, "\n")] = '\0';
            char *host = strchr(who, ' ');
            if (host != NULL)
                *host++ = '\0';
            if (err != NULL && errlen > 0)
                snprintf(err, errlen, "%s is in use by another dustdemd (pid %s%s%s holds %s)", dir,
                         who[0] ? who : "unknown", host != NULL ? " on " : "", host != NULL ? host : "", path);
            rc = 1;
        } else {
            fail_errno(err, errlen, "cannot lock", path);
        }
        close(lfd);
        free(path);
        return rc;
    }
    char who[160], host[128] = "";
    if (gethostname(host, sizeof host - 1) != 0)
        host[0] = '\0';
    host[strcspn(host, " \n")] = '\0';
    int len = snprintf(who, sizeof who, "%ld%s%s\n", (long)getpid(), host[0] ? " " : "", host);
    if (ftruncate(lfd, 0) != 0 || pwrite(lfd, who, (size_t)len, 0) != (ssize_t)len) {
        /* the pid is for people; the lock itself holds */
    }
    free(path);
    *fd = lfd;
    return 0;
}

int files_lock_dir(const char *dir, int *fd, char *err, size_t errlen)
{
    return lock_once(dir, fd, err, errlen);
}

int files_lock_dir_wait(const char *dir, double wait_s, const volatile sig_atomic_t *stop, int *fd, char *err,
                        size_t errlen)
{
    struct timespec t0, now;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        int rc = lock_once(dir, fd, err, errlen);
        if (rc != 1 || (stop != NULL && *stop != 0))
            return rc;
        clock_gettime(CLOCK_MONOTONIC, &now);
        double waited = (double)(now.tv_sec - t0.tv_sec) + 1e-9 * (double)(now.tv_nsec - t0.tv_nsec);
        if (!(waited < wait_s))
            return 1;
        struct timespec nap = {0, FILES_LOCK_POLL_NS};
        nanosleep(&nap, NULL); /* a signal cuts it short: *stop is looked at next */
    }
}

int files_scan_dir(const char *dir, void (*fn)(const char *name, void *ctx), void *ctx, char *err, size_t errlen)
{
    DIR *d = opendir(dir);
    if (d == NULL) {
        snprintf(err, errlen, "cannot read %s: %s", dir, strerror(errno));
        return -1;
    }
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (e->d_name[0] != '.')
            fn(e->d_name, ctx);
    closedir(d);
    return 0;
}

int files_state_subdir(char *root, size_t cap, const char *state_dir, const char *name, char *err, size_t errlen)
{
    if ((size_t)snprintf(root, cap, "%s/%s", state_dir, name) >= cap) {
        snprintf(err, errlen, "state directory path too long: %s", state_dir);
        return -1;
    }
    return files_mkdir_p(root, err, errlen);
}

void files_step_name(char *buf, size_t cap, const char *prefix, int digits, const char *suffix, int64_t step)
{
    snprintf(buf, cap, "%s%0*" PRId64 "%s", prefix, digits, step, suffix);
}

bool files_step_parse(const char *name, const char *prefix, size_t digits, const char *suffix, int64_t *step)
{
    size_t plen = strlen(prefix), slen = strlen(suffix);
    if (strlen(name) != plen + digits + slen || strncmp(name, prefix, plen) != 0 ||
        strcmp(name + plen + digits, suffix) != 0)
        return false;
    int64_t v = 0;
    for (size_t i = 0; i < digits; i++) {
        char c = name[plen + i];
        if (c < '0' || c > '9')
            return false;
        v = v * 10 + (c - '0');
    }
    *step = v;
    return true;
}
