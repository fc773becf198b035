/*
 * executor_local.c -- `--executor local`: the jobs run on this machine, in
 * the worker threads of workers.h (which implement the executor contract
 * themselves); this file only adapts their calls to executor_ops.
 */
#include <stdio.h>

#include "executor_ops.h"
#include "workers.h"

void *executor_local_new(int n_workers, events *ev, char *err, size_t errlen)
{
    return workers_new(n_workers, ev, err, errlen);
}

static void local_destroy(void *self)
{
    workers *w = self;
    workers_destroy(&w);
}

static void local_describe(const void *self, char *buf, size_t cap)
{
    int n = workers_count(self);
    snprintf(buf, cap, "local: %d worker%s", n, n == 1 ? "" : "s");
}

static int local_count(const void *self)
{
    return workers_count(self);
}

static int local_start(void *self, int slot, const worker_job *j, char *err, size_t errlen)
{
    return workers_start(self, slot, j, err, errlen);
}

static void local_cancel(void *self, int slot)
{
    workers_cancel(self, slot);
}

static void local_stop(void *self, int slot)
{
    workers_stop(self, slot);
}

static void local_checkpoint(void *self, int slot)
{
    workers_checkpoint(self, slot);
}

static bool local_progress(void *self, int slot, job_progress *out)
{
    return workers_progress(self, slot, out);
}

static void local_forget(void *self, const char *job_id, const char *dir)
{
    (void)self, (void)job_id, (void)dir; /* nothing of a job outlives its worker */
}

const executor_ops executor_local_ops = {
    "local",      local_destroy, local_describe,   local_count,    local_start,
    local_cancel, local_stop,    local_checkpoint, local_progress, local_forget,
};
