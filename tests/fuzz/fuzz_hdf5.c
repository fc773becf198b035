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
 * HDF5 itself (Debian's libhdf5, not instrumented) parses the file's
 * structure; a crash inside it that no check before the call can avoid is
 * documented in docs/checkpoint.md.  Built like fuzz_messages
 * (tests/fuzz/CMakeLists.txt): as the libFuzzer binary fuzz_hdf5 with
 * -DDUST_FUZZ=ON, and always with replay.c's main as fuzz_hdf5_replay.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "checkpoint.h"
#include "particles.h"
#include "snapshot.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void refused(const char *what, const char *err)
{
    if (err[0] == '\0') {
        fprintf(stderr, "%s: refused without a message\n", what);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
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
    return 0;
}
