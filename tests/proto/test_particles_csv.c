/*
 * test_particles_csv.c -- the CSV particle format (proto/particles_csv.h).
 *
 * Proves: 3- and 4-column files with a header, comments, blank lines,
 * spaces and CR LF parse to the exact doubles written (%.17g round trip),
 * with the line of every particle; each malformed input is refused with a
 * message naming its line and field (non-finite numbers, words, wrong and
 * changing field counts, empty fields, radii <= 0, NUL bytes, overlong
 * fields, nothing but comments) -- and no message quotes the text (a
 * server user must not read a file's bytes through an error); a million lines of garbage are refused at
 * the first line (and in far less than a second, so the parser does not
 * read on); a million valid lines parse.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "particles_csv.h"
#include "testlib.h"

static dust_status parse(const char *text, dust_particle_set *s, char *err, size_t errlen)
{
    return proto_csv_particles(text, strlen(text), "agg.csv", s, err, errlen);
}

TEST(valid_files)
{
    dust_particle_set s;
    char err[256] = "";
    const char *t = "# an aggregate\n"
                    "x, y, z, r\n"
                    "\n"
                    "0, 0, 0, 1e-7\r\n"
                    "  1.9897969e-7 ,0,0 , 1e-7   # the second grain\n"
                    "0x1p-23, -0.0, 3.5e-7, 2e-7";
    CHECK(parse(t, &s, err, sizeof err) == DUST_OK);
    CHECK(s.n == 3 && s.radius != NULL && s.line != NULL);
    CHECK(s.line[0] == 4 && s.line[1] == 5 && s.line[2] == 6);
    CHECK(s.x[3] == 1.9897969e-7 && s.x[6] == 0x1p-23 && signbit(s.x[7]) && s.radius[2] == 2e-7);
    CHECK(strcmp(s.origin, "agg.csv") == 0);
    dust_particle_set_free(&s);
    CHECK(parse("1,2,3\n4,5,6\n", &s, err, sizeof err) == DUST_OK);
    CHECK(s.n == 2 && s.radius == NULL && s.x[5] == 6.0);
    dust_particle_set_free(&s);
    /* %.17g round trip of awkward doubles */
    double v[6] = {0.1, 1.0 / 3.0, -2.2250738585072014e-308, 1e-300, 123456789.123456789, -0.0};
    char buf[400];
    snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g\n%.17g,%.17g,%.17g\n", v[0], v[1], v[2], v[3], v[4], v[5]);
    CHECK(parse(buf, &s, err, sizeof err) == DUST_OK);
    CHECK(s.n == 2 && memcmp(s.x, v, sizeof v) == 0);
    dust_particle_set_free(&s);
}

TEST(errors_name_the_line)
{
    struct {
        const char *text, *want;
    } cases[] = {
        {"0,0,0\n1,1,nan\n", "agg.csv line 2: field 3 (z) is not finite; expected a finite number"},
        {"0,0,0\n1,inf,1\n", "agg.csv line 2: field 2 (y) is not finite; expected a finite number"},
        {"0,0,0\n1e999,0,0\n", "agg.csv line 2: field 1 (x) is not finite; expected a finite number"},
        {"x,y,z\n0,0,zero\n", "agg.csv line 2: field 3 (z) is not a number; expected a decimal"},
        {"0,0\n", "agg.csv line 1: 2 fields; expected a particle x, y, z or x, y, z, r"},
        {"0,0,0,1e-7,5\n", "agg.csv line 1: 5 fields"},
        {"0,0,0\n1,1,1,1e-7\n", "agg.csv line 2: 4 fields, but the particles before have 3"},
        {"0,,0\n", "agg.csv line 1: field 2 (y) is empty"},
        {"0,0,0,0\n", "agg.csv line 1: field 4 (r) is not > 0; expected a radius > 0"},
        {"0,0,0,-1e-7\n", "agg.csv line 1: field 4 (r) is not > 0; expected a radius > 0"},
        {"# nothing\n\n", "agg.csv: no particles"},
        {"x,y,z\n", "agg.csv: no particles"},
        {"0,0,1.00000000000000000000000000000000000000000000000000000000000000001\n",
         "agg.csv line 1: field 3 (z) is 67 characters long; expected a number of at most 64"},
        {"1,2,3\n4,5,6)\n", "agg.csv line 2: field 3 (z) is not a number"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        dust_particle_set s;
        char err[256] = "";
        dust_status st = parse(cases[k].text, &s, err, sizeof err);
        int ok = st == DUST_EINVAL && strstr(err, cases[k].want) == err && s.n == 0 && s.x == NULL;
        if (!ok)
            fprintf(stderr, "case %zu: got '%s'\n  wanted '%s'\n", k, err, cases[k].want);
        CHECK(ok);
    }
    dust_particle_set s;
    char err[256] = "";
    const char nul[] = "0,0,0\n0,\0,0\n";
    CHECK(proto_csv_particles(nul, sizeof nul - 1, "agg.csv", &s, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "agg.csv line 2: a NUL byte at column 3") != NULL);
    CHECK(proto_csv_particles("", 0, "agg.csv", &s, err, sizeof err) == DUST_EINVAL);
    CHECK(proto_csv_particles(NULL, 0, "agg.csv", &s, NULL, 0) == DUST_EINVAL);
}

/* No message quotes the text: a file whose first line is a secret (a
 * password file, a key) named as a scene's particle file must not be
 * readable through the error.  Each case's bad line holds the marker
 * "SeCrEt" (or a number that must not be echoed); no message may hold it. */
TEST(errors_never_quote_the_text)
{
    const char *cases[] = {
        "root:SeCrEt:0:0:root:/root:/bin/bash\n",
        "SeCrEt\n",
        "SeCrEt,SeCrEt,SeCrEt\n",
        "0,0,SeCrEt\n",
        "0,0,0\n1,SeCrEt,1\n",
        "0,0,0,SeCrEt\n",
        "0,0,0,-31415926\n",
        "0,0,31415926e999\n",
        "0,0,nan31415926\n",
        "0,0,SeCrEt000000000000000000000000000000000000000000000000000000000000000000\n",
        "x,y,SeCrEt\n",
        "0,0,0,1e-7,SeCrEt\n",
        "SeCrEt,,\n",
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        dust_particle_set s;
        char err[512] = "";
        dust_status st = parse(cases[k], &s, err, sizeof err);
        int ok = st == DUST_EINVAL && strstr(err, "agg.csv line ") == err && strstr(err, "SeCrEt") == NULL &&
                 strstr(err, "31415926") == NULL && strstr(err, "root") == NULL;
        if (!ok)
            fprintf(stderr, "case %zu: '%s'\n", k, err);
        CHECK(ok);
    }
}

static double now_s(void)
{
    struct timespec ts;
    timespec_get(&ts, TIME_UTC);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

TEST(million_lines)
{
    const size_t lines = 1000000;
    /* garbage: refused at its first line, without reading on */
    size_t len = lines * 24;
    char *t = malloc(len + 1);
    CHECK(t != NULL);
    if (t == NULL)
        return;
    for (size_t i = 0; i < lines; i++)
        memcpy(t + 24 * i, "}{ not a csv file ]]]\xff\x01\n", 24);
    t[len] = '\0';
    dust_particle_set s;
    char err[256] = "";
    double t0 = now_s();
    CHECK(proto_csv_particles(t, len, "garbage.csv", &s, err, sizeof err) == DUST_EINVAL);
    double took = now_s() - t0;
    printf("a million lines of garbage: refused in %.3g s: %s\n", took, err);
    CHECK(strncmp(err, "garbage.csv line 1: ", 20) == 0);
    CHECK(took < 1.0);
    free(t);
    /* a million particles parse */
    len = lines * 16;
    t = malloc(len + 1);
    CHECK(t != NULL);
    if (t == NULL)
        return;
    for (size_t i = 0; i < lines; i++)
        memcpy(t + 16 * i, "1e-7,2e-7,3e-7 \n", 16);
    t0 = now_s();
    CHECK(proto_csv_particles(t, len, "big.csv", &s, err, sizeof err) == DUST_OK);
    printf("a million particles parsed in %.3g s\n", now_s() - t0);
    CHECK(s.n == lines && s.line[lines - 1] == lines && s.x[3 * lines - 1] == 3e-7);
    dust_particle_set_free(&s);
    /* garbage on the last of a million good lines: named */
    memcpy(t + 16 * (lines - 1), "1e-7,2e-7,oops\n\n", 16);
    CHECK(proto_csv_particles(t, len, "big.csv", &s, err, sizeof err) == DUST_EINVAL);
    CHECK(strstr(err, "big.csv line 1000000: field 3 (z) is not a number") != NULL);
    free(t);
}

int main(void)
{
    RUN(valid_files);
    RUN(errors_name_the_line);
    RUN(errors_never_quote_the_text);
    RUN(million_lines);
    return test_summary();
}
