/*
 * particles.c -- the particle sets of "file" aggregates from CSV, H5MD
 * snapshots, checkpoints and directories (design: particles.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "particles.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "checkpoint.h"
#include "files.h"
#include "snapshot.h"
#include "h5io.h"
#include "particles_csv.h"

static const unsigned char hdf5_signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

/* Whether the file starts with the HDF5 signature (at offset 0: dustdem
 * writes no user block). */
static int is_hdf5(const char *path, bool *yes, char *err, size_t errlen)
{
    *yes = false;
    int fd = open(path, O_RDONLY);
    if (fd < 0) {
        snprintf(err, errlen, "cannot open %s: %s", path, strerror(errno));
        return -1;
    }
    unsigned char head[8];
    ssize_t got = read(fd, head, sizeof head);
    close(fd);
    *yes = got == (ssize_t)sizeof head && memcmp(head, hdf5_signature, sizeof head) == 0;
    return 0;
}

/* The set of a checkpoint's job state (takes nothing from js). */
static int from_checkpoint(const dust_job_state *js, const char *path, dust_particle_set *out, char *err,
                           size_t errlen)
{
    const dust_state *st = &js->sim;
    size_t n = st->n, m = st->n_contacts;
    memset(out, 0, sizeof *out);
    out->x = malloc((n ? 3 * n : 1) * sizeof *out->x);
    out->species = malloc(n ? n : 1);
    out->contacts = malloc((m ? 2 * m : 1) * sizeof *out->contacts);
    if (!out->x || !out->species || !out->contacts) {
        dust_particle_set_free(out);
        snprintf(err, errlen, "out of memory reading %s", path);
        return -1;
    }
    out->n = n;
    memcpy(out->x, st->x, 3 * n * sizeof *out->x);
    memcpy(out->species, st->material, n);
    out->has_materials = true;
    out->n_species = st->n_materials;
    memcpy(out->materials, st->materials, sizeof out->materials);
    out->has_contacts = true;
    out->n_contacts = m;
    memcpy(out->contacts, st->pairs, 2 * m * sizeof *out->contacts);
    snprintf(out->origin, sizeof out->origin, "%s: /particles/all/position", path);
    return 0;
}

#define NOT_FINAL (-2) /* read_checkpoint: a sound checkpoint, but not of the run's end */

static int read_checkpoint(const char *path, bool need_final, dust_particle_set *out, char *err, size_t errlen)
{
    dust_job_state js;
    char msg[1024];
    ckpt_status cs = ckpt_read(path, &js, NULL, NULL, msg, sizeof msg);
    if (cs != CKPT_OK) {
        snprintf(err, errlen, "%s", msg);
        return -1;
    }
    if (need_final && !js.finished) {
        snprintf(err, errlen, "%s is the state at step %lld, not the final state of its run", path,
                 (long long)js.sim.step);
        dust_job_state_free(&js);
        return NOT_FINAL;
    }
    int rc = from_checkpoint(&js, path, out, err, errlen);
    dust_job_state_free(&js);
    return rc;
}

static int read_snapshot(hid_t f, const char *path, dust_particle_set *out, char *err, size_t errlen)
{
    char msg[600];
    int rank = 0;
    uint64_t dims[2] = {0, 0};
    memset(out, 0, sizeof *out);
    if (h5io_shape(f, "/particles/all/position", &rank, dims, msg, sizeof msg) != 0) {
        snprintf(err, errlen, "%s: %s", path, msg);
        return -1;
    }
    if (rank != 2 || dims[1] != 3 || dims[0] == 0 || dims[0] > (uint64_t)INT32_MAX) {
        snprintf(err, errlen, "%s: /particles/all/position must be [N][3] with 1 <= N <= %d, got rank %d, %llu x %llu",
                 path, INT32_MAX, rank, (unsigned long long)dims[0], (unsigned long long)dims[1]);
        return -1;
    }
    size_t n = (size_t)dims[0];
    bool with_radius = h5io_exists(f, "/particles/all/radius");
    bool with_fragment = h5io_exists(f, "/particles/all/fragment");
    /* the stored bytes before the buffers: a crafted file may declare any N */
    if (h5io_check_array(f, "/particles/all/position", H5IO_F64, n, 3, msg, sizeof msg) != 0 ||
        (with_radius && h5io_check_array(f, "/particles/all/radius", H5IO_F64, n, 0, msg, sizeof msg) != 0) ||
        (with_fragment && h5io_check_array(f, "/particles/all/fragment", H5IO_I32, n, 0, msg, sizeof msg) != 0)) {
        snprintf(err, errlen, "%s: %s", path, msg);
        return -1;
    }
    out->x = malloc(3 * n * sizeof *out->x);
    out->radius = with_radius ? malloc(n * sizeof *out->radius) : NULL;
    out->cluster = with_fragment ? malloc(n * sizeof *out->cluster) : NULL;
    if (!out->x || (with_radius && !out->radius) || (with_fragment && !out->cluster)) {
        dust_particle_set_free(out);
        snprintf(err, errlen, "out of memory reading %s", path);
        return -1;
    }
    if (h5io_read_array(f, "/particles/all/position", H5IO_F64, n, 3, out->x, msg, sizeof msg) != 0 ||
        (with_radius && h5io_read_array(f, "/particles/all/radius", H5IO_F64, n, 0, out->radius, msg, sizeof msg) != 0) ||
        (with_fragment &&
         h5io_read_array(f, "/particles/all/fragment", H5IO_I32, n, 0, out->cluster, msg, sizeof msg) != 0)) {
        dust_particle_set_free(out);
        snprintf(err, errlen, "%s: %s", path, msg);
        return -1;
    }
    for (size_t i = 0; with_fragment && i < n; i++) {
        if (out->cluster[i] < 0 || (uint64_t)out->cluster[i] >= n) {
            snprintf(err, errlen, "%s: /particles/all/fragment row %zu is %d, not a fragment index", path, i,
                     (int)out->cluster[i]);
            dust_particle_set_free(out);
            return -1;
        }
    }
    out->n = n;
    out->run_state = true; /* a snapshot is a simulation's state: its contacts may be stretched */
    snprintf(out->origin, sizeof out->origin, "%s: /particles/all/position", path);
    return 0;
}

/* The set of an open HDF5 file (closed here): a checkpoint is read again
 * by ckpt_read (of path, or of the image when image != NULL). */
static int read_hdf5_open(hid_t f, const char *path, const void *image, size_t len, dust_particle_set *out,
                          char *err, size_t errlen)
{
    int rc;
    if (h5io_exists(f, "/dustdem/restart")) {
        H5Fclose(f);
        H5Eclear2(H5E_DEFAULT);
        if (image == NULL)
            return read_checkpoint(path, false, out, err, errlen);
        dust_job_state js;
        char msg[1024];
        if (ckpt_read_image(image, len, path, &js, NULL, NULL, msg, sizeof msg) != CKPT_OK) {
            snprintf(err, errlen, "%s", msg);
            return -1;
        }
        rc = from_checkpoint(&js, path, out, err, errlen);
        dust_job_state_free(&js);
        return rc;
    }
    if (h5io_exists(f, "/dustdem/snapshot")) {
        rc = read_snapshot(f, path, out, err, errlen);
    } else {
        snprintf(err, errlen, "%s is HDF5 but neither a dustdem snapshot nor a checkpoint (no /dustdem/snapshot or "
                              "/dustdem/restart)",
                 path);
        rc = -1;
    }
    H5Fclose(f);
    H5Eclear2(H5E_DEFAULT);
    return rc;
}

static int read_hdf5(const char *path, dust_particle_set *out, char *err, size_t errlen)
{
    h5io_init();
    char h5[400];
    hid_t f = h5io_open_read(path, h5, sizeof h5);
    if (f < 0) {
        snprintf(err, errlen, "%s does not open as HDF5: %s", path, h5);
        return -1;
    }
    return read_hdf5_open(f, path, NULL, 0, out, err, errlen);
}

int particles_read_hdf5_image(const void *image, size_t len, const char *name, dust_particle_set *out, char *err,
                              size_t errlen)
{
    memset(out, 0, sizeof *out);
    h5io_init();
    hid_t f = h5io_open_image(image, len, name, err, errlen);
    if (f < 0)
        return -1;
    return read_hdf5_open(f, name, image, len, out, err, errlen);
}

/* The newest checkpoint of dir that passes every check. */
static int read_directory(const char *dir, bool need_final, dust_particle_set *out, char *err, size_t errlen)
{
    ckpt_entry *list = NULL;
    size_t n = 0;
    char msg[1024] = "";
    if (ckpt_list(dir, &list, &n, msg, sizeof msg) != 0) {
        snprintf(err, errlen, "%s", msg);
        return -1;
    }
    if (n == 0) {
        free(list);
        snprintf(err, errlen, "%s holds no checkpoint (checkpoint-<step>.h5)", dir);
        return -1;
    }
    int rc = -1;
    for (size_t i = 0; i < n && rc != 0; i++) {
        char *path = files_join(dir, list[i].name);
        if (path == NULL) {
            snprintf(err, errlen, "out of memory");
            break;
        }
        rc = read_checkpoint(path, need_final, out, msg, sizeof msg);
        free(path);
        if (rc == NOT_FINAL)
            break; /* the newest valid one is not final: older ones are not either */
    }
    if (rc != 0)
        snprintf(err, errlen, "%s: no usable checkpoint (%s)", dir, msg);
    free(list);
    return rc == 0 ? 0 : -1;
}

int particles_read_path(const char *path, dust_particle_set *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    struct stat sb;
    if (stat(path, &sb) != 0) {
        snprintf(err, errlen, "cannot read %s: %s", path, strerror(errno));
        return -1;
    }
    if (S_ISDIR(sb.st_mode))
        return read_directory(path, false, out, err, errlen);
    if (!S_ISREG(sb.st_mode)) {
        snprintf(err, errlen, "%s is not a regular file or a directory", path);
        return -1;
    }
    if ((uint64_t)sb.st_size > (uint64_t)PARTICLES_MAX_BYTES) {
        snprintf(err, errlen, "%s is %lld bytes, more than the limit of %zu", path, (long long)sb.st_size,
                 PARTICLES_MAX_BYTES);
        return -1;
    }
    bool h5 = false;
    if (is_hdf5(path, &h5, err, errlen) != 0)
        return -1;
    if (h5)
        return read_hdf5(path, out, err, errlen);
    char *text = NULL;
    size_t len = 0;
    char msg[1024];
    if (files_read_all(path, PARTICLES_MAX_BYTES, &text, &len, msg, sizeof msg) != 0) {
        snprintf(err, errlen, "%s", msg);
        return -1;
    }
    dust_status st = proto_csv_particles(text, len, path, out, err, errlen);
    free(text);
    return st == DUST_OK ? 0 : -1;
}

/* The final state of a finished job kept as a snapshot (the job has its
 * result.json; its newest snapshot is the state it ended in, since a
 * finished job's last snapshot is written with or before its result). */
static int read_final_snapshot(const char *dir, dust_particle_set *out)
{
    char *result = files_join(dir, "result.json");
    struct stat sb;
    bool done = result != NULL && stat(result, &sb) == 0;
    free(result);
    char *sub = done ? files_join(dir, SNAP_SUBDIR) : NULL;
    DIR *d = sub ? opendir(sub) : NULL;
    int64_t best = -1;
    struct dirent *e;
    while (d != NULL && (e = readdir(d)) != NULL) {
        int64_t step;
        if (snap_parse_name(e->d_name, &step) && step > best)
            best = step;
    }
    if (d != NULL)
        closedir(d);
    int rc = -1;
    if (best >= 0) {
        /* the server's own HDF5 file, read as nothing else (never as CSV,
         * whose messages could quote a line of it) */
        char name[64], msg[1024];
        snprintf(name, sizeof name, "snapshot-%012lld.h5", (long long)best);
        char *path = files_join(sub, name);
        struct stat fb;
        bool h5 = false;
        rc = path != NULL && stat(path, &fb) == 0 && S_ISREG(fb.st_mode) && is_hdf5(path, &h5, msg, sizeof msg) == 0 &&
                     h5
                 ? read_hdf5(path, out, msg, sizeof msg)
                 : -1;
        free(path);
    }
    free(sub);
    return rc;
}

int particles_read_job(const char *state_dir, const char *job, dust_particle_set *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    size_t n = strlen(job);
    bool ok = n > 0 && n < DUST_JOB_ID_MAX;
    for (size_t i = 0; ok && i < n; i++) {
        char c = job[i];
        ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    }
    if (!ok) {
        snprintf(err, errlen, "'%.64s' is not a job id ([A-Za-z0-9_-], at most 64)", job);
        return -1;
    }
    char *jobs = files_join(state_dir, "jobs");
    char *dir = jobs ? files_join(jobs, job) : NULL;
    free(jobs);
    if (dir == NULL) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    struct stat sb;
    int rc;
    if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
        snprintf(err, errlen, "there is no job '%s' on this server", job);
        rc = -1;
    } else {
        char msg[1400];
        rc = read_directory(dir, true, out, msg, sizeof msg);
        if (rc != 0 && read_final_snapshot(dir, out) == 0)
            rc = 0;
        if (rc != 0)
            snprintf(err, errlen, "job '%s' has no final state to read (is it done?): %s", job, msg);
    }
    free(dir);
    return rc;
}

int particles_refuse_paths(const dust_scene *sc, char *err, size_t errlen)
{
    if (sc->kind != DUST_SETUP_COLLISION)
        return 0;
    for (int k = 0; k < 2; k++) {
        if (k == 1 && !sc->collision.projectile_differs)
            break;
        const dust_aggregate_params *p = dust_scene_aggregate(sc, k);
        if (dust_aggregate_needs_file(p) && p->job[0] == '\0') {
            snprintf(err, errlen, "%s.path: the job server reads no file a scene names; give \"job\": the id of a "
                                  "finished job of this server, or run the scene with dustdemd run",
                     k == 0 ? "scene.setup.aggregate" : "scene.setup.projectile");
            return -1;
        }
    }
    return 0;
}

int particles_check_limit(size_t n, int64_t max, char *err, size_t errlen)
{
    if (max <= 0 || (uint64_t)n <= (uint64_t)max)
        return 0;
    snprintf(err, errlen, "the scene has %zu particles once its aggregates are built, more than the limit of %lld "
                          "(max-particles); nothing was simulated",
             n, (long long)max);
    return -1;
}

void particles_free_scene(dust_particle_set sets[2])
{
    dust_particle_set_free(&sets[0]);
    dust_particle_set_free(&sets[1]);
}

int particles_load_scene(const dust_scene *sc, const char *base_dir, const char *state_dir,
                         dust_particle_set sets[2], const dust_particle_set *loaded[2], char *err, size_t errlen)
{
    memset(sets, 0, 2 * sizeof *sets);
    loaded[0] = loaded[1] = NULL;
    if (sc->kind != DUST_SETUP_COLLISION)
        return 0;
    for (int k = 0; k < 2; k++) {
        if (k == 1 && !sc->collision.projectile_differs)
            break; /* the projectile is the target again: loaded[0] serves both */
        const dust_aggregate_params *p = dust_scene_aggregate(sc, k);
        if (!dust_aggregate_needs_file(p))
            continue;
        const char *field = k == 0 ? "scene.setup.aggregate" : "scene.setup.projectile";
        char msg[1600];
        int rc;
        if (p->job[0] != '\0') {
            if (state_dir == NULL) {
                snprintf(err, errlen, "%s.job: only the job server (dustdemd serve) resolves job ids; here give "
                                      "\"path\": the job's folder <state>/jobs/%s (or --state <state>: the "
                                      "server's mode)",
                         field, p->job);
                particles_free_scene(sets);
                return -1;
            }
            rc = particles_read_job(state_dir, p->job, &sets[k], msg, sizeof msg);
            if (rc != 0)
                snprintf(err, errlen, "%s.job: %s", field, msg);
        } else {
            if (state_dir != NULL) {
                particles_refuse_paths(sc, err, errlen);
                particles_free_scene(sets);
                return -1;
            }
            char *full = (p->path[0] != '/' && base_dir != NULL && base_dir[0] != '\0') ? files_join(base_dir, p->path)
                                                                                      : strdup(p->path);
            if (full == NULL) {
                snprintf(err, errlen, "out of memory");
                particles_free_scene(sets);
                return -1;
            }
            rc = particles_read_path(full, &sets[k], msg, sizeof msg);
            free(full);
            if (rc != 0)
                snprintf(err, errlen, "%s.path: %s", field, msg);
        }
        if (rc != 0) {
            particles_free_scene(sets);
            return -1;
        }
        loaded[k] = &sets[k];
    }
    return 0;
}
