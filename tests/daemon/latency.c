/*
 * latency.c -- daemon_latency ENDPOINT JOB N: the round-trip time of N
 * status requests for JOB through libdustclient (one REQ socket, requests
 * back to back), printed as median, p90, p99 and maximum in milliseconds.
 * Meant to run while JOB computes, to show that the event loop answers
 * while the workers simulate.  It measures; it asserts nothing about speed
 * (exit 1 only when a request fails).
 */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, strtok_r */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "client.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: daemon_latency ENDPOINT JOB N\n");
        return 2;
    }
    int n = atoi(argv[3]);
    if (n < 1 || n > 10000000) {
        fprintf(stderr, "daemon_latency: N must be in [1, 1e7]\n");
        return 2;
    }
    dustclient_options o = dustclient_options_default();
    o.endpoint = argv[1];
    dustclient *c;
    char err[1024];
    if (dustclient_new(&c, &o, err, sizeof err) != DUSTCLIENT_OK) {
        fprintf(stderr, "daemon_latency: %s\n", err);
        return 1;
    }
    double *t = malloc((size_t)n * sizeof *t);
    int running = 0;
    for (int i = 0; i < n; i++) {
        proto_msg rep;
        double t0 = now_ms();
        dustclient_status st = dustclient_status_of(c, argv[2], &rep, err, sizeof err);
        t[i] = now_ms() - t0;
        if (st != DUSTCLIENT_OK) {
            fprintf(stderr, "daemon_latency: request %d: %s\n", i, err);
            proto_msg_free(&rep);
            free(t);
            dustclient_destroy(&c);
            return 1;
        }
        running += rep.n_jobs == 1 && rep.jobs[0].state == PROTO_STATE_RUNNING;
        proto_msg_free(&rep);
    }
    qsort(t, (size_t)n, sizeof *t, cmp_double);
    printf("daemon_latency: %d status requests (%d while the job was running): median %.3f ms, p90 %.3f ms, "
           "p99 %.3f ms, max %.3f ms\n",
           n, running, t[n / 2], t[(int)(0.9 * (n - 1))], t[(int)(0.99 * (n - 1))], t[n - 1]);
    free(t);
    dustclient_destroy(&c);
    return 0;
}
