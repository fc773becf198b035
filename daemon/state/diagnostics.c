/*
 * diagnostics.c -- DIR/diagnostics.csv (diagnostics.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "diagnostics.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "files.h"

#define DIAG_HEADER                                                                                              \
    "step,t,contacts,contacts_between,coordination,compression_length,separation,e_kin,e_normal,e_sliding,e_rolling,e_twisting," \
    "e_damping,e_total\n"

struct diag_file {
    FILE *fp;
    char *path;
    int64_t last_step;
};

int64_t diag_every_steps(const proto_run_options *o, const dust_scene *sc, double dt)
{
    if (o != NULL && o->diagnostics_every_steps != PROTO_DIAG_UNSET)
        return (int64_t)o->diagnostics_every_steps;
    if (sc == NULL || sc->kind != DUST_SETUP_COLLISION || !(dt > 0.0) || !(sc->stop.max_time > 0.0))
        return 0;
    double steps = ceil(sc->stop.max_time / dt / DIAG_DEFAULT_ROWS);
    if (!(steps >= DIAG_MIN_EVERY))
        return DIAG_MIN_EVERY;
    return steps > 1e15 ? (int64_t)1e15 : (int64_t)steps;
}

/* The step a row starts with; -1 when the line is not a complete row. */
static int64_t row_step(const char *line, size_t len)
{
    if (len == 0 || line[len - 1] != '\n' || line[0] < '0' || line[0] > '9')
        return -1;
    char *end;
    errno = 0;
    long long v = strtoll(line, &end, 10);
    if (errno != 0 || *end != ',' || v < 0)
        return -1;
    return (int64_t)v;
}

/* Rewrites path with its header and the complete rows of steps <=
 * up_to_step, in order (stops at the first row that is not), atomically. */
static int keep_rows(diag_file *f, const char *dir, int64_t up_to_step, char *err, size_t errlen)
{
    FILE *in = fopen(f->path, "r");
    if (in == NULL) {
        if (errno == ENOENT)
            return 1; /* start anew */
        snprintf(err, errlen, "%s: %s", f->path, strerror(errno));
        return -1;
    }
    char *tmp = files_join(dir, "." DIAG_FILE_NAME ".tmp");
    FILE *out = tmp != NULL ? fopen(tmp, "w") : NULL;
    if (out == NULL) {
        snprintf(err, errlen, "%s: %s", tmp ? tmp : DIAG_FILE_NAME, tmp ? strerror(errno) : "out of memory");
        fclose(in);
        free(tmp);
        return -1;
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t n = getline(&line, &cap, in);
    int rc = 0;
    if (n <= 0 || strcmp(line, DIAG_HEADER) != 0) {
        rc = 1; /* not ours (or empty): start anew */
    } else {
        fputs(DIAG_HEADER, out);
        while ((n = getline(&line, &cap, in)) > 0) {
            int64_t s = row_step(line, (size_t)n);
            if (s < 0 || s <= f->last_step || s > up_to_step)
                break;
            fwrite(line, 1, (size_t)n, out);
            f->last_step = s;
        }
    }
    free(line);
    fclose(in);
    if (fflush(out) != 0 || fsync(fileno(out)) != 0) {
        snprintf(err, errlen, "%s: %s", tmp, strerror(errno));
        rc = -1;
    }
    if (fclose(out) != 0 && rc == 0) {
        snprintf(err, errlen, "%s: %s", tmp, strerror(errno));
        rc = -1;
    }
    if (rc == 0 && rename(tmp, f->path) != 0) {
        snprintf(err, errlen, "%s: %s", f->path, strerror(errno));
        rc = -1;
    }
    if (rc != 0)
        unlink(tmp);
    free(tmp);
    if (rc == 0 && files_fsync_dir(dir, err, errlen) != 0)
        rc = -1;
    return rc;
}

int diag_open(diag_file **out, const char *dir, int64_t up_to_step, char *err, size_t errlen)
{
    *out = NULL;
    diag_file *f = calloc(1, sizeof *f);
    if (f == NULL || (f->path = files_join(dir, DIAG_FILE_NAME)) == NULL) {
        free(f);
        snprintf(err, errlen, "%s/" DIAG_FILE_NAME ": out of memory", dir);
        return -1;
    }
    f->last_step = -1;
    int k = up_to_step < 0 ? 1 : keep_rows(f, dir, up_to_step, err, errlen);
    if (k < 0) {
        diag_close(&f);
        return -1;
    }
    if (k > 0) {
        f->last_step = -1;
        f->fp = fopen(f->path, "w");
        if (f->fp != NULL && fputs(DIAG_HEADER, f->fp) < 0) {
            fclose(f->fp);
            f->fp = NULL;
        }
    } else {
        f->fp = fopen(f->path, "a");
    }
    if (f->fp == NULL || fflush(f->fp) != 0) {
        snprintf(err, errlen, "%s: %s", f->path, strerror(errno));
        diag_close(&f);
        return -1;
    }
    *out = f;
    return 0;
}

int64_t diag_last_step(const diag_file *f)
{
    return f != NULL ? f->last_step : -1;
}

int diag_write(diag_file *f, const dust_diag *d, char *err, size_t errlen)
{
    if (f == NULL || d->step <= f->last_step)
        return 0;
    const dust_energy *e = &d->energy;
    /* one line per fprintf and a flush: a reader (dustdem result
     * --diagnostics) sees whole rows, a kill leaves at most a torn last one */
    int w = fprintf(f->fp,
                    "%" PRId64 ",%.17g,%zu,%zu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                    d->step, d->time, d->contacts, d->contacts_between, d->coordination, d->compression_length, d->separation,
                    e->kin_trans + e->kin_rot, e->formed + e->broken, e->inel_sliding, e->inel_rolling,
                    e->inel_twisting, e->damping, e->total);
    if (w < 0 || fflush(f->fp) != 0) {
        snprintf(err, errlen, "%s: %s", f->path, strerror(errno));
        return -1;
    }
    f->last_step = d->step;
    return 0;
}

int diag_sample(diag_file *f, const dust_job *job, char *err, size_t errlen)
{
    if (f == NULL)
        return 0;
    dust_diag d;
    dust_status st = dust_job_diagnostics(job, &d);
    if (st != DUST_OK) {
        snprintf(err, errlen, "diagnostics: %s", dust_strerror(st));
        return -1;
    }
    return diag_write(f, &d, err, errlen);
}

void diag_close(diag_file **pf)
{
    diag_file *f = *pf;
    if (f == NULL)
        return;
    if (f->fp != NULL)
        fclose(f->fp);
    free(f->path);
    free(f);
    *pf = NULL;
}
