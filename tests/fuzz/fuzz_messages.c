/*
 * fuzz_messages.c -- libFuzzer target for the protocol decoder
 * (proto_decode, proto/messages.c): every input is decoded as a request and
 * as a reply.  Properties, checked with abort() so the fuzzer reports them:
 *   - a refused input always comes with a message;
 *   - an accepted one re-encodes, the encoding decodes again, and encoding
 *     that gives the same text (the codec is a fixed point after one trip).
 * Memory errors and undefined behaviour are the sanitizers' business.
 *
 * Built two ways (tests/fuzz/CMakeLists.txt): with clang and -DDUST_FUZZ=ON
 * as the libFuzzer binary fuzz_messages; always, with replay.c's main, as
 * fuzz_messages_replay, which runs the committed corpus once per file as a
 * normal test.
 */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "messages.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check_one(const uint8_t *data, size_t size, bool reply)
{
    proto_msg m;
    char err[512];
    err[0] = '\0';
    proto_status st = proto_decode(data, size, reply, &m, err, sizeof err);
    if (st != PROTO_OK) {
        if (err[0] == '\0') {
            fprintf(stderr, "refused without a message\n");
            abort();
        }
        proto_msg_free(&m);
        return;
    }
    size_t n1 = 0, n2 = 0;
    char *t1 = proto_encode(&m, &n1, err, sizeof err);
    if (t1 == NULL) {
        fprintf(stderr, "an accepted message does not re-encode: %s\n", err);
        abort();
    }
    proto_msg d;
    if (proto_decode(t1, n1, reply, &d, err, sizeof err) != PROTO_OK) {
        fprintf(stderr, "its encoding does not decode: %s\n%s\n", err, t1);
        abort();
    }
    char *t2 = proto_encode(&d, &n2, err, sizeof err);
    if (t2 == NULL || n1 != n2 || memcmp(t1, t2, n1) != 0) {
        fprintf(stderr, "the second encoding differs:\n%s\n%s\n", t1, t2 != NULL ? t2 : "(none)");
        abort();
    }
    free(t1);
    free(t2);
    proto_msg_free(&d);
    proto_msg_free(&m);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    check_one(data, size, false);
    check_one(data, size, true);
    return 0;
}
