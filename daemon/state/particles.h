/*
 * particles.h -- reading the particle sets of "file" aggregates.
 *
 * The "file" aggregate method (core/aggregates/file.c) builds an aggregate
 * from a dust_particle_set in memory: core/ reads no files and needs no
 * HDF5.  This module is where a scene's "path" or "job" becomes such a set:
 *
 *   CSV text       (x, y, z[, r] per line) parsed by proto/particles_csv.c;
 *   H5MD snapshot  (snapshot.h): /particles/all/position and, when present,
 *                  /particles/all/radius and /particles/all/fragment (the
 *                  run's own clusters: "select": "largest" keeps its
 *                  fragment 0, exactly the run's N_lar); contacts from
 *                  distances, allowing the stretch of a simulation state;
 *   checkpoint     (checkpoint.h, read and checked by ckpt_read, hashes
 *                  included): positions, species with their materials'
 *                  constants, and the contact list as the run left it --
 *                  so a remnant is collided again with its own bonds;
 *   a directory    a run directory (dustdemd run --out) or a job folder:
 *                  its newest checkpoint that passes every check;
 *   "job": ID      (the job server only) the folder STATE/jobs/ID: its
 *                  newest valid checkpoint when that is the job's final
 *                  state, else -- a finished job (result.json) that kept
 *                  its final state as a snapshot only -- its newest
 *                  snapshot.
 *
 * The type of a file is told by its content (the HDF5 signature; then
 * /dustdem/restart or /dustdem/snapshot), never by its name.  Files larger
 * than PARTICLES_MAX_BYTES are refused before they are read.  Messages name
 * the file and the line (CSV) or the dataset.  Selecting the largest
 * cluster, the overlap and connectivity checks and the contacts from
 * distances are the aggregate method's (core), so every source gets them.
 *
 * Security: a scene submitted to the job server comes from another user;
 * the server reads no file a scene names ("path" is refused at submit,
 * particles_refuse_paths, and again by whatever runs the job: the local
 * workers and `dustdemd run --state STATE`, the server mode its Slurm jobs
 * use) and resolves "job" only inside its own state directory (job ids
 * cannot name a path outside it; only its HDF5 checkpoints and snapshots
 * are read there, so no message quotes a line of any file).  A plain
 * `dustdemd run` reads the paths of the scene it was given, relative to the
 * scene file's directory.
 *
 * All functions return 0 on success or -1 with a message in err; on
 * failure the sets are empty.
 */
#ifndef DAEMON_PARTICLES_H
#define DAEMON_PARTICLES_H

#include <stddef.h>
#include <stdint.h>

#include "dust.h"

#define PARTICLES_MAX_BYTES ((size_t)1 << 30)

/* Reads a CSV file, a snapshot or checkpoint file, or the newest valid
 * checkpoint of a directory. */
int particles_read_path(const char *path, dust_particle_set *out, char *err, size_t errlen);

/* The set of an HDF5 snapshot or checkpoint held in memory (len bytes,
 * name for messages): what particles_read_path reads from such a file.
 * For tests and the fuzz target (tests/fuzz/fuzz_hdf5.c). */
int particles_read_hdf5_image(const void *image, size_t len, const char *name, dust_particle_set *out, char *err,
                              size_t errlen);

/* Reads the final state of job `job` of the job server's state directory
 * (the newest valid checkpoint of STATE/jobs/<job>, which must be marked
 * finished). */
int particles_read_job(const char *state_dir, const char *job, dust_particle_set *out, char *err, size_t errlen);

/* The particle sets a scene's "file" aggregates need: for each of target
 * (0) and projectile (1) whose method reads a file, sets[k] is filled and
 * loaded[k] points to it; otherwise loaded[k] is NULL (a projectile that is
 * the target again reuses loaded[0]; see dust_collision_build_loaded).
 * Relative paths start at base_dir (NULL: the working directory).
 * state_dir != NULL means "the job server": "job" is resolved there and
 * "path" is refused; state_dir == NULL (dustdemd run) refuses "job".
 * Messages start with the scene field ("scene.setup.aggregate.path: ..."). */
int particles_load_scene(const dust_scene *sc, const char *base_dir, const char *state_dir,
                         dust_particle_set sets[2], const dust_particle_set *loaded[2], char *err, size_t errlen);

/* -1 with a message naming the field ("scene.setup.aggregate.path: the job
 * server reads no file a scene names; ...") when an aggregate of sc reads
 * a file by "path"; 0 otherwise.  The job server's refusal of such scenes
 * at submit and when it runs them. */
int particles_refuse_paths(const dust_scene *sc, char *err, size_t errlen);

/* -1 with a message when a scene built to n particles exceeds max (the
 * server's max-particles; max <= 0: no limit), 0 otherwise.  Checked once
 * the aggregates are built -- a "job" remnant's N is known only then --
 * and before any step. */
int particles_check_limit(size_t n, int64_t max, char *err, size_t errlen);

/* Frees what particles_load_scene filled (both sets). */
void particles_free_scene(dust_particle_set sets[2]);

#endif /* DAEMON_PARTICLES_H */
