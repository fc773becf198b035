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

/* Runs `program figures.gp` in absdir (its log in absdir/gnuplot.log,
 * removed on success), then checks that each of pngs[0..n_png) exists and is
 * not empty.  REPORT_ENOPLOT with the reason (gnuplot missing, its last
 * line of output, a figure not written) on failure. */
report_status report_run_gnuplot(const char *program, const char *absdir, const char *const *pngs, size_t n_png,
                                 char *err, size_t errlen);

#endif /* REPORT_UTIL_H */
