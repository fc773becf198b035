/*
 * hostile.c -- daemon_hostile ENDPOINT JOB: feeds a running dustdemd serve
 * every kind of bad message and checks that each one gets exactly one
 * reply, an error where the message is not a valid request, and that the
 * daemon stays alive with its jobs untouched.
 *
 * What it sends (counted and printed at the end):
 *   - crafted bad requests: malformed JSON, wrong types, unknown ops and
 *     keys, duplicate keys, bad versions, path-like job ids, non-finite and
 *     too large numbers, invalid UTF-8, deep nesting, 100,000 keys;
 *   - every truncation of a valid submit message;
 *   - 10,000 random byte strings (0 to 400 bytes);
 *   - 4,000 random mutations of valid messages: the reply must be an error
 *     exactly when proto_decode refuses the same bytes;
 *   - frame-level abuse: an empty body, two and three body frames, a DEALER
 *     without and with only the delimiter, a 2 MiB frame (above the
 *     protocol limit, below the socket limit: a `limit` error) and an 8 MiB
 *     frame (above ZMQ_MAXMSGSIZE: libzmq disconnects that peer, no reply
 *     is possible; the daemon must not notice otherwise).
 * Then: ping answers, the status of JOB (a finished job) is unchanged, and
 * the number of jobs is unchanged (no garbage became a job).
 *
 * Exit status 0 when every check held; the last line of stdout gives the
 * counts.  Talks only to the endpoint given (a test's ipc:// socket).
 */
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zmq.h>

#include "messages.h"

#define REPLY_TIMEOUT_MS 5000

static void *ctx, *req_sock;
static const char *endpoint;
static long sent_bad, error_replies, ok_replies, unanswered, mismatches;

static void *open_req(void)
{
    void *s = zmq_socket(ctx, ZMQ_REQ);
    int zero = 0;
    zmq_setsockopt(s, ZMQ_LINGER, &zero, sizeof zero);
    if (zmq_connect(s, endpoint) != 0) {
        fprintf(stderr, "cannot connect to %s: %s\n", endpoint, zmq_strerror(zmq_errno()));
        exit(2);
    }
    return s;
}

/* Sends nframes frames (bufs/lens) as one request on the REQ socket and
 * returns the reply (malloc'd) or NULL when none came in time. */
static char *request(const void *const *bufs, const size_t *lens, int nframes, size_t *rlen)
{
    for (int i = 0; i < nframes; i++)
        zmq_send(req_sock, bufs[i], lens[i], i + 1 < nframes ? ZMQ_SNDMORE : 0);
    zmq_pollitem_t it = {req_sock, 0, ZMQ_POLLIN, 0};
    if (zmq_poll(&it, 1, REPLY_TIMEOUT_MS) <= 0) {
        zmq_close(req_sock);
        req_sock = open_req();
        return NULL;
    }
    zmq_msg_t m;
    zmq_msg_init(&m);
    zmq_msg_recv(&m, req_sock, 0);
    bool more = zmq_msg_more(&m) != 0;
    *rlen = zmq_msg_size(&m);
    char *out = malloc(*rlen + 1);
    memcpy(out, zmq_msg_data(&m), *rlen);
    out[*rlen] = '\0';
    zmq_msg_close(&m);
    if (more) {
        fprintf(stderr, "a reply had several frames\n");
        mismatches++;
    }
    return out;
}

/* One exchange; want_error: the reply must be an error reply. */
static void probe_frames(const void *const *bufs, const size_t *lens, int nframes, bool want_error, const char *what)
{
    size_t rlen = 0;
    char *r = request(bufs, lens, nframes, &rlen);
    if (want_error)
        sent_bad++;
    if (r == NULL) {
        unanswered++;
        fprintf(stderr, "no reply to %s\n", what);
        return;
    }
    proto_msg m;
    char err[512];
    proto_status st = proto_decode(r, rlen, true, &m, err, sizeof err);
    if (st != PROTO_OK) {
        mismatches++;
        fprintf(stderr, "the reply to %s does not decode: %s\n", what, err);
    } else if (m.op == PROTO_OP_ERROR) {
        error_replies++;
    } else {
        ok_replies++;
        if (want_error) {
            mismatches++;
            fprintf(stderr, "%s was accepted: %s\n", what, r);
        }
    }
    proto_msg_free(&m);
    free(r);
}

static void probe(const void *buf, size_t len, bool want_error, const char *what)
{
    const void *bufs[1] = {buf};
    size_t lens[1] = {len};
    probe_frames(bufs, lens, 1, want_error, what);
}

static void probe_text(const char *text)
{
    probe(text, strlen(text), true, text);
}

static uint64_t rng = 0x2545f4914f6cdd1dULL;
static uint64_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* A fresh DEALER exchange: frames out, frames back (count), within ms. */
static int dealer_exchange(const void *const *bufs, const size_t *lens, int n, int ms, char *last, size_t cap)
{
    void *d = zmq_socket(ctx, ZMQ_DEALER);
    int zero = 0;
    zmq_setsockopt(d, ZMQ_LINGER, &zero, sizeof zero);
    zmq_connect(d, endpoint);
    for (int i = 0; i < n; i++)
        zmq_send(d, bufs[i], lens[i], i + 1 < n ? ZMQ_SNDMORE : 0);
    zmq_pollitem_t it = {d, 0, ZMQ_POLLIN, 0};
    int frames = 0;
    if (zmq_poll(&it, 1, ms) > 0) {
        bool more = true;
        while (more) {
            zmq_msg_t m;
            zmq_msg_init(&m);
            if (zmq_msg_recv(&m, d, 0) < 0)
                break;
            more = zmq_msg_more(&m) != 0;
            size_t k = zmq_msg_size(&m) < cap - 1 ? zmq_msg_size(&m) : cap - 1;
            memcpy(last, zmq_msg_data(&m), k);
            last[k] = '\0';
            zmq_msg_close(&m);
            frames++;
        }
    }
    zmq_close(d);
    return frames;
}

/* The status of job, re-encoded without the request id (NULL on failure). */
static char *job_status(const char *job)
{
    char text[256];
    snprintf(text, sizeof text, "{\"v\":1,\"op\":\"status\",\"job\":\"%s\"}", job);
    const void *bufs[1] = {text};
    size_t lens[1] = {strlen(text)}, rlen;
    char *r = request(bufs, lens, 1, &rlen);
    if (r == NULL)
        return NULL;
    proto_msg m;
    char err[256];
    char *out = NULL;
    if (proto_decode(r, rlen, true, &m, err, sizeof err) == PROTO_OK && m.op == PROTO_OP_STATUS) {
        m.req[0] = '\0';
        size_t n;
        out = proto_encode(&m, &n, err, sizeof err);
    }
    proto_msg_free(&m);
    free(r);
    return out;
}

static long job_count(void)
{
    const char *text = "{\"v\":1,\"op\":\"list\",\"limit\":1}";
    const void *bufs[1] = {text};
    size_t lens[1] = {strlen(text)}, rlen;
    char *r = request(bufs, lens, 1, &rlen);
    if (r == NULL)
        return -1;
    proto_msg m;
    char err[256];
    long n = -1;
    if (proto_decode(r, rlen, true, &m, err, sizeof err) == PROTO_OK && m.op == PROTO_OP_LIST)
        n = (long)m.n_jobs + (long)m.more;
    proto_msg_free(&m);
    free(r);
    return n;
}

static const char *const crafted[] = {
    "",
    " ",
    "{",
    "}",
    "null",
    "[]",
    "42",
    "\"ping\"",
    "{\"v\":1,\"op\":\"ping\"",
    "{\"v\":1,\"op\":\"ping\"}garbage",
    "{\"v\":1,\"op\":\"ping\"}{\"v\":1,\"op\":\"ping\"}",
    "{\"op\":\"ping\"}",
    "{\"v\":0,\"op\":\"ping\"}",
    "{\"v\":2,\"op\":\"ping\"}",
    "{\"v\":1.5,\"op\":\"ping\"}",
    "{\"v\":\"1\",\"op\":\"ping\"}",
    "{\"v\":null,\"op\":\"ping\"}",
    "{\"v\":1}",
    "{\"v\":1,\"op\":null}",
    "{\"v\":1,\"op\":\"PING\"}",
    "{\"v\":1,\"op\":\"shutdown\"}",
    "{\"v\":1,\"op\":\"error\"}",
    "{\"v\":1,\"op\":\"ping\",\"extra\":true}",
    "{\"v\":1,\"op\":\"ping\",\"v\":1}",
    "{\"v\":1,\"op\":\"ping\",\"req\":123}",
    "{\"v\":1,\"op\":\"ping\",\"req\":\"\\u0007bell\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":\"../../etc/passwd\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":\"/abs\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":\"..\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":\".hidden\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":\"a b\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":\"a\\u0000b\"}",
    "{\"v\":1,\"op\":\"status\",\"job\":[\"a\"]}",
    "{\"v\":1,\"op\":\"result\"}",
    "{\"v\":1,\"op\":\"result\",\"job\":\"nosuchjob\"}",
    "{\"v\":1,\"op\":\"cancel\",\"job\":{}}",
    "{\"v\":1,\"op\":\"cancel\",\"job\":\"nosuchjob\"}",
    "{\"v\":1,\"op\":\"list\",\"limit\":-1}",
    "{\"v\":1,\"op\":\"list\",\"limit\":1e300}",
    "{\"v\":1,\"op\":\"list\",\"limit\":9007199254740993}",
    "{\"v\":1,\"op\":\"list\",\"states\":[\"done\",7]}",
    "{\"v\":1,\"op\":\"list\",\"name_prefix\":\"\xc3\x28\"}",
    "{\"v\":1,\"op\":\"submit\"}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":null}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":[]}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\"}}}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1e999}}}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":-0}}}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"warp\",\"relative_velocity\":1}}}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1},\"time_step\":50}}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"collision\",\"relative_velocity\":5,"
    "\"aggregate\":{\"radius_over_r1\":200,\"filling_factor\":0.74}}},\"job\":\"huge\"}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},\"priority\":101}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},\"name\":\"\\n\"}",
    "{\"v\":1,\"op\":\"submit\",\"scene\":{\"setup\":{\"kind\":\"pair\",\"relative_velocity\":1}},\"job\":\"x/y\"}",
    "\xff\xfe\xfd",
    "{\"\xff\":1}",
    "{\"v\":1,\"op\":\"ping\"\x00}",
};

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: daemon_hostile ENDPOINT JOB\n");
        return 2;
    }
    endpoint = argv[1];
    const char *job = argv[2];
    ctx = zmq_ctx_new();
    req_sock = open_req();

    char *before = job_status(job);
    long count_before = job_count();
    if (before == NULL || count_before < 1) {
        fprintf(stderr, "cannot read the job's status before the test\n");
        return 1;
    }

    /* crafted */
    for (size_t i = 0; i < sizeof crafted / sizeof crafted[0]; i++)
        probe_text(crafted[i]);
    probe("{\"v\":1,\"op\":\"ping\"\0}", 21, true, "embedded NUL");

    /* deep nesting and many keys */
    size_t big = 1u << 20;
    char *buf = malloc(big + 16);
    size_t k = (size_t)snprintf(buf, big, "{\"v\":1,\"op\":\"ping\",\"x\":");
    for (int i = 0; i < 100000; i++)
        buf[k++] = '[';
    for (int i = 0; i < 100000; i++)
        buf[k++] = ']';
    buf[k++] = '}';
    probe(buf, k, true, "100,000 levels of nesting");
    k = (size_t)snprintf(buf, big, "{\"v\":1,\"op\":\"ping\"");
    for (int i = 0; k + 32 < big; i++)
        k += (size_t)snprintf(buf + k, big - k, ",\"k%d\":%d", i, i);
    buf[k++] = '}';
    probe(buf, k, true, "a million bytes of keys");

    /* every truncation of a valid submit */
    const char *submit = "{\"v\":1,\"op\":\"submit\",\"job\":\"trunc-1\",\"name\":\"t\",\"priority\":0,\"scene\":"
                         "{\"setup\":{\"kind\":\"collision\",\"relative_velocity\":5,\"seed\":3,\"aggregate\":"
                         "{\"radius_over_r1\":4,\"filling_factor\":0.4}}}}";
    for (size_t n = 0; n < strlen(submit); n++)
        probe(submit, n, true, "a truncated submit");

    /* random byte strings */
    for (int i = 0; i < 10000; i++) {
        size_t n = next_rand() % 401;
        for (size_t j = 0; j < n; j++)
            buf[j] = (char)(next_rand() & 0xff);
        if (n > 0 && buf[0] == '{')
            buf[0] = '('; /* stay garbage: a random object is not a request anyway */
        probe(buf, n, true, "random bytes");
    }

    /* mutations of valid messages (not submit: a valid one would create a job) */
    const char *seeds[] = {
        "{\"v\":1,\"op\":\"ping\",\"req\":\"abc\"}",
        "{\"v\":1,\"op\":\"status\",\"job\":\"nosuchjob\"}",
        "{\"v\":1,\"op\":\"list\",\"states\":[\"done\",\"queued\"],\"name_prefix\":\"x\",\"limit\":3}",
        "{\"v\":1,\"op\":\"result\",\"job\":\"nosuchjob\"}",
    };
    long mutations = 0;
    for (int i = 0; i < 4000; i++) {
        const char *s = seeds[next_rand() % 4];
        size_t n = strlen(s);
        memcpy(buf, s, n);
        int edits = 1 + (int)(next_rand() % 3);
        for (int e = 0; e < edits && n > 0; e++) {
            size_t at = next_rand() % n;
            if (next_rand() % 2)
                buf[at] = (char)(next_rand() & 0xff);
            else
                buf[at] = "{}[]\",:0123456789.e-tfnu\\"[next_rand() % 26];
        }
        proto_msg local;
        char err[256];
        bool valid = proto_decode(buf, n, false, &local, err, sizeof err) == PROTO_OK;
        proto_msg_free(&local);
        probe(buf, n, !valid, "a mutated message");
        if (!valid)
            mutations++;
    }

    /* frames */
    const void *bufs[3];
    size_t lens[3];
    bufs[0] = "";
    lens[0] = 0;
    probe_frames(bufs, lens, 1, true, "an empty frame");
    const char *ping = "{\"v\":1,\"op\":\"ping\"}";
    bufs[0] = ping;
    lens[0] = strlen(ping);
    bufs[1] = ping;
    lens[1] = strlen(ping);
    bufs[2] = "x";
    lens[2] = 1;
    probe_frames(bufs, lens, 2, true, "two frames");
    probe_frames(bufs, lens, 3, true, "three frames");
    char last[4096];
    int got = dealer_exchange(bufs, lens, 1, REPLY_TIMEOUT_MS, last, sizeof last);
    if (got != 1 || strstr(last, "\"op\":\"ping\"") == NULL) {
        fprintf(stderr, "a DEALER without delimiter got %d frames: %s\n", got, last);
        mismatches++;
    }
    bufs[0] = "";
    lens[0] = 0;
    got = dealer_exchange(bufs, lens, 1, REPLY_TIMEOUT_MS, last, sizeof last);
    sent_bad++;
    if (got != 2 || strstr(last, "\"code\":\"bad_request\"") == NULL) {
        fprintf(stderr, "a DEALER sending only a delimiter got %d frames: %s\n", got, last);
        mismatches++;
    } else {
        error_replies++;
    }
    char *two = malloc(2u << 20);
    memset(two, ' ', 2u << 20);
    two[0] = '{';
    two[(2u << 20) - 1] = '}';
    size_t rlen;
    bufs[0] = two;
    lens[0] = 2u << 20;
    char *r = request(bufs, lens, 1, &rlen);
    sent_bad++;
    if (r == NULL || strstr(r, "\"code\":\"limit\"") == NULL) {
        fprintf(stderr, "a 2 MiB request got %s\n", r != NULL ? r : "no reply");
        mismatches++;
    } else {
        error_replies++;
    }
    free(r);
    free(two);
    char *huge = calloc(8u << 20, 1);
    bufs[0] = huge;
    lens[0] = 8u << 20;
    got = dealer_exchange(bufs, lens, 1, 1000, last, sizeof last);
    sent_bad++;
    free(huge);
    if (got != 0) {
        fprintf(stderr, "an 8 MiB frame got a reply (expected a disconnect)\n");
        mismatches++;
    }

    /* afterwards */
    char *after = job_status(job);
    long count_after = job_count();
    bool alive = after != NULL;
    bool same = alive && strcmp(before, after) == 0;
    if (!same)
        fprintf(stderr, "the job's status changed:\nbefore %s\nafter  %s\n", before, after ? after : "(none)");
    if (count_after != count_before)
        fprintf(stderr, "the number of jobs changed: %ld -> %ld\n", count_before, count_after);
    printf("daemon_hostile: %ld bad messages sent (%ld mutated); %ld error replies, %ld ok replies to valid "
           "mutations, %ld unanswered, %ld mismatches; daemon %s, job %s, jobs %ld -> %ld\n",
           sent_bad, mutations, error_replies, ok_replies, unanswered, mismatches, alive ? "alive" : "DEAD",
           same ? "untouched" : "CHANGED", count_before, count_after);
    free(before);
    free(after);
    free(buf);
    zmq_close(req_sock);
    zmq_ctx_term(ctx);
    return alive && same && unanswered == 0 && mismatches == 0 && count_after == count_before ? 0 : 1;
}
