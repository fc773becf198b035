/*
 * fuzz_csv.c -- libFuzzer target for the CSV particle reader
 * (proto_csv_particles, proto/particles_csv.c).  Properties, checked with
 * abort() so the fuzzer reports them:
 *   - a refused input always comes with a message naming the origin, and
 *     the message is exactly one of the reader's own templates (numbers
 *     aside), so it quotes no byte of the text (a server user must not read
 *     a file through an error);
 *   - an accepted input has 1..PROTO_CSV_MAX_PARTICLES particles, finite
 *     coordinates, radii > 0 when present, and increasing line numbers.
 * Built like fuzz_messages (tests/fuzz/CMakeLists.txt).
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "particles_csv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The messages the reader may give, with every run of digits written '#'
 * and the column name in parentheses written "(c)".  A message that is not
 * exactly one of these quotes something else -- the text. */
static const char *const templates[] = {
    "fuzz.csv: empty: no particles",
    "fuzz.csv: no particles (only comments, blank lines or a header)",
    "fuzz.csv: no particles (only nothing)",
    "fuzz.csv: out of memory after # particles",
    "fuzz.csv line #: a NUL byte at column #: not a text file",
    "fuzz.csv line #: # field; expected a particle x, y, z or x, y, z, r (or the header x,y,z or x,y,z,r)",
    "fuzz.csv line #: # fields; expected a particle x, y, z or x, y, z, r (or the header x,y,z or x,y,z,r)",
    "fuzz.csv line #: # fields, but the particles before have #",
    "fuzz.csv line #: more than # particles",
    "fuzz.csv line #: field # (c) is empty",
    "fuzz.csv line #: field # (c) is # characters long; expected a number of at most #",
    "fuzz.csv line #: field # (c) is not a number; expected a decimal or C floating-point number (e.g. #.#e-#)",
    "fuzz.csv line #: field # (c) is not finite; expected a finite number (not nan, inf, or beyond the range of a "
    "double)",
    "fuzz.csv line #: field # (c) is not > #; expected a radius > #, in m",
};

static bool is_template(const char *err)
{
    char norm[600];
    size_t k = 0;
    for (size_t i = 0; err[i] != '\0' && k + 4 < sizeof norm; i++) {
        if (err[i] >= '0' && err[i] <= '9') {
            norm[k++] = '#';
            while (err[i + 1] >= '0' && err[i + 1] <= '9')
                i++;
        } else if (err[i] == '(' && err[i + 1] != '\0' && strchr("xyzr", err[i + 1]) && err[i + 2] == ')') {
            memcpy(norm + k, "(c)", 3);
            k += 3;
            i += 2;
        } else {
            norm[k++] = err[i];
        }
    }
    norm[k] = '\0';
    for (size_t t = 0; t < sizeof templates / sizeof templates[0]; t++)
        if (strcmp(norm, templates[t]) == 0)
            return true;
    return false;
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
        if (!is_template(err)) {
            fprintf(stderr, "the message is none of the reader's own (does it quote the text?): '%s'\n", err);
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
