/*
 * events.h -- what the worker threads and the store thread report to the
 * event loop, and the mailbox that carries it (one
 * thread owns the daemon's state; the others report through a queue).
 *
 * The mailbox is a mutex-protected FIFO of heap-allocated events plus an
 * eventfd: pushing makes the eventfd readable, so the loop polls it beside
 * its ZeroMQ socket (zmq_poll takes raw file descriptors) and never waits
 * on a lock while a request is pending.  Events are owned by the mailbox
 * until popped, then by the loop (free them with events_free).
 *
 * job_progress is the snapshot of a running job that a worker publishes
 * after every chunk of steps and the loop copies on each status request.
 */
#ifndef DAEMON_EVENTS_H
#define DAEMON_EVENTS_H

#include <stdbool.h>
#include <stdint.h>

#include "messages.h"

typedef struct job_progress {
    bool built;              /* the job has been built (or resumed) */
    int64_t n_particles, step, max_steps, contacts, n_largest;
    double time, max_time;   /* s */
    double steps_per_s;      /* NaN unknown */
    double eta_s;            /* NaN unknown */
    int64_t decidable_step;  /* earliest step a decision can end the run (progress_decidable_step);
                                PROTO_NONE none */
    double decidable_time;   /* its simulated time, s; NaN none */
    double eta_decidable_s;  /* wall s to it; NaN unknown or passed */
    int64_t checkpoint_step; /* PROTO_NONE none */
    double checkpoint_time;  /* Unix s; NaN none */
    int64_t resumed_step;    /* PROTO_NONE: not resumed in this session */
    double wall_seconds;     /* all sessions, s */
    char note[160];          /* where the job stands outside this process (the Slurm
                                executor: "Slurm job 123 RUNNING on node7"); "" none */
} job_progress;

/* How a worker's run of a job ended. */
typedef enum worker_end {
    WORKER_DONE = 0,   /* finished; result.json written */
    WORKER_FAILED,     /* message says why */
    WORKER_CANCELLED,  /* stopped on request */
    WORKER_STOPPED     /* stopped for a daemon shutdown, after its checkpoint */
} worker_end;

typedef enum event_kind {
    EV_STORE = 0,       /* a store task completed (task) */
    EV_CHECKPOINT,      /* a worker wrote a checkpoint (slot, job, progress) */
    EV_WORKER_END       /* a worker finished with a job (slot, job, end, message, progress) */
} event_kind;

struct store_task;

typedef struct event {
    event_kind kind;
    struct store_task *task;
    int slot;
    char job[PROTO_JOB_ID_MAX + 1];
    worker_end end;
    char message[PROTO_TEXT_MAX + 1];
    job_progress progress;
    struct event *next;
} event;

typedef struct events events;

/* A mailbox; NULL with err filled when the eventfd cannot be made. */
events *events_new(char *err, size_t errlen);
void events_destroy(events **q);

/* The descriptor to poll for input (readable while events are waiting). */
int events_fd(const events *q);

/* Takes ownership of ev (allocated with events_alloc). */
void events_push(events *q, event *ev);

/* Every waiting event in arrival order (a list linked by next), or NULL;
 * clears the descriptor's readiness. */
event *events_pop_all(events *q);

/* A zeroed event of the given kind, or NULL when out of memory. */
event *events_alloc(event_kind kind);
void events_free(event *ev);

#endif /* DAEMON_EVENTS_H */
