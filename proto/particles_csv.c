/*
 * particles_csv.c -- CSV particle positions -> dust_particle_set (format:
 * particles_csv.h).
 *
 * One pass over the text, line by line; each line's commas are counted,
 * then it is split into its 3 or 4 fields, each trimmed and parsed with
 * strtod from a NUL-terminated copy.  The arrays grow by doubling.
 * The work is linear in the text and stops at the first bad line, so a huge
 * file of garbage costs one line.
 */
#include "particles_csv.h"

#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__)
#define CSV_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define CSV_PRINTF(a, b)
#endif

typedef struct csv_ctx {
    const char *origin;
    char *err;
    size_t errlen;
} csv_ctx;

static dust_status csv_fail(const csv_ctx *c, unsigned line, const char *fmt, ...) CSV_PRINTF(3, 4);
static dust_status csv_fail(const csv_ctx *c, unsigned line, const char *fmt, ...)
{
    if (c->err == NULL || c->errlen == 0)
        return DUST_EINVAL;
    int k = line ? snprintf(c->err, c->errlen, "%s line %u: ", c->origin, line)
                 : snprintf(c->err, c->errlen, "%s: ", c->origin);
    if (k >= 0 && (size_t)k < c->errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(c->err + k, c->errlen - (size_t)k, fmt, ap);
        va_end(ap);
    }
    return DUST_EINVAL;
}

static bool is_blank(char ch)
{
    return ch == ' ' || ch == '\t' || ch == '\r';
}

/* Trims blanks around [*b, *e). */
static void trim(const char **b, const char **e)
{
    while (*b < *e && is_blank(**b))
        (*b)++;
    while (*e > *b && is_blank((*e)[-1]))
        (*e)--;
}

static bool field_is(const char *b, const char *e, char name)
{
    return e - b == 1 && tolower((unsigned char)*b) == name;
}

typedef struct csv_set {
    double *x, *r;
    uint32_t *line;
    size_t n, cap;
} csv_set;

static bool grow(csv_set *s, bool radius)
{
    size_t nc = s->cap ? 2 * s->cap : 1024;
    double *nx = realloc(s->x, 3 * nc * sizeof *nx);
    if (nx == NULL)
        return false;
    s->x = nx;
    uint32_t *nl = realloc(s->line, nc * sizeof *nl);
    if (nl == NULL)
        return false;
    s->line = nl;
    if (radius) {
        double *nr = realloc(s->r, nc * sizeof *nr);
        if (nr == NULL)
            return false;
        s->r = nr;
    }
    s->cap = nc;
    return true;
}

dust_status proto_csv_particles(const char *text, size_t len, const char *origin, dust_particle_set *out, char *err,
                                size_t errlen)
{
    memset(out, 0, sizeof *out);
    csv_ctx c = {origin ? origin : "CSV", err, errlen};
    if (err && errlen)
        err[0] = '\0';
    if (text == NULL || len == 0)
        return csv_fail(&c, 0, "empty: no particles");
    static const char *const col_names[4] = {"x", "y", "z", "r"};
    csv_set s = {NULL, NULL, NULL, 0, 0};
    int ncols = 0; /* fields per particle line, fixed by the first */
    bool header_allowed = true;
    dust_status st = DUST_OK;
    unsigned line = 0;
    const char *p = text, *end = text + len;
    while (p < end && st == DUST_OK) {
        line++;
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        const char *le = eol ? eol : end;
        const char *nul = memchr(p, '\0', (size_t)(le - p));
        if (nul != NULL) {
            st = csv_fail(&c, line, "a NUL byte at column %zu: not a text file", (size_t)(nul - p) + 1);
            break;
        }
        const char *hash = memchr(p, '#', (size_t)(le - p));
        const char *body_e = hash ? hash : le, *body_b = p;
        trim(&body_b, &body_e);
        p = eol ? eol + 1 : end;
        if (body_b == body_e)
            continue; /* blank or comment */
        int nf = 1;
        for (const char *q = body_b; q < body_e; q++)
            nf += *q == ',';
        if (nf < 3 || nf > 4) {
            st = csv_fail(&c, line, "%d field%s; expected a particle x, y, z or x, y, z, r (or the header x,y,z or "
                          "x,y,z,r)",
                          nf, nf == 1 ? "" : "s");
            break;
        }
        const char *fb[4], *fe[4];
        const char *q = body_b;
        for (int k = 0; k < nf; k++) {
            const char *comma = memchr(q, ',', (size_t)(body_e - q));
            fb[k] = q;
            fe[k] = comma ? comma : body_e;
            trim(&fb[k], &fe[k]);
            q = comma ? comma + 1 : body_e;
        }
        if (header_allowed && field_is(fb[0], fe[0], 'x') && field_is(fb[1], fe[1], 'y') &&
            field_is(fb[2], fe[2], 'z') && (nf == 3 || field_is(fb[3], fe[3], 'r'))) {
            header_allowed = false;
            ncols = nf;
            continue;
        }
        header_allowed = false;
        if (ncols == 0)
            ncols = nf;
        if (nf != ncols) {
            st = csv_fail(&c, line, "%d fields, but the particles before have %d", nf, ncols);
            break;
        }
        if (s.n == PROTO_CSV_MAX_PARTICLES) {
            st = csv_fail(&c, line, "more than %u particles", (unsigned)PROTO_CSV_MAX_PARTICLES);
            break;
        }
        if (s.n == s.cap && !grow(&s, ncols == 4)) {
            st = DUST_ENOMEM;
            if (err)
                snprintf(err, errlen, "%s: out of memory after %zu particles", c.origin, s.n);
            break;
        }
        double v[4];
        for (int k = 0; k < nf && st == DUST_OK; k++) {
            char buf[PROTO_CSV_FIELD_MAX + 1];
            size_t flen = (size_t)(fe[k] - fb[k]);
            if (flen == 0) {
                st = csv_fail(&c, line, "field %d (%s) is empty", k + 1, col_names[k]);
                break;
            }
            if (flen > PROTO_CSV_FIELD_MAX) {
                st = csv_fail(&c, line, "field %d (%s) is %zu characters long; expected a number of at most %d",
                              k + 1, col_names[k], flen, PROTO_CSV_FIELD_MAX);
                break;
            }
            memcpy(buf, fb[k], flen);
            buf[flen] = '\0';
            char *stop = NULL;
            double d = strtod(buf, &stop);
            if (stop == buf || *stop != '\0') {
                st = csv_fail(&c, line, "field %d (%s) is not a number; expected a decimal or C floating-point "
                              "number (e.g. 1.5e-7)",
                              k + 1, col_names[k]);
                break;
            }
            if (!isfinite(d)) {
                st = csv_fail(&c, line, "field %d (%s) is not finite; expected a finite number (not nan, inf, or "
                              "beyond the range of a double)",
                              k + 1, col_names[k]);
                break;
            }
            if (k == 3 && !(d > 0.0)) {
                st = csv_fail(&c, line, "field 4 (r) is not > 0; expected a radius > 0, in m");
                break;
            }
            v[k] = d;
        }
        if (st != DUST_OK)
            break;
        for (int k = 0; k < 3; k++)
            s.x[3 * s.n + (size_t)k] = v[k];
        if (ncols == 4)
            s.r[s.n] = v[3];
        s.line[s.n] = line;
        s.n++;
    }
    if (st == DUST_OK && s.n == 0)
        st = csv_fail(&c, 0, "no particles (only %s)", line ? "comments, blank lines or a header" : "nothing");
    if (st != DUST_OK) {
        free(s.x);
        free(s.r);
        free(s.line);
        return st;
    }
    out->n = s.n;
    out->x = s.x;
    out->radius = ncols == 4 ? s.r : NULL;
    if (ncols != 4)
        free(s.r);
    out->line = s.line;
    snprintf(out->origin, sizeof out->origin, "%s", c.origin);
    return DUST_OK;
}
