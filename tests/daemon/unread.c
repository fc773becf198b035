/*
 * unread.c -- daemon_unread ENDPOINT PID MARKER N: a client that sends N
 * status requests (every job) and never reads a reply, beside one that
 * does, while the memory of the daemon (process PID) is watched.
 *
 *   1. `good` (REQ) asks for the status of every job (R bytes, the size of
 *      each reply the other client will not read) and the daemon's VmRSS
 *      is taken as the baseline;
 *   2. `quiet` (DEALER, the envelope of a REQ, at most one reply taken in)
 *      sends the N requests and then a cancel of the queued job MARKER;
 *   3. `good` asks for MARKER's status until it is cancelled: the daemon
 *      serves a peer's requests in order, so by then it has answered (or
 *      dropped the replies of) all N; every one of these requests must be
 *      answered, and VmRSS is sampled at each;
 *   4. `good` pings.
 * Fails (exit 1) when a reply of `good` does not come, or when VmRSS grew
 * by more than BOUND_REPLIES replies of R bytes (the daemon holds at most
 * its send limit of them per peer; unbounded, it would hold N).  Exit 2
 * when N x R is too small for the bound to tell the two apart.  No timing
 * is assumed: the deadlines only catch a daemon that stopped answering.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <zmq.h>

#define REPLY_TIMEOUT_MS 30000
#define MARKER_DEADLINE_S 120
#define BOUND_REPLIES 150

static void *ctx, *good;

static long vmrss_kb(const char *pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%s/status", pid);
    FILE *f = fopen(path, "r");
    if (f == NULL)
        return -1;
    long kb = -1;
    while (fgets(line, sizeof line, f) != NULL)
        if (strncmp(line, "VmRSS:", 6) == 0)
            kb = strtol(line + 6, NULL, 10);
    fclose(f);
    return kb;
}

/* One request on `good`; the reply (malloc'd, NUL-terminated) or NULL. */
static char *ask(const char *body, size_t *len)
{
    if (zmq_send(good, body, strlen(body), 0) < 0)
        return NULL;
    zmq_pollitem_t it = {good, 0, ZMQ_POLLIN, 0};
    if (zmq_poll(&it, 1, REPLY_TIMEOUT_MS) <= 0)
        return NULL;
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, good, 0) < 0) {
        zmq_msg_close(&m);
        return NULL;
    }
    size_t n = zmq_msg_size(&m);
    char *out = malloc(n + 1);
    if (out != NULL) {
        memcpy(out, zmq_msg_data(&m), n);
        out[n] = '\0';
    }
    zmq_msg_close(&m);
    if (len != NULL)
        *len = n;
    return out;
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: daemon_unread ENDPOINT PID MARKER N\n");
        return 2;
    }
    const char *endpoint = argv[1], *pid = argv[2], *marker = argv[3];
    long n = strtol(argv[4], NULL, 10);
    if (n < 1 || n > 100000 || strlen(marker) > 64) {
        fprintf(stderr, "daemon_unread: N must be in [1, 100000], MARKER a job id\n");
        return 2;
    }
    ctx = zmq_ctx_new();
    int zero = 0, one = 1, small = 4096, sndhwm = (int)n + 16;
    good = zmq_socket(ctx, ZMQ_REQ);
    zmq_setsockopt(good, ZMQ_LINGER, &zero, sizeof zero);
    void *quiet = zmq_socket(ctx, ZMQ_DEALER);
    zmq_setsockopt(quiet, ZMQ_LINGER, &zero, sizeof zero);
    zmq_setsockopt(quiet, ZMQ_RCVHWM, &one, sizeof one);
    zmq_setsockopt(quiet, ZMQ_RCVBUF, &small, sizeof small);
    zmq_setsockopt(quiet, ZMQ_SNDHWM, &sndhwm, sizeof sndhwm);
    if (zmq_connect(good, endpoint) != 0 || zmq_connect(quiet, endpoint) != 0) {
        fprintf(stderr, "daemon_unread: cannot connect to %s: %s\n", endpoint, zmq_strerror(zmq_errno()));
        return 1;
    }

    static const char status_all[] = "{\"v\":1,\"op\":\"status\"}";
    size_t r_len = 0;
    char *rep = NULL;
    for (int i = 0; i < 3; i++) { /* the daemon's working set for such a reply, in the baseline */
        free(rep);
        rep = ask(status_all, &r_len);
        if (rep == NULL || strstr(rep, "\"ok\":true") == NULL) {
            fprintf(stderr, "daemon_unread: the status of every job was not answered: %.200s\n", rep ? rep : "");
            return 1;
        }
    }
    free(rep);
    long rss0 = vmrss_kb(pid);
    if (rss0 < 0) {
        fprintf(stderr, "daemon_unread: no VmRSS for process %s\n", pid);
        return 1;
    }
    double bound_kb = BOUND_REPLIES * (double)r_len / 1024.0;
    if ((double)n * (double)r_len / 1024.0 < 4.0 * bound_kb) {
        fprintf(stderr, "daemon_unread: %ld replies of %zu bytes are too few to tell a bound of %.0f kB\n", n, r_len,
                bound_kb);
        return 2;
    }

    for (long i = 0; i < n; i++)
        if (zmq_send(quiet, "", 0, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0 ||
            zmq_send(quiet, status_all, strlen(status_all), ZMQ_DONTWAIT) < 0) {
            fprintf(stderr, "daemon_unread: request %ld not queued: %s\n", i, zmq_strerror(zmq_errno()));
            return 1;
        }
    char cancel[160];
    snprintf(cancel, sizeof cancel, "{\"v\":1,\"op\":\"cancel\",\"job\":\"%s\"}", marker);
    if (zmq_send(quiet, "", 0, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0 ||
        zmq_send(quiet, cancel, strlen(cancel), ZMQ_DONTWAIT) < 0) {
        fprintf(stderr, "daemon_unread: the cancel was not queued: %s\n", zmq_strerror(zmq_errno()));
        return 1;
    }

    char status_marker[160];
    snprintf(status_marker, sizeof status_marker, "{\"v\":1,\"op\":\"status\",\"job\":\"%s\"}", marker);
    long rss_max = rss0, asked = 0;
    time_t t0 = time(NULL);
    for (;;) {
        char *r = ask(status_marker, NULL);
        asked++;
        if (r == NULL) {
            fprintf(stderr, "daemon_unread: status request %ld of the reading client got no reply\n", asked);
            return 1;
        }
        bool cancelled = strstr(r, "\"state\":\"cancelled\"") != NULL;
        free(r);
        long rss = vmrss_kb(pid);
        if (rss > rss_max)
            rss_max = rss;
        if (cancelled)
            break;
        if (time(NULL) - t0 > MARKER_DEADLINE_S) {
            fprintf(stderr, "daemon_unread: %s not cancelled within %d s\n", marker, MARKER_DEADLINE_S);
            return 1;
        }
        struct timespec ts = {0, 10000000L};
        nanosleep(&ts, NULL);
    }
    char *pong = ask("{\"v\":1,\"op\":\"ping\"}", NULL);
    if (pong == NULL || strstr(pong, "\"ok\":true") == NULL) {
        fprintf(stderr, "daemon_unread: no ping reply after the unread requests\n");
        return 1;
    }
    free(pong);
    long rss1 = vmrss_kb(pid);
    if (rss1 > rss_max)
        rss_max = rss1;
    double grew = (double)(rss_max - rss0);
    printf("unread: %ld status replies of %zu bytes unread; the daemon grew by %.0f kB (bound %.0f kB, %d replies; "
           "all of them would be %.0f kB); %ld requests of the reading client answered\n",
           n, r_len, grew, bound_kb, BOUND_REPLIES, (double)n * (double)r_len / 1024.0, asked + 1);
    zmq_close(quiet);
    zmq_close(good);
    zmq_ctx_term(ctx);
    if (grew > bound_kb) {
        fprintf(stderr, "daemon_unread: the daemon grew by %.0f kB, more than %d replies (%.0f kB)\n", grew,
                BOUND_REPLIES, bound_kb);
        return 1;
    }
    return 0;
}
