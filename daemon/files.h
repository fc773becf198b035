/*
 * files.h -- the daemon's file helpers: bounded reads, mkdir -p, and atomic
 * replacement of a file (style.md principle 11).
 *
 * Atomic write protocol (files_write_atomic): the data go to a temporary
 * file ".<name>.tmp" in the same directory, which is flushed to disk
 * (fsync), renamed over <name>, and the directory itself is fsynced so the
 * rename survives a crash.  A reader therefore sees either the old file or
 * the complete new one, never a torn one.  On failure the temporary file is
 * removed and the old file is left as it was.
 *
 * All functions return 0 on success, or -1 with a message (naming the path
 * and strerror(errno)) in err.
 */
#ifndef DAEMON_FILES_H
#define DAEMON_FILES_H

#include <stddef.h>

/* Reads the whole file into a malloc'd buffer (*data, NUL-terminated for
 * convenience; *len excludes the NUL).  Refuses files larger than max_bytes. */
int files_read_all(const char *path, size_t max_bytes, char **data, size_t *len, char *err, size_t errlen);

/* Creates dir and its missing parents (mode 0755); an existing directory is
 * fine. */
int files_mkdir_p(const char *dir, char *err, size_t errlen);

/* Writes len bytes to dir/name atomically (see above). */
int files_write_atomic(const char *dir, const char *name, const void *data, size_t len, char *err, size_t errlen);

#endif /* DAEMON_FILES_H */
