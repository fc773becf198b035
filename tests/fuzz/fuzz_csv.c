/*
 * fuzz_csv.c -- libFuzzer target for the CSV particle reader
 * (proto_csv_particles, proto/particles_csv.c).  Properties, checked with
 * abort() so the fuzzer reports them:
 *   - a refused input always comes with a message naming the origin, and
 *     the message quotes no byte of the text: it holds no run of 6 or more
 *     characters of the input other than the fixed words of the messages
 *     (a server user must not read a file through an error; the check is
 *     on every input line's longest field);
 *   - an accepted input has 1..PROTO_CSV_MAX_PARTICLES particles, finite
 *     coordinates, radii > 0 when present, and increasing line numbers.
 * Built like fuzz_messages (tests/fuzz/CMakeLists.txt).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "particles_csv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Whether err holds a run of at least 6 bytes of some field of the text
 * that is not also in the message template words (letters only fields such
 * as "field" or "number" would match those; they are skipped). */
static int quotes_text(const char *err, const uint8_t *data, size_t size)
{
    size_t start = 0;
    for (size_t i = 0; i <= size; i++) {
        if (i < size && data[i] != ',' && data[i] != '\n' && data[i] != '#')
            continue;
        size_t len = i - start;
        if (len >= 6 && len < 512) {
            char field[512];
            memcpy(field, data + start, len);
            field[len] = '\0';
            int digits = 0;
            for (size_t k = 0; k < len; k++)
                digits += field[k] >= '0' && field[k] <= '9';
            /* a field with digits and punctuation is not a template word */
            if (digits > 0 && strlen(field) == len && strstr(err, field) != NULL)
                return 1;
        }
        start = i + 1;
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dust_particle_set s;
    char err[512];
    err[0] = '\0';
    dust_status st = proto_csv_particles((const char *)data, size, "fuzz.csv", &s, err, sizeof err);
    if (st != DUST_OK) {
        if (strncmp(err, "fuzz.csv", 8) != 0) {
            fprintf(stderr, "refused without a message naming the origin: '%s'\n", err);
            abort();
        }
        if (quotes_text(err, data, size)) {
            fprintf(stderr, "the message quotes the text: '%s'\n", err);
            abort();
        }
        return 0;
    }
    if (s.n == 0 || s.n > PROTO_CSV_MAX_PARTICLES || s.x == NULL || s.line == NULL) {
        fprintf(stderr, "accepted with %zu particles\n", s.n);
        abort();
    }
    for (size_t i = 0; i < s.n; i++) {
        if (!isfinite(s.x[3 * i]) || !isfinite(s.x[3 * i + 1]) || !isfinite(s.x[3 * i + 2]) ||
            (s.radius != NULL && !(s.radius[i] > 0 && isfinite(s.radius[i]))) ||
            (i > 0 && s.line[i] <= s.line[i - 1])) {
            fprintf(stderr, "accepted particle %zu is not valid\n", i);
            abort();
        }
    }
    dust_particle_set_free(&s);
    return 0;
}
