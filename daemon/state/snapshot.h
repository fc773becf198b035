/*
 * snapshot.h -- periodic snapshot files for looking at a run, with an XDMF
 * sidecar that opens the series in ParaView or VisIt.
 *
 * A snapshot is not a checkpoint: it holds what a viewer needs, not what a
 * continuation needs.  Files, in the run directory DIR:
 *
 *   DIR/snapshots/snapshot-<step, 12 digits>.h5   one per snapshot, each a
 *                                                 complete H5MD 1.1 file:
 *     /h5md ...                         (as in checkpoint.h)
 *     /particles/all/box                dimension 3, boundary none
 *     /particles/all/position           f64 [N][3]  m
 *     /particles/all/velocity           f64 [N][3]  m s-1
 *     /particles/all/angular_velocity   f64 [N][3]  s-1
 *     /particles/all/radius             f64 [N]     m
 *     /particles/all/id                 i32 [N]     0..N-1
 *     /particles/all/fragment           i32 [N]     fragment (connected
 *                                       component of the contact graph),
 *                                       0 = the largest (dust_sim_fragments)
 *     /dustdem/snapshot                 attrs step i64, time f64 (s),
 *                                       n_fragments i64, schema_version
 *   DIR/snapshots.xmf                   XDMF 2 temporal collection of one
 *                                       Polyvertex grid per snapshot, with
 *                                       <Time Value>, Geometry XYZ ->
 *                                       position, attributes velocity,
 *                                       angular_velocity (vectors), radius,
 *                                       fragment, id (scalars); HDF5 paths
 *                                       relative to the .xmf
 *
 * Every file is replaced atomically (temporary file, fsync, rename, fsync
 * of the directory), so a viewer never sees a torn snapshot or sidecar.
 */
#ifndef DAEMON_SNAPSHOT_H
#define DAEMON_SNAPSHOT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

#define SNAP_SUBDIR "snapshots"
#define SNAP_XMF_NAME "snapshots.xmf"

typedef struct snap_series snap_series;

/* Opens the series of run directory dir.  Snapshots already in
 * dir/snapshots with a step <= up_to_step are taken into the series (a
 * resumed run continues it); one that does not read is left out and
 * counted in *skipped (its name in note).  Creates dir/snapshots. */
int snap_series_open(snap_series **out, const char *dir, int64_t up_to_step, int *skipped, char *note,
                     size_t notelen, char *err, size_t errlen);

/* Writes the snapshot of the simulation's current state, adds it to the
 * series (replacing one of the same step) and rewrites the sidecar.
 * *bytes (may be NULL) receives the file size. */
int snap_write(snap_series *s, const dust_sim *sim, uint64_t *bytes, char *err, size_t errlen);

/* Whether name is a snapshot file name ("snapshot-<12 digits>.h5"); its
 * step into *step. */
bool snap_parse_name(const char *name, int64_t *step);

/* Step, time and N of a snapshot file held in memory, as the series reads
 * them from disk (for tests and tests/fuzz/fuzz_hdf5.c). */
int snap_read_image(const void *image, size_t len, const char *name, int64_t *step, double *time, uint64_t *n,
                    char *err, size_t errlen);

/* The step of the latest snapshot in the series, or -1. */
int64_t snap_last_step(const snap_series *s);

void snap_series_destroy(snap_series **s);

#endif /* DAEMON_SNAPSHOT_H */
