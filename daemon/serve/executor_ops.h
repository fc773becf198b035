/*
 * executor_ops.h -- what an executor implements (executor.h), for
 * executor.c and the implementations (executor_local.c, executor_slurm.c)
 * only.  `self` is the implementation's own state.
 */
#ifndef DAEMON_EXECUTOR_OPS_H
#define DAEMON_EXECUTOR_OPS_H

#include "executor.h"

typedef struct executor_ops {
    const char *kind;
    void (*destroy)(void *self);
    void (*describe)(const void *self, char *buf, size_t cap);
    int (*count)(const void *self);
    int (*start)(void *self, int slot, const worker_job *j, char *err, size_t errlen);
    void (*cancel)(void *self, int slot);
    void (*stop)(void *self, int slot);
    void (*checkpoint)(void *self, int slot);
    bool (*progress)(void *self, int slot, job_progress *out);
    void (*forget)(void *self, const char *job, const char *dir);
} executor_ops;

/* Constructors: the implementation's state, or NULL with err. */
void *executor_local_new(int n_workers, events *ev, char *err, size_t errlen);
void *executor_slurm_new(const executor_config *cfg, const char *state_dir, events *ev, char *err, size_t errlen);
int executor_slurm_check(const executor_config *cfg, char *err, size_t errlen);

extern const executor_ops executor_local_ops;
extern const executor_ops executor_slurm_ops;

#endif /* DAEMON_EXECUTOR_OPS_H */
