/*
 * particles_csv.h -- particle positions as CSV text -> dust_particle_set.
 *
 * Why here: the "file" aggregate method (core/aggregates/file.c) takes a
 * particle set in memory, because core/ reads no files; reading is the
 * daemon's (daemon/state/particles.c), which also reads dustdem's HDF5
 * files.  CSV is a text format like the scene format, so its parser lives
 * with the other formats in proto/ (which needs only core and cJSON, never
 * the daemon): it turns bytes already in memory into a set, and never
 * touches the file system.
 *
 * Format: one particle per line, comma-separated, SI units (m):
 *
 *     x, y, z          (radius: the aggregate's material radius)
 *     x, y, z, r       (radius per particle)
 *
 *   - blank lines and lines whose first non-blank character is '#' are
 *     skipped; a '#' after the fields starts a comment too;
 *   - an optional header line before the first particle names the columns:
 *     "x,y,z" or "x,y,z,r" (case-insensitive, spaces allowed);
 *   - fields are C numbers (strtod syntax, "C" locale), at most
 *     PROTO_CSV_FIELD_MAX characters, finite; r > 0; spaces and tabs around
 *     fields are ignored; a line ending in CR LF is accepted;
 *   - every particle line has the same number of fields as the first (3 or
 *     4);
 *   - at most PROTO_CSV_MAX_PARTICLES particles.
 * The first line that breaks a rule refuses the whole text, with a message
 * naming it, its field and what was expected:
 * "<origin> line 17: field 3 (z) is not finite; expected a finite number ...".
 * Messages never quote the text itself (a server user must not be able to
 * read a file's bytes through an error): they say line, field and rule.
 * The set records the line of every particle (dust_particle_set.line), so
 * that the aggregate's own checks (overlaps, connectivity) name lines too.
 * Like all of proto/, these functions never print and never exit.
 */
#ifndef PROTO_PARTICLES_CSV_H
#define PROTO_PARTICLES_CSV_H

#include <stddef.h>

#include "dust.h"

#define PROTO_CSV_MAX_PARTICLES (1u << 24)
#define PROTO_CSV_FIELD_MAX 64

/* Parses len bytes of CSV text (need not be NUL-terminated).  origin names
 * the text in messages and in out->origin (e.g. the file path).  On success
 * *out owns its arrays (dust_particle_set_free); on failure *out is empty
 * and err names the line.  DUST_EINVAL for bad text, DUST_ENOMEM. */
dust_status proto_csv_particles(const char *text, size_t len, const char *origin, dust_particle_set *out, char *err,
                                size_t errlen);

#endif /* PROTO_PARTICLES_CSV_H */
