/*
 * checkpoint.h -- a whole job (dust_job_state) in one self-checking HDF5
 * file, written crash-safely, and the directory of a run's checkpoints.
 *
 * File layout (schema 4.0; H5MD 1.1 at the skeleton so generic tools read
 * the particles, private and versioned below /dustdem).
 * N particles, M contacts; every dataset chunked with fletcher32; the
 * integer datasets also shuffle + deflate(1).  Units SI (H5MD units module).
 *
 *   /h5md                          version = {1, 1}
 *     author {name}, creator {name = "dustdemd", version}
 *     modules/units                system = "SI", version = {1, 0}
 *   /particles/all
 *     box                          dimension = 3, boundary = {none, none, none}
 *     position         f64 [N][3]  m
 *     velocity         f64 [N][3]  m s-1
 *     angular_velocity f64 [N][3]  s-1 (rad/s)
 *     force            f64 [N][3]  kg m s-2   force of the last step
 *     torque           f64 [N][3]  kg m+2 s-2 torque of the last step
 *     id               i32 [N]     0..N-1 (the particle index)
 *     species          u8  [N]     material index
 *   /connectivity/contacts  i32 [M][2]  (id_i, id_j), i < j, sorted;
 *                                        attr particles_group -> /particles/all
 *   /dustdem/restart               everything else a bitwise continuation
 *                                  needs; attributes:
 *       schema_version i32[2], dust_version, model_id, build, written_at,
 *       step i64, time f64 (copies of the columns below, for people),
 *       state_hash u64 (dust_state_hash), job_hash u64 (ckpt_job_hash),
 *       wall_seconds f64, threads i32 (informational, not hashed)
 *     scene_json    string [1]     the resolved scene (proto_scene_to_json)
 *     integers      i64 [KI]       named columns (attr `columns`): step, N, M,
 *                                  counters, the stopping rule's state, the
 *                                  aggregate reports (aggregate.target.*,
 *                                  aggregate.projectile.*), which history
 *                                  arrays exist
 *     reals         f64 [KR]       named columns: time, time_step, skin,
 *                                  damping coefficients, energy bookings,
 *                                  initial energy, the aggregate reports'
 *                                  coordination numbers, R_g, R_c, phi, bias
 *     materials     f64 [n_materials][6]  attr `columns`, `units`
 *     effects       string [5]     effect names by kind (attr `kinds`)
 *     run_options   f64 [5]        named columns (proto_run_options)
 *     diagnostics_every_steps f64 [1]  the run option; NaN unset (absent in
 *                                  older checkpoints: unset)
 *     x_ref         f64 [N][3]     positions at the last neighbour-list build
 *     contacts/     row-aligned with /connectivity/contacts, present only when
 *                   the effect that needs them is on:
 *       sqrt_q f64 [M], pointer_i f64 [M][3], pointer_j f64 [M][3],
 *       twist_angle f64 [M] (rad), normal_prev f64 [M][3],
 *       damping_force f64 [M] (kg m s-2)
 *
 * A read passes only when every check holds, in this order: the file opens
 * as HDF5; /h5md and /dustdem/restart exist; the schema major version is
 * CKPT_SCHEMA_MAJOR and the build identity (DUST_VERSION and
 * ckpt_model_id) is this build's -- otherwise the file is refused with the
 * reason (CKPT_EREFUSED); every dataset is present with its shape, type and
 * checksum, and reads (HDF5 verifies each chunk's fletcher32); the scene
 * parses and re-encodes to the same text; ids are 0..N-1; and the state
 * hash and job hash recomputed from what was read equal the stored ones.
 * The engine's own import (dust_job_import) is the caller's last check.
 *
 * What a read refuses before it allocates (a crafted file must not make it
 * allocate much more than the file's size, nor overflow a product): N >
 * 2^31 - 1; n_contacts above N (N - 1) / 2 or above k N / 2, where k =
 * (4 r_hi / r_lo + 3)^3 bounds the contacts of one sphere given the
 * smallest and largest material radii (343 for equal spheres: contact_cap
 * in checkpoint.c says why); and any dataset that does not store the bytes
 * its shape declares (h5io_check_array: layout, filters, every chunk
 * present, stored bytes within the file and at least the declared ones, or
 * 1/1032 of them when deflated).  docs/checkpoint.md lists the refusals.
 *
 * Crash safety of ckpt_write (HDF5 1.10 has no metadata journal): HDF5 builds the file in
 * memory (h5io_create_in_memory), so no HDF5 state depends on the disk;
 * the image is then written to DIR/.checkpoint.h5.tmp, fsynced (HDF5
 * itself never fsyncs), renamed to DIR/checkpoint-<step, 12 digits>.h5,
 * and the directory is fsynced.  A crash at any point leaves every earlier
 * checkpoint intact; the temporary file is never read.  A write error
 * (disk full) removes the temporary file and leaves the rest as it was.
 * ckpt_write refuses to replace an existing checkpoint (see
 * ckpt_set_aside).  Fault points for tests: fault.h.
 */
#ifndef DAEMON_CHECKPOINT_H
#define DAEMON_CHECKPOINT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "dust.h"
#include "scene.h"

#define CKPT_SCHEMA_MAJOR 4
#define CKPT_SCHEMA_MINOR 0
#define CKPT_TMP_NAME ".checkpoint.h5.tmp"
#define CKPT_NAME_MAX 48

typedef enum ckpt_status {
    CKPT_OK = 0,
    CKPT_ESYS,     /* the system failed (I/O, out of memory); the file may be fine */
    CKPT_EBAD,     /* the file fails a check: torn, truncated, damaged, incomplete */
    CKPT_EREFUSED  /* a sound file of another schema or another build of the model */
} ckpt_status;

/* What a checkpoint holds besides the job state. */
typedef struct ckpt_meta {
    proto_run_options run; /* the run options in force (hashed) */
    double wall_seconds;   /* wall time of the run up to this checkpoint, s (not hashed) */
    int threads;           /* threads of the writing process (not hashed) */
} ckpt_meta;

/* Provenance found by a read (for inspect and messages). */
typedef struct ckpt_info {
    int32_t schema[2];
    char dust_version[32];
    char model_id[40];
    char build[200];
    char written_at[40];
    uint64_t state_hash, job_hash; /* stored (equal to the recomputed ones on success) */
    uint64_t file_bytes;
} ckpt_info;

/* Timing and size of one write. */
typedef struct ckpt_stats {
    double seconds;       /* whole write, s */
    double seconds_sync;  /* of which fsync of file and directory, s */
    uint64_t bytes;       /* file size */
} ckpt_stats;

/* This build's model identity: "m" + 16 hex digits of a hash over the
 * effect registry (every kind, every registered name), the schema major
 * version and the sizes of the core's state records.  A checkpoint
 * continues only with a build of the same identity and DUST_VERSION. */
const char *ckpt_model_id(void);

/* "checkpoint-000000001200.h5" into buf (cap >= CKPT_NAME_MAX). */
void ckpt_file_name(char *buf, size_t cap, int64_t step);

/* Whether name is a checkpoint file name; its step into *step. */
bool ckpt_parse_name(const char *name, int64_t *step);

/* FNV-1a 64 over everything of the job state that dust_state_hash does not
 * cover (the scene text, the stopping rule, the CPE reports, effects by
 * name, materials) and the run options. */
uint64_t ckpt_job_hash(const dust_job_state *js, const char *scene_json, size_t len, const proto_run_options *run);

/* Writes js into dir as checkpoint-<js->sim.step>.h5 (crash-safe, above).
 * path receives the final path; stats may be NULL.  On failure nothing is
 * left behind but the earlier files, and err says what failed. */
ckpt_status ckpt_write(const char *dir, const dust_job_state *js, const ckpt_meta *meta, char *path, size_t pathcap,
                       ckpt_stats *stats, char *err, size_t errlen);

/* Reads and checks a checkpoint (every check above but the engine import).
 * On success *js owns its arrays (dust_job_state_free); meta and info may be
 * NULL.  On failure *js is empty and err says which check failed. */
ckpt_status ckpt_read(const char *path, dust_job_state *js, ckpt_meta *meta, ckpt_info *info, char *err,
                      size_t errlen);

/* ckpt_read of a file image held in memory (len bytes; name names it in
 * messages): the same checks, for tests and the fuzz target
 * (tests/fuzz/fuzz_hdf5.c). */
ckpt_status ckpt_read_image(const void *image, size_t len, const char *name, dust_job_state *js, ckpt_meta *meta,
                            ckpt_info *info, char *err, size_t errlen);

/* Writes the whole job state as text, one value per line ("name = value",
 * doubles as C99 hex floats, arrays one element per line), in a fixed order:
 * two states are bitwise equal exactly when their dumps are.  Leaves out
 * what is not state (run options, wall time, provenance). */
int ckpt_dump(FILE *out, const dust_job_state *js);

/* The checkpoint files of dir, newest (highest step) first; *out is
 * malloc'd (free it).  Other files, the temporary file included, are not
 * listed. */
typedef struct ckpt_entry {
    int64_t step;
    char name[CKPT_NAME_MAX];
} ckpt_entry;
int ckpt_list(const char *dir, ckpt_entry **out, size_t *n, char *err, size_t errlen);

/* Removes the checkpoint files of dir with a step below below_step and
 * fsyncs the directory; *removed counts them.  Only names matching
 * ckpt_parse_name are touched. */
int ckpt_prune(const char *dir, int64_t below_step, int *removed, char *err, size_t errlen);

/* Renames dir/name to dir/name.rejected (or .rejected.2, .3, ...) and
 * fsyncs the directory: keeps a file that failed its checks out of the way
 * of a new checkpoint of the same step without deleting it.  The new name
 * goes to newname. */
int ckpt_set_aside(const char *dir, const char *name, char *newname, size_t cap, char *err, size_t errlen);

#endif /* DAEMON_CHECKPOINT_H */
