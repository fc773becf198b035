/*
 * executor.c -- the executor interface (executor.h): picks the
 * implementation by kind and forwards every call to it.
 */
#include "executor.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "executor_ops.h"

struct executor {
    const executor_ops *ops;
    void *self;
};

int executor_config_check(const executor_config *cfg, char *err, size_t errlen)
{
    if (strcmp(cfg->kind, "local") == 0)
        return 0;
    if (strcmp(cfg->kind, "slurm") == 0)
        return executor_slurm_check(cfg, err, errlen);
    snprintf(err, errlen, "executor must be local or slurm, got '%.40s'", cfg->kind);
    return -1;
}

executor *executor_new(const executor_config *cfg, int n_workers, const char *state_dir, events *ev, char *err,
                       size_t errlen)
{
    executor *x = calloc(1, sizeof *x);
    if (x == NULL) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    if (strcmp(cfg->kind, "slurm") == 0) {
        x->ops = &executor_slurm_ops;
        x->self = executor_slurm_new(cfg, state_dir, ev, err, errlen);
    } else {
        x->ops = &executor_local_ops;
        x->self = executor_local_new(n_workers, ev, err, errlen);
    }
    if (x->self == NULL) {
        free(x);
        return NULL;
    }
    return x;
}

void executor_destroy(executor **xp)
{
    if (xp == NULL || *xp == NULL)
        return;
    (*xp)->ops->destroy((*xp)->self);
    free(*xp);
    *xp = NULL;
}

const char *executor_kind(const executor *x)
{
    return x->ops->kind;
}

void executor_describe(const executor *x, char *buf, size_t cap)
{
    x->ops->describe(x->self, buf, cap);
}

int executor_count(const executor *x)
{
    return x->ops->count(x->self);
}

int executor_start(executor *x, int slot, const worker_job *j, char *err, size_t errlen)
{
    return x->ops->start(x->self, slot, j, err, errlen);
}

void executor_cancel(executor *x, int slot)
{
    x->ops->cancel(x->self, slot);
}

void executor_stop(executor *x, int slot)
{
    x->ops->stop(x->self, slot);
}

void executor_checkpoint(executor *x, int slot)
{
    x->ops->checkpoint(x->self, slot);
}

bool executor_progress(executor *x, int slot, job_progress *out)
{
    return x->ops->progress(x->self, slot, out);
}

void executor_forget(executor *x, const char *job, const char *dir)
{
    x->ops->forget(x->self, job, dir);
}
