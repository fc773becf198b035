/*
 * final.h -- what a finished job keeps in its folder: the disk policy of
 * the job server (`dustdemd serve --keep-finished`) and of `dustdemd run
 * --keep-finished`.
 *
 * A study of 220 runs must not fill the disk with checkpoints of finished
 * jobs (an R_agg/r1 = 70 checkpoint is about 124 MB), yet every remnant
 * should stay viewable.  So a finished job keeps its final state, and the
 * intermediate checkpoints go:
 *
 *   snapshot    (the server's default) the final state as a snapshot --
 *               DIR/snapshots/snapshot-<step>.h5 (positions, velocities,
 *               spins, radii, the fragment of every particle) and
 *               DIR/snapshots.xmf, which ParaView opens (snapshot.h); about
 *               a fifth of a checkpoint -- and every checkpoint removed;
 *   checkpoint  the final checkpoint (the whole state, H5MD at the skeleton;
 *               dustdemd inspect reads it), every earlier one removed;
 *   all         the final checkpoint and the final snapshot, and the
 *               intermediate checkpoints as the rotation left them.
 *
 * Order, so that a crash never loses the final state: the final state is
 * written first, then result.json, and only then are checkpoints removed
 * (final_prune); a job whose result.json exists has its final state on
 * disk.  final_prune never removes the last checkpoint of a folder that has
 * no snapshot (a job finished before this policy existed keeps its state).
 */
#ifndef DAEMON_FINAL_H
#define DAEMON_FINAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

typedef enum final_policy { FINAL_SNAPSHOT = 0, FINAL_CHECKPOINT, FINAL_ALL } final_policy;

/* "snapshot", "checkpoint", "all"; false when unknown. */
bool final_policy_parse(const char *name, final_policy *out);
const char *final_policy_name(final_policy p);

/* Whether the policy keeps a final checkpoint / a final snapshot. */
bool final_wants_checkpoint(final_policy p);
bool final_wants_snapshot(final_policy p);

/* Writes the snapshot of the simulation's state into the series of dir
 * (dir/snapshots/, dir/snapshots.xmf; earlier snapshots stay in it).
 * *bytes (may be NULL) receives its size.  0, or -1 with err. */
int final_snapshot(const char *dir, const dust_sim *sim, uint64_t *bytes, char *err, size_t errlen);

/* Removes the checkpoints the policy does not keep (see above); *removed
 * counts them.  0, or -1 with err (nothing is lost: a file that could not
 * be removed stays). */
int final_prune(const char *dir, final_policy p, int *removed, char *err, size_t errlen);

#endif /* DAEMON_FINAL_H */
