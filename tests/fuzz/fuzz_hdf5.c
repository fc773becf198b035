/*
 * fuzz_hdf5.c -- libFuzzer target for the readers of dustdem's HDF5 files,
 * fed from memory through HDF5's file-image path (h5io_open_image): every
 * input is read
 *   - as a checkpoint (ckpt_read_image: every check of ckpt_read) and, when
 *     it passes, imported by the engine (dust_job_import), as `dustdemd run
 *     --resume` and `inspect` do;
 *   - as a snapshot of a series (snap_read_image: step, time, N);
 *   - as the particle set of a "file" aggregate (particles_read_hdf5_image:
 *     snapshot or checkpoint by content).
 * Properties, checked with abort() so the fuzzer reports them: a refused
 * input always comes with a message, and an accepted snapshot's N is
 * backed by its stored positions.  Memory errors and undefined behaviour
 * are the sanitizers'; an allocation beyond the input's size is caught by
 * libFuzzer's -malloc_limit_mb / -rss_limit_mb (deploy/test.sh).
 *
 * Recipe inputs.  Mutated bytes of a real file rarely get past HDF5's
 * metadata checksums, so an input that starts with "DCR1" is instead a
 * recipe of edits applied through HDF5 to a real checkpoint made at start-up
 * (a 22-particle collision): records of 16 bytes, op (1 byte), target
 * (1 byte), flags (2 bytes), a 4-byte and an 8-byte little-endian value:
 *   op 0  set column (target) of /dustdem/restart/integers to the 8-byte value;
 *   op 1  replace dataset (target) of the list below by one of the same type
 *         and filters declaring (8-byte value, its columns) rows with no
 *         data, chunks of the 4-byte value rows, the fill time by flags;
 *   op 2  replace it by one storing (4-byte value mod 4096) rows of the
 *         8-byte value's bytes;
 *   op 3  set column (target) of /dustdem/restart/reals to the 8-byte value's
 *         bits.
 * The edited file (valid checksums) is then read as above: the counts and
 * shapes a crafted file can declare, with the file still well-formed.
 *
 * HDF5 itself (Debian's libhdf5, not instrumented) parses the file's
 * structure; a crash inside it that no check before the call can avoid is
 * documented in docs/checkpoint.md.  Built like fuzz_messages
 * (tests/fuzz/CMakeLists.txt): as the libFuzzer binary fuzz_hdf5 with
 * -DDUST_FUZZ=ON, and always with replay.c's main as fuzz_hdf5_replay.
 */
#define _POSIX_C_SOURCE 200809L

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <hdf5.h>

#include "checkpoint.h"
#include "h5io.h"
#include "scene.h"
#include "particles.h"
#include "snapshot.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* FUZZ_HDF5_VERBOSE=1: every reader's answer on stderr (to see what a
 * corpus file or recipe reaches). */
static void refused(const char *what, const char *err)
{
    if (getenv("FUZZ_HDF5_VERBOSE") != NULL)
        fprintf(stderr, "  %s: %s\n", what, err);
    if (err[0] == '\0') {
        fprintf(stderr, "%s: refused without a message\n", what);
        abort();
    }
}

/* ------------------------------------------------------------ recipes */

static const char *const datasets[] = {
    "/particles/all/position", "/particles/all/velocity", "/particles/all/angular_velocity",
    "/particles/all/force", "/particles/all/torque", "/particles/all/species", "/particles/all/id",
    "/connectivity/contacts", "/dustdem/restart/x_ref", "/dustdem/restart/contacts/sqrt_q",
    "/dustdem/restart/contacts/pointer_i", "/dustdem/restart/contacts/pointer_j",
    "/dustdem/restart/contacts/twist_angle", "/dustdem/restart/contacts/normal_prev",
    "/dustdem/restart/contacts/damping_force", "/dustdem/restart/integers", "/dustdem/restart/reals",
    "/dustdem/restart/materials", "/dustdem/restart/run_options", "/dustdem/restart/effects",
    "/dustdem/restart/scene_json",
};
#define N_DATASETS (sizeof datasets / sizeof datasets[0])

static void *g_base;
static size_t g_base_len;

/* The base checkpoint: a small collision at its start, written by ckpt_write. */
static void make_base(void)
{
    static const char scene[] = "{\"effects\": {\"damping\": {\"model\": \"viscous\", \"ratio\": 0.05}},"
                                " \"setup\": {\"kind\": \"collision\", \"relative_velocity\": 20, \"seed\": 3,"
                                " \"aggregate\": {\"radius_over_r1\": 3, \"filling_factor\": 0.4}}}";
    char err[512], dir[64] = "/tmp/fuzz_hdf5_XXXXXX", path[256];
    dust_scene sc;
    dust_job *job = NULL;
    dust_job_state js;
    ckpt_meta meta = {proto_run_options_default(), 0.0, 1};
    if (mkdtemp(dir) == NULL || proto_scene_parse(scene, strlen(scene), &sc, err, sizeof err) != DUST_OK ||
        dust_job_new(&job, &sc, 1, err, sizeof err) != DUST_OK || dust_job_export(job, &js) != DUST_OK) {
        fprintf(stderr, "fuzz_hdf5: no base checkpoint\n");
        abort();
    }
    if (ckpt_write(dir, &js, &meta, path, sizeof path, NULL, err, sizeof err) != CKPT_OK) {
        fprintf(stderr, "fuzz_hdf5: %s\n", err);
        abort();
    }
    FILE *f = fopen(path, "rb");
    g_base = malloc(1u << 20);
    g_base_len = f && g_base ? fread(g_base, 1, 1u << 20, f) : 0;
    if (f)
        fclose(f);
    unlink(path);
    rmdir(dir);
    dust_job_state_free(&js);
    dust_job_destroy(&job);
}

static uint64_t le(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; i--)
        v = (v << 8) | p[i];
    return v;
}

/* Copies attribute name of src onto the dataset *dst_p. */
static herr_t copy_attr(hid_t src, const char *name, const H5A_info_t *info, void *dst_p)
{
    (void)info;
    hid_t a = H5Aopen(src, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
    hssize_t np = H5Sget_simple_extent_npoints(sp);
    size_t bytes = H5Tget_size(t) * (size_t)(np > 0 ? np : 1);
    void *buf = bytes < (1u << 20) ? calloc(1, bytes) : NULL;
    hid_t b = buf ? H5Acreate2(*(hid_t *)dst_p, name, t, sp, H5P_DEFAULT, H5P_DEFAULT) : -1;
    if (b >= 0 && H5Aread(a, t, buf) >= 0)
        H5Awrite(b, t, buf);
    if (b >= 0)
        H5Aclose(b);
    free(buf);
    H5Tclose(t);
    H5Sclose(sp);
    H5Aclose(a);
    return 0;
}

/* Replaces dataset path by one of the same type and filters declaring rows
 * rows (and its columns); with data, `stored` rows of the byte pattern. */
static void replace_dataset(hid_t f, const char *path, uint64_t rows, uint64_t chunk_rows, unsigned flags,
                            bool with_data, uint64_t pattern)
{
    hid_t old = H5Dopen2(f, path, H5P_DEFAULT);
    if (old < 0)
        return;
    hid_t type = H5Dget_type(old), dcpl = H5Dget_create_plist(old), space = H5Dget_space(old);
    hsize_t dims[2] = {0, 0};
    int rank = H5Sget_simple_extent_dims(space, dims, NULL);
    H5Sclose(space);
    char tmp[300];
    snprintf(tmp, sizeof tmp, "%s.old", path);
    H5Lmove(f, path, f, tmp, H5P_DEFAULT, H5P_DEFAULT);
    dims[0] = rows;
    hsize_t cdims[2] = {chunk_rows ? chunk_rows : 1, (flags & 2) ? dims[1] + 1 : dims[1]};
    H5Pset_chunk(dcpl, rank > 0 ? rank : 1, cdims);
    H5Pset_fill_time(dcpl, (flags & 1) ? H5D_FILL_TIME_IFSET : H5D_FILL_TIME_NEVER);
    hsize_t maxdims[2] = {H5S_UNLIMITED, (flags & 2) ? H5S_UNLIMITED : dims[1]};
    space = H5Screate_simple(rank > 0 ? rank : 1, dims, maxdims);
    hid_t ds = H5Dcreate2(f, path, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    size_t row = H5Tget_size(type) * (rank > 1 ? dims[1] : 1);
    if (ds >= 0 && with_data && rows > 0 && row > 0 && rows * row <= (1u << 20)) {
        uint8_t *buf = malloc(rows * row);
        for (size_t i = 0; buf != NULL && i < rows * row; i++)
            buf[i] = (uint8_t)(pattern >> (8 * (i % 8)));
        if (buf != NULL)
            H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
        free(buf);
    }
    if (ds >= 0) {
        H5Aiterate2(old, H5_INDEX_NAME, H5_ITER_INC, NULL, copy_attr, &ds);
        H5Dclose(ds);
    }
    H5Dclose(old);
    H5Ldelete(f, tmp, H5P_DEFAULT);
    H5Sclose(space);
    H5Pclose(dcpl);
    H5Tclose(type);
}

static void set_column(hid_t f, const char *path, size_t col, uint64_t bits)
{
    hid_t ds = H5Dopen2(f, path, H5P_DEFAULT);
    if (ds < 0)
        return;
    hid_t space = H5Dget_space(ds);
    hssize_t n = H5Sget_simple_extent_npoints(space);
    H5Sclose(space);
    uint64_t *v = n > 0 && n < 4096 ? calloc((size_t)n, 8) : NULL;
    hid_t ft = H5Dget_type(ds);
    hid_t mt = H5Tget_class(ft) == H5T_FLOAT ? H5T_NATIVE_DOUBLE : H5T_NATIVE_UINT64;
    H5Tclose(ft);
    if (v != NULL && H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0) {
        v[col % (size_t)n] = bits;
        H5Dwrite(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    }
    free(v);
    H5Dclose(ds);
}

/* The base checkpoint edited by the recipe, as a file image (malloc'd). */
static void *apply_recipe(const uint8_t *data, size_t size, size_t *len)
{
    *len = 0;
    if (g_base == NULL)
        make_base();
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fapl_core(fapl, 1u << 16, 0);
    H5Pset_file_image(fapl, g_base, g_base_len);
    hid_t f = H5Fopen("recipe.h5", H5F_ACC_RDWR, fapl);
    H5Pclose(fapl);
    if (f < 0)
        return NULL;
    for (size_t at = 4; at + 16 <= size && at < 4 + 16 * 32; at += 16) {
        const uint8_t *r = data + at;
        unsigned op = r[0] % 4, target = r[1], flags = (unsigned)le(r + 2, 2);
        uint64_t v32 = le(r + 4, 4), v64 = le(r + 8, 8);
        if (op == 0)
            set_column(f, "/dustdem/restart/integers", target, v64);
        else if (op == 3)
            set_column(f, "/dustdem/restart/reals", target, v64);
        else
            replace_dataset(f, datasets[target % N_DATASETS], op == 1 ? v64 : v32 % 4096, op == 1 ? v32 : v32 % 64,
                            flags, op == 2, v64);
    }
    void *image = NULL;
    char err[256];
    if (h5io_close_to_image(f, &image, len, err, sizeof err) != 0)
        return NULL;
    return image;
}

/* --------------------------------------------------------------- target */

static void read_all(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    h5io_init();
    if (size >= 4 && memcmp(data, "DCR1", 4) == 0) {
        size_t len = 0;
        void *image = apply_recipe(data, size, &len);
        if (image != NULL)
            read_all(image, len);
        free(image);
        H5Eclear2(H5E_DEFAULT);
        return 0;
    }
    read_all(data, size);
    return 0;
}

static void read_all(const uint8_t *data, size_t size)
{
    char err[2048];
    err[0] = '\0';
    dust_job_state js;
    ckpt_meta meta;
    ckpt_info info;
    if (ckpt_read_image(data, size, "fuzz.h5", &js, &meta, &info, err, sizeof err) != CKPT_OK) {
        refused("ckpt_read_image", err);
    } else {
        dust_job *job = NULL;
        err[0] = '\0';
        if (dust_job_import(&job, &js, 1, err, sizeof err) != DUST_OK)
            refused("dust_job_import", err);
        else if (getenv("FUZZ_HDF5_VERBOSE") != NULL)
            fprintf(stderr, "  a valid checkpoint of %zu particles, %zu contacts\n", js.sim.n, js.sim.n_contacts);
        dust_job_destroy(&job);
        dust_job_state_free(&js);
    }

    int64_t step = 0;
    double time = 0;
    uint64_t n = 0;
    err[0] = '\0';
    if (snap_read_image(data, size, "fuzz.h5", &step, &time, &n, err, sizeof err) != 0)
        refused("snap_read_image", err);
    else if (n > size) { /* 24 bytes a particle are stored */
        fprintf(stderr, "snap_read_image: N = %llu from %zu bytes\n", (unsigned long long)n, size);
        abort();
    }

    dust_particle_set s;
    err[0] = '\0';
    if (particles_read_hdf5_image(data, size, "fuzz.h5", &s, err, sizeof err) != 0)
        refused("particles_read_hdf5_image", err);
    else
        dust_particle_set_free(&s);
}
