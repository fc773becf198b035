/*
 * watch_cmd.c -- `dustdemd plot` and `dustdemd render` (watch_cmd.h).
 *
 * plot: diagnostics.csv and T_R of the folder, handed to report_watch_plot.
 * render: the states of the folder (snapshots, first and newest
 * checkpoint), the slice of each through the plane z = z0 that holds the
 * collision axis x and the impact parameter's direction y (z0 and the
 * picture's centre: the grains' centre of volume in the first state, which
 * the set-up puts at rest), one data file per state, one gnuplot script.
 * A grain is target when its index is below the job's n_target (the
 * set-up puts the target's grains first, as diagnostics.c counts them).
 */
#define _DEFAULT_SOURCE /* realpath */

#include "watch_cmd.h"

#include <dirent.h>
#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "checkpoint.h"
#include "diagnostics.h"
#include "exit_status.h"
#include "files.h"
#include "h5io.h"
#include "snapshot.h"
#include "watch.h"

#define MAX_TEXT (1u << 30)
#define MAX_AT 256

static const char *plot_usage = "usage: dustdemd plot DIR --out OUT\n\n"
                                "energy.png, compression.png and coordination.png (gnuplot) from DIR/diagnostics.csv,\n"
                                "against t/T_R (T_R = R_agg/v); definitions: docs/diagnostics.md.\n"
                                "exit status: 0 done, 1 system error or gnuplot missing, 2 usage error or no diagnostics\n";

static const char *render_usage =
    "usage: dustdemd render DIR --out OUT [--at T1,T2,...]\n\n"
    "cross-sections through the collision axis (grains within one radius of the plane), target and\n"
    "projectile in two colours: one render-<step>.png per state DIR has (DIR/snapshots/*.h5, the first and\n"
    "the newest checkpoint) and render-grid.png of all; --at T1,T2,... (us): the state nearest to each time.\n"
    "exit status: 0 done, 1 system error or gnuplot missing, 2 usage error or nothing to render\n";

/* DIR and --out from argv; extra options through at (render only). */
static int parse_args(const char *verb, const char *usage, int argc, char **argv, const char **dir,
                      const char **out, const char **at)
{
    *dir = *out = NULL;
    if (at != NULL)
        *at = NULL;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            fputs(usage, stdout);
            return -1;
        }
        if (strcmp(a, "--out") == 0 || (at != NULL && strcmp(a, "--at") == 0)) {
            if (i + 1 >= argc) {
                fprintf(stderr, "dustdemd %s: %s needs a value\n%s", verb, a, usage);
                return DUSTDEMD_EXIT_USAGE;
            }
            *(strcmp(a, "--out") == 0 ? out : at) = argv[++i];
            continue;
        }
        if (a[0] == '-' || *dir != NULL) {
            fprintf(stderr, "dustdemd %s: unexpected argument '%s'\n%s", verb, a, usage);
            return DUSTDEMD_EXIT_USAGE;
        }
        *dir = a;
    }
    if (*dir == NULL || *out == NULL) {
        fprintf(stderr, "dustdemd %s: %s is required\n%s", verb, *dir == NULL ? "a run folder DIR" : "--out OUT",
                usage);
        return DUSTDEMD_EXIT_USAGE;
    }
    return DUSTDEMD_EXIT_OK;
}

/* The first (lowest step) and newest checkpoint names of dir; 0 or -1. */
static int first_last_ckpt(const char *dir, char *first, char *last, size_t cap, char *err, size_t errlen)
{
    ckpt_entry *list = NULL;
    size_t n = 0;
    if (ckpt_list(dir, &list, &n, err, errlen) != 0)
        return -1;
    if (n == 0) {
        free(list);
        snprintf(err, errlen, "%s has no checkpoint (not a run folder?)", dir);
        return -1;
    }
    snprintf(last, cap, "%s/%s", dir, list[0].name);
    snprintf(first, cap, "%s/%s", dir, list[n - 1].name);
    free(list);
    return 0;
}

/* ---------------------------------------------------------------- plot */

int plot_main(int argc, char **argv)
{
    const char *dir, *out;
    int rc = parse_args("plot", plot_usage, argc, argv, &dir, &out, NULL);
    if (rc != 0)
        return rc < 0 ? DUSTDEMD_EXIT_OK : rc;
    char err[2048];
    char *csv = NULL, *res = NULL;
    size_t len = 0, rlen = 0;
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", dir, DIAG_FILE_NAME);
    if (files_read_all(path, MAX_TEXT, &csv, &len, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd plot: %s (diagnostics off for this run?)\n", err);
        return DUSTDEMD_EXIT_USAGE;
    }
    /* a running job may be writing its last line: plot the complete ones */
    while (len > 0 && csv[len - 1] != '\n')
        len--;
    report_watch_info info;
    snprintf(path, sizeof path, "%s/result.json", dir);
    if (files_read_all(path, MAX_TEXT, &res, &rlen, err, sizeof err) == 0) {
        report_status st = report_watch_info_from_result(res, rlen, &info, err, sizeof err);
        free(res);
        if (st != REPORT_OK) {
            fprintf(stderr, "dustdemd plot: %s: %s\n", path, err);
            free(csv);
            return DUSTDEMD_EXIT_USAGE;
        }
    } else {
        /* still running: T_R from the scene of its first checkpoint */
        char first[PATH_MAX + 64], last[PATH_MAX + 64];
        dust_job_state js;
        if (first_last_ckpt(dir, first, last, sizeof first, err, sizeof err) != 0 ||
            ckpt_read(first, &js, NULL, NULL, err, sizeof err) != CKPT_OK) {
            fprintf(stderr, "dustdemd plot: no result.json and no readable checkpoint in %s: %s\n", dir, err);
            free(csv);
            return DUSTDEMD_EXIT_USAGE;
        }
        const dust_collision_setup *cs = &js.scene.collision;
        bool ok = js.scene.kind == DUST_SETUP_COLLISION && cs->crossing_radius > 0 && cs->relative_velocity > 0;
        memset(&info, 0, sizeof info);
        if (ok) {
            info.t_r = cs->crossing_radius / cs->relative_velocity;
            info.r1 = js.scene.material.radius;
            snprintf(info.title, sizeof info.title, "R_agg = %.3g µm, v = %.3g m/s (running)",
                     cs->crossing_radius * 1e6, cs->relative_velocity);
        }
        dust_job_state_free(&js);
        if (!ok) {
            fprintf(stderr, "dustdemd plot: %s is not a collision: nothing to plot against t/T_R\n", first);
            free(csv);
            return DUSTDEMD_EXIT_USAGE;
        }
    }
    report_options o = report_options_default();
    report_status st = report_watch_plot(csv, len, &info, out, &o, err, sizeof err);
    free(csv);
    if (st != REPORT_OK) {
        fprintf(stderr, "dustdemd plot: %s\n", err);
        return st == REPORT_EINVAL ? DUSTDEMD_EXIT_USAGE : DUSTDEMD_EXIT_SYSTEM;
    }
    printf("%s/energy.png\n%s/compression.png\n%s/coordination.png\n", out, out, out);
    return DUSTDEMD_EXIT_OK;
}

/* -------------------------------------------------------------- render */

typedef struct state {
    int64_t step;
    double time;             /* s */
    char path[PATH_MAX + 64];
    bool snapshot;           /* else a checkpoint */
    size_t n;
    double *x, *r;           /* loaded: 3n positions, n radii */
} state;

typedef struct states {
    state *s;
    size_t n, cap;
} states;

static state *push(states *ss)
{
    if (ss->n == ss->cap) {
        size_t nc = ss->cap ? 2 * ss->cap : 32;
        state *ns = realloc(ss->s, nc * sizeof *ns);
        if (ns == NULL)
            return NULL;
        ss->s = ns;
        ss->cap = nc;
    }
    state *s = &ss->s[ss->n++];
    memset(s, 0, sizeof *s);
    return s;
}

static int by_step(const void *a, const void *b)
{
    const state *x = a, *y = b;
    return (x->step > y->step) - (x->step < y->step);
}

/* A snapshot's step and time (attributes), and with load its positions and radii. */
static int read_snapshot(state *s, bool load, char *err, size_t errlen)
{
    h5io_init();
    hid_t fapl = h5io_fapl();
    hid_t f = fapl >= 0 ? H5Fopen(s->path, H5F_ACC_RDONLY, fapl) : -1;
    if (fapl >= 0)
        H5Pclose(fapl);
    if (f < 0) {
        char h5[300] = "";
        h5io_error_text(h5, sizeof h5);
        snprintf(err, errlen, "%.1000s does not open: %.300s", s->path, h5);
        return -1;
    }
    char msg[512] = "";
    int rank = 0, rc = 0;
    uint64_t dims[2] = {0, 0};
    if (h5io_read_attr_numbers(f, "/dustdem/snapshot", "step", H5IO_I64, &s->step, 1, msg, sizeof msg) != 0 ||
        h5io_read_attr_numbers(f, "/dustdem/snapshot", "time", H5IO_F64, &s->time, 1, msg, sizeof msg) != 0 ||
        h5io_shape(f, "/particles/all/position", &rank, dims, msg, sizeof msg) != 0)
        rc = -1;
    else if (rank != 2 || dims[1] != 3 || dims[0] > (uint64_t)INT32_MAX) {
        snprintf(msg, sizeof msg, "/particles/all/position is not [N][3]");
        rc = -1;
    } else if (load) {
        s->n = (size_t)dims[0];
        if (h5io_check_array(f, "/particles/all/position", H5IO_F64, s->n, 3, msg, sizeof msg) != 0 ||
            h5io_check_array(f, "/particles/all/radius", H5IO_F64, s->n, 0, msg, sizeof msg) != 0)
            rc = -1;
        else if ((s->x = malloc(3 * s->n * sizeof *s->x + 1)) == NULL || (s->r = malloc(s->n * sizeof *s->r + 1)) == NULL) {
            snprintf(msg, sizeof msg, "out of memory");
            rc = -1;
        } else if (h5io_read_array(f, "/particles/all/position", H5IO_F64, s->n, 3, s->x, msg, sizeof msg) != 0 ||
                   h5io_read_array(f, "/particles/all/radius", H5IO_F64, s->n, 0, s->r, msg, sizeof msg) != 0)
            rc = -1;
    }
    H5Fclose(f);
    H5Eclear2(H5E_DEFAULT);
    if (rc != 0)
        snprintf(err, errlen, "%.1000s: %.900s", s->path, msg);
    return rc;
}

/* A checkpoint's state: positions, radii (of its material), and the job's n_target. */
static int read_checkpoint(state *s, size_t *n_target, dust_scene *scene, char *err, size_t errlen)
{
    dust_job_state js;
    char msg[1024];
    if (ckpt_read(s->path, &js, NULL, NULL, msg, sizeof msg) != CKPT_OK) {
        snprintf(err, errlen, "%.1000s: %.900s", s->path, msg);
        return -1;
    }
    s->step = js.sim.step;
    s->time = js.sim.time;
    s->n = js.sim.n;
    s->x = malloc(3 * s->n * sizeof *s->x + 1);
    s->r = malloc(s->n * sizeof *s->r + 1);
    if (s->x == NULL || s->r == NULL) {
        dust_job_state_free(&js);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    memcpy(s->x, js.sim.x, 3 * s->n * sizeof *s->x);
    for (size_t i = 0; i < s->n; i++)
        s->r[i] = js.sim.materials[js.sim.material[i]].radius;
    if (n_target != NULL)
        *n_target = js.n_target;
    if (scene != NULL)
        *scene = js.scene;
    dust_job_state_free(&js);
    return 0;
}

/* The --at list: up to MAX_AT non-negative finite times in us. */
static int parse_at(const char *text, double *at, size_t *n)
{
    *n = 0;
    const char *p = text;
    for (;;) {
        char *e;
        errno = 0;
        double v = strtod(p, &e);
        if (e == p || (*e != ',' && *e != '\0') || errno == ERANGE || !isfinite(v) || v < 0 || *n == MAX_AT) {
            size_t l = strcspn(p, ",");
            fprintf(stderr, "dustdemd render: --at: '%.*s' is not a time in us (non-negative numbers, comma-separated, "
                            "at most %d)\n",
                    (int)(l > 40 ? 40 : l), p, MAX_AT);
            return -1;
        }
        at[(*n)++] = v * 1e-6;
        if (*e == '\0')
            return 0;
        p = e + 1;
    }
}

static void free_states(states *ss)
{
    for (size_t i = 0; i < ss->n; i++) {
        free(ss->s[i].x);
        free(ss->s[i].r);
    }
    free(ss->s);
}

/* The render's geometry: centre (x0, y0, z0), ranges in um. */
typedef struct frame {
    double x0, y0, z0;
    double xlo, xhi, ylo, yhi;
} frame;

static bool in_slice(const state *s, size_t i, const frame *fr)
{
    return fabs(s->x[3 * i + 2] - fr->z0) <= s->r[i];
}

static int write_render_data(const char *absdir, const state *s, size_t n_target, const frame *fr, char *err,
                             size_t errlen)
{
    char name[64], path[PATH_MAX + 80], tmp[PATH_MAX + 80];
    snprintf(name, sizeof name, "render-%012" PRId64 ".dat", s->step);
    snprintf(path, sizeof path, "%s/%s", absdir, name);
    snprintf(tmp, sizeof tmp, "%s/.%s.tmp", absdir, name);
    FILE *f = fopen(tmp, "w");
    if (f == NULL) {
        snprintf(err, errlen, "cannot create %.1500s: %.200s", tmp, strerror(errno));
        return -1;
    }
    fprintf(f, "# x(um) y(um) radius(um) origin(0 target, 1 projectile) index -- grains within one radius of z = "
               "%.9g um, step %" PRId64 "\n",
            fr->z0 * 1e6, s->step);
    for (size_t i = 0; i < s->n; i++)
        if (in_slice(s, i, fr))
            fprintf(f, "%.6f %.6f %.6f %d %zu\n", (s->x[3 * i] - fr->x0) * 1e6, (s->x[3 * i + 1] - fr->y0) * 1e6,
                    s->r[i] * 1e6, i < n_target ? 0 : 1, i);
    bool ok = !ferror(f);
    ok = fclose(f) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        snprintf(err, errlen, "cannot write %.1500s: %.200s", path, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

#define COLOUR_TARGET "#2060c0"
#define COLOUR_PROJECTILE "#e07010"

static void gp_panel(FILE *f, const state *s, double t_r, bool small)
{
    fprintf(f, "set title \"");
    if (small)
        fprintf(f, "%.4g µs (%.2f T_R)", s->time * 1e6, s->time / t_r);
    else
        fprintf(f, "t = %.4g µs = %.2f T_R   (step %" PRId64 ")", s->time * 1e6, s->time / t_r, s->step);
    fprintf(f, "\"\nplot 'render-%012" PRId64 ".dat' using 1:($4 == 0 ? $2 : NaN):3 with circles lw 0.6 lc rgb '" COLOUR_TARGET
               "' title 'target', \\\n     '' using 1:($4 == 1 ? $2 : NaN):3 with circles lw 0.6 lc rgb '" COLOUR_PROJECTILE
               "' title 'projectile'\n",
            s->step);
}

static int write_render_script(const char *absdir, const state *sel, size_t n, const frame *fr, double t_r,
                               const char *dirname, char *err, size_t errlen)
{
    char path[PATH_MAX + 80], tmp[PATH_MAX + 80];
    snprintf(path, sizeof path, "%s/render.gp", absdir);
    snprintf(tmp, sizeof tmp, "%s/.render.gp.tmp", absdir);
    FILE *f = fopen(tmp, "w");
    if (f == NULL) {
        snprintf(err, errlen, "cannot create %.1500s: %.200s", tmp, strerror(errno));
        return -1;
    }
    double xr = fr->xhi - fr->xlo, yr = fr->yhi - fr->ylo;
    int w = 1000, h = (int)lround(110 + 860.0 * yr / xr);
    h = h < 300 ? 300 : h > 1400 ? 1400 : h;
    fprintf(f, "# cross-sections of %s (dustdemd render; run: gnuplot render.gp)\n", dirname);
    fprintf(f, "set terminal pngcairo size %d,%d noenhanced font 'sans,11'\n", w, h);
    fprintf(f, "set size ratio -1\nset xrange [%.6f:%.6f]\nset yrange [%.6f:%.6f]\n", fr->xlo, fr->xhi, fr->ylo, fr->yhi);
    fprintf(f, "set xlabel 'x, along the collision axis (µm)'\nset ylabel 'y (µm)'\n"
               "set key outside top right\nset tics out\n");
    /* outlines separate the grains; where they are many and small they would hide the colours */
    size_t most = 0;
    for (size_t i = 0; i < n; i++) {
        size_t k = 0;
        for (size_t g = 0; g < sel[i].n; g++)
            k += in_slice(&sel[i], g, fr);
        most = k > most ? k : most;
    }
    fprintf(f, "set style fill solid 1.0 %s\n", most <= 3000 ? "border lc rgb '#303030'" : "noborder");
    for (size_t i = 0; i < n; i++) {
        fprintf(f, "set output 'render-%012" PRId64 ".png'\n", sel[i].step);
        gp_panel(f, &sel[i], t_r, false);
    }
    /* the grid: all side by side, in time order */
    size_t cols = (size_t)ceil(sqrt(1.5 * (double)n)); /* about 3:2 panels across to down */
    cols = cols > n ? n : cols < 1 ? 1 : cols;
    size_t rows = (n + cols - 1) / cols;
    int pw = 380, ph = (int)lround(70 + 300.0 * yr / xr);
    ph = ph < 160 ? 160 : ph > 600 ? 600 : ph;
    fprintf(f, "set terminal pngcairo size %zu,%zu noenhanced font 'sans,9'\nset output 'render-grid.png'\n",
            cols * (size_t)pw, rows * (size_t)ph + 40);
    if (most > 600)
        fprintf(f, "set style fill solid 1.0 noborder\n");
    fprintf(f, "unset key\nset xlabel 'x (µm)'\nset ylabel 'y (µm)'\n"
               "set multiplot layout %zu,%zu title \"%s: target (blue) and projectile (orange), grains within one "
               "radius of the plane through the collision axis\"\n",
            rows, cols, dirname);
    for (size_t i = 0; i < n; i++)
        gp_panel(f, &sel[i], t_r, true);
    fprintf(f, "unset multiplot\n");
    bool ok = !ferror(f);
    ok = fclose(f) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        snprintf(err, errlen, "cannot write %.1500s: %.200s", path, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* The states of dir, sorted by step, unloaded but for the checkpoints. */
static int gather(const char *dir, states *ss, size_t *n_target, dust_scene *scene, char *err, size_t errlen)
{
    char first[PATH_MAX + 64], last[PATH_MAX + 64];
    if (first_last_ckpt(dir, first, last, sizeof first, err, errlen) != 0)
        return -1;
    state *s = push(ss);
    if (s == NULL)
        return snprintf(err, errlen, "out of memory"), -1;
    snprintf(s->path, sizeof s->path, "%s", first);
    if (read_checkpoint(s, n_target, scene, err, errlen) != 0)
        return -1;
    if (strcmp(first, last) != 0) {
        if ((s = push(ss)) == NULL)
            return snprintf(err, errlen, "out of memory"), -1;
        snprintf(s->path, sizeof s->path, "%s", last);
        if (read_checkpoint(s, NULL, NULL, err, errlen) != 0)
            return -1;
    }
    char sub[PATH_MAX + 32];
    snprintf(sub, sizeof sub, "%s/%s", dir, SNAP_SUBDIR);
    DIR *d = opendir(sub);
    if (d != NULL) {
        struct dirent *de;
        while ((de = readdir(d)) != NULL) {
            int64_t step;
            if (!snap_parse_name(de->d_name, &step))
                continue;
            bool dup = false;
            for (size_t i = 0; i < ss->n; i++)
                dup = dup || ss->s[i].step == step;
            if (dup)
                continue;
            if ((s = push(ss)) == NULL) {
                closedir(d);
                return snprintf(err, errlen, "out of memory"), -1;
            }
            if (snprintf(s->path, sizeof s->path, "%.3800s/%.255s", sub, de->d_name) >= (int)sizeof s->path) {
                ss->n--;
                continue;
            }
            s->snapshot = true;
            if (read_snapshot(s, false, err, errlen) != 0 || s->step != step) {
                /* a torn or foreign file: left out (the run may be writing it) */
                ss->n--;
                continue;
            }
        }
        closedir(d);
    }
    qsort(ss->s, ss->n, sizeof *ss->s, by_step);
    return 0;
}

int render_main(int argc, char **argv)
{
    const char *dir, *out, *at_text;
    int rc = parse_args("render", render_usage, argc, argv, &dir, &out, &at_text);
    if (rc != 0)
        return rc < 0 ? DUSTDEMD_EXIT_OK : rc;
    double at[MAX_AT];
    size_t n_at = 0;
    if (at_text != NULL && parse_at(at_text, at, &n_at) != 0)
        return DUSTDEMD_EXIT_USAGE;
    char err[2048];
    states ss = {0};
    size_t n_target = 0;
    dust_scene scene;
    memset(&scene, 0, sizeof scene);
    if (gather(dir, &ss, &n_target, &scene, err, sizeof err) != 0) {
        fprintf(stderr, "dustdemd render: %s\n", err);
        free_states(&ss);
        return DUSTDEMD_EXIT_USAGE;
    }
    double t_r = NAN;
    if (scene.kind == DUST_SETUP_COLLISION && scene.collision.crossing_radius > 0 &&
        scene.collision.relative_velocity > 0)
        t_r = scene.collision.crossing_radius / scene.collision.relative_velocity;
    if (!(t_r > 0) || n_target == 0) {
        fprintf(stderr, "dustdemd render: %s is not a collision of two aggregates\n", dir);
        free_states(&ss);
        return DUSTDEMD_EXIT_USAGE;
    }
    /* the selection: all, or the nearest to each --at time (each once) */
    bool *pick = calloc(ss.n, sizeof *pick);
    if (pick == NULL) {
        free_states(&ss);
        fprintf(stderr, "dustdemd render: out of memory\n");
        return DUSTDEMD_EXIT_SYSTEM;
    }
    for (size_t i = 0; i < ss.n; i++)
        pick[i] = n_at == 0;
    for (size_t k = 0; k < n_at; k++) {
        size_t best = 0;
        for (size_t i = 1; i < ss.n; i++)
            if (fabs(ss.s[i].time - at[k]) < fabs(ss.s[best].time - at[k]))
                best = i;
        pick[best] = true;
    }
    size_t m = 0;
    for (size_t i = 0; i < ss.n; i++)
        if (pick[i])
            ss.s[m++] = ss.s[i];
        else {
            free(ss.s[i].x);
            free(ss.s[i].r);
        }
    ss.n = m;
    free(pick);
    rc = DUSTDEMD_EXIT_OK;
    for (size_t i = 0; i < ss.n && rc == 0; i++) {
        if (ss.s[i].snapshot && read_snapshot(&ss.s[i], true, err, sizeof err) != 0)
            rc = DUSTDEMD_EXIT_USAGE;
        else if (ss.s[i].n != ss.s[0].n || n_target >= ss.s[i].n) {
            snprintf(err, sizeof err, "%.1000s holds %zu grains, the run %zu", ss.s[i].path, ss.s[i].n, ss.s[0].n);
            rc = DUSTDEMD_EXIT_USAGE;
        }
    }
    if (rc != 0) {
        fprintf(stderr, "dustdemd render: %s\n", err);
        free_states(&ss);
        return rc;
    }
    /* the frame: centred on the first state's centre of volume (the set-up's rest frame) */
    frame fr = {0};
    const state *s0 = &ss.s[0];
    double wsum = 0;
    for (size_t i = 0; i < s0->n; i++) {
        double w = s0->r[i] * s0->r[i] * s0->r[i];
        wsum += w;
        fr.x0 += w * s0->x[3 * i];
        fr.y0 += w * s0->x[3 * i + 1];
        fr.z0 += w * s0->x[3 * i + 2];
    }
    fr.x0 /= wsum;
    fr.y0 /= wsum;
    fr.z0 /= wsum;
    fr.xlo = fr.ylo = INFINITY;
    fr.xhi = fr.yhi = -INFINITY;
    for (size_t k = 0; k < ss.n; k++)
        for (size_t i = 0; i < ss.s[k].n; i++) {
            const state *s = &ss.s[k];
            if (!in_slice(s, i, &fr))
                continue;
            double x = (s->x[3 * i] - fr.x0) * 1e6, y = (s->x[3 * i + 1] - fr.y0) * 1e6, r = s->r[i] * 1e6;
            fr.xlo = fmin(fr.xlo, x - r);
            fr.xhi = fmax(fr.xhi, x + r);
            fr.ylo = fmin(fr.ylo, y - r);
            fr.yhi = fmax(fr.yhi, y + r);
        }
    if (!(fr.xhi > fr.xlo)) {
        fr.xlo = fr.ylo = -1;
        fr.xhi = fr.yhi = 1;
    }
    double pad = 0.04 * fmax(fr.xhi - fr.xlo, fr.yhi - fr.ylo);
    fr.xlo -= pad;
    fr.xhi += pad;
    fr.ylo -= pad;
    fr.yhi += pad;
    char absdir[PATH_MAX];
    if (report_mkdir_p(out) != 0 || realpath(out, absdir) == NULL) {
        fprintf(stderr, "dustdemd render: cannot create %s: %s\n", out, strerror(errno));
        free_states(&ss);
        return DUSTDEMD_EXIT_SYSTEM;
    }
    for (size_t k = 0; k < ss.n && rc == 0; k++)
        if (write_render_data(absdir, &ss.s[k], n_target, &fr, err, sizeof err) != 0)
            rc = DUSTDEMD_EXIT_SYSTEM;
    const char *base = strrchr(dir, '/') != NULL && strrchr(dir, '/')[1] != '\0' ? strrchr(dir, '/') + 1 : dir;
    if (rc == 0 && write_render_script(absdir, ss.s, ss.n, &fr, t_r, base, err, sizeof err) != 0)
        rc = DUSTDEMD_EXIT_SYSTEM;
    char **names = rc == 0 ? calloc(ss.n + 1, sizeof *names) : NULL;
    if (rc == 0 && names == NULL) {
        snprintf(err, sizeof err, "out of memory");
        rc = DUSTDEMD_EXIT_SYSTEM;
    }
    for (size_t k = 0; rc == 0 && k <= ss.n; k++) {
        names[k] = malloc(40);
        if (names[k] == NULL) {
            snprintf(err, sizeof err, "out of memory");
            rc = DUSTDEMD_EXIT_SYSTEM;
        } else if (k < ss.n)
            snprintf(names[k], 40, "render-%012" PRId64 ".png", ss.s[k].step);
        else
            snprintf(names[k], 40, "render-grid.png");
    }
    if (rc == 0) {
        report_status st = report_gnuplot_run("gnuplot", absdir, "render.gp", (const char *const *)names, ss.n + 1, err,
                                              sizeof err);
        if (st != REPORT_OK)
            rc = DUSTDEMD_EXIT_SYSTEM;
    }
    if (rc != 0)
        fprintf(stderr, "dustdemd render: %s\n", err);
    else
        for (size_t k = 0; k <= ss.n; k++)
            printf("%s/%s\n", out, names[k]);
    for (size_t k = 0; names != NULL && k <= ss.n; k++)
        free(names[k]);
    free(names);
    free_states(&ss);
    return rc;
}
