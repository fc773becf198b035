/*
 * json.h -- small cJSON helpers shared by the encoders of proto/ (internal).
 *
 * cJSON prints numbers with "%1.15g" when that re-reads within DBL_EPSILON,
 * which loses the last bits, and prints NaN/Inf as null.
 * Everything proto/ writes must re-read bit for bit, so numbers are
 * formatted here ("%.17g" for doubles, exact decimal for integers) and
 * inserted as raw JSON text.  Non-finite doubles become JSON null, which no
 * decoder of proto/ accepts as a number.
 *
 * Every function returns the created item, or NULL when out of memory (then
 * nothing was added).
 */
#ifndef PROTO_JSON_H
#define PROTO_JSON_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

/* A double as a raw JSON number with 17 significant digits (null if not
 * finite). */
cJSON *proto_json_number(double v);

/* Integers as exact decimal raw JSON numbers. */
cJSON *proto_json_int(int64_t v);
cJSON *proto_json_uint(uint64_t v);

/* Adds item under key to obj; on failure deletes item.  Returns item or NULL
 * (also when item is NULL on entry, so calls can be chained). */
cJSON *proto_json_add(cJSON *obj, const char *key, cJSON *item);

/* Appends item to array arr; same ownership rule as proto_json_add. */
cJSON *proto_json_append(cJSON *arr, cJSON *item);

/* Convenience: proto_json_add(obj, key, proto_json_number(v)) etc. */
cJSON *proto_json_add_number(cJSON *obj, const char *key, double v);
cJSON *proto_json_add_int(cJSON *obj, const char *key, int64_t v);
cJSON *proto_json_add_uint(cJSON *obj, const char *key, uint64_t v);

/* A JSON array of n doubles / n size_t values (NULL when out of memory). */
cJSON *proto_json_number_array(const double *v, size_t n);
cJSON *proto_json_size_array(const size_t *v, size_t n);

/* Shortest "%.<p>g" text (p = 1..17) of v that reads back as the same double,
 * for human-readable messages; whole numbers without an exponent when that
 * is not longer ("100", "1e+13").  Writes at most cap bytes (cap >= 32 is
 * always enough) and returns buf. */
char *proto_json_format_double(char *buf, size_t cap, double v);

/* A duration for people: "4.2s", "37s", "12m05s", "3h07m", "2d04h"; "--" when
 * unknown (negative or non-finite).  Shared by the daemon and the client. */
char *proto_format_duration(char *buf, size_t cap, double seconds);

/* The ETA part of a progress line for people, knowing the stopping rule
 * (dust_progress: the rule cannot decide before decidable_step, at
 * simulated time decidable_time, s):
 *   "decidable from t 2.106e-08 s (ETA 3m10s), at the latest ETA 16m05s"
 *       while step < decidable_step;
 *   "rule checking since t 2.106e-08 s, at the latest ETA 16m05s"
 *       once it is passed (the run ends when the rule decides);
 *   "ETA 16m05s" when decidable_step < 0: the run does not stop once
 *       decided (or cannot decide before max_time), so nothing is said
 *       about deciding early.
 * ETAs in wall seconds (NaN: "--").  Shared by `dustdemd run` and
 * `dustdem status`/`watch`; returns buf. */
char *proto_format_eta(char *buf, size_t cap, int64_t step, int64_t decidable_step, double decidable_time,
                       double eta_decidable_s, double eta_s);

/* The exact text of a value (a subtree or a bare number): every number
 * rewritten as "%.17g", so that the text re-reads to the same doubles
 * (cJSON's own printer keeps 15 digits when they re-read "close enough").
 * Formatted as cJSON_Print does, or compact.  malloc'd; NULL when out of
 * memory. */
char *proto_json_exact_text(const cJSON *item, bool formatted);

/* The text of a file: the exact text of o (above), indented as cJSON_Print
 * does, with a final newline; malloc'd, NULL when out of memory. */
char *proto_json_file_text(const cJSON *o);

/* Parses a whole document that must be one JSON object (len bytes, need not
 * be NUL-terminated; only whitespace may follow it).  NULL with err ("WHAT
 * is not valid JSON (error at byte 12)", "... must be a JSON object") on
 * failure; cJSON_Delete the result. */
cJSON *proto_json_parse_document(const char *text, size_t len, const char *what, char *err, size_t errlen);

/* "an object", "a string", ... for error messages. */
const char *proto_json_type_name(const cJSON *v);

/* A user-supplied string for quoting in a message: at most 40 characters
 * (then "..."), everything but printable ASCII replaced by '?'. */
const char *proto_json_quote(char *buf, size_t cap, const char *s);

#endif /* PROTO_JSON_H */
