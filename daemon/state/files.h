/*
 * files.h -- the daemon's file helpers: bounded reads, mkdir -p, and atomic
 * replacement of a file.
 *
 * Atomic write protocol (files_write_atomic): the data go to a temporary
 * file ".<name>.tmp" in the same directory, which is flushed to disk
 * (fsync), renamed over <name>, and the directory itself is fsynced so the
 * rename survives a crash.  A reader therefore sees either the old file or
 * the complete new one, never a torn one.  On failure the temporary file is
 * removed and the old file is left as it was.
 *
 * A run directory is locked (files_lock_dir) by the process that writes it.
 *
 * All functions return 0 on success, or -1 with a message (naming the path
 * and strerror(errno)) in err.
 */
#ifndef DAEMON_FILES_H
#define DAEMON_FILES_H

#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Reads the whole file into a malloc'd buffer (*data, NUL-terminated for
 * convenience; *len excludes the NUL).  Refuses files larger than max_bytes. */
int files_read_all(const char *path, size_t max_bytes, char **data, size_t *len, char *err, size_t errlen);

/* Creates dir and its missing parents (mode 0755); an existing directory is
 * fine. */
int files_mkdir_p(const char *dir, char *err, size_t errlen);

/* Writes len bytes to dir/name atomically (see above). */
int files_write_atomic(const char *dir, const char *name, const void *data, size_t len, char *err, size_t errlen);

/* Writes len bytes to fd, retrying on EINTR and short writes; 0 or -1 with
 * errno set. */
int files_write_all(int fd, const void *data, size_t len);

/* "dir/name" in a malloc'd string (NULL when out of memory). */
char *files_join(const char *dir, const char *name);

/* fsync of a file by path (opened read-only: enough on Linux for a file
 * another handle wrote, e.g. HDF5's). */
int files_fsync_path(const char *path, char *err, size_t errlen);

/* fsync of a directory, so that a rename or unlink in it survives a crash;
 * file systems that cannot fsync a directory (EINVAL) are accepted. */
int files_fsync_dir(const char *dir, char *err, size_t errlen);

/* Takes an exclusive advisory lock on dir/.dustdemd.lock (flock, created if
 * needed, "PID HOST" written into it for people) so that two runs never
 * write one directory -- also two copies of one Slurm job on two nodes, as
 * long as the shared filesystem has coherent flock (NFS v3 with lockd, v4;
 * Lustre mounted with -o flock; GPFS, BeeGFS, CephFS).  *fd receives the
 * lock's descriptor; the lock lasts until it is closed or the process ends
 * (a crash leaves no stale lock).  Returns 0 when locked, 1 when another
 * process holds the lock (err: "DIR is in use by another dustdemd (pid P on
 * HOST holds ...)"), -1 on any other error. */
int files_lock_dir(const char *dir, int *fd, char *err, size_t errlen);

/* files_lock_dir, but a lock held by another process is tried again every
 * 0.2 s for up to wait_s seconds, or until *stop is nonzero (stop may be
 * NULL).  Same returns: 1 when it was still held at the end. */
int files_lock_dir_wait(const char *dir, double wait_s, const volatile sig_atomic_t *stop, int *fd, char *err,
                        size_t errlen);

/* Calls fn(name, ctx) for each entry of dir whose name does not start with
 * '.', in readdir's order; -1 with err ("cannot read DIR: ...") when dir
 * cannot be opened. */
int files_scan_dir(const char *dir, void (*fn)(const char *name, void *ctx), void *ctx, char *err, size_t errlen);

/* root = STATE_DIR/name, created if missing (the job server's jobs/ and
 * campaigns/); -1 with err when it does not fit in cap or cannot be made. */
int files_state_subdir(char *root, size_t cap, const char *state_dir, const char *name, char *err, size_t errlen);

/* Files named by a step, PREFIX + the step in `digits` decimal digits
 * (leading zeros) + SUFFIX: "checkpoint-000000001200.h5",
 * "snapshot-000000001200.h5".  files_step_name writes one into buf;
 * files_step_parse tells whether name is one and reads its step. */
void files_step_name(char *buf, size_t cap, const char *prefix, int digits, const char *suffix, int64_t step);
bool files_step_parse(const char *name, const char *prefix, size_t digits, const char *suffix, int64_t *step);

#endif /* DAEMON_FILES_H */
