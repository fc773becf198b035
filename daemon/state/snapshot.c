/*
 * snapshot.c -- snapshot files and their XDMF sidecar (snapshot.h).
 *
 * The series is an in-memory list of (step, time, N) sorted by step; the
 * sidecar is regenerated from it after every snapshot (a few hundred bytes
 * per entry).  On open the list is rebuilt from the files on disk, reading
 * only each file's step, time and particle count.
 *
 * Layout: the series; reading an existing snapshot; writing one; the
 * sidecar.
 */
#define _POSIX_C_SOURCE 200809L

#include "snapshot.h"

#include <dirent.h>
#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "files.h"
#include "h5io.h"

#define SNAP_PREFIX "snapshot-"
#define SNAP_SUFFIX ".h5"
#define SNAP_DIGITS 12
#define SNAP_GRP "/dustdem/snapshot"

typedef struct snap_entry {
    int64_t step;
    double time;
    uint64_t n;
} snap_entry;

struct snap_series {
    char *dir;     /* run directory */
    char *subdir;  /* dir/snapshots */
    snap_entry *e;
    size_t n, cap;
};

bool snap_parse_name(const char *name, int64_t *step)
{
    return files_step_parse(name, SNAP_PREFIX, SNAP_DIGITS, SNAP_SUFFIX, step);
}

static void snap_name(char *buf, size_t cap, int64_t step)
{
    files_step_name(buf, cap, SNAP_PREFIX, SNAP_DIGITS, SNAP_SUFFIX, step);
}

/* Adds or replaces the entry of e.step, keeping the list sorted. */
static int series_put(snap_series *s, snap_entry e)
{
    size_t i = 0;
    while (i < s->n && s->e[i].step < e.step)
        i++;
    if (i < s->n && s->e[i].step == e.step) {
        s->e[i] = e;
        return 0;
    }
    if (s->n == s->cap) {
        size_t nc = s->cap ? 2 * s->cap : 64;
        snap_entry *ne = realloc(s->e, nc * sizeof *ne);
        if (ne == NULL)
            return -1;
        s->e = ne;
        s->cap = nc;
    }
    memmove(&s->e[i + 1], &s->e[i], (s->n - i) * sizeof *s->e);
    s->e[i] = e;
    s->n++;
    return 0;
}

/* Step, time and N of an open snapshot file (closed here).  N is taken
 * only when /particles/all/position stores its N x 3 doubles (the sidecar
 * tells viewers to read them). */
static int read_entry_open(hid_t f, const char *path, snap_entry *e, char *err, size_t errlen)
{
    int rank = 0;
    uint64_t dims[2] = {0, 0};
    char msg[512] = "";
    int rc = h5io_read_attr_numbers(f, SNAP_GRP, "step", H5IO_I64, &e->step, 1, msg, sizeof msg) ||
                     h5io_read_attr_numbers(f, SNAP_GRP, "time", H5IO_F64, &e->time, 1, msg, sizeof msg) ||
                     h5io_shape(f, "/particles/all/position", &rank, dims, msg, sizeof msg)
                 ? -1
                 : 0;
    if (rc != 0)
        snprintf(err, errlen, "%s: %s", path, msg);
    else if (rank != 2 || dims[1] != 3 || dims[0] > (uint64_t)INT32_MAX) {
        snprintf(err, errlen, "%s: /particles/all/position is not [N][3] with N <= %d", path, INT32_MAX);
        rc = -1;
    } else if (h5io_check_array(f, "/particles/all/position", H5IO_F64, (size_t)dims[0], 3, msg, sizeof msg) != 0) {
        snprintf(err, errlen, "%s: %s", path, msg);
        rc = -1;
    }
    e->n = dims[0];
    H5Fclose(f);
    H5Eclear2(H5E_DEFAULT);
    return rc;
}

/* Step, time and N of an existing snapshot file. */
static int read_entry(const char *path, snap_entry *e, char *err, size_t errlen)
{
    char h5[300];
    hid_t f = h5io_open_read(path, h5, sizeof h5);
    if (f < 0) {
        snprintf(err, errlen, "%s does not open: %s", path, h5);
        return -1;
    }
    return read_entry_open(f, path, e, err, errlen);
}

int snap_read_image(const void *image, size_t len, const char *name, int64_t *step, double *time, uint64_t *n,
                    char *err, size_t errlen)
{
    h5io_init();
    hid_t f = h5io_open_image(image, len, name, err, errlen);
    if (f < 0)
        return -1;
    snap_entry e = {0, 0, 0};
    int rc = read_entry_open(f, name, &e, err, errlen);
    *step = e.step;
    *time = e.time;
    *n = e.n;
    return rc;
}

int snap_series_open(snap_series **out, const char *dir, int64_t up_to_step, int *skipped, char *note,
                     size_t notelen, char *err, size_t errlen)
{
    *out = NULL;
    *skipped = 0;
    if (note && notelen)
        note[0] = '\0';
    h5io_init();
    snap_series *s = calloc(1, sizeof *s);
    size_t need = strlen(dir) + sizeof SNAP_SUBDIR + 2;
    if (s == NULL || (s->dir = strdup(dir)) == NULL || (s->subdir = malloc(need)) == NULL) {
        snap_series_destroy(&s);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    snprintf(s->subdir, need, "%s/%s", dir, SNAP_SUBDIR);
    if (files_mkdir_p(s->subdir, err, errlen) != 0) {
        snap_series_destroy(&s);
        return -1;
    }
    DIR *d = opendir(s->subdir);
    if (d == NULL) {
        snprintf(err, errlen, "cannot open directory %s: %s", s->subdir, strerror(errno));
        snap_series_destroy(&s);
        return -1;
    }
    struct dirent *de;
    int rc = 0;
    while ((de = readdir(d)) != NULL) {
        int64_t step;
        if (!snap_parse_name(de->d_name, &step) || step > up_to_step)
            continue;
        char msg[512];
        char *path = files_join(s->subdir, de->d_name);
        if (path == NULL) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
            break;
        }
        snap_entry e;
        int bad = read_entry(path, &e, msg, sizeof msg) != 0 || e.step != step;
        free(path);
        if (bad) {
            if (*skipped == 0 && note && notelen)
                snprintf(note, notelen, "%s", msg);
            (*skipped)++;
            continue;
        }
        if (series_put(s, e) != 0) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
            break;
        }
    }
    closedir(d);
    if (rc != 0) {
        snap_series_destroy(&s);
        return -1;
    }
    *out = s;
    return 0;
}

void snap_series_destroy(snap_series **sp)
{
    if (sp == NULL || *sp == NULL)
        return;
    free((*sp)->dir);
    free((*sp)->subdir);
    free((*sp)->e);
    free(*sp);
    *sp = NULL;
}

int64_t snap_last_step(const snap_series *s)
{
    return s->n ? s->e[s->n - 1].step : -1;
}

/* ---------------------------------------------------------- the sidecar */

#if defined(__GNUC__)
#define SNAP_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define SNAP_PRINTF(a, b)
#endif

/* printf into a growing buffer. */
static int append(char **buf, size_t *len, size_t *cap, const char *fmt, ...) SNAP_PRINTF(4, 5);

static int append(char **buf, size_t *len, size_t *cap, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int w = vsnprintf(*buf + *len, *cap - *len, fmt, ap);
        va_end(ap);
        if (w < 0)
            return -1;
        if ((size_t)w < *cap - *len) {
            *len += (size_t)w;
            return 0;
        }
        size_t nc = 2 * *cap + (size_t)w;
        char *nb = realloc(*buf, nc);
        if (nb == NULL)
            return -1;
        *buf = nb;
        *cap = nc;
    }
}

/* One DataItem of the sidecar. */
static int data_item(char **b, size_t *l, size_t *c, uint64_t n, int cols, const char *ntype, int prec,
                     const char *file, const char *dataset)
{
    char dims[64];
    if (cols)
        snprintf(dims, sizeof dims, "%" PRIu64 " %d", n, cols);
    else
        snprintf(dims, sizeof dims, "%" PRIu64, n);
    return append(b, l, c,
                  "          <DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">"
                  "%s/%s:%s</DataItem>\n",
                  dims, ntype, prec, SNAP_SUBDIR, file, dataset);
}

static int write_sidecar(const snap_series *s, char *err, size_t errlen)
{
    size_t cap = 4096, len = 0;
    char *b = malloc(cap);
    if (b == NULL) {
        snprintf(err, errlen, "out of memory writing %s", SNAP_XMF_NAME);
        return -1;
    }
    b[0] = '\0';
    int rc = append(&b, &len, &cap,
                    "<?xml version=\"1.0\" ?>\n"
                    "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
                    "<!-- dustdemd snapshots: one Polyvertex grid per file in " SNAP_SUBDIR "/ (snapshot.h) -->\n"
                    "<Xdmf Version=\"2.0\">\n"
                    "  <Domain>\n"
                    "    <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    static const struct {
        const char *name, *type, *ntype;
        int cols, prec;
    } attrs[] = {
        {"velocity", "Vector", "Float", 3, 8},
        {"angular_velocity", "Vector", "Float", 3, 8},
        {"radius", "Scalar", "Float", 0, 8},
        {"fragment", "Scalar", "Int", 0, 4},
        {"id", "Scalar", "Int", 0, 4},
    };
    for (size_t i = 0; rc == 0 && i < s->n; i++) {
        const snap_entry *e = &s->e[i];
        char file[64];
        snap_name(file, sizeof file, e->step);
        rc = append(&b, &len, &cap,
                    "      <Grid Name=\"step %" PRId64 "\" GridType=\"Uniform\">\n"
                    "        <Time Value=\"%.17g\"/>\n"
                    "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%" PRIu64
                    "\" NodesPerElement=\"1\"/>\n"
                    "        <Geometry GeometryType=\"XYZ\">\n",
                    e->step, e->time, e->n);
        rc = rc || data_item(&b, &len, &cap, e->n, 3, "Float", 8, file, "/particles/all/position") ||
             append(&b, &len, &cap, "        </Geometry>\n");
        for (size_t a = 0; rc == 0 && a < sizeof attrs / sizeof attrs[0]; a++) {
            char ds[64];
            snprintf(ds, sizeof ds, "/particles/all/%s", attrs[a].name);
            rc = append(&b, &len, &cap, "        <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"Node\">\n",
                        attrs[a].name, attrs[a].type) ||
                 data_item(&b, &len, &cap, e->n, attrs[a].cols, attrs[a].ntype, attrs[a].prec, file, ds) ||
                 append(&b, &len, &cap, "        </Attribute>\n");
        }
        rc = rc || append(&b, &len, &cap, "      </Grid>\n");
    }
    rc = rc || append(&b, &len, &cap, "    </Grid>\n  </Domain>\n</Xdmf>\n");
    if (rc != 0) {
        free(b);
        snprintf(err, errlen, "out of memory writing %s", SNAP_XMF_NAME);
        return -1;
    }
    rc = files_write_atomic(s->dir, SNAP_XMF_NAME, b, len, err, errlen);
    free(b);
    return rc;
}

/* ------------------------------------------------------------- writing */

static int write_file(hid_t f, const dust_sim *sim, const dust_fragments *fr, char *err, size_t errlen)
{
    size_t n = dust_sim_n(sim);
    double *radius = malloc((n ? n : 1) * sizeof *radius);
    int32_t *id = malloc((n ? n : 1) * sizeof *id);
    if (radius == NULL || id == NULL) {
        free(radius);
        free(id);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < n; i++) {
        radius[i] = dust_sim_radius(sim, i);
        id[i] = (int32_t)i;
    }
    int64_t step = dust_sim_steps(sim), nfrag = (int64_t)fr->n_fragments;
    double time = dust_sim_time(sim);
    const int32_t schema[2] = {1, 0};
    int rc = h5io_write_h5md(f, err, errlen) ||
                     h5io_write_array(f, "/particles/all/position", H5IO_F64, n, 3, dust_sim_positions(sim), false,
                                      "m", err, errlen) ||
                     h5io_write_array(f, "/particles/all/velocity", H5IO_F64, n, 3, dust_sim_velocities(sim), false,
                                      "m s-1", err, errlen) ||
                     h5io_write_array(f, "/particles/all/angular_velocity", H5IO_F64, n, 3, dust_sim_spins(sim),
                                      false, "s-1", err, errlen) ||
                     h5io_write_array(f, "/particles/all/radius", H5IO_F64, n, 0, radius, false, "m", err, errlen) ||
                     h5io_write_array(f, "/particles/all/id", H5IO_I32, n, 0, id, true, NULL, err, errlen) ||
                     h5io_write_array(f, "/particles/all/fragment", H5IO_I32, n, 0, fr->label, true, NULL, err,
                                      errlen) ||
                     h5io_make_groups(f, SNAP_GRP, err, errlen) ||
                     h5io_attr_numbers(f, SNAP_GRP, "schema_version", H5IO_I32, schema, 2, err, errlen) ||
                     h5io_attr_numbers(f, SNAP_GRP, "step", H5IO_I64, &step, 0, err, errlen) ||
                     h5io_attr_numbers(f, SNAP_GRP, "time", H5IO_F64, &time, 0, err, errlen) ||
                     h5io_attr_numbers(f, SNAP_GRP, "n_fragments", H5IO_I64, &nfrag, 0, err, errlen)
                 ? -1
                 : 0;
    free(radius);
    free(id);
    return rc;
}

int snap_write(snap_series *s, const dust_sim *sim, uint64_t *bytes, char *err, size_t errlen)
{
    h5io_init();
    int64_t step = dust_sim_steps(sim);
    size_t n = dust_sim_n(sim);
    char name[64], msg[1024] = "";
    snap_name(name, sizeof name, step);
    dust_fragments fr;
    dust_status fst = dust_sim_fragments(sim, &fr);
    if (fst != DUST_OK) {
        snprintf(err, errlen, "snapshot at step %" PRId64 ": cannot compute fragments (%s)", step,
                 dust_strerror(fst));
        return -1;
    }
    void *image = NULL;
    size_t len = 0;
    hid_t f = h5io_create_in_memory(name, n * 96 + ((size_t)1 << 20), msg, sizeof msg);
    int rc = f < 0 ? -1 : 0;
    if (rc == 0 && write_file(f, sim, &fr, msg, sizeof msg) != 0) {
        H5Fclose(f);
        H5Eclear2(H5E_DEFAULT);
        rc = -1;
    } else if (rc == 0) {
        rc = h5io_close_to_image(f, &image, &len, msg, sizeof msg);
    }
    dust_fragments_free(&fr);
    if (rc == 0)
        rc = files_write_atomic(s->subdir, name, image, len, msg, sizeof msg);
    free(image);
    if (rc != 0) {
        snprintf(err, errlen, "snapshot at step %" PRId64 " not written: %s", step, msg);
        return -1;
    }
    if (bytes != NULL)
        *bytes = (uint64_t)len;
    snap_entry e = {step, dust_sim_time(sim), (uint64_t)n};
    if (series_put(s, e) != 0) {
        snprintf(err, errlen, "snapshot at step %" PRId64 ": out of memory", step);
        return -1;
    }
    return write_sidecar(s, err, errlen);
}
