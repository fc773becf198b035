/*
 * h5io.h -- the daemon's thin layer over HDF5 (Debian libhdf5 1.10.8): quiet
 * errors turned into messages, and checked reads and writes of the few
 * shapes the checkpoint and snapshot files use.
 *
 * Conventions of every file written through here:
 *   - built in memory and handed to the caller as one image to write
 *     (h5io_create_in_memory): the disk I/O, its errors and its fsync are
 *     the caller's (checkpoint.c, snapshot.c), never HDF5's;
 *   - file format bounds 1.8 (H5F_LIBVER_V18 .. V18): superblock v2 and
 *     version-2 object headers, which carry checksums over the metadata
 *     (attributes included); readable by HDF5 1.8 and later tools;
 *   - explicit little-endian file types (H5T_IEEE_F64LE, H5T_STD_I64LE,
 *     H5T_STD_I32LE, H5T_STD_U8LE, H5T_STD_U64LE), native memory types;
 *   - every dataset chunked (about H5IO_CHUNK_BYTES per chunk, rows split
 *     evenly so the last chunk is not mostly empty) with the fletcher32
 *     checksum; integer datasets may add shuffle + deflate level 1 (floats
 *     from dynamics barely compress);
 *   - zero-length datasets are still written (one-row chunks, dimension 0
 *     extendible), so a reader never has to guess whether one is missing;
 *   - strings are fixed-length, NUL-terminated, ASCII.
 * A read checks the dataset's rank, shape, type class and size, and that it
 * carries fletcher32, then reads it (HDF5 verifies the checksum of every
 * chunk on the way); any mismatch becomes a message naming the dataset.
 *
 * HDF5's automatic error printing is switched off (h5io_init); a failed
 * call's error stack is rendered into the message instead (h5io_error_text).
 * All functions return 0 on success or -1 with a message in err.
 */
#ifndef DAEMON_H5IO_H
#define DAEMON_H5IO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <hdf5.h>

#define H5IO_CHUNK_BYTES (768u * 1024u) /* below the 1 MiB default chunk cache */
/* No deflate stream expands more than this (zlib's technical details: at
 * most 1032:1); a deflated dataset that stores fewer bytes than its
 * declared size over this cannot hold its data. */
#define H5IO_DEFLATE_MAX_RATIO 1032u
/* The largest attribute a reader accepts (HDF5 keeps compact attributes
 * under 64 KiB; dustdem's are a few hundred bytes). */
#define H5IO_ATTR_MAX_BYTES (64u * 1024u)

/* Element types of datasets and attributes. */
typedef enum h5io_type { H5IO_F64, H5IO_I64, H5IO_I32, H5IO_U8, H5IO_U64 } h5io_type;

/* Silences HDF5's error printing for the calling thread (HDF5's error
 * stacks are per thread); idempotent.  The checkpoint and snapshot writers
 * and readers call it on entry. */
void h5io_init(void);

/* The innermost descriptions of the current HDF5 error stack ("Checksum
 * error", "truncated file: eof = ...") joined by "; ", then clears it. */
void h5io_error_text(char *buf, size_t cap);

/* A file access property list: format bounds 1.8, strong close degree (a
 * close releases every object of the file).  Caller closes it. */
hid_t h5io_fapl(void);

/* Opens the file at path read only with h5io_fapl; on failure (a negative
 * id) the HDF5 error stack's text goes into why (h5io_error_text), for the
 * caller's message. */
hid_t h5io_open_read(const char *path, char *why, size_t cap);

/* A new file built in memory (the core driver without backing store, same
 * format bounds as h5io_fapl): HDF5 never touches the disk while writing,
 * so a full disk or a crash can never leave HDF5 with a half-written file
 * it cannot close (HDF5 1.10 crashes at exit after a failed flush).  The
 * caller writes the image itself (h5io_close_to_image).  size_hint: the
 * expected file size, bytes (the buffer grows by that much at a time). */
hid_t h5io_create_in_memory(const char *name, size_t size_hint, char *err, size_t errlen);

/* Closes a file of h5io_create_in_memory and returns its complete image in
 * a malloc'd buffer (free it).  The file is closed on every path. */
int h5io_close_to_image(hid_t file, void **image, size_t *len, char *err, size_t errlen);

/* Opens a file image held in memory, read only (the core driver; HDF5
 * keeps its own copy of the bytes).  name names the file in messages.
 * The reader of a file on disk opens it with H5Fopen and h5io_fapl. */
hid_t h5io_open_image(const void *image, size_t len, const char *name, char *err, size_t errlen);

/* Creates the groups of path ("/a/b/c") that do not exist. */
int h5io_make_groups(hid_t file, const char *path, char *err, size_t errlen);

/* Writes a dataset at path (its parent group must exist): rows x cols
 * elements (cols 0: a 1-D dataset of rows elements) of type t from data,
 * chunked and checksummed, shuffle + deflate(1) when compress.  unit, when
 * not NULL, becomes the H5MD `unit` attribute. */
int h5io_write_array(hid_t file, const char *path, h5io_type t, size_t rows, size_t cols, const void *data,
                     bool compress, const char *unit, char *err, size_t errlen);

/* A 1-D dataset of n fixed-length strings of width `width` bytes (each
 * NUL-padded), chunked and checksummed. */
int h5io_write_strings(hid_t file, const char *path, const char *const *strs, size_t n, size_t width, char *err,
                       size_t errlen);

/* A text as a 1-D dataset of len characters (type H5T_C_S1 of size 1),
 * chunked and checksummed; no terminating NUL is stored. */
int h5io_write_text(hid_t file, const char *path, const char *text, size_t len, char *err, size_t errlen);

/* Attributes on the object at path ("/" for the root group). */
int h5io_attr_string(hid_t file, const char *path, const char *name, const char *value, char *err, size_t errlen);
int h5io_attr_strings(hid_t file, const char *path, const char *name, const char *const *values, size_t n,
                      char *err, size_t errlen);
/* n values of type t (n == 0: a scalar attribute holding one value). */
int h5io_attr_numbers(hid_t file, const char *path, const char *name, h5io_type t, const void *values, size_t n,
                      char *err, size_t errlen);
/* An H5MD object reference attribute pointing at target (H5R_OBJECT). */
int h5io_attr_reference(hid_t file, const char *path, const char *name, const char *target, char *err,
                        size_t errlen);

/* The H5MD 1.1 skeleton shared by checkpoints and snapshots: /h5md with
 * version {1, 1}, author (name from $USER, else "unknown"), creator
 * ("dustdemd", DUST_VERSION), modules/units (system "SI"), and
 * /particles/all/box with dimension 3 and open ("none") boundaries. */
int h5io_write_h5md(hid_t file, char *err, size_t errlen);

/* Whether a link at path exists (every intermediate group must exist). */
bool h5io_exists(hid_t file, const char *path);

/* The shape of the dataset at path: *rank and up to 2 dims.  -1 when it is
 * missing or not a dataset. */
int h5io_shape(hid_t file, const char *path, int *rank, uint64_t dims[2], char *err, size_t errlen);

/* Every check of h5io_read_array without reading: call it before
 * allocating the buffer of a dataset whose shape came from the file. */
int h5io_check_array(hid_t file, const char *path, h5io_type t, size_t rows, size_t cols, char *err, size_t errlen);

/* Reads the dataset at path into data, which holds rows x cols elements of
 * type t (cols 0: 1-D).  Refuses a missing dataset, another shape, another
 * type class or size, a dataset without fletcher32, and one that does not
 * store the bytes it declares: not chunked as h5io writes (chunks of whole
 * rows, at most H5IO_CHUNK_BYTES or one row), a filter other than
 * fletcher32, shuffle and deflate, a chunk missing, stored bytes beyond the
 * file's size, or fewer stored bytes than declared (over
 * H5IO_DEFLATE_MAX_RATIO when deflated). */
int h5io_read_array(hid_t file, const char *path, h5io_type t, size_t rows, size_t cols, void *data, char *err,
                    size_t errlen);

/* Reads a 1-D character dataset (h5io_write_text) into a malloc'd,
 * NUL-terminated buffer of at most max_len characters. */
int h5io_read_text(hid_t file, const char *path, size_t max_len, char **text, size_t *len, char *err, size_t errlen);

/* Reads a 1-D dataset of n fixed-length strings into out (n x width bytes,
 * each NUL-terminated; a longer stored string is refused). */
int h5io_read_strings(hid_t file, const char *path, size_t n, size_t width, char *out, char *err, size_t errlen);

/* Reads a string attribute (fixed or variable length) into buf. */
int h5io_read_attr_string(hid_t file, const char *path, const char *name, char *buf, size_t cap, char *err,
                          size_t errlen);

/* Reads an attribute of n values of type t (n == 1 also accepts a scalar
 * attribute); refuses another count or type class. */
int h5io_read_attr_numbers(hid_t file, const char *path, const char *name, h5io_type t, void *values, size_t n,
                           char *err, size_t errlen);

/* Reads an attribute of n fixed-length strings into out (n x width). */
int h5io_read_attr_strings(hid_t file, const char *path, const char *name, size_t n, size_t width, char *out,
                           char *err, size_t errlen);

#endif /* DAEMON_H5IO_H */
