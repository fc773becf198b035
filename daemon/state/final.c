/*
 * final.c -- the final state of a finished job and the removal of its
 * intermediate checkpoints (policy and order: final.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "final.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "checkpoint.h"
#include "files.h"
#include "snapshot.h"

static const char *const names[] = {"snapshot", "checkpoint", "all"};

bool final_policy_parse(const char *name, final_policy *out)
{
    for (int i = 0; i < 3; i++)
        if (strcmp(name, names[i]) == 0) {
            *out = (final_policy)i;
            return true;
        }
    return false;
}

const char *final_policy_name(final_policy p)
{
    return (unsigned)p < 3 ? names[p] : "unknown";
}

bool final_wants_checkpoint(final_policy p)
{
    return p == FINAL_CHECKPOINT || p == FINAL_ALL;
}

bool final_wants_snapshot(final_policy p)
{
    return p == FINAL_SNAPSHOT || p == FINAL_ALL;
}

int final_snapshot(const char *dir, const dust_sim *sim, uint64_t *bytes, char *err, size_t errlen)
{
    snap_series *s = NULL;
    int skipped = 0;
    char note[512];
    if (snap_series_open(&s, dir, dust_sim_steps(sim), &skipped, note, sizeof note, err, errlen) != 0)
        return -1;
    int rc = snap_write(s, sim, bytes, err, errlen);
    snap_series_destroy(&s);
    return rc;
}

int final_prune(const char *dir, final_policy p, int *removed, char *err, size_t errlen)
{
    *removed = 0;
    if (p == FINAL_ALL)
        return 0;
    ckpt_entry *list = NULL;
    size_t n = 0;
    if (ckpt_list(dir, &list, &n, err, errlen) != 0)
        return -1;
    int64_t newest = n > 0 ? list[0].step : -1;
    free(list);
    if (n == 0)
        return 0;
    bool snapshot = false;
    if (p == FINAL_SNAPSHOT) {
        char *xmf = files_join(dir, SNAP_XMF_NAME);
        struct stat sb;
        snapshot = xmf != NULL && stat(xmf, &sb) == 0 && S_ISREG(sb.st_mode) && sb.st_size > 0;
        free(xmf);
    }
    /* without a snapshot the newest checkpoint is the only final state: it stays */
    int64_t below = snapshot ? INT64_MAX : newest;
    return ckpt_prune(dir, below, removed, err, errlen);
}
