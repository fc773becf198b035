/*
 * test_cli.c -- libdustcli (cli/dustcli.h): the option-table parser and
 * the thousands separators that dustdem and dustdemd share.
 *
 * Proves: cli_thousands groups by three with its sign, INT64_MIN and 0
 * included, and truncates to the buffer; cli_opt_find matches whole names
 * only; cli_opt_next splits NAME=VALUE and NAME VALUE, refuses a value on
 * a flag and a missing one, and names unknown options; cli_opt_set stores
 * each kind at its member, checks ranges and whole numbers (NaN, inf,
 * trailing text, overflow refused), refuses a string too long for its
 * array and a row whose size does not fit its kind, and stores nothing on
 * a refusal.
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "dustcli.h"
#include "testlib.h"

TEST(thousands)
{
    char b[32];
    CHECK(strcmp(cli_thousands(b, sizeof b, 0), "0") == 0);
    CHECK(strcmp(cli_thousands(b, sizeof b, 999), "999") == 0);
    CHECK(strcmp(cli_thousands(b, sizeof b, 1000), "1,000") == 0);
    CHECK(strcmp(cli_thousands(b, sizeof b, -12510000), "-12,510,000") == 0);
    CHECK(strcmp(cli_thousands(b, sizeof b, INT64_MIN), "-9,223,372,036,854,775,808") == 0);
    CHECK(strcmp(cli_thousands(b, sizeof b, INT64_MAX), "9,223,372,036,854,775,807") == 0);
    char small[5];
    CHECK(strcmp(cli_thousands(small, sizeof small, 123456), "123,") == 0);
}

typedef struct conf {
    bool flag;
    const char *str;
    char chars[8];
    int i;
    long l;
    int64_t q;
    double d, w;
    int custom;
} conf;

#define ROW(n, k, m, lo, hi)                                                                                   \
    {.name = n, .kind = k, .min = lo, .max = hi, .off = offsetof(conf, m), .size = sizeof(((conf *)0)->m)}
static const cli_opt rows[] = {
    ROW("--flag", CLI_FLAG, flag, 0, 0),       ROW("--str", CLI_STRING, str, 0, 0),
    ROW("--chars", CLI_CHARS, chars, 0, 0),    ROW("--i", CLI_INT, i, -5, 5),
    ROW("--l", CLI_LONG, l, 0, 1e12),          ROW("--q", CLI_INT64, q, 0, 9007199254740991.0),
    ROW("--d", CLI_DOUBLE, d, 0.5, 2),         ROW("--w", CLI_DOUBLE_WHOLE, w, 1, 1e12),
    ROW("--custom", CLI_CUSTOM, custom, 0, 0), ROW("--bad-size", CLI_INT, q, 0, 10),
};
#define N_ROWS (sizeof rows / sizeof rows[0])

TEST(find)
{
    CHECK(cli_opt_find(rows, N_ROWS, "--str", 5) == &rows[1]);
    CHECK(cli_opt_find(rows, N_ROWS, "--string", 8) == NULL);
    CHECK(cli_opt_find(rows, N_ROWS, "--st", 4) == NULL);
    CHECK(cli_opt_find(rows, N_ROWS, "--i=3", 3) == &rows[3]);
}

TEST(next)
{
    char *argv[] = {"prog", "--str=a=b", "--i", "3", "--flag", "--flag=1", "--nosuch", "--d"};
    int argc = 8, i = 1;
    const cli_opt *o = NULL;
    const char *val = NULL;
    CHECK(cli_opt_next(rows, N_ROWS, argc, argv, &i, &o, &val) == CLI_OK && o == &rows[1] && strcmp(val, "a=b") == 0);
    CHECK(i == 1);
    i = 2;
    CHECK(cli_opt_next(rows, N_ROWS, argc, argv, &i, &o, &val) == CLI_OK && o == &rows[3] && strcmp(val, "3") == 0);
    CHECK(i == 3);
    i = 4;
    CHECK(cli_opt_next(rows, N_ROWS, argc, argv, &i, &o, &val) == CLI_OK && o == &rows[0] && strcmp(val, "") == 0);
    CHECK(i == 4);
    i = 5;
    CHECK(cli_opt_next(rows, N_ROWS, argc, argv, &i, &o, &val) == CLI_E_VALUE && o == &rows[0]);
    i = 6;
    CHECK(cli_opt_next(rows, N_ROWS, argc, argv, &i, &o, &val) == CLI_E_UNKNOWN && o == NULL);
    i = 7;
    CHECK(cli_opt_next(rows, N_ROWS, argc, argv, &i, &o, &val) == CLI_E_NO_VALUE && o == &rows[6]);
    CHECK(i == 7);
}

TEST(set)
{
    conf c;
    memset(&c, 0, sizeof c);
    CHECK(cli_opt_set(&rows[0], &c, "") == CLI_OK && c.flag);
    const char *s = "text";
    CHECK(cli_opt_set(&rows[1], &c, s) == CLI_OK && c.str == s);
    CHECK(cli_opt_set(&rows[2], &c, "1234567") == CLI_OK && strcmp(c.chars, "1234567") == 0);
    CHECK(cli_opt_set(&rows[2], &c, "12345678") == CLI_E_LONG && strcmp(c.chars, "1234567") == 0);
    CHECK(cli_opt_set(&rows[3], &c, "-5") == CLI_OK && c.i == -5);
    CHECK(cli_opt_set(&rows[3], &c, "6") == CLI_E_NUMBER && c.i == -5);
    CHECK(cli_opt_set(&rows[3], &c, "1.5") == CLI_E_NUMBER && c.i == -5);
    CHECK(cli_opt_set(&rows[3], &c, "2x") == CLI_E_NUMBER && c.i == -5);
    CHECK(cli_opt_set(&rows[3], &c, "") == CLI_E_NUMBER && c.i == -5);
    CHECK(cli_opt_set(&rows[3], &c, "nan") == CLI_E_NUMBER && c.i == -5);
    CHECK(cli_opt_set(&rows[4], &c, "1e12") == CLI_OK && c.l == 1000000000000L);
    CHECK(cli_opt_set(&rows[4], &c, "1e400") == CLI_E_NUMBER && c.l == 1000000000000L);
    CHECK(cli_opt_set(&rows[5], &c, "9007199254740991") == CLI_OK && c.q == 9007199254740991LL);
    CHECK(cli_opt_set(&rows[6], &c, "0.75") == CLI_OK && c.d == 0.75);
    CHECK(cli_opt_set(&rows[6], &c, "inf") == CLI_E_NUMBER && c.d == 0.75);
    CHECK(cli_opt_set(&rows[6], &c, "0.25") == CLI_E_NUMBER && c.d == 0.75);
    CHECK(cli_opt_set(&rows[7], &c, "3e6") == CLI_OK && c.w == 3e6);
    CHECK(cli_opt_set(&rows[7], &c, "1.5") == CLI_E_NUMBER && c.w == 3e6);
    CHECK(cli_opt_set(&rows[8], &c, "x") == CLI_E_KIND && c.custom == 0);
    CHECK(cli_opt_set(&rows[9], &c, "3") == CLI_E_KIND && c.q == 9007199254740991LL);
}

int main(void)
{
    RUN(thousands);
    RUN(find);
    RUN(next);
    RUN(set);
    return test_summary();
}
