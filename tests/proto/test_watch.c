/*
 * test_watch.c -- libdustreport's reader of diagnostics.csv (report/watch.h),
 * which the client feeds with bytes from a server: a good file reads back
 * bit for bit (columns found by name, in any order, extra ones ignored);
 * a missing column, a row of another width, a field that is not a number,
 * steps that do not increase, and a file without a header are refused
 * with the line and column named; the campaign summary (maximum
 * compression, the partition at the decision or at the end) and T_R from
 * a result.json.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testlib.h"
#include "watch.h"

#define HEAD "step,t,contacts,contacts_between,coordination,compression_length,separation,e_kin,e_normal,e_sliding," \
             "e_rolling,e_twisting,e_damping,e_total\n"

static const char *good = HEAD "0,0,10,0,2,0,1e-06,4,0,0,0,0,0,1\n"
                               "50,1e-09,12,2,2.4,3.0000000000000001e-08,9e-07,3,0.25,0.5,0.125,0.0625,0.0625,1\n"
                               "100,2e-09,12,2,2.4,2e-08,nan,1,0.5,1.5,0.5,0.25,0.25,1\n";

static report_status parse(const char *text, report_diag *d, char *err)
{
    return report_diag_parse(text, strlen(text), d, err, 300);
}

TEST(reads_back)
{
    report_diag d;
    char err[300] = "";
    CHECK(parse(good, &d, err) == REPORT_OK);
    CHECK(d.n == 3);
    CHECK(d.row[1][RW_COMPRESSION] == 3.0000000000000001e-08);
    CHECK(d.row[1][RW_STEP] == 50 && d.row[2][RW_E_SLIDING] == 1.5 && isnan(d.row[2][RW_SEPARATION]));
    report_diag_free(&d);
    /* columns by name: reordered, an extra one, CRLF, no final newline */
    const char *other = "e_total,t,step,contacts,contacts_between,coordination,compression_length,separation,e_kin,"
                        "e_normal,e_sliding,e_rolling,e_twisting,e_damping,extra\r\n"
                        "1,0,0,1,0,1,0,1,2,0,0,0,0,0,x\r\n"
                        "1,5,7,1,0,1,0,1,2,0,0,0,0,0,y";
    CHECK(parse(other, &d, err) == REPORT_OK);
    CHECK(d.n == 2 && d.row[1][RW_STEP] == 7 && d.row[1][RW_T] == 5);
    report_diag_free(&d);
    CHECK(parse(HEAD, &d, err) == REPORT_OK && d.n == 0);
    report_diag_free(&d);
}

static void refused(const char *text, const char *want)
{
    report_diag d;
    char err[300] = "";
    report_status st = parse(text, &d, err);
    CHECK(st == REPORT_EINVAL);
    CHECK(d.n == 0 && d.row == NULL);
    if (strstr(err, want) == NULL) {
        fprintf(stderr, "message '%s' lacks '%s'\n", err, want);
        CHECK(0);
    }
}

TEST(refusals)
{
    refused("", "line 1: empty file");
    refused("step,t\n0,0\n", "line 1: no column 'contacts' in the header");
    refused(HEAD "0,0,10,0,2,0,1e-06,4,0,0,0,0,0\n", "line 2: 13 fields, the header has 14");
    refused(HEAD "0,0,10,0,2,0,1e-06,4,0,0,0,0,0,1\n50,1e-09,abc,0,2,0,1e-06,4,0,0,0,0,0,1\n",
            "line 3, column contacts: 'abc' is not a number");
    refused(HEAD "0,0,10,0,2,,1e-06,4,0,0,0,0,0,1\n", "line 2, column compression_length: '' is not a number");
    refused(HEAD "0,0,10,0,2,0,1e-06,4,0,0,0,0,0,1\n0,0,10,0,2,0,1e-06,4,0,0,0,0,0,1\n",
            "line 3, column step: 0 does not follow 0");
    refused(HEAD "0,0,10,0,2,0,1e400,4,0,0,0,0,0,1\n", "column separation: '1e400' is not a number");
    /* more fields than the reader splits */
    char wide[400];
    snprintf(wide, sizeof wide, "%s", "step");
    for (int i = 0; i < 70; i++)
        strcat(wide, ",a");
    refused(wide, "line 1: too many columns");
}

TEST(summary)
{
    report_diag d;
    char err[300] = "";
    CHECK(parse(good, &d, err) == REPORT_OK);
    report_watch_summary s;
    CHECK(report_watch_summarize(&d, 99, &s, err, sizeof err) == REPORT_OK);
    CHECK(s.max_compression == 3.0000000000000001e-08 && s.step == 50);
    CHECK(s.kin == 0.75 && s.normal == 0.0625 && s.sliding == 0.125 && s.rolling == 0.03125);
    CHECK(s.twisting == 0.015625 && s.damping == 0.015625);
    CHECK(report_watch_summarize(&d, -1, &s, err, sizeof err) == REPORT_OK);
    CHECK(s.step == 100 && s.kin == 0.25 && s.sliding == 0.375);
    CHECK(report_watch_summarize(&d, 0, &s, err, sizeof err) == REPORT_OK && s.step == 0 && s.kin == 1);
    report_diag_free(&d);
    /* past the closest approach (the smallest separation) compression_length is no compression */
    const char *apart = HEAD "0,0,10,0,2,0,1e-06,4,0,0,0,0,0,1\n"
                             "50,1e-09,12,2,2.4,2e-08,8e-07,3,0,0,0,0,0,1\n"
                             "100,2e-09,12,2,2.4,5e-08,2e-06,1,0,0,0,0,0,1\n";
    CHECK(parse(apart, &d, err) == REPORT_OK);
    CHECK(report_diag_closest(&d) == 1);
    CHECK(report_watch_summarize(&d, -1, &s, err, sizeof err) == REPORT_OK);
    CHECK(s.max_compression == 2e-08 && s.closest_step == 50 && s.step == 100);
    report_diag_free(&d);
    report_diag e = {0, NULL};
    CHECK(report_watch_summarize(&e, -1, &s, err, sizeof err) == REPORT_EINVAL);
}

TEST(info)
{
    const char *res = "{\"scene\": {\"setup\": {\"kind\": \"collision\", \"crossing_radius\": 3e-6, "
                      "\"relative_velocity\": 5}}, \"materials\": [{\"radius\": 1e-7}]}";
    report_watch_info in;
    char err[300] = "";
    CHECK(report_watch_info_from_result(res, strlen(res), &in, err, sizeof err) == REPORT_OK);
    CHECK(in.t_r == 3e-6 / 5 && in.r1 == 1e-7);
    const char *pair = "{\"scene\": {\"setup\": {\"kind\": \"pair\"}}}";
    CHECK(report_watch_info_from_result(pair, strlen(pair), &in, err, sizeof err) == REPORT_EINVAL);
    CHECK(strstr(err, "scene.setup.kind") != NULL);
    const char *bad = "{\"scene\": {\"setup\": {\"kind\": \"collision\", \"crossing_radius\": -1, "
                      "\"relative_velocity\": 5}}}";
    CHECK(report_watch_info_from_result(bad, strlen(bad), &in, err, sizeof err) == REPORT_EINVAL);
    CHECK(strstr(err, "scene.setup.crossing_radius") != NULL);
    CHECK(report_watch_info_from_result("{", 1, &in, err, sizeof err) == REPORT_EINVAL);
}

int main(void)
{
    RUN(reads_back);
    RUN(refusals);
    RUN(summary);
    RUN(info);
    return test_summary();
}
