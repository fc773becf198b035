/*
 * watch.c -- the figures of one collision's diagnostics series and the
 * gnuplot runner (watch.h).
 *
 * Reads as: parse diagnostics.csv; what a result.json tells of T_R; the
 * campaign summary; the data file and script; gnuplot.
 */
#define _GNU_SOURCE /* realpath, posix_spawn_file_actions_addchdir_np */

#include "watch.h"
#include "report_util.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

const char *const report_diag_columns[RW_NCOL] = {
    "step",         "t",         "contacts",  "contacts_between", "coordination", "compression_length", "separation",
    "e_kin",        "e_normal",  "e_sliding", "e_rolling",        "e_twisting",   "e_damping"};

/* ------------------------------------------------------------- parsing */

/* The next line of [p, end): its length without the newline; *next after it. */
static size_t next_line(const char *p, const char *end, const char **next)
{
    const char *q = memchr(p, '\n', (size_t)(end - p));
    if (q == NULL) {
        *next = end;
        return (size_t)(end - p);
    }
    *next = q + 1;
    return (size_t)(q - p) - (q > p && q[-1] == '\r');
}

#define RW_MAX_FIELDS 64

/* Splits a line into at most RW_MAX_FIELDS comma-separated fields (copied
 * into buf, NUL-terminated); -1 when there are more. */
static int split(const char *line, size_t len, char *buf, char **field)
{
    memcpy(buf, line, len);
    buf[len] = '\0';
    int n = 0;
    char *s = buf;
    for (;;) {
        if (n == RW_MAX_FIELDS)
            return -1;
        field[n++] = s;
        char *c = strchr(s, ',');
        if (c == NULL)
            break;
        *c = '\0';
        s = c + 1;
    }
    return n;
}

report_status report_diag_parse(const char *csv, size_t len, report_diag *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (csv == NULL)
        return report_fail(err, errlen, REPORT_EINVAL, "diagnostics.csv: no text");
    const char *p = csv, *end = csv + len, *next;
    size_t maxline = 0;
    for (const char *q = p; q < end;) {
        size_t l = next_line(q, end, &next);
        maxline = l > maxline ? l : maxline;
        q = next;
    }
    char *buf = malloc(maxline + 1);
    if (buf == NULL)
        return report_fail(err, errlen, REPORT_ENOMEM, "out of memory reading diagnostics.csv");
    char *field[RW_MAX_FIELDS];
    size_t l = next_line(p, end, &next);
    int nf = split(p, l, buf, field);
    if (len == 0 || nf < 0) {
        free(buf);
        return report_fail(err, errlen, REPORT_EINVAL,
                           "diagnostics.csv line 1: %s", len == 0 ? "empty file, no header" : "too many columns");
    }
    int col[RW_NCOL];
    for (int c = 0; c < RW_NCOL; c++) {
        col[c] = -1;
        for (int k = 0; k < nf; k++)
            if (strcmp(field[k], report_diag_columns[c]) == 0)
                col[c] = k;
        if (col[c] < 0) {
            free(buf);
            return report_fail(err, errlen, REPORT_EINVAL, "diagnostics.csv line 1: no column '%s' in the header",
                         report_diag_columns[c]);
        }
    }
    size_t cap = 0, line_no = 1;
    report_status st = REPORT_OK;
    for (p = next; p < end && st == REPORT_OK; p = next) {
        line_no++;
        l = next_line(p, end, &next);
        if (l == 0 && next == end)
            break;
        int m = split(p, l, buf, field);
        if (m != nf) {
            st = report_fail(err, errlen, REPORT_EINVAL,
                             "diagnostics.csv line %zu: %d fields, the header has %d", line_no,
                       m < 0 ? RW_MAX_FIELDS + 1 : m, nf);
            break;
        }
        if (out->n == cap) {
            size_t nc = cap ? 2 * cap : 256;
            void *r = realloc(out->row, nc * sizeof *out->row);
            if (r == NULL) {
                st = report_fail(err, errlen, REPORT_ENOMEM, "out of memory reading diagnostics.csv");
                break;
            }
            out->row = r;
            cap = nc;
        }
        double *row = out->row[out->n];
        for (int c = 0; c < RW_NCOL; c++) {
            const char *s = field[col[c]];
            char *e;
            errno = 0;
            double v = strtod(s, &e);
            if (*s == '\0' || *e != '\0' || errno == ERANGE) {
                st = report_fail(err, errlen, REPORT_EINVAL,
                                 "diagnostics.csv line %zu, column %s: '%.40s' is not a number",
                           line_no, report_diag_columns[c], s);
                break;
            }
            row[c] = v;
        }
        if (st == REPORT_OK && (!isfinite(row[RW_STEP]) || (out->n > 0 && row[RW_STEP] <= out->row[out->n - 1][RW_STEP])))
            st = report_fail(err, errlen, REPORT_EINVAL,
                             "diagnostics.csv line %zu, column step: %.17g does not follow %.17g",
                       line_no, row[RW_STEP], out->n > 0 ? out->row[out->n - 1][RW_STEP] : -1.0);
        if (st == REPORT_OK)
            out->n++;
    }
    free(buf);
    if (st != REPORT_OK)
        report_diag_free(out);
    return st;
}

void report_diag_free(report_diag *d)
{
    if (d == NULL)
        return;
    free(d->row);
    d->row = NULL;
    d->n = 0;
}

/* ------------------------------------------------------------ metadata */

static bool json_num(const cJSON *o, const char *key, double *v)
{
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble))
        return false;
    *v = x->valuedouble;
    return true;
}

report_status report_watch_info_from_result(const char *result_json, size_t len, report_watch_info *out, char *err,
                                            size_t errlen)
{
    memset(out, 0, sizeof *out);
    out->r1 = NAN;
    cJSON *r = cJSON_ParseWithLength(result_json, len);
    if (r == NULL)
        return report_fail(err, errlen, REPORT_EINVAL, "result.json does not parse as JSON");
    const cJSON *setup = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(r, "scene"), "setup");
    const cJSON *kind = cJSON_GetObjectItemCaseSensitive(setup, "kind");
    double rc = NAN, v = NAN;
    report_status st = REPORT_OK;
    if (!cJSON_IsString(kind) || strcmp(kind->valuestring, "collision") != 0)
        st = report_fail(err, errlen, REPORT_EINVAL, "result.json: scene.setup.kind is not \"collision\"");
    else if (!json_num(setup, "crossing_radius", &rc) || !(rc > 0))
        st = report_fail(err, errlen, REPORT_EINVAL,
                         "result.json: scene.setup.crossing_radius is not a positive number");
    else if (!json_num(setup, "relative_velocity", &v) || !(v > 0))
        st = report_fail(err, errlen, REPORT_EINVAL,
                         "result.json: scene.setup.relative_velocity is not a positive number");
    if (st == REPORT_OK) {
        out->t_r = rc / v;
        const cJSON *m = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(r, "materials"), 0);
        double r1;
        if (json_num(m, "radius", &r1) && r1 > 0)
            out->r1 = r1;
        snprintf(out->title, sizeof out->title, "R_agg = %.3g µm, v = %.3g m/s", rc * 1e6, v);
    }
    cJSON_Delete(r);
    return st;
}

/* ------------------------------------------------------------- summary */

size_t report_diag_closest(const report_diag *d)
{
    size_t best = 0;
    for (size_t i = 1; i < d->n; i++)
        if (d->row[i][RW_SEPARATION] < d->row[best][RW_SEPARATION] || isnan(d->row[best][RW_SEPARATION]))
            best = i;
    return best;
}

report_status report_watch_summarize(const report_diag *d, int64_t decision_step, report_watch_summary *out,
                                     char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (d->n == 0)
        return report_fail(err, errlen, REPORT_EINVAL, "diagnostics.csv has no rows");
    double e0 = d->row[0][RW_E_KIN];
    if (!(e0 > 0))
        return report_fail(err, errlen, REPORT_EINVAL, "diagnostics.csv: the first row's e_kin is not positive");
    out->max_compression = 0.0;
    size_t at = 0, approach = report_diag_closest(d);
    out->closest_step = (int64_t)d->row[approach][RW_STEP];
    for (size_t i = 0; i < d->n; i++) {
        double c = d->row[i][RW_COMPRESSION];
        if (i <= approach && c > out->max_compression)
            out->max_compression = c;
        if (decision_step < 0 || d->row[i][RW_STEP] <= (double)decision_step)
            at = i;
    }
    const double *r = d->row[at];
    out->step = (int64_t)r[RW_STEP];
    out->kin = r[RW_E_KIN] / e0;
    out->normal = r[RW_E_NORMAL] / e0;
    out->sliding = r[RW_E_SLIDING] / e0;
    out->rolling = r[RW_E_ROLLING] / e0;
    out->twisting = r[RW_E_TWISTING] / e0;
    out->damping = r[RW_E_DAMPING] / e0;
    return REPORT_OK;
}

/* ----------------------------------------------------------- the files */

/* A gnuplot single-quoted string ('' stands for '). */
static void gq(FILE *f, const char *s)
{
    fputc('\'', f);
    for (; *s; s++) {
        if (*s == '\'')
            fputc('\'', f);
        fputc(*s, f);
    }
    fputc('\'', f);
}

/* Opens dir/.name.tmp for writing; finish with close_rename. */
static FILE *open_tmp(const char *dir, const char *name, char *tmp, size_t cap)
{
    if (snprintf(tmp, cap, "%s/.%s.tmp", dir, name) >= (int)cap) {
        errno = ENAMETOOLONG;
        return NULL;
    }
    return fopen(tmp, "w");
}

static report_status close_rename(FILE *f, const char *tmp, const char *dir, const char *name, char *err,
                                  size_t errlen)
{
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    bool ok = !ferror(f);
    ok = fclose(f) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        return report_fail(err, errlen, REPORT_EIO, "cannot write %s: %s", path, strerror(e));
    }
    return REPORT_OK;
}

static void write_data(FILE *f, const report_diag *d, const report_watch_info *in)
{
    double e0 = d->row[0][RW_E_KIN];
    fprintf(f, "# t/T_R t(us) step contacts contacts_between coordination compression_length(µm) separation(µm) "
               "e_kin/E0 e_normal/E0 e_sliding/E0 e_rolling/E0 e_twisting/E0 e_damping/E0 dissipated/E0 approach(1: up to "
               "the closest approach)  "
               "(E0 = %.6g J, T_R = %.6g s)\n",
            e0, in->t_r);
    size_t ca = report_diag_closest(d);
    for (size_t i = 0; i < d->n; i++) {
        const double *r = d->row[i];
        double dis = r[RW_E_NORMAL] + r[RW_E_SLIDING] + r[RW_E_ROLLING] + r[RW_E_TWISTING] + r[RW_E_DAMPING];
        fprintf(f, "%.9g %.9g %.0f %.0f %.0f %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %s\n", r[RW_T] / in->t_r,
                r[RW_T] * 1e6, r[RW_STEP], r[RW_CONTACTS], r[RW_CONTACTS_BETWEEN], r[RW_COORDINATION],
                r[RW_COMPRESSION] * 1e6, r[RW_SEPARATION] * 1e6, r[RW_E_KIN] / e0, r[RW_E_NORMAL] / e0,
                r[RW_E_SLIDING] / e0, r[RW_E_ROLLING] / e0, r[RW_E_TWISTING] / e0, r[RW_E_DAMPING] / e0, dis / e0,
                i <= ca ? "1" : "0");
    }
}

static void fig(FILE *f, const char *png, const char *what, const report_watch_info *in, const char *ylabel)
{
    char t[400];
    snprintf(t, sizeof t, "%s -- %s", what, in->title);
    fprintf(f, "set output ");
    gq(f, png);
    fprintf(f, "\nset title ");
    gq(f, t);
    fprintf(f, "\nset xlabel ");
    gq(f, "t / T_R   (T_R = R_agg / v)");
    fprintf(f, "\nset ylabel ");
    gq(f, ylabel);
    fprintf(f, "\n");
}

static void write_script(FILE *f, const report_diag *d, const report_watch_info *in)
{
    fprintf(f, "# figures of one collision's diagnostics (libdustreport; run: gnuplot plots.gp)\n"
               "set terminal pngcairo size 1000,620 noenhanced font 'sans,11'\n"
               "set grid\nset key bmargin center horizontal maxrows 2 width 2\nset bmargin 7\nset xrange [0:*]\nset autoscale xfixmax\nD = 'diagnostics.dat'\n");
    /* energy */
    char what[200];
    snprintf(what, sizeof what, "Energy (E0 = E_kin(0) = %.3g J)", d->row[0][RW_E_KIN]);
    fig(f, "energy.png", what, in, "energy / E_kin(0)");
    fprintf(f, "set yrange [0:*]\n"
               "plot D using 1:9 with lines lw 2.5 lc rgb '#000000' title 'kinetic', \\\n"
               "     D using 1:15 with lines lw 2 dt 2 lc rgb '#555555' title 'dissipated, all', \\\n"
               "     D using 1:10 with lines lw 2 lc rgb '#d62728' title 'normal (JKR hysteresis)', \\\n"
               "     D using 1:11 with lines lw 2 lc rgb '#1f77b4' title 'sliding', \\\n"
               "     D using 1:12 with lines lw 2 lc rgb '#2ca02c' title 'rolling', \\\n"
               "     D using 1:13 with lines lw 2 lc rgb '#9467bd' title 'twisting', \\\n"
               "     D using 1:14 with lines lw 2 lc rgb '#ff7f0e' title 'damping'\n");
    /* compression */
    fig(f, "compression.png", "Compression and separation", in, "compression length (µm)");
    double cmax = 0.0;
    for (size_t i = 0; i <= report_diag_closest(d); i++)
        cmax = d->row[i][RW_COMPRESSION] > cmax ? d->row[i][RW_COMPRESSION] : cmax;
    /* the scale of the compression up to the closest approach (what follows may leave it) */
    if (cmax > 0)
        fprintf(f, "set yrange [0:%.9g]\n", 1.5e6 * cmax);
    else
        fprintf(f, "set yrange [0:*]\n");
    fprintf(f, "set y2range [*:*]\nset y2label 'separation of the centres of mass (µm)'\n"
               "set ytics nomirror\nset y2tics\n");
    if (isfinite(in->r1))
        fprintf(f, "set ylabel 'compression length (µm; r1 = %.3g µm)'\n", in->r1 * 1e6);
    size_t ca = report_diag_closest(d);
    fprintf(f, "set arrow 1 from %.9g, graph 0 to %.9g, graph 1 nohead dt 3 lc rgb '#777777'\n"
               "set label 2 'closest approach' at %.9g, graph 0.03 offset 0.5, 0 tc rgb '#555555'\n",
            d->row[ca][RW_T] / in->t_r, d->row[ca][RW_T] / in->t_r, d->row[ca][RW_T] / in->t_r);
    fprintf(f, "plot D using 1:($16 == 1 ? $7 : NaN) axes x1y1 with lines lw 2.5 lc rgb '#d62728' title "
               "'compression length', \\\n"
               "     D using 1:($16 == 0 || $0 == %zu ? $7 : NaN) axes x1y1 with lines lw 1 dt 2 lc rgb '#d62728' "
               "title 'after the closest approach (no compression once they recede)', \\\n"
               "     D using 1:8 axes x1y2 with lines lw 2 lc rgb '#1f77b4' title 'separation'\n"
               "unset label 2\nunset arrow 1\n",
            ca);
    /* coordination */
    fig(f, "coordination.png", "Contacts", in, "mean coordination number");
    fprintf(f, "set yrange [*:*]\nset y2range [0:*]\nset y2label 'contacts between target and projectile'\n"
               "plot D using 1:6 axes x1y1 with lines lw 2.5 lc rgb '#2ca02c' title 'coordination (2 contacts / N)', "
               "\\\n     D using 1:5 axes x1y2 with lines lw 2 lc rgb '#9467bd' title 'contacts between'\n");
}

report_status report_watch_plot(const char *csv, size_t len, const report_watch_info *info, const char *out_dir,
                                const report_options *o, char *err, size_t errlen)
{
    report_options def = report_options_default();
    if (o == NULL)
        o = &def;
    if (info == NULL || !(info->t_r > 0) || !isfinite(info->t_r))
        return report_fail(err, errlen, REPORT_EINVAL, "T_R must be a positive number");
    report_diag d;
    report_status st = report_diag_parse(csv, len, &d, err, errlen);
    if (st != REPORT_OK)
        return st;
    if (d.n == 0) {
        report_diag_free(&d);
        return report_fail(err, errlen, REPORT_EINVAL, "diagnostics.csv has a header and no rows: nothing to plot");
    }
    char absdir[PATH_MAX], tmp[PATH_MAX + 64];
    if (report_mkdir_p(out_dir) != 0 || realpath(out_dir, absdir) == NULL) {
        report_diag_free(&d);
        return report_fail(err, errlen, REPORT_EIO, "cannot create %s: %s", out_dir, strerror(errno));
    }
    FILE *f = open_tmp(absdir, "diagnostics.dat", tmp, sizeof tmp);
    if (f == NULL)
        st = report_fail(err, errlen, REPORT_EIO, "cannot write in %s: %s", absdir, strerror(errno));
    else {
        write_data(f, &d, info);
        st = close_rename(f, tmp, absdir, "diagnostics.dat", err, errlen);
    }
    if (st == REPORT_OK) {
        f = open_tmp(absdir, "plots.gp", tmp, sizeof tmp);
        if (f == NULL)
            st = report_fail(err, errlen, REPORT_EIO, "cannot write in %s: %s", absdir, strerror(errno));
        else {
            write_script(f, &d, info);
            st = close_rename(f, tmp, absdir, "plots.gp", err, errlen);
        }
    }
    report_diag_free(&d);
    if (st != REPORT_OK)
        return st;
    const char *pngs[3] = {"energy.png", "compression.png", "coordination.png"};
    return report_gnuplot_run(o->gnuplot != NULL ? o->gnuplot : "gnuplot", absdir, "plots.gp", pngs, 3, err, errlen);
}
