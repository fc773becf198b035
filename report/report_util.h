/*
 * report_util.h -- what the files of libdustreport share (private to
 * report/: report.c, report_search.c, watch.c): a growing text buffer,
 * numbers and CSV fields as the tables write them, whole-file writes,
 * gnuplot quoting and running.  Nothing here prints or exits.
 */
#ifndef REPORT_UTIL_H
#define REPORT_UTIL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

#include "campaign.h"
#include "report.h"

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

/* A text that grows as it is written; failed once out of memory (then
 * every write is a no-op and report_write_file says so). */
typedef struct sbuf {
    char *s;
    size_t n, cap;
    bool failed;
} sbuf;

void report_sb_printf(sbuf *b, const char *fmt, ...) PRINTF_LIKE(2, 3);

/* A double as the shortest text that reads back the same; "" for NaN. */
const char *report_num(char *buf, size_t cap, double v);

/* A CSV field: as is, or quoted (doubling quotes) when it holds , " or a
 * newline; then "," or, when last, "\n". */
void report_csv_field(sbuf *b, const char *s, bool last);

/* The value of key k at point p for a table: a number as the shortest
 * round-trip text, a JSON string without its quotes, anything else as JSON. */
const char *report_value_text(const proto_campaign *c, size_t p, size_t k, char *buf, size_t cap);

/* Writes the message into err (when given) and returns st. */
report_status report_fail(char *err, size_t errlen, report_status st, const char *fmt, ...) PRINTF_LIKE(4, 5);

/* mkdir -p; 0 or -1 with errno. */
int report_mkdir_p(const char *dir);

/* dir/name written whole: a temporary file, then a rename. */
report_status report_write_file(const char *dir, const char *name, const sbuf *b, char *err, size_t errlen);

/* A gnuplot single-quoted string: '' stands for '. */
void report_gp_quote(sbuf *b, const char *s);

/* A whole-number or finite-number member of a JSON object (nullable: null
 * reads as NaN); false when it is missing or of another kind. */
bool report_json_int(const cJSON *o, const char *key, int64_t *out);
bool report_json_num(const cJSON *o, const char *key, double *out, bool nullable);

/* Whether the scene echoed in a result.json is this resolved scene: the echo
 * is read back by this build and compared by proto_scene_same_run, so a key
 * added since the result was written counts with its default.  *same false also when the
 * echo is not a scene this build reads; REPORT_ENOMEM when out of memory. */
report_status report_scene_is(const cJSON *scene, const dust_scene *resolved, bool *same, char *err, size_t errlen);

/* gnuplot runs through report_gnuplot_run (watch.h). */

#endif /* REPORT_UTIL_H */
