/*
 * log.h -- the daemon's log: one line per event on stderr, with a level
 * and, outside systemd, a timestamp.
 *
 *   2025-06-01T10:00:00.123Z dustdemd[4711] <info> job=k3Qx9a submitted (priority 0)
 *
 * Under systemd (JOURNAL_STREAM set) the line is "<6>job=k3Qx9a ..." instead:
 * the journal adds the time and reads the <N> prefix as the priority.
 * Levels are syslog's (3 error, 4 warning, 5 notice, 6 info, 7 debug); lines
 * above the threshold (log_set_level) are dropped.  Thread-safe: each line
 * is formatted into one buffer and written with a single write(2).
 *
 * log_job appends a line to a job's own log file (DIR/job.log) as well; it
 * opens, appends and closes (O_APPEND, no fsync: a lost log line is not lost
 * work) and never fails loudly.
 */
#ifndef DAEMON_LOG_H
#define DAEMON_LOG_H

#include <stdbool.h>

typedef enum log_level {
    LOG_LEVEL_ERROR = 3,
    LOG_LEVEL_WARNING = 4,
    LOG_LEVEL_NOTICE = 5,
    LOG_LEVEL_INFO = 6,
    LOG_LEVEL_DEBUG = 7
} log_level;

#if defined(__GNUC__)
#define LOG_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define LOG_PRINTF(a, b)
#endif

/* Once at start: the program name for the prefix and the threshold. */
void log_init(const char *program, log_level threshold);
void log_set_level(log_level threshold);

/* Parses "error", "warning", "notice", "info", "debug"; false if unknown. */
bool log_level_parse(const char *name, log_level *out);

void log_msg(log_level level, const char *fmt, ...) LOG_PRINTF(2, 3);

/* The same line, also appended to dir/job.log (with a timestamp). */
void log_job(log_level level, const char *dir, const char *fmt, ...) LOG_PRINTF(3, 4);

/* Only appends to dir/job.log (for lines the daemon log has already). */
void log_job_only(const char *dir, const char *fmt, ...) LOG_PRINTF(2, 3);

#endif /* DAEMON_LOG_H */
