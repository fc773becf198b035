/*
 * checkpoint.c -- dust_job_state <-> one HDF5 file (layout and checks:
 * checkpoint.h), and the checkpoint directory (list, prune, set aside).
 *
 * Everything that is not a bulk array is described by two column tables
 * (int_cols, real_cols): a name, and where the value lives in
 * dust_job_state.  The writer packs the job state through them into the
 * datasets /dustdem/restart/integers and /dustdem/restart/reals with the
 * names as the `columns` attribute; the reader checks the names column by
 * column (a file whose columns differ is not of this schema) and unpacks
 * through the same table, checking each value's range.  The bulk arrays
 * are one more table (array_rows): HDF5 path, element type, shape, and the
 * pointer member of dust_state.  So the file layout and the code cannot
 * drift apart, and adding a field is adding a row.  A new column changes
 * the shape of its dataset, so older files no longer read: that is a new
 * schema major version (CKPT_SCHEMA_MAJOR); a new optional dataset that
 * older readers may ignore is a minor one.
 *
 * Layout: identity and names; the tables; packing and hashes; the writer;
 * the reader; the directory functions.
 */
#define _POSIX_C_SOURCE 200809L

#include "checkpoint.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "fault.h"
#include "files.h"
#include "h5io.h"

#define GRP "/dustdem/restart"
#define CKPT_PREFIX "checkpoint-"
#define CKPT_SUFFIX ".h5"
#define CKPT_STEP_DIGITS 12
#define SCENE_TEXT_MAX (1u << 20)

#ifndef DUSTDEMD_BUILD_INFO
#define DUSTDEMD_BUILD_INFO "unknown build"
#endif

#if defined(__GNUC__)
#define CKPT_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define CKPT_PRINTF(a, b)
#endif

/* ------------------------------------------------- identity and names */

static char g_model_id[24];

static void make_model_id(void)
{
    uint64_t h = dust_fnv1a(DUST_FNV1A_BASIS, "dustdem model", 13);
    for (int k = 0; k < DUST_KIND_COUNT; k++) {
        const char *kind = dust_effect_kind_name((dust_effect_kind)k);
        h = dust_fnv1a(h, kind, strlen(kind) + 1);
        for (int i = 0; dust_effect_registered((dust_effect_kind)k, i) != NULL; i++) {
            const char *name = dust_effect_registered((dust_effect_kind)k, i);
            h = dust_fnv1a(h, name, strlen(name) + 1);
        }
    }
    const uint64_t sizes[4] = {CKPT_SCHEMA_MAJOR, sizeof(dust_state), sizeof(dust_job_state), sizeof(dust_scene)};
    h = dust_fnv1a(h, sizes, sizeof sizes);
    snprintf(g_model_id, sizeof g_model_id, "m%016" PRIx64, h);
}

const char *ckpt_model_id(void)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT; /* the job server writes from worker threads */
    pthread_once(&once, make_model_id);
    return g_model_id;
}

void ckpt_file_name(char *buf, size_t cap, int64_t step)
{
    files_step_name(buf, cap, CKPT_PREFIX, CKPT_STEP_DIGITS, CKPT_SUFFIX, step);
}

bool ckpt_parse_name(const char *name, int64_t *step)
{
    return files_step_parse(name, CKPT_PREFIX, CKPT_STEP_DIGITS, CKPT_SUFFIX, step);
}

/* ---------------------------------------------------------- the tables */

typedef enum col_kind {
    C_I64,      /* int64_t */
    C_SIZE,     /* size_t, >= 0 */
    C_INT,      /* int */
    C_BOOL,     /* bool, 0 or 1 */
    C_CREATION, /* dust_creation */
    C_REASON,   /* dust_stop_reason */
    C_OUTCOME,  /* dust_outcome */
    C_U64,      /* uint64_t, stored as the int64 of the same bits */
    C_HAS       /* whether the pointer member is non-NULL (optional arrays) */
} col_kind;

typedef struct int_col {
    const char *name;
    col_kind kind;
    size_t off; /* in dust_job_state */
} int_col;

typedef struct real_col {
    const char *name;
    size_t off; /* double member of dust_job_state */
} real_col;

#define JS(m) offsetof(dust_job_state, m)
#define HIST(k, p, i) {p ".histogram." #i, C_SIZE, JS(aggregates[k].histogram[i])}
#define AGG_INTS(k, p)                                                                                             \
    {p ".n", C_SIZE, JS(aggregates[k].n)}, {p ".sites", C_SIZE, JS(aggregates[k].sites)},                          \
        {p ".contacts", C_SIZE, JS(aggregates[k].contacts)},                                                       \
        {p ".components", C_SIZE, JS(aggregates[k].components)},                                                   \
        {p ".removal_skips", C_SIZE, JS(aggregates[k].removal_skips)}, HIST(k, p, 0), HIST(k, p, 1),               \
        HIST(k, p, 2), HIST(k, p, 3), HIST(k, p, 4), HIST(k, p, 5), HIST(k, p, 6), HIST(k, p, 7), HIST(k, p, 8),   \
        HIST(k, p, 9), HIST(k, p, 10), HIST(k, p, 11), HIST(k, p, 12),                                             \
        {p ".misses", C_SIZE, JS(aggregates[k].misses)},                                                           \
        {p ".profile.0", C_SIZE, JS(aggregates[k].profile[0])},                                                    \
        {p ".profile.1", C_SIZE, JS(aggregates[k].profile[1])},                                                    \
        {p ".profile.2", C_SIZE, JS(aggregates[k].profile[2])},                                                    \
        {p ".profile.3", C_SIZE, JS(aggregates[k].profile[3])},                                                    \
        {p ".profile.4", C_SIZE, JS(aggregates[k].profile[4])},                                                    \
        {p ".source_particles", C_SIZE, JS(aggregates[k].source_particles)},                                       \
        {p ".source_hash", C_U64, JS(aggregates[k].source_hash)},                                                 \
        {p ".relax_steps", C_SIZE, JS(aggregates[k].relax_steps)},                                                 \
        {p ".compress_passes", C_SIZE, JS(aggregates[k].compress_passes)},                                         \
        {p ".compress_steps", C_SIZE, JS(aggregates[k].compress_steps)},                                           \
        {p ".compress_rows", C_SIZE, JS(aggregates[k].compress_rows)}
/* the 16 rows (DUST_COMPRESS_ROWS) of a compressed aggregate's P(phi) table */
#define COMP_ROW(k, p, m, name, i) {p ".compression." name "." #i, JS(aggregates[k].m[i])}
#define COMP_ROWS(k, p, m, name)                                                                                   \
    COMP_ROW(k, p, m, name, 0), COMP_ROW(k, p, m, name, 1), COMP_ROW(k, p, m, name, 2), COMP_ROW(k, p, m, name, 3),   \
        COMP_ROW(k, p, m, name, 4), COMP_ROW(k, p, m, name, 5), COMP_ROW(k, p, m, name, 6),                        \
        COMP_ROW(k, p, m, name, 7), COMP_ROW(k, p, m, name, 8), COMP_ROW(k, p, m, name, 9),                        \
        COMP_ROW(k, p, m, name, 10), COMP_ROW(k, p, m, name, 11), COMP_ROW(k, p, m, name, 12),                     \
        COMP_ROW(k, p, m, name, 13), COMP_ROW(k, p, m, name, 14), COMP_ROW(k, p, m, name, 15)
_Static_assert(DUST_COMPRESS_ROWS == 16, "COMP_ROWS lists 16 rows");
#define AGG_REALS(k, p)                                                                                            \
    {p ".coordination", JS(aggregates[k].coordination)},                                                           \
        {p ".coordination_interior", JS(aggregates[k].coordination_interior)},                                     \
        {p ".radius_of_gyration", JS(aggregates[k].radius_of_gyration)},                                           \
        {p ".characteristic_radius", JS(aggregates[k].characteristic_radius)},                                     \
        {p ".filling_factor", JS(aggregates[k].filling_factor)},                                                   \
        {p ".extraction_bias", JS(aggregates[k].extraction_bias)},                                                 \
        {p ".profile_radius", JS(aggregates[k].profile_radius)},                                                   \
        {p ".profile_filling_factor.0", JS(aggregates[k].profile_filling[0])},                                     \
        {p ".profile_filling_factor.1", JS(aggregates[k].profile_filling[1])},                                     \
        {p ".profile_filling_factor.2", JS(aggregates[k].profile_filling[2])},                                     \
        {p ".profile_filling_factor.3", JS(aggregates[k].profile_filling[3])},                                     \
        {p ".profile_filling_factor.4", JS(aggregates[k].profile_filling[4])},                                     \
        {p ".relax_kinetic", JS(aggregates[k].relax_kinetic)},                                                     \
        {p ".source_filling_factor", JS(aggregates[k].source_filling_factor)},                                     \
        COMP_ROWS(k, p, compress_phi, "phi_wall"), COMP_ROWS(k, p, compress_phi_rc, "phi_rc"),                     \
        COMP_ROWS(k, p, compress_pressure, "pressure")

static const int_col int_cols[] = {
    {"step", C_I64, JS(sim.step)},
    {"n", C_SIZE, JS(sim.n)},
    {"n_contacts", C_SIZE, JS(sim.n_contacts)},
    {"n_materials", C_INT, JS(sim.n_materials)},
    {"creation", C_CREATION, JS(sim.creation)},
    {"counters.contacts", C_I64, JS(sim.counters.contacts)},
    {"counters.created", C_I64, JS(sim.counters.created)},
    {"counters.deleted", C_I64, JS(sim.counters.deleted)},
    {"counters.inelastic_sliding", C_I64, JS(sim.counters.inel_sliding)},
    {"counters.inelastic_rolling", C_I64, JS(sim.counters.inel_rolling)},
    {"counters.inelastic_twisting", C_I64, JS(sim.counters.inel_twisting)},
    {"counters.neighbour_builds", C_I64, JS(sim.counters.nlist_builds)},
    {"job.n_target", C_SIZE, JS(n_target)},
    {"job.n_projectile", C_SIZE, JS(n_projectile)},
    {"job.max_steps", C_I64, JS(max_steps)},
    {"job.check_every", C_I64, JS(check_every)},
    {"job.next_check", C_I64, JS(next_check)},
    {"job.seen_events", C_I64, JS(seen_events)},
    {"job.n_largest", C_SIZE, JS(n_largest)},
    {"job.n_fragments", C_SIZE, JS(n_fragments)},
    {"job.finished", C_BOOL, JS(finished)},
    {"job.stop_reason", C_REASON, JS(reason)},
    {"job.decision.reached", C_BOOL, JS(decision.reached)},
    {"job.decision.step", C_I64, JS(decision.step)},
    {"job.decision.n_largest", C_SIZE, JS(decision.n_largest)},
    {"job.decision.n_fragments", C_SIZE, JS(decision.n_fragments)},
    {"job.decision.outcome", C_OUTCOME, JS(decision.outcome)},
    AGG_INTS(0, "aggregate.target"),
    AGG_INTS(1, "aggregate.projectile"),
    {"has.sqrt_q", C_HAS, JS(sim.sqrt_q)},
    {"has.pointer_i", C_HAS, JS(sim.ni)},
    {"has.pointer_j", C_HAS, JS(sim.nj)},
    {"has.twist_angle", C_HAS, JS(sim.phi)},
    {"has.normal_prev", C_HAS, JS(sim.nc_prev)},
    {"has.damping_force", C_HAS, JS(sim.f_damp)},
};
#define N_INT_COLS (sizeof int_cols / sizeof int_cols[0])

static const real_col real_cols[] = {
    {"time", JS(sim.time)},
    {"time_step", JS(sim.time_step)},
    {"skin", JS(sim.skin)},
    {"effects.damping_ratio", JS(sim.effects.damping_ratio)},
    {"effects.t_vis", JS(sim.effects.t_vis)},
    {"energy.formed", JS(sim.e_formed)},
    {"energy.broken", JS(sim.e_broken)},
    {"energy.inelastic_sliding", JS(sim.e_inel_sliding)},
    {"energy.inelastic_rolling", JS(sim.e_inel_rolling)},
    {"energy.inelastic_twisting", JS(sim.e_inel_twisting)},
    {"energy.damping", JS(sim.e_damping)},
    {"job.coordination_initial", JS(coordination_initial)},
    {"job.t_last_event", JS(t_last_event)},
    {"job.t_last_stretch", JS(t_last_stretch)},
    {"job.stretch_low", JS(stretch_low)},
    {"job.t_last_dissipation", JS(t_last_dissipation)},
    {"job.inelastic_prev", JS(inelastic_prev)},
    {"job.decision.time", JS(decision.time)},
    {"job.decision.f_gro", JS(decision.f_gro)},
    {"energy_initial.kinetic_translational", JS(energy_initial.kin_trans)},
    {"energy_initial.kinetic_rotational", JS(energy_initial.kin_rot)},
    {"energy_initial.u_normal", JS(energy_initial.u_normal)},
    {"energy_initial.u_sliding", JS(energy_initial.u_sliding)},
    {"energy_initial.u_rolling", JS(energy_initial.u_rolling)},
    {"energy_initial.u_twisting", JS(energy_initial.u_twisting)},
    {"energy_initial.formed", JS(energy_initial.formed)},
    {"energy_initial.broken", JS(energy_initial.broken)},
    {"energy_initial.inelastic_sliding", JS(energy_initial.inel_sliding)},
    {"energy_initial.inelastic_rolling", JS(energy_initial.inel_rolling)},
    {"energy_initial.inelastic_twisting", JS(energy_initial.inel_twisting)},
    {"energy_initial.damping", JS(energy_initial.damping)},
    {"energy_initial.total", JS(energy_initial.total)},
    AGG_REALS(0, "aggregate.target"),
    AGG_REALS(1, "aggregate.projectile"),
};
#define N_REAL_COLS (sizeof real_cols / sizeof real_cols[0])

static const char *const material_cols[DUST_MATERIAL_FIELDS] = {"radius", "density", "youngs_modulus", "poisson_ratio",
                                             "surface_energy", "critical_rolling_displacement"};
static const char *const material_units[6] = {"m", "kg m-3", "kg m-1 s-2", "", "kg s-2", "m"};

static const char *const run_cols[5] = {"checkpoint.every_steps", "checkpoint.every_seconds", "checkpoint.keep",
                                        "checkpoint.stop_on_error", "snapshots.every_steps"};

/* The bulk arrays, in the order they are written. */
typedef struct array_row {
    const char *path;
    h5io_type type;
    size_t cols;      /* 0: 1-D */
    bool per_contact; /* M rows, else N */
    size_t off;       /* pointer member of dust_state */
    bool optional;    /* NULL when the effect that needs it is off */
    bool compress;    /* integer data: shuffle + deflate(1) */
    const char *unit;
} array_row;

#define ST(m) offsetof(dust_state, m)
static const array_row array_rows[] = {
    {"/particles/all/position", H5IO_F64, 3, false, ST(x), false, false, "m"},
    {"/particles/all/velocity", H5IO_F64, 3, false, ST(v), false, false, "m s-1"},
    {"/particles/all/angular_velocity", H5IO_F64, 3, false, ST(w), false, false, "s-1"},
    {"/particles/all/force", H5IO_F64, 3, false, ST(f), false, false, "kg m s-2"},
    {"/particles/all/torque", H5IO_F64, 3, false, ST(t), false, false, "kg m+2 s-2"},
    {"/particles/all/species", H5IO_U8, 0, false, ST(material), false, true, NULL},
    {"/connectivity/contacts", H5IO_I32, 2, true, ST(pairs), false, true, NULL},
    {GRP "/x_ref", H5IO_F64, 3, false, ST(x_ref), false, false, "m"},
    {GRP "/contacts/sqrt_q", H5IO_F64, 0, true, ST(sqrt_q), true, false, NULL},
    {GRP "/contacts/pointer_i", H5IO_F64, 3, true, ST(ni), true, false, NULL},
    {GRP "/contacts/pointer_j", H5IO_F64, 3, true, ST(nj), true, false, NULL},
    {GRP "/contacts/twist_angle", H5IO_F64, 0, true, ST(phi), true, false, NULL},
    {GRP "/contacts/normal_prev", H5IO_F64, 3, true, ST(nc_prev), true, false, NULL},
    {GRP "/contacts/damping_force", H5IO_F64, 0, true, ST(f_damp), true, false, "kg m s-2"},
};
#define N_ARRAYS (sizeof array_rows / sizeof array_rows[0])

static void *array_get(const dust_state *st, const array_row *r)
{
    void *p;
    memcpy(&p, (const char *)st + r->off, sizeof p);
    return p;
}

static void array_set(dust_state *st, const array_row *r, void *p)
{
    memcpy((char *)st + r->off, &p, sizeof p);
}

static size_t elem_size(h5io_type t)
{
    return t == H5IO_U8 ? 1 : t == H5IO_I32 ? 4 : 8;
}

/* The C_HAS column of an optional array row. */
static size_t has_col_of(const array_row *r)
{
    for (size_t c = 0; c < N_INT_COLS; c++)
        if (int_cols[c].kind == C_HAS && int_cols[c].off == JS(sim) + r->off)
            return c;
    return N_INT_COLS;
}

/* -------------------------------------------------- packing and hashes */

static void pack_ints(const dust_job_state *js, int64_t *out)
{
    for (size_t c = 0; c < N_INT_COLS; c++) {
        const char *p = (const char *)js + int_cols[c].off;
        switch (int_cols[c].kind) {
        case C_I64: {
            int64_t v;
            memcpy(&v, p, sizeof v);
            out[c] = v;
            break;
        }
        case C_SIZE: {
            size_t v;
            memcpy(&v, p, sizeof v);
            out[c] = (int64_t)v;
            break;
        }
        case C_INT: {
            int v;
            memcpy(&v, p, sizeof v);
            out[c] = v;
            break;
        }
        case C_BOOL: {
            bool v;
            memcpy(&v, p, sizeof v);
            out[c] = v ? 1 : 0;
            break;
        }
        case C_CREATION: {
            dust_creation v;
            memcpy(&v, p, sizeof v);
            out[c] = (int64_t)v;
            break;
        }
        case C_REASON: {
            dust_stop_reason v;
            memcpy(&v, p, sizeof v);
            out[c] = (int64_t)v;
            break;
        }
        case C_OUTCOME: {
            dust_outcome v;
            memcpy(&v, p, sizeof v);
            out[c] = (int64_t)v;
            break;
        }
        case C_U64: {
            uint64_t v;
            memcpy(&v, p, sizeof v);
            memcpy(&out[c], &v, sizeof v);
            break;
        }
        case C_HAS: {
            void *v;
            memcpy(&v, p, sizeof v);
            out[c] = v != NULL;
            break;
        }
        }
    }
}

static void pack_reals(const dust_job_state *js, double *out)
{
    for (size_t c = 0; c < N_REAL_COLS; c++)
        memcpy(&out[c], (const char *)js + real_cols[c].off, sizeof(double));
}

static void pack_run(const proto_run_options *r, double *out)
{
    out[0] = (double)r->checkpoint_every_steps;
    out[1] = r->checkpoint_every_seconds;
    out[2] = (double)r->checkpoint_keep;
    out[3] = r->checkpoint_stop_on_error ? 1.0 : 0.0;
    out[4] = (double)r->snapshot_every_steps;
}

/* Effect names, each NUL-padded to DUST_EFFECT_NAME_MAX bytes. */
static void pack_effects(const dust_effects *e, char out[DUST_KIND_COUNT][DUST_EFFECT_NAME_MAX])
{
    memset(out, 0, (size_t)DUST_KIND_COUNT * DUST_EFFECT_NAME_MAX);
    for (int k = 0; k < DUST_KIND_COUNT; k++)
        memcpy(out[k], e->name[k], strnlen(e->name[k], DUST_EFFECT_NAME_MAX - 1));
}

uint64_t ckpt_job_hash(const dust_job_state *js, const char *scene_json, size_t len, const proto_run_options *run)
{
    uint64_t h = dust_fnv1a(DUST_FNV1A_BASIS, "dustdem job 1", 13);
    uint64_t l = len;
    h = dust_fnv1a(h, &l, sizeof l);
    h = dust_fnv1a(h, scene_json, len);
    int64_t ints[N_INT_COLS];
    double reals[N_REAL_COLS], runv[5];
    pack_ints(js, ints);
    pack_reals(js, reals);
    h = dust_fnv1a(h, ints, sizeof ints);
    h = dust_fnv1a(h, reals, sizeof reals);
    int nm = js->sim.n_materials;
    for (int a = 0; a < nm && a < DUST_MAX_MATERIALS; a++) {
        double v[DUST_MATERIAL_FIELDS];
        dust_material_values(&js->sim.materials[a], v);
        h = dust_fnv1a(h, v, sizeof v);
    }
    char names[DUST_KIND_COUNT][DUST_EFFECT_NAME_MAX];
    pack_effects(&js->sim.effects, names);
    h = dust_fnv1a(h, names, sizeof names);
    pack_run(run, runv);
    h = dust_fnv1a(h, runv, sizeof runv);
    if (run->diagnostics_every_steps != PROTO_DIAG_UNSET) {
        /* only when set: checkpoints written before the option hash as before */
        double dv = (double)run->diagnostics_every_steps;
        h = dust_fnv1a(h, &dv, sizeof dv);
    }
    return h;
}

/* The resolved scene as compact JSON text; checks that it decodes to a
 * scene that encodes to the same text (so the restored scene is the same,
 * field for field).  malloc'd; NULL with a message on failure. */
static char *scene_text(const dust_scene *sc, char *err, size_t errlen)
{
    char spare[256];
    if (err == NULL || errlen == 0) {
        err = spare;
        errlen = sizeof spare;
    }
    cJSON *j = proto_scene_to_json(sc);
    char *text = j ? cJSON_PrintUnformatted(j) : NULL;
    cJSON_Delete(j);
    if (text == NULL) {
        snprintf(err, errlen, "out of memory encoding the scene");
        return NULL;
    }
    dust_scene back;
    char msg[256];
    dust_status st = proto_scene_parse(text, strlen(text), &back, msg, sizeof msg);
    cJSON *j2 = st == DUST_OK ? proto_scene_to_json(&back) : NULL;
    char *text2 = j2 ? cJSON_PrintUnformatted(j2) : NULL;
    cJSON_Delete(j2);
    bool same = text2 != NULL && strcmp(text, text2) == 0;
    free(text2);
    if (!same) {
        snprintf(err, errlen, "the resolved scene does not survive its JSON round trip (%s)",
                 st == DUST_OK ? "the re-encoded text differs" : msg);
        free(text);
        return NULL;
    }
    return text;
}

/* ---------------------------------------------------------------- writer */

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void utc_now(char *buf, size_t cap)
{
    time_t t = time(NULL);
    struct tm tm;
    if (gmtime_r(&t, &tm) == NULL || strftime(buf, cap, "%Y-%m-%dT%H:%M:%SZ", &tm) == 0)
        snprintf(buf, cap, "unknown");
}

static const char *const stage_text[FAULT_N_STAGES] = {
    "after creating the file", "half-way through", "before fsync", "before the rename", "before the directory fsync"};

/* An injected failure at a fault point: a message like a real one. */
static int injected(fault_stage s, const char *tmp, char *err, size_t errlen)
{
    if (fault_point(s) == 0)
        return 0;
    snprintf(err, errlen, "writing %s %s: %s (injected by DUSTDEM_FAULT)", tmp, stage_text[s], strerror(errno));
    return -1;
}

/* Writes the whole file into the open (in-memory) handle, but the state
 * hash attribute. */
static int write_contents(hid_t file, const dust_job_state *js, const ckpt_meta *meta, const char *scene,
                          uint64_t job_hash, char *err, size_t errlen)
{
    const dust_state *st = &js->sim;
    size_t n = st->n, m = st->n_contacts;
    if (h5io_write_h5md(file, err, errlen) != 0)
        return -1;

    int32_t *id = malloc((n ? n : 1) * sizeof *id);
    if (id == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    for (size_t i = 0; i < n; i++)
        id[i] = (int32_t)i;
    int rc = h5io_write_array(file, "/particles/all/id", H5IO_I32, n, 0, id, true, NULL, err, errlen);
    free(id);
    if (rc != 0 || h5io_make_groups(file, "/connectivity", err, errlen) != 0 ||
        h5io_make_groups(file, GRP "/contacts", err, errlen) != 0)
        return -1;

    for (size_t a = 0; a < N_ARRAYS; a++) {
        const array_row *r = &array_rows[a];
        const void *data = array_get(st, r);
        if (data == NULL && r->optional)
            continue;
        if (data == NULL) {
            snprintf(err, errlen, "the state lacks the array for %s", r->path);
            return -1;
        }
        if (h5io_write_array(file, r->path, r->type, r->per_contact ? m : n, r->cols, data, r->compress, r->unit,
                             err, errlen) != 0)
            return -1;
    }
    if (h5io_attr_reference(file, "/connectivity/contacts", "particles_group", "/particles/all", err, errlen) != 0)
        return -1;

    /* the private group */
    int64_t ints[N_INT_COLS];
    double reals[N_REAL_COLS], runv[5];
    const char *int_names[N_INT_COLS], *real_names[N_REAL_COLS];
    pack_ints(js, ints);
    pack_reals(js, reals);
    pack_run(&meta->run, runv);
    const double diagv = meta->run.diagnostics_every_steps == PROTO_DIAG_UNSET
                             ? NAN
                             : (double)meta->run.diagnostics_every_steps;
    for (size_t c = 0; c < N_INT_COLS; c++)
        int_names[c] = int_cols[c].name;
    for (size_t c = 0; c < N_REAL_COLS; c++)
        real_names[c] = real_cols[c].name;
    double mats[DUST_MAX_MATERIALS][6];
    int nm = st->n_materials;
    for (int i = 0; i < nm; i++) {
        const dust_material *mt = &st->materials[i];
        mats[i][0] = mt->radius;
        mats[i][1] = mt->density;
        mats[i][2] = mt->youngs_modulus;
        mats[i][3] = mt->poisson_ratio;
        mats[i][4] = mt->surface_energy;
        mats[i][5] = mt->critical_rolling_displacement;
    }
    char names[DUST_KIND_COUNT][DUST_EFFECT_NAME_MAX];
    const char *name_ptrs[DUST_KIND_COUNT], *kinds[DUST_KIND_COUNT];
    pack_effects(&st->effects, names);
    for (int k = 0; k < DUST_KIND_COUNT; k++) {
        name_ptrs[k] = names[k];
        kinds[k] = dust_effect_kind_name((dust_effect_kind)k);
    }
    const int32_t schema[2] = {CKPT_SCHEMA_MAJOR, CKPT_SCHEMA_MINOR};
    const int32_t threads = meta->threads;
    char when[40];
    utc_now(when, sizeof when);
    if (h5io_write_text(file, GRP "/scene_json", scene, strlen(scene), err, errlen) ||
        h5io_write_array(file, GRP "/integers", H5IO_I64, N_INT_COLS, 0, ints, true, NULL, err, errlen) ||
        h5io_attr_strings(file, GRP "/integers", "columns", int_names, N_INT_COLS, err, errlen) ||
        h5io_write_array(file, GRP "/reals", H5IO_F64, N_REAL_COLS, 0, reals, false, NULL, err, errlen) ||
        h5io_attr_strings(file, GRP "/reals", "columns", real_names, N_REAL_COLS, err, errlen) ||
        h5io_write_array(file, GRP "/materials", H5IO_F64, (size_t)nm, 6, mats, false, NULL, err, errlen) ||
        h5io_attr_strings(file, GRP "/materials", "columns", material_cols, 6, err, errlen) ||
        h5io_attr_strings(file, GRP "/materials", "units", material_units, 6, err, errlen) ||
        h5io_write_strings(file, GRP "/effects", name_ptrs, DUST_KIND_COUNT, DUST_EFFECT_NAME_MAX, err, errlen) ||
        h5io_attr_strings(file, GRP "/effects", "kinds", kinds, DUST_KIND_COUNT, err, errlen) ||
        h5io_write_array(file, GRP "/run_options", H5IO_F64, 5, 0, runv, false, NULL, err, errlen) ||
        h5io_attr_strings(file, GRP "/run_options", "columns", run_cols, 5, err, errlen) ||
        h5io_write_array(file, GRP "/diagnostics_every_steps", H5IO_F64, 1, 0, &diagv, false, NULL, err, errlen) ||
        h5io_attr_numbers(file, GRP, "schema_version", H5IO_I32, schema, 2, err, errlen) ||
        h5io_attr_string(file, GRP, "dust_version", DUST_VERSION, err, errlen) ||
        h5io_attr_string(file, GRP, "model_id", ckpt_model_id(), err, errlen) ||
        h5io_attr_string(file, GRP, "build", DUSTDEMD_BUILD_INFO, err, errlen) ||
        h5io_attr_string(file, GRP, "written_at", when, err, errlen) ||
        h5io_attr_numbers(file, GRP, "step", H5IO_I64, &st->step, 0, err, errlen) ||
        h5io_attr_numbers(file, GRP, "time", H5IO_F64, &st->time, 0, err, errlen) ||
        h5io_attr_numbers(file, GRP, "job_hash", H5IO_U64, &job_hash, 0, err, errlen) ||
        h5io_attr_numbers(file, GRP, "wall_seconds", H5IO_F64, &meta->wall_seconds, 0, err, errlen) ||
        h5io_attr_numbers(file, GRP, "threads", H5IO_I32, &threads, 0, err, errlen))
        return -1;
    return 0;
}

/* dust_state_hash on a thread of its own while HDF5 builds the file (the
 * state is not modified meanwhile: both only read it).  Without a thread,
 * the hash is computed by hash_finish. */
typedef struct hash_task {
    const dust_state *st;
    uint64_t hash;
    pthread_t thread;
} hash_task;

static void *hash_main(void *arg)
{
    hash_task *t = arg;
    t->hash = dust_state_hash(t->st);
    return NULL;
}

static bool hash_start(hash_task *t, const dust_state *st)
{
    t->st = st;
    t->hash = 0;
    return pthread_create(&t->thread, NULL, hash_main, t) == 0;
}

static uint64_t hash_finish(hash_task *t, bool threaded)
{
    if (!threaded || pthread_join(t->thread, NULL) != 0)
        return dust_state_hash(t->st);
    return t->hash;
}

/* Bytes of the bulk arrays, plus room for the metadata: the in-memory
 * file's size hint. */
static size_t expected_bytes(const dust_state *st)
{
    size_t total = (size_t)1 << 20;
    for (size_t a = 0; a < N_ARRAYS; a++) {
        const array_row *r = &array_rows[a];
        size_t rows = r->per_contact ? st->n_contacts : st->n;
        total += rows * (r->cols ? r->cols : 1) * elem_size(r->type);
    }
    return total + st->n * sizeof(int32_t);
}

/* The image to disk: tmp, fsync, rename to final, fsync of dir, with the
 * fault points between the stages.  *in_place tells whether final exists
 * (from then on it is never removed). */
static int write_image(const char *dir, const char *tmp, const char *final, const void *image, size_t len,
                       double *t_sync, bool *created, bool *in_place, char *msg, size_t cap)
{
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        snprintf(msg, cap, "cannot create %s: %s", tmp, strerror(errno));
        return -1;
    }
    *created = true;
    size_t half = len / 2;
    const char *bytes = image;
    int rc = -1;
    if (injected(FAULT_CREATE, tmp, msg, cap) != 0)
        goto close_fd;
    if (files_write_all(fd, bytes, half) != 0) {
        snprintf(msg, cap, "cannot write %s: %s", tmp, strerror(errno));
        goto close_fd;
    }
    if (injected(FAULT_MID_WRITE, tmp, msg, cap) != 0)
        goto close_fd;
    if (files_write_all(fd, bytes + half, len - half) != 0) {
        snprintf(msg, cap, "cannot write %s: %s", tmp, strerror(errno));
        goto close_fd;
    }
    *t_sync = now_s();
    if (injected(FAULT_BEFORE_FSYNC, tmp, msg, cap) != 0)
        goto close_fd;
    if (fsync(fd) != 0) {
        snprintf(msg, cap, "cannot fsync %s: %s", tmp, strerror(errno));
        goto close_fd;
    }
    rc = 0;
close_fd:
    if (close(fd) != 0 && rc == 0) {
        snprintf(msg, cap, "cannot close %s: %s", tmp, strerror(errno));
        rc = -1;
    }
    if (rc != 0 || injected(FAULT_BEFORE_RENAME, tmp, msg, cap) != 0)
        return -1;
    if (rename(tmp, final) != 0) {
        snprintf(msg, cap, "cannot rename %s to %s: %s", tmp, final, strerror(errno));
        return -1;
    }
    *created = false;
    *in_place = true;
    if (injected(FAULT_BEFORE_DIR_FSYNC, final, msg, cap) != 0 || files_fsync_dir(dir, msg, cap) != 0)
        return -1;
    return 0;
}

ckpt_status ckpt_write(const char *dir, const dust_job_state *js, const ckpt_meta *meta, char *path, size_t pathcap,
                       ckpt_stats *stats, char *err, size_t errlen)
{
    double t0 = now_s();
    h5io_init();
    fault_begin_write();
    const dust_state *st = &js->sim;
    char name[CKPT_NAME_MAX], msg[1024] = "";
    ckpt_file_name(name, sizeof name, st->step);
    if (path != NULL && pathcap > 0)
        snprintf(path, pathcap, "%s/%s", dir, name);
    if (st->n > (size_t)INT32_MAX || st->n_materials < 1 || st->n_materials > DUST_MAX_MATERIALS) {
        snprintf(err, errlen, "checkpoint at step %" PRId64 ": state out of range (N = %zu, %d materials)", st->step,
                 st->n, st->n_materials);
        return CKPT_EBAD;
    }
    char *tmp = files_join(dir, CKPT_TMP_NAME), *final = files_join(dir, name);
    char *scene = NULL;
    void *image = NULL;
    size_t len = 0;
    ckpt_status rc = CKPT_ESYS;
    bool created = false, in_place = false;
    double t_sync = t0;
    if (tmp == NULL || final == NULL) {
        snprintf(msg, sizeof msg, "out of memory");
        goto fail;
    }
    struct stat sb;
    if (lstat(final, &sb) == 0) {
        snprintf(msg, sizeof msg, "%s exists; a checkpoint is never replaced", final);
        goto fail;
    }
    scene = scene_text(&js->scene, msg, sizeof msg);
    if (scene == NULL) {
        rc = CKPT_EBAD;
        goto fail;
    }
    uint64_t job_hash = ckpt_job_hash(js, scene, strlen(scene), &meta->run);

    /* the file, in memory; the state hash (a pass over every byte of the
       state) is computed meanwhile on a second thread */
    hash_task ht;
    bool threaded = hash_start(&ht, st);
    hid_t file = h5io_create_in_memory(final, expected_bytes(st), msg, sizeof msg);
    int wrc = file < 0 ? -1 : write_contents(file, js, meta, scene, job_hash, msg, sizeof msg);
    uint64_t state_hash = hash_finish(&ht, threaded);
    if (wrc == 0)
        wrc = h5io_attr_numbers(file, GRP, "state_hash", H5IO_U64, &state_hash, 0, msg, sizeof msg);
    if (wrc != 0) {
        if (file >= 0)
            H5Fclose(file);
        H5Eclear2(H5E_DEFAULT);
        goto fail;
    }
    if (h5io_close_to_image(file, &image, &len, msg, sizeof msg) != 0)
        goto fail;

    /* the image, to disk */
    if (write_image(dir, tmp, final, image, len, &t_sync, &created, &in_place, msg, sizeof msg) != 0) {
        if (in_place) {
            snprintf(err, errlen, "checkpoint at step %" PRId64 ": %s is complete, but %s", st->step, final, msg);
            goto out;
        }
        goto fail;
    }
    if (stats != NULL) {
        double t1 = now_s();
        stats->seconds = t1 - t0;
        stats->seconds_sync = t1 - t_sync;
        stats->bytes = (uint64_t)len;
    }
    rc = CKPT_OK;
    goto out;
fail:
    if (created)
        unlink(tmp); /* frees the space (disk full); the earlier checkpoints are untouched */
    snprintf(err, errlen, "checkpoint at step %" PRId64 " not written: %s", st->step, msg);
out:
    free(image);
    free(scene);
    free(tmp);
    free(final);
    return rc;
}

/* ---------------------------------------------------------------- reader */

static ckpt_status bad(char *err, size_t errlen, ckpt_status rc, const char *fmt, ...) CKPT_PRINTF(4, 5);
static ckpt_status bad(char *err, size_t errlen, ckpt_status rc, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
    return rc;
}

/* Reads and checks the column names of a column dataset. */
static int check_columns(hid_t file, const char *path, const char *const *want, size_t n, char *err, size_t errlen)
{
    enum { W = 64 };
    char *names = malloc(n * W);
    if (names == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    int rc = h5io_read_attr_strings(file, path, "columns", n, W, names, err, errlen);
    for (size_t c = 0; rc == 0 && c < n; c++) {
        if (strcmp(names + c * W, want[c]) != 0) {
            snprintf(err, errlen, "%s column %zu is '%s', expected '%s'", path, c, names + c * W, want[c]);
            rc = -1;
        }
    }
    free(names);
    return rc;
}

/* Unpacks the integer columns; has[c] receives the C_HAS flags. */
static int unpack_ints(dust_job_state *js, const int64_t *in, bool *has, char *err, size_t errlen)
{
    for (size_t c = 0; c < N_INT_COLS; c++) {
        char *p = (char *)js + int_cols[c].off;
        int64_t v = in[c];
        const char *name = int_cols[c].name;
        switch (int_cols[c].kind) {
        case C_I64:
            memcpy(p, &v, sizeof v);
            break;
        case C_SIZE: {
            if (v < 0) {
                snprintf(err, errlen, GRP "/integers %s is negative (%" PRId64 ")", name, v);
                return -1;
            }
            size_t s = (size_t)v;
            memcpy(p, &s, sizeof s);
            break;
        }
        case C_INT: {
            if (v < INT_MIN || v > INT_MAX) {
                snprintf(err, errlen, GRP "/integers %s is out of range (%" PRId64 ")", name, v);
                return -1;
            }
            int i = (int)v;
            memcpy(p, &i, sizeof i);
            break;
        }
        case C_BOOL:
        case C_HAS: {
            if (v != 0 && v != 1) {
                snprintf(err, errlen, GRP "/integers %s must be 0 or 1, got %" PRId64, name, v);
                return -1;
            }
            if (int_cols[c].kind == C_HAS) {
                has[c] = v == 1;
            } else {
                bool b = v == 1;
                memcpy(p, &b, sizeof b);
            }
            break;
        }
        case C_CREATION: {
            if (v != DUST_CREATION_BOUNDARY && v != DUST_CREATION_SUBSTEP) {
                snprintf(err, errlen, GRP "/integers %s is not a creation scheme (%" PRId64 ")", name, v);
                return -1;
            }
            dust_creation e = (dust_creation)v;
            memcpy(p, &e, sizeof e);
            break;
        }
        case C_REASON:
        case C_OUTCOME: {
            bool reason = int_cols[c].kind == C_REASON;
            if (reason ? (v < DUST_STOP_NONE || v > DUST_STOP_MAX_TIME)
                       : (v < DUST_OUTCOME_STICKING || v > DUST_OUTCOME_FRAGMENTATION)) {
                snprintf(err, errlen, GRP "/integers %s is not %s (%" PRId64 ")", name,
                         reason ? "a stop reason" : "an outcome class", v);
                return -1;
            }
            if (reason) {
                dust_stop_reason e = (dust_stop_reason)v;
                memcpy(p, &e, sizeof e);
            } else {
                dust_outcome e = (dust_outcome)v;
                memcpy(p, &e, sizeof e);
            }
            break;
        }
        case C_U64:
            memcpy(p, &v, sizeof v);
            break;
        }
    }
    return 0;
}

static int unpack_run(const double *v, proto_run_options *r, char *err, size_t errlen)
{
    for (int i = 0; i < 5; i++) {
        if (i == 1 ? !(isnan(v[i]) || (v[i] >= 0 && v[i] <= 1e9))
                   : !(v[i] >= 0 && v[i] <= 9007199254740991.0 && v[i] == floor(v[i]))) {
            snprintf(err, errlen, GRP "/run_options %s is out of range (%g)", run_cols[i], v[i]);
            return -1;
        }
    }
    *r = proto_run_options_default();
    r->checkpoint_every_steps = (uint64_t)v[0];
    r->checkpoint_every_seconds = v[1];
    r->checkpoint_keep = (uint64_t)v[2];
    r->checkpoint_stop_on_error = v[3] != 0;
    r->snapshot_every_steps = (uint64_t)v[4];
    return 0;
}

/* The most contacts N spheres of the state's material radii can have
 * (checkpoint.h, "What a read refuses").  A contact partner j of sphere i
 * has its centre within r_i + r_j + delta_c of i's, and delta_c (the JKR
 * breaking stretch, nanometres) is far below the smallest radius r_lo, so
 * within 2 r_hi + r_lo.  Two partners overlap by less than half the
 * smallest diameter (the engine's contacts overlap by a small fraction of
 * a radius), so balls of radius r_lo / 2 around the partners' centres are
 * disjoint, and all lie within 2 r_hi + 1.5 r_lo of i's centre: by volume,
 * at most k = (4 r_hi / r_lo + 3)^3 partners (343 for equal spheres, whose
 * true bound is 12; far above any real state, far below what a crafted
 * count needs).  Each contact has two ends: at most k N / 2 contacts, and
 * never more than N (N - 1) / 2. */
static int contact_cap(const dust_state *st, uint64_t *most, char *err, size_t errlen)
{
    double lo = INFINITY, hi = 0;
    for (int i = 0; i < st->n_materials; i++) {
        double r = st->materials[i].radius;
        if (!(isfinite(r) && r > 0)) {
            snprintf(err, errlen, GRP "/materials row %d: radius %g is not a finite number > 0", i, r);
            return -1;
        }
        lo = fmin(lo, r);
        hi = fmax(hi, r);
    }
    double k = pow(4.0 * hi / lo + 3.0, 3.0);
    double cap = k * (double)st->n / 2.0;
    uint64_t all = st->n < 2 ? 0 : (uint64_t)st->n * (uint64_t)(st->n - 1) / 2;
    *most = cap >= (double)all ? all : (uint64_t)cap; /* all < 2^61: the double compares safely */
    return 0;
}

/* The checks that need an open file; *js is filled (arrays owned). */
static ckpt_status read_open(hid_t file, const char *path, dust_job_state *js, ckpt_meta *meta, ckpt_info *info,
                             char *err, size_t errlen)
{
    char msg[768] = "";
    int32_t h5md_version[2];
    if (!h5io_exists(file, "/h5md") || h5io_read_attr_numbers(file, "/h5md", "version", H5IO_I32, h5md_version, 2,
                                                               msg, sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s is not an H5MD file (/h5md or its version is missing)", path);
    if (!h5io_exists(file, GRP))
        return bad(err, errlen, CKPT_EBAD, "%s is not a dustdem checkpoint (no %s)", path, GRP);

    /* schema and build: a sound file that this build must not continue */
    if (h5io_read_attr_numbers(file, GRP, "schema_version", H5IO_I32, info->schema, 2, msg, sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    if (info->schema[0] != CKPT_SCHEMA_MAJOR)
        return bad(err, errlen, CKPT_EREFUSED,
                   "%s has checkpoint schema version %d.%d; this build reads schema %d.x only: refused", path,
                   (int)info->schema[0], (int)info->schema[1], CKPT_SCHEMA_MAJOR);
    if (h5io_read_attr_string(file, GRP, "dust_version", info->dust_version, sizeof info->dust_version, msg,
                              sizeof msg) != 0 ||
        h5io_read_attr_string(file, GRP, "model_id", info->model_id, sizeof info->model_id, msg, sizeof msg) != 0 ||
        h5io_read_attr_string(file, GRP, "build", info->build, sizeof info->build, msg, sizeof msg) != 0 ||
        h5io_read_attr_string(file, GRP, "written_at", info->written_at, sizeof info->written_at, msg,
                              sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    if (strcmp(info->dust_version, DUST_VERSION) != 0 || strcmp(info->model_id, ckpt_model_id()) != 0)
        return bad(err, errlen, CKPT_EREFUSED,
                   "%s was written by dustdem %s (model %s); this is dustdem %s (model %s): refused, a checkpoint "
                   "continues only with the build of the model that wrote it",
                   path, info->dust_version, info->model_id, DUST_VERSION, ckpt_model_id());

    /* the column datasets */
    int64_t ints[N_INT_COLS];
    double reals[N_REAL_COLS], runv[5];
    bool has[N_INT_COLS];
    const char *int_names[N_INT_COLS], *real_names[N_REAL_COLS];
    memset(has, 0, sizeof has);
    for (size_t c = 0; c < N_INT_COLS; c++)
        int_names[c] = int_cols[c].name;
    for (size_t c = 0; c < N_REAL_COLS; c++)
        real_names[c] = real_cols[c].name;
    if (h5io_read_array(file, GRP "/integers", H5IO_I64, N_INT_COLS, 0, ints, msg, sizeof msg) != 0 ||
        check_columns(file, GRP "/integers", int_names, N_INT_COLS, msg, sizeof msg) != 0 ||
        h5io_read_array(file, GRP "/reals", H5IO_F64, N_REAL_COLS, 0, reals, msg, sizeof msg) != 0 ||
        check_columns(file, GRP "/reals", real_names, N_REAL_COLS, msg, sizeof msg) != 0 ||
        h5io_read_array(file, GRP "/run_options", H5IO_F64, 5, 0, runv, msg, sizeof msg) != 0 ||
        check_columns(file, GRP "/run_options", run_cols, 5, msg, sizeof msg) != 0 ||
        unpack_ints(js, ints, has, msg, sizeof msg) != 0 || unpack_run(runv, &meta->run, msg, sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    if (h5io_exists(file, GRP "/diagnostics_every_steps")) {
        /* absent in checkpoints written before the option: unset */
        double dv;
        if (h5io_read_array(file, GRP "/diagnostics_every_steps", H5IO_F64, 1, 0, &dv, msg, sizeof msg) != 0)
            return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
        if (!(isnan(dv) || (dv >= 0 && dv <= 9007199254740991.0 && dv == floor(dv))))
            return bad(err, errlen, CKPT_EBAD, "%s: " GRP "/diagnostics_every_steps is out of range (%g)", path, dv);
        meta->run.diagnostics_every_steps = isnan(dv) ? PROTO_DIAG_UNSET : (uint64_t)dv;
    }
    for (size_t c = 0; c < N_REAL_COLS; c++)
        memcpy((char *)js + real_cols[c].off, &reals[c], sizeof(double));
    dust_state *st = &js->sim;
    if (st->n > (size_t)INT32_MAX || st->n_materials < 1 || st->n_materials > DUST_MAX_MATERIALS)
        return bad(err, errlen, CKPT_EBAD, "%s: N = %zu or n_materials = %d out of range", path, st->n,
                   st->n_materials);
    uint64_t all_pairs = st->n < 2 ? 0 : (uint64_t)st->n * (uint64_t)(st->n - 1) / 2; /* N <= 2^31: no overflow */
    if ((uint64_t)st->n_contacts > all_pairs)
        return bad(err, errlen, CKPT_EBAD,
                   "%s: " GRP "/integers n_contacts = %zu is more than the N (N - 1) / 2 = %" PRIu64
                   " pairs of N = %zu particles",
                   path, st->n_contacts, all_pairs, st->n);

    double mats[DUST_MAX_MATERIALS][6];
    char names[DUST_KIND_COUNT][DUST_EFFECT_NAME_MAX];
    if (h5io_read_array(file, GRP "/materials", H5IO_F64, (size_t)st->n_materials, 6, mats, msg, sizeof msg) != 0 ||
        check_columns(file, GRP "/materials", material_cols, 6, msg, sizeof msg) != 0 ||
        h5io_read_strings(file, GRP "/effects", DUST_KIND_COUNT, DUST_EFFECT_NAME_MAX, &names[0][0], msg,
                          sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    for (int i = 0; i < st->n_materials; i++) {
        dust_material *mt = &st->materials[i];
        mt->radius = mats[i][0];
        mt->density = mats[i][1];
        mt->youngs_modulus = mats[i][2];
        mt->poisson_ratio = mats[i][3];
        mt->surface_energy = mats[i][4];
        mt->critical_rolling_displacement = mats[i][5];
    }
    for (int k = 0; k < DUST_KIND_COUNT; k++)
        memcpy(st->effects.name[k], names[k], DUST_EFFECT_NAME_MAX);
    uint64_t most = 0;
    if (contact_cap(st, &most, msg, sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    if ((uint64_t)st->n_contacts > most)
        return bad(err, errlen, CKPT_EBAD,
                   "%s: " GRP "/integers n_contacts = %zu is more than the %" PRIu64
                   " contacts N = %zu spheres of these radii can have (checkpoint.h)",
                   path, st->n_contacts, most, st->n);

    /* the bulk arrays: each checked against the bytes the file stores
       before its buffer is allocated (a crafted file may declare any shape) */
    for (size_t a = 0; a < N_ARRAYS; a++) {
        const array_row *r = &array_rows[a];
        if (r->optional) {
            size_t hc = has_col_of(r);
            if (hc >= N_INT_COLS || !has[hc])
                continue;
        }
        size_t rows = r->per_contact ? st->n_contacts : st->n;
        size_t bytes = 0;
        if (__builtin_mul_overflow(rows, (r->cols ? r->cols : 1) * elem_size(r->type), &bytes))
            return bad(err, errlen, CKPT_EBAD, "%s: %s would hold more than 2^64 bytes", path, r->path);
        if (h5io_check_array(file, r->path, r->type, rows, r->cols, msg, sizeof msg) != 0)
            return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
        void *buf = malloc(bytes ? bytes : 1);
        if (buf == NULL)
            return bad(err, errlen, CKPT_ESYS, "%s: out of memory reading %s", path, r->path);
        array_set(st, r, buf);
        if (h5io_read_array(file, r->path, r->type, rows, r->cols, buf, msg, sizeof msg) != 0)
            return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    }
    for (size_t i = 0; i < st->n; i++) {
        if (st->material[i] >= st->n_materials)
            return bad(err, errlen, CKPT_EBAD, "%s: /particles/all/species[%zu] is %u, but there are %d materials",
                       path, i, (unsigned)st->material[i], st->n_materials);
    }
    int32_t *id = malloc((st->n ? st->n : 1) * sizeof *id);
    if (id == NULL)
        return bad(err, errlen, CKPT_ESYS, "%s: out of memory", path);
    if (h5io_read_array(file, "/particles/all/id", H5IO_I32, st->n, 0, id, msg, sizeof msg) != 0) {
        free(id);
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    }
    for (size_t i = 0; i < st->n; i++) {
        if (id[i] != (int32_t)i) {
            int got = (int)id[i];
            free(id);
            return bad(err, errlen, CKPT_EBAD, "%s: /particles/all/id[%zu] is %d, expected %zu", path, i, got, i);
        }
    }
    free(id);

    /* the scene */
    char *text = NULL;
    size_t len = 0;
    if (h5io_read_text(file, GRP "/scene_json", SCENE_TEXT_MAX, &text, &len, msg, sizeof msg) != 0)
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    msg[0] = '\0';
    dust_status ps = proto_scene_parse(text, len, &js->scene, msg, sizeof msg);
    char *again = ps == DUST_OK ? scene_text(&js->scene, msg, sizeof msg) : NULL;
    bool same = again != NULL && strcmp(again, text) == 0;
    free(again);
    if (!same) {
        free(text);
        return bad(err, errlen, CKPT_EBAD, "%s: " GRP "/scene_json: %s", path,
                   ps != DUST_OK || msg[0] ? msg : "the scene does not re-encode to the stored text");
    }

    /* copies for people must agree with the columns */
    int64_t step_attr = 0;
    double time_attr = 0, wall = 0;
    int32_t threads = 0;
    if (h5io_read_attr_numbers(file, GRP, "step", H5IO_I64, &step_attr, 1, msg, sizeof msg) != 0 ||
        h5io_read_attr_numbers(file, GRP, "time", H5IO_F64, &time_attr, 1, msg, sizeof msg) != 0 ||
        h5io_read_attr_numbers(file, GRP, "state_hash", H5IO_U64, &info->state_hash, 1, msg, sizeof msg) != 0 ||
        h5io_read_attr_numbers(file, GRP, "job_hash", H5IO_U64, &info->job_hash, 1, msg, sizeof msg) != 0 ||
        h5io_read_attr_numbers(file, GRP, "wall_seconds", H5IO_F64, &wall, 1, msg, sizeof msg) != 0 ||
        h5io_read_attr_numbers(file, GRP, "threads", H5IO_I32, &threads, 1, msg, sizeof msg) != 0) {
        free(text);
        return bad(err, errlen, CKPT_EBAD, "%s: %s", path, msg);
    }
    if (step_attr != st->step || memcmp(&time_attr, &st->time, sizeof time_attr) != 0) {
        free(text);
        return bad(err, errlen, CKPT_EBAD, "%s: the step/time attributes of " GRP " disagree with its columns", path);
    }
    meta->wall_seconds = wall;
    meta->threads = threads;

    /* the content hashes, recomputed from what was read */
    uint64_t sh = dust_state_hash(st);
    uint64_t jh = ckpt_job_hash(js, text, len, &meta->run);
    free(text);
    if (sh != info->state_hash)
        return bad(err, errlen, CKPT_EBAD,
                   "%s: state hash mismatch (stored %016" PRIx64 ", computed %016" PRIx64 "): the content is damaged",
                   path, info->state_hash, sh);
    if (jh != info->job_hash)
        return bad(err, errlen, CKPT_EBAD,
                   "%s: job hash mismatch (stored %016" PRIx64 ", computed %016" PRIx64 "): the content is damaged",
                   path, info->job_hash, jh);
    return CKPT_OK;
}

/* read_open, then closes the file; on failure *js is emptied. */
static ckpt_status read_and_close(hid_t file, const char *path, dust_job_state *js, ckpt_meta *meta,
                                  ckpt_info *info, char *err, size_t errlen)
{
    ckpt_status rc = read_open(file, path, js, meta, info, err, errlen);
    if (H5Fclose(file) < 0 && rc == CKPT_OK)
        rc = bad(err, errlen, CKPT_EBAD, "%s: cannot close the file", path);
    H5Eclear2(H5E_DEFAULT);
    if (rc != CKPT_OK)
        dust_job_state_free(js);
    return rc;
}

/* The common start of ckpt_read and ckpt_read_image: everything zeroed, and
 * the caller's NULL meta/info pointed at its locals. */
static void read_begin(dust_job_state *js, ckpt_meta **meta, ckpt_info **info, ckpt_meta *meta_local,
                       ckpt_info *info_local)
{
    h5io_init();
    memset(js, 0, sizeof *js);
    if (*meta == NULL)
        *meta = meta_local;
    if (*info == NULL)
        *info = info_local;
    memset(*meta, 0, sizeof **meta);
    memset(*info, 0, sizeof **info);
}

ckpt_status ckpt_read(const char *path, dust_job_state *js, ckpt_meta *meta, ckpt_info *info, char *err,
                      size_t errlen)
{
    ckpt_meta meta_local;
    ckpt_info info_local;
    read_begin(js, &meta, &info, &meta_local, &info_local);
    struct stat sb;
    if (stat(path, &sb) != 0) {
        int e = errno;
        return bad(err, errlen, e == ENOENT ? CKPT_EBAD : CKPT_ESYS, "cannot stat %s: %s", path, strerror(e));
    }
    if (!S_ISREG(sb.st_mode))
        return bad(err, errlen, CKPT_EBAD, "%s is not a regular file", path);
    info->file_bytes = (uint64_t)sb.st_size;
    if (sb.st_size == 0)
        return bad(err, errlen, CKPT_EBAD, "%s is empty (a torn write)", path);

    char h5[400];
    hid_t file = h5io_open_read(path, h5, sizeof h5);
    if (file < 0)
        return bad(err, errlen, CKPT_EBAD, "%s does not open as HDF5 (truncated, torn or damaged): %s", path, h5);
    return read_and_close(file, path, js, meta, info, err, errlen);
}

ckpt_status ckpt_read_image(const void *image, size_t len, const char *name, dust_job_state *js, ckpt_meta *meta,
                            ckpt_info *info, char *err, size_t errlen)
{
    ckpt_meta meta_local;
    ckpt_info info_local;
    read_begin(js, &meta, &info, &meta_local, &info_local);
    info->file_bytes = (uint64_t)len;
    if (image == NULL || len == 0)
        return bad(err, errlen, CKPT_EBAD, "%s is empty (a torn write)", name);
    char msg[600];
    hid_t file = h5io_open_image(image, len, name, msg, sizeof msg);
    if (file < 0)
        return bad(err, errlen, CKPT_EBAD, "%s", msg);
    return read_and_close(file, name, js, meta, info, err, errlen);
}

/* ---------------------------------------------------------------- dump */

int ckpt_dump(FILE *out, const dust_job_state *js)
{
    char *scene = scene_text(&js->scene, NULL, 0);
    if (scene == NULL)
        return -1;
    fprintf(out, "scene = %s\n", scene);
    free(scene);
    int64_t ints[N_INT_COLS];
    double reals[N_REAL_COLS];
    pack_ints(js, ints);
    pack_reals(js, reals);
    for (size_t c = 0; c < N_INT_COLS; c++)
        fprintf(out, "%s = %" PRId64 "\n", int_cols[c].name, ints[c]);
    for (size_t c = 0; c < N_REAL_COLS; c++)
        fprintf(out, "%s = %a\n", real_cols[c].name, reals[c]);
    const dust_state *st = &js->sim;
    for (int k = 0; k < DUST_KIND_COUNT; k++)
        fprintf(out, "effects.%s = %.*s\n", dust_effect_kind_name((dust_effect_kind)k), DUST_EFFECT_NAME_MAX,
                st->effects.name[k]);
    for (int i = 0; i < st->n_materials && i < DUST_MAX_MATERIALS; i++) {
        double v[DUST_MATERIAL_FIELDS];
        dust_material_values(&st->materials[i], v);
        for (int c = 0; c < DUST_MATERIAL_FIELDS; c++)
            fprintf(out, "materials[%d].%s = %a\n", i, material_cols[c], v[c]);
    }
    for (size_t a = 0; a < N_ARRAYS; a++) {
        const array_row *r = &array_rows[a];
        const void *data = array_get(st, r);
        if (data == NULL) {
            fprintf(out, "%s = absent\n", r->path);
            continue;
        }
        size_t rows = r->per_contact ? st->n_contacts : st->n, cols = r->cols ? r->cols : 1;
        for (size_t i = 0; i < rows; i++) {
            fprintf(out, "%s[%zu] =", r->path, i);
            for (size_t c = 0; c < cols; c++) {
                size_t k = i * cols + c;
                if (r->type == H5IO_F64)
                    fprintf(out, " %a", ((const double *)data)[k]);
                else if (r->type == H5IO_I32)
                    fprintf(out, " %d", (int)((const int32_t *)data)[k]);
                else
                    fprintf(out, " %u", (unsigned)((const uint8_t *)data)[k]);
            }
            fputc('\n', out);
        }
    }
    fprintf(out, "state_hash = %016" PRIx64 "\n", dust_state_hash(st));
    return ferror(out) ? -1 : 0;
}

/* ------------------------------------------------------ the directory */

static int cmp_newest_first(const void *a, const void *b)
{
    const ckpt_entry *x = a, *y = b;
    return x->step < y->step ? 1 : x->step > y->step ? -1 : 0;
}

int ckpt_list(const char *dir, ckpt_entry **out, size_t *n, char *err, size_t errlen)
{
    *out = NULL;
    *n = 0;
    DIR *d = opendir(dir);
    if (d == NULL) {
        snprintf(err, errlen, "cannot open directory %s: %s", dir, strerror(errno));
        return -1;
    }
    size_t cap = 0, cnt = 0;
    ckpt_entry *list = NULL;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        int64_t step;
        if (!ckpt_parse_name(e->d_name, &step))
            continue;
        if (cnt == cap) {
            size_t nc = cap ? 2 * cap : 16;
            ckpt_entry *nl = realloc(list, nc * sizeof *nl);
            if (nl == NULL) {
                free(list);
                closedir(d);
                snprintf(err, errlen, "out of memory listing %s", dir);
                return -1;
            }
            list = nl;
            cap = nc;
        }
        list[cnt].step = step;
        memcpy(list[cnt].name, e->d_name, strlen(e->d_name) + 1); /* fits: ckpt_parse_name checked the length */
        cnt++;
    }
    closedir(d);
    if (cnt > 1)
        qsort(list, cnt, sizeof *list, cmp_newest_first);
    *out = list;
    *n = cnt;
    return 0;
}

int ckpt_prune(const char *dir, int64_t below_step, int *removed, char *err, size_t errlen)
{
    *removed = 0;
    ckpt_entry *list;
    size_t n;
    if (ckpt_list(dir, &list, &n, err, errlen) != 0)
        return -1;
    int rc = 0;
    for (size_t i = 0; i < n; i++) {
        if (list[i].step >= below_step)
            continue;
        char *p = files_join(dir, list[i].name);
        if (p == NULL || unlink(p) != 0) {
            snprintf(err, errlen, "cannot remove %s/%s: %s", dir, list[i].name, p ? strerror(errno) : "out of memory");
            rc = -1;
        } else {
            (*removed)++;
        }
        free(p);
    }
    free(list);
    if (*removed > 0 && files_fsync_dir(dir, rc ? NULL : err, rc ? 0 : errlen) != 0)
        rc = -1;
    return rc;
}

int ckpt_set_aside(const char *dir, const char *name, char *newname, size_t cap, char *err, size_t errlen)
{
    char *from = files_join(dir, name);
    if (from == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    size_t need = strlen(from) + 32;
    char *to = malloc(need);
    int rc = -1;
    if (to == NULL) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    for (int k = 1; k < 1000; k++) {
        if (k == 1)
            snprintf(to, need, "%s.rejected", from);
        else
            snprintf(to, need, "%s.rejected.%d", from, k);
        struct stat sb;
        if (lstat(to, &sb) != 0)
            break;
    }
    if (rename(from, to) != 0) {
        snprintf(err, errlen, "cannot rename %s to %s: %s", from, to, strerror(errno));
        goto out;
    }
    snprintf(newname, cap, "%s", to);
    rc = files_fsync_dir(dir, err, errlen);
out:
    free(from);
    free(to);
    return rc;
}
