/*
 * h5io.c -- checked HDF5 reads and writes with quiet errors (h5io.h).
 *
 * Layout: error rendering and set-up; type tables; writers (groups,
 * arrays, strings, attributes); readers (shape checks, arrays, text,
 * attributes).  Every function closes what it opened on every path; on a
 * failure the HDF5 error stack is rendered into the caller's message and
 * cleared.
 */
#define _POSIX_C_SOURCE 200809L

#include "h5io.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"

#if defined(__GNUC__)
#define H5IO_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define H5IO_PRINTF(a, b)
#endif

/* ------------------------------------------------------------ errors */

void h5io_init(void)
{
    H5open();
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

typedef struct walk_acc {
    char *buf;
    size_t cap, len;
    int count;
} walk_acc;

static herr_t walk_cb(unsigned n, const H5E_error2_t *e, void *data)
{
    (void)n;
    walk_acc *a = data;
    if (a->count >= 2 || e->desc == NULL || e->desc[0] == '\0')
        return 0;
    if (a->len + 4 >= a->cap)
        return 0;
    size_t start = a->len;
    int w = snprintf(a->buf + a->len, a->cap - a->len, "%s%s", a->count ? "; " : "", e->desc);
    if (w > 0)
        a->len += (size_t)w < a->cap - a->len ? (size_t)w : a->cap - a->len - 1;
    for (size_t i = start; i < a->len; i++) /* one line per message (the I/O errors hold newlines) */
        if (a->buf[i] == '\n' || a->buf[i] == '\r')
            a->buf[i] = ' ';
    a->count++;
    return 0;
}

void h5io_error_text(char *buf, size_t cap)
{
    if (cap == 0)
        return;
    buf[0] = '\0';
    walk_acc a = {buf, cap, 0, 0};
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, walk_cb, &a);
    H5Eclear2(H5E_DEFAULT);
    if (buf[0] == '\0')
        snprintf(buf, cap, "HDF5 error");
}

/* "<what>: <HDF5 error text>" into err; returns -1. */
static int fail_h5(char *err, size_t errlen, const char *fmt, ...) H5IO_PRINTF(3, 4);
static int fail_h5(char *err, size_t errlen, const char *fmt, ...)
{
    char h5[400];
    h5io_error_text(h5, sizeof h5);
    if (err != NULL && errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        int w = vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
        if (w >= 0 && (size_t)w < errlen)
            snprintf(err + w, errlen - (size_t)w, ": %s", h5);
    }
    return -1;
}

/* A message without HDF5 detail; returns -1. */
static int fail_msg(char *err, size_t errlen, const char *fmt, ...) H5IO_PRINTF(3, 4);
static int fail_msg(char *err, size_t errlen, const char *fmt, ...)
{
    H5Eclear2(H5E_DEFAULT);
    if (err != NULL && errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return -1;
}

hid_t h5io_fapl(void)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (fapl < 0)
        return fapl;
    if (H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18) < 0 ||
        H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0 ||
        /* advisory locks fail on file systems without flock (Lustre, NFS);
           the run directory has its own lock (files.h) */
        H5Pset_file_locking(fapl, 0, 1) < 0) {
        H5Pclose(fapl);
        return -1;
    }
    return fapl;
}

hid_t h5io_open_read(const char *path, char *why, size_t cap)
{
    hid_t fapl = h5io_fapl();
    hid_t f = fapl >= 0 ? H5Fopen(path, H5F_ACC_RDONLY, fapl) : -1;
    if (cap > 0)
        why[0] = '\0';
    if (f < 0)
        h5io_error_text(why, cap); /* before any other call clears the error stack */
    if (fapl >= 0)
        H5Pclose(fapl);
    return f;
}

hid_t h5io_create_in_memory(const char *name, size_t size_hint, char *err, size_t errlen)
{
    hid_t fapl = h5io_fapl();
    size_t increment = size_hint < ((size_t)1 << 20) ? ((size_t)1 << 20) : size_hint;
    hid_t f = -1;
    if (fapl >= 0 && H5Pset_fapl_core(fapl, increment, 0) >= 0)
        f = H5Fcreate(name, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    if (f < 0) {
        fail_h5(err, errlen, "cannot create %s in memory", name);
    }
    if (fapl >= 0)
        H5Pclose(fapl);
    return f;
}

hid_t h5io_open_image(const void *image, size_t len, const char *name, char *err, size_t errlen)
{
    if (image == NULL || len == 0) { /* the core driver would then read a file of that name from disk */
        fail_msg(err, errlen, "%s is empty", name);
        return -1;
    }
    hid_t fapl = h5io_fapl();
    hid_t f = -1;
    if (fapl >= 0 && H5Pset_fapl_core(fapl, (size_t)1 << 16, 0) >= 0 && H5Pset_file_image(fapl, (void *)image, len) >= 0)
        f = H5Fopen(name, H5F_ACC_RDONLY, fapl);
    char h5[400] = "";
    if (f < 0)
        h5io_error_text(h5, sizeof h5); /* before the clean-up clears the error stack */
    if (fapl >= 0)
        H5Pclose(fapl);
    if (f < 0)
        fail_msg(err, errlen, "%s does not open as HDF5 (truncated, torn or damaged): %s", name, h5);
    return f;
}

/* Bob Jenkins' lookup3 hashlittle (public domain), the checksum of HDF5's
 * version-2 metadata (HDF5 file format specification, "Checksum"). */
#define ROT32(x, k) (((x) << (k)) | ((x) >> (32 - (k))))
static uint32_t lookup3(const uint8_t *k, size_t length, uint32_t initval)
{
    uint32_t a, b, c;
    a = b = c = 0xdeadbeefu + (uint32_t)length + initval;
    while (length > 12) {
        a += k[0] + ((uint32_t)k[1] << 8) + ((uint32_t)k[2] << 16) + ((uint32_t)k[3] << 24);
        b += k[4] + ((uint32_t)k[5] << 8) + ((uint32_t)k[6] << 16) + ((uint32_t)k[7] << 24);
        c += k[8] + ((uint32_t)k[9] << 8) + ((uint32_t)k[10] << 16) + ((uint32_t)k[11] << 24);
        a -= c, a ^= ROT32(c, 4), c += b;
        b -= a, b ^= ROT32(a, 6), a += c;
        c -= b, c ^= ROT32(b, 8), b += a;
        a -= c, a ^= ROT32(c, 16), c += b;
        b -= a, b ^= ROT32(a, 19), a += c;
        c -= b, c ^= ROT32(b, 4), b += a;
        length -= 12;
        k += 12;
    }
    if (length == 0)
        return c;
    uint8_t t[12] = {0};
    memcpy(t, k, length);
    a += t[0] + ((uint32_t)t[1] << 8) + ((uint32_t)t[2] << 16) + ((uint32_t)t[3] << 24);
    b += t[4] + ((uint32_t)t[5] << 8) + ((uint32_t)t[6] << 16) + ((uint32_t)t[7] << 24);
    c += t[8] + ((uint32_t)t[9] << 8) + ((uint32_t)t[10] << 16) + ((uint32_t)t[11] << 24);
    c ^= b, c -= ROT32(b, 14);
    a ^= c, a -= ROT32(c, 11);
    b ^= a, b -= ROT32(a, 25);
    c ^= b, c -= ROT32(b, 16);
    a ^= c, a -= ROT32(c, 4);
    b ^= a, b -= ROT32(a, 14);
    c ^= b, c -= ROT32(b, 24);
    return c;
}

/* HDF5 1.10.8's H5Fget_file_image clears the superblock's file-consistency
 * flags (set while the file is open for writing) in the copy but leaves the
 * checksum computed with them, so a version-2 superblock fails its checksum
 * when the image is opened.  This recomputes it: superblock v2/v3 with
 * 8-byte offsets is 12 bytes of signature, versions, sizes and flags, four
 * 8-byte addresses, then the checksum over the 44 bytes before it. */
static void fix_superblock_checksum(uint8_t *img, size_t len)
{
    static const uint8_t sig[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
    if (len < 48 || memcmp(img, sig, 8) != 0 || (img[8] != 2 && img[8] != 3) || img[9] != 8)
        return;
    uint32_t c = lookup3(img, 44, 0);
    for (int i = 0; i < 4; i++)
        img[44 + i] = (uint8_t)(c >> (8 * i));
}

int h5io_close_to_image(hid_t file, void **image, size_t *len, char *err, size_t errlen)
{
    *image = NULL;
    *len = 0;
    int rc = 0;
    ssize_t size = H5Fflush(file, H5F_SCOPE_GLOBAL) >= 0 ? H5Fget_file_image(file, NULL, 0) : -1;
    void *buf = NULL;
    if (size <= 0)
        rc = fail_h5(err, errlen, "cannot get the file image");
    else if ((buf = malloc((size_t)size)) == NULL)
        rc = fail_msg(err, errlen, "out of memory for a file image of %lld bytes", (long long)size);
    else if (H5Fget_file_image(file, buf, (size_t)size) != size)
        rc = fail_h5(err, errlen, "cannot copy the file image");
    if (H5Fclose(file) < 0 && rc == 0)
        rc = fail_h5(err, errlen, "cannot close the in-memory file");
    if (rc != 0) {
        free(buf);
        return -1;
    }
    fix_superblock_checksum(buf, (size_t)size);
    *image = buf;
    *len = (size_t)size;
    return 0;
}

/* ------------------------------------------------------------- types */

static hid_t file_type(h5io_type t)
{
    switch (t) {
    case H5IO_F64:
        return H5T_IEEE_F64LE;
    case H5IO_I64:
        return H5T_STD_I64LE;
    case H5IO_I32:
        return H5T_STD_I32LE;
    case H5IO_U8:
        return H5T_STD_U8LE;
    case H5IO_U64:
        return H5T_STD_U64LE;
    }
    return -1;
}

static hid_t mem_type(h5io_type t)
{
    switch (t) {
    case H5IO_F64:
        return H5T_NATIVE_DOUBLE;
    case H5IO_I64:
        return H5T_NATIVE_INT64;
    case H5IO_I32:
        return H5T_NATIVE_INT32;
    case H5IO_U8:
        return H5T_NATIVE_UINT8;
    case H5IO_U64:
        return H5T_NATIVE_UINT64;
    }
    return -1;
}

static size_t type_size(h5io_type t)
{
    switch (t) {
    case H5IO_F64:
    case H5IO_I64:
    case H5IO_U64:
        return 8;
    case H5IO_I32:
        return 4;
    case H5IO_U8:
        return 1;
    }
    return 1;
}

static const char *type_name(h5io_type t)
{
    switch (t) {
    case H5IO_F64:
        return "float64";
    case H5IO_I64:
        return "int64";
    case H5IO_I32:
        return "int32";
    case H5IO_U8:
        return "uint8";
    case H5IO_U64:
        return "uint64";
    }
    return "?";
}

/* Whether a stored type matches t by class, size and sign. */
static bool type_matches(hid_t ftype, h5io_type t)
{
    H5T_class_t cls = H5Tget_class(ftype);
    size_t size = H5Tget_size(ftype);
    if (size != type_size(t))
        return false;
    if (t == H5IO_F64)
        return cls == H5T_FLOAT;
    if (cls != H5T_INTEGER)
        return false;
    H5T_sign_t sign = H5Tget_sign(ftype);
    return (t == H5IO_U8 || t == H5IO_U64) ? sign == H5T_SGN_NONE : sign == H5T_SGN_2;
}

/* Fixed-length NUL-terminated string type of width bytes. */
static hid_t string_type(size_t width)
{
    hid_t st = H5Tcopy(H5T_C_S1);
    if (st < 0)
        return st;
    if (H5Tset_size(st, width) < 0 || H5Tset_strpad(st, H5T_STR_NULLTERM) < 0 ||
        H5Tset_cset(st, H5T_CSET_ASCII) < 0) {
        H5Tclose(st);
        return -1;
    }
    return st;
}

/* Rows per chunk: at most H5IO_CHUNK_BYTES per chunk, rows split evenly. */
static hsize_t chunk_rows(size_t rows, size_t row_bytes)
{
    if (rows == 0)
        return 1;
    size_t max_rows = H5IO_CHUNK_BYTES / (row_bytes ? row_bytes : 1);
    if (max_rows < 1)
        max_rows = 1;
    size_t chunks = (rows + max_rows - 1) / max_rows;
    return (hsize_t)((rows + chunks - 1) / chunks);
}

/* ------------------------------------------------------------ writers */

int h5io_make_groups(hid_t file, const char *path, char *err, size_t errlen)
{
    char buf[256];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf || path[0] != '/')
        return fail_msg(err, errlen, "bad group path '%s'", path);
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (i < n && buf[i] != '/')
            continue;
        char saved = buf[i];
        buf[i] = '\0';
        htri_t ex = H5Lexists(file, buf, H5P_DEFAULT);
        if (ex < 0)
            return fail_h5(err, errlen, "cannot look up group %s", buf);
        if (ex == 0) {
            hid_t g = H5Gcreate2(file, buf, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
            if (g < 0)
                return fail_h5(err, errlen, "cannot create group %s", buf);
            H5Gclose(g);
        }
        buf[i] = saved;
    }
    return 0;
}

/* Creates a chunked, checksummed dataset; returns the dataset, or -1 with
 * the HDF5 error text in h5err (rendered before the clean-up calls, which
 * would clear the error stack). */
static hid_t create_dataset(hid_t file, const char *path, hid_t ftype, size_t rows, size_t cols, size_t elem_bytes,
                            bool compress, char *h5err, size_t cap)
{
    int rank = cols ? 2 : 1;
    hsize_t dims[2] = {rows, cols};
    hsize_t maxdims[2] = {rows ? (hsize_t)rows : H5S_UNLIMITED, cols};
    hsize_t chunk[2] = {chunk_rows(rows, elem_bytes * (cols ? cols : 1)), cols};
    hid_t space = H5Screate_simple(rank, dims, maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    hid_t ds = -1;
    if (space >= 0 && dcpl >= 0 && H5Pset_chunk(dcpl, rank, chunk) >= 0 &&
        (!compress || (H5Pset_shuffle(dcpl) >= 0 && H5Pset_deflate(dcpl, 1) >= 0)) &&
        H5Pset_fletcher32(dcpl) >= 0 && H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER) >= 0)
        ds = H5Dcreate2(file, path, ftype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (ds < 0)
        h5io_error_text(h5err, cap);
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (space >= 0)
        H5Sclose(space);
    return ds;
}

int h5io_write_array(hid_t file, const char *path, h5io_type t, size_t rows, size_t cols, const void *data,
                     bool compress, const char *unit, char *err, size_t errlen)
{
    char h5[400];
    hid_t ds = create_dataset(file, path, file_type(t), rows, cols, type_size(t), compress, h5, sizeof h5);
    if (ds < 0)
        return fail_msg(err, errlen, "cannot create dataset %s: %s", path, h5);
    if (rows > 0 && H5Dwrite(ds, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
        int rc = fail_h5(err, errlen, "cannot write dataset %s", path);
        H5Dclose(ds);
        return rc;
    }
    if (H5Dclose(ds) < 0)
        return fail_h5(err, errlen, "cannot close dataset %s", path);
    if (unit != NULL && unit[0] != '\0')
        return h5io_attr_string(file, path, "unit", unit, err, errlen);
    return 0;
}

int h5io_write_strings(hid_t file, const char *path, const char *const *strs, size_t n, size_t width, char *err,
                       size_t errlen)
{
    char *buf = calloc(n ? n : 1, width);
    if (buf == NULL)
        return fail_msg(err, errlen, "cannot write dataset %s: out of memory", path);
    for (size_t i = 0; i < n; i++) {
        size_t len = strlen(strs[i]);
        if (len + 1 > width) {
            free(buf);
            return fail_msg(err, errlen, "cannot write dataset %s: string %zu is longer than %zu bytes", path, i,
                            width - 1);
        }
        memcpy(buf + i * width, strs[i], len);
    }
    char h5[400] = "HDF5 error";
    hid_t st = string_type(width);
    hid_t ds = st >= 0 ? create_dataset(file, path, st, n, 0, width, false, h5, sizeof h5) : -1;
    int rc = 0;
    if (ds < 0)
        rc = fail_msg(err, errlen, "cannot create dataset %s: %s", path, h5);
    else if (n > 0 && H5Dwrite(ds, st, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        rc = fail_h5(err, errlen, "cannot write dataset %s", path);
    if (ds >= 0 && H5Dclose(ds) < 0 && rc == 0)
        rc = fail_h5(err, errlen, "cannot close dataset %s", path);
    if (st >= 0)
        H5Tclose(st);
    free(buf);
    return rc;
}

int h5io_write_text(hid_t file, const char *path, const char *text, size_t len, char *err, size_t errlen)
{
    const char *one[1] = {text};
    if (memchr(text, '\0', len) != NULL)
        return fail_msg(err, errlen, "cannot write dataset %s: the text holds a NUL byte", path);
    char *copy = malloc(len + 1);
    if (copy == NULL)
        return fail_msg(err, errlen, "cannot write dataset %s: out of memory", path);
    memcpy(copy, text, len);
    copy[len] = '\0';
    one[0] = copy;
    int rc = h5io_write_strings(file, path, one, 1, len + 1, err, errlen);
    free(copy);
    return rc;
}

/* Writes an attribute of type ftype / mtype and dataspace space. */
static int write_attr(hid_t file, const char *path, const char *name, hid_t ftype, hid_t mtype, hid_t space,
                      const void *data, char *err, size_t errlen)
{
    hid_t obj = H5Oopen(file, path, H5P_DEFAULT);
    if (obj < 0)
        return fail_h5(err, errlen, "cannot open %s for attribute %s", path, name);
    int rc = 0;
    hid_t a = H5Acreate2(obj, name, ftype, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0)
        rc = fail_h5(err, errlen, "cannot create attribute %s of %s", name, path);
    else if (H5Awrite(a, mtype, data) < 0)
        rc = fail_h5(err, errlen, "cannot write attribute %s of %s", name, path);
    if (a >= 0)
        H5Aclose(a);
    H5Oclose(obj);
    return rc;
}

int h5io_attr_string(hid_t file, const char *path, const char *name, const char *value, char *err, size_t errlen)
{
    hid_t st = string_type(strlen(value) + 1);
    hid_t space = H5Screate(H5S_SCALAR);
    int rc = st < 0 || space < 0 ? fail_h5(err, errlen, "cannot make attribute %s", name)
                                 : write_attr(file, path, name, st, st, space, value, err, errlen);
    if (space >= 0)
        H5Sclose(space);
    if (st >= 0)
        H5Tclose(st);
    return rc;
}

int h5io_attr_strings(hid_t file, const char *path, const char *name, const char *const *values, size_t n,
                      char *err, size_t errlen)
{
    size_t width = 1;
    for (size_t i = 0; i < n; i++)
        if (strlen(values[i]) + 1 > width)
            width = strlen(values[i]) + 1;
    char *buf = calloc(n ? n : 1, width);
    if (buf == NULL)
        return fail_msg(err, errlen, "cannot write attribute %s of %s: out of memory", name, path);
    for (size_t i = 0; i < n; i++)
        memcpy(buf + i * width, values[i], strlen(values[i]));
    hsize_t dims[1] = {n};
    hid_t st = string_type(width);
    hid_t space = H5Screate_simple(1, dims, NULL);
    int rc = st < 0 || space < 0 ? fail_h5(err, errlen, "cannot make attribute %s", name)
                                 : write_attr(file, path, name, st, st, space, buf, err, errlen);
    if (space >= 0)
        H5Sclose(space);
    if (st >= 0)
        H5Tclose(st);
    free(buf);
    return rc;
}

int h5io_attr_numbers(hid_t file, const char *path, const char *name, h5io_type t, const void *values, size_t n,
                      char *err, size_t errlen)
{
    hsize_t dims[1] = {n};
    hid_t space = n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, NULL);
    if (space < 0)
        return fail_h5(err, errlen, "cannot make attribute %s", name);
    int rc = write_attr(file, path, name, file_type(t), mem_type(t), space, values, err, errlen);
    H5Sclose(space);
    return rc;
}

int h5io_attr_reference(hid_t file, const char *path, const char *name, const char *target, char *err,
                        size_t errlen)
{
    hobj_ref_t ref;
    if (H5Rcreate(&ref, file, target, H5R_OBJECT, -1) < 0)
        return fail_h5(err, errlen, "cannot make a reference to %s", target);
    hid_t space = H5Screate(H5S_SCALAR);
    if (space < 0)
        return fail_h5(err, errlen, "cannot make attribute %s", name);
    int rc = write_attr(file, path, name, H5T_STD_REF_OBJ, H5T_STD_REF_OBJ, space, &ref, err, errlen);
    H5Sclose(space);
    return rc;
}

int h5io_write_h5md(hid_t file, char *err, size_t errlen)
{
    const int32_t version[2] = {1, 1}, units_version[2] = {1, 0}, dimension = 3;
    const char *const boundary[3] = {"none", "none", "none"};
    const char *user = getenv("USER");
    if (user == NULL || user[0] == '\0')
        user = getenv("LOGNAME");
    if (user == NULL || user[0] == '\0' || strlen(user) > 64)
        user = "unknown";
    if (h5io_make_groups(file, "/h5md/author", err, errlen) || h5io_make_groups(file, "/h5md/creator", err, errlen) ||
        h5io_make_groups(file, "/h5md/modules/units", err, errlen) ||
        h5io_make_groups(file, "/particles/all/box", err, errlen) ||
        h5io_attr_numbers(file, "/h5md", "version", H5IO_I32, version, 2, err, errlen) ||
        h5io_attr_string(file, "/h5md/author", "name", user, err, errlen) ||
        h5io_attr_string(file, "/h5md/creator", "name", "dustdemd", err, errlen) ||
        h5io_attr_string(file, "/h5md/creator", "version", DUST_VERSION, err, errlen) ||
        h5io_attr_string(file, "/h5md/modules/units", "system", "SI", err, errlen) ||
        h5io_attr_numbers(file, "/h5md/modules/units", "version", H5IO_I32, units_version, 2, err, errlen) ||
        h5io_attr_numbers(file, "/particles/all/box", "dimension", H5IO_I32, &dimension, 0, err, errlen) ||
        h5io_attr_strings(file, "/particles/all/box", "boundary", boundary, 3, err, errlen))
        return -1;
    return 0;
}

/* ------------------------------------------------------------ readers */

bool h5io_exists(hid_t file, const char *path)
{
    char buf[256];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf || path[0] != '/')
        return false;
    if (n == 1)
        return true;
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (i < n && buf[i] != '/')
            continue;
        char saved = buf[i];
        buf[i] = '\0';
        htri_t ex = H5Lexists(file, buf, H5P_DEFAULT);
        if (ex <= 0) {
            H5Eclear2(H5E_DEFAULT);
            return false;
        }
        buf[i] = saved;
    }
    return true;
}

/* Opens the dataset at path, with a message naming it when missing. */
static hid_t open_dataset(hid_t file, const char *path, char *err, size_t errlen)
{
    if (!h5io_exists(file, path)) {
        fail_msg(err, errlen, "dataset %s is missing", path);
        return -1;
    }
    hid_t ds = H5Dopen2(file, path, H5P_DEFAULT);
    if (ds < 0)
        fail_h5(err, errlen, "cannot open dataset %s", path);
    return ds;
}

int h5io_shape(hid_t file, const char *path, int *rank, uint64_t dims[2], char *err, size_t errlen)
{
    hid_t ds = open_dataset(file, path, err, errlen);
    if (ds < 0)
        return -1;
    hid_t space = H5Dget_space(ds);
    int r = space >= 0 ? H5Sget_simple_extent_ndims(space) : -1;
    hsize_t d[H5S_MAX_RANK];
    int rc = 0;
    if (r < 0 || r > 2 || H5Sget_simple_extent_dims(space, d, NULL) < 0) {
        rc = r > 2 ? fail_msg(err, errlen, "dataset %s has rank %d, expected at most 2", path, r)
                   : fail_h5(err, errlen, "cannot read the shape of dataset %s", path);
    } else {
        *rank = r;
        dims[0] = r > 0 ? d[0] : 1;
        dims[1] = r > 1 ? d[1] : 0;
    }
    if (space >= 0)
        H5Sclose(space);
    H5Dclose(ds);
    return rc;
}

/* Checks rank and dims of an open dataset against rows x cols. */
static int check_shape(hid_t ds, const char *path, size_t rows, size_t cols, char *err, size_t errlen)
{
    hid_t space = H5Dget_space(ds);
    if (space < 0)
        return fail_h5(err, errlen, "cannot read the shape of dataset %s", path);
    int want_rank = cols ? 2 : 1;
    int r = H5Sget_simple_extent_ndims(space);
    hsize_t d[H5S_MAX_RANK] = {0};
    int rc = 0;
    if (r < 0 || H5Sget_simple_extent_dims(space, d, NULL) < 0)
        rc = fail_h5(err, errlen, "cannot read the shape of dataset %s", path);
    else if (r != want_rank || d[0] != rows || (cols && d[1] != cols)) {
        char got[64], want[64];
        if (r == 1)
            snprintf(got, sizeof got, "(%llu)", (unsigned long long)d[0]);
        else if (r == 2)
            snprintf(got, sizeof got, "(%llu, %llu)", (unsigned long long)d[0], (unsigned long long)d[1]);
        else
            snprintf(got, sizeof got, "rank %d", r);
        if (cols)
            snprintf(want, sizeof want, "(%zu, %zu)", rows, cols);
        else
            snprintf(want, sizeof want, "(%zu)", rows);
        rc = fail_msg(err, errlen, "dataset %s has shape %s, expected %s", path, got, want);
    }
    H5Sclose(space);
    return rc;
}

/* The layout, filters and stored bytes of an open dataset of rows rows of
 * row_bytes bytes each, checked against what this module writes and
 * against what the file holds, before anything of that size is allocated
 * (a crafted file may declare any shape and store nothing):
 *   - chunked, with chunks of whole rows (cols columns; 0: 1-D) of at
 *     most H5IO_CHUNK_BYTES (or one row, when a row is larger), never more
 *     rows than the dataset;
 *   - filters fletcher32 (required), shuffle and deflate only;
 *   - every chunk stored (a missing chunk would read as fill values);
 *   - the stored bytes within the file, and, without deflate, at least the
 *     declared bytes; with deflate, at least the declared bytes divided by
 *     H5IO_DEFLATE_MAX_RATIO (no deflate stream expands more).
 * The products are overflow-checked. */
static int check_stored(hid_t ds, const char *path, uint64_t rows, size_t cols, uint64_t row_bytes, char *err,
                        size_t errlen)
{
    uint64_t declared = 0;
    if (__builtin_mul_overflow(rows, row_bytes, &declared))
        return fail_msg(err, errlen, "dataset %s declares %llu rows of %llu bytes: more than 2^64 bytes", path,
                        (unsigned long long)rows, (unsigned long long)row_bytes);
    hid_t dcpl = H5Dget_create_plist(ds);
    if (dcpl < 0)
        return fail_h5(err, errlen, "cannot read the layout of dataset %s", path);
    int rc = 0;
    hsize_t cdims[H5S_MAX_RANK] = {0};
    int crank = H5Pget_layout(dcpl) == H5D_CHUNKED ? H5Pget_chunk(dcpl, H5S_MAX_RANK, cdims) : -1;
    uint64_t chunk_bytes = 0, max_chunk = row_bytes > H5IO_CHUNK_BYTES ? row_bytes : H5IO_CHUNK_BYTES;
    if (crank < 1 || cdims[0] < 1)
        rc = fail_msg(err, errlen, "dataset %s is not chunked (dustdem writes every dataset chunked)", path);
    else if (crank != (cols ? 2 : 1) || (cols && cdims[1] != cols))
        rc = fail_msg(err, errlen, "dataset %s has chunks of another shape than whole rows", path);
    else if (__builtin_mul_overflow((uint64_t)cdims[0], row_bytes, &chunk_bytes) || chunk_bytes > max_chunk ||
             (rows > 0 && cdims[0] > rows))
        rc = fail_msg(err, errlen, "dataset %s has chunks of %llu rows, more than it or dustdem writes", path,
                      (unsigned long long)cdims[0]);
    bool fletcher = false, deflate = false;
    int nf = rc == 0 ? H5Pget_nfilters(dcpl) : 0;
    if (nf < 0)
        rc = fail_h5(err, errlen, "cannot read the filters of dataset %s", path);
    for (int i = 0; rc == 0 && i < nf; i++) {
        unsigned flags = 0, conf = 0;
        size_t nelem = 0;
        H5Z_filter_t id = H5Pget_filter2(dcpl, (unsigned)i, &flags, &nelem, NULL, 0, NULL, &conf);
        if (id == H5Z_FILTER_FLETCHER32)
            fletcher = true;
        else if (id == H5Z_FILTER_DEFLATE)
            deflate = true;
        else if (id != H5Z_FILTER_SHUFFLE)
            rc = fail_msg(err, errlen, "dataset %s uses filter %d, which dustdem does not write", path, (int)id);
    }
    H5Pclose(dcpl);
    H5Eclear2(H5E_DEFAULT);
    if (rc == 0 && !fletcher)
        return fail_msg(err, errlen, "dataset %s has no fletcher32 checksum", path);
    if (rc != 0)
        return rc;

    uint64_t want_chunks = rows == 0 ? 0 : (rows - 1) / cdims[0] + 1;
    hsize_t nchunks = 0;
    hid_t space = H5Dget_space(ds);
    herr_t cst = space >= 0 ? H5Dget_num_chunks(ds, space, &nchunks) : -1;
    if (space >= 0)
        H5Sclose(space);
    if (cst < 0)
        return fail_h5(err, errlen, "cannot count the chunks of dataset %s", path);
    if (nchunks != want_chunks)
        return fail_msg(err, errlen, "dataset %s stores %llu chunks of the %llu its shape needs (data missing)", path,
                        (unsigned long long)nchunks, (unsigned long long)want_chunks);
    hid_t file = H5Iget_file_id(ds);
    hsize_t file_bytes = 0;
    herr_t fst = file >= 0 ? H5Fget_filesize(file, &file_bytes) : -1;
    if (file >= 0)
        H5Fclose(file);
    if (fst < 0)
        return fail_h5(err, errlen, "cannot read the size of the file of dataset %s", path);
    uint64_t stored = H5Dget_storage_size(ds);
    H5Eclear2(H5E_DEFAULT);
    if (stored > file_bytes)
        return fail_msg(err, errlen, "dataset %s claims %llu stored bytes in a file of %llu", path,
                        (unsigned long long)stored, (unsigned long long)file_bytes);
    if (deflate ? declared / H5IO_DEFLATE_MAX_RATIO > stored : declared > stored)
        return fail_msg(err, errlen, "dataset %s declares %llu bytes (%llu rows) but stores %llu%s (data missing)",
                        path, (unsigned long long)declared, (unsigned long long)rows, (unsigned long long)stored,
                        deflate ? ", too few for deflate" : "");
    return 0;
}

/* Shape, type, layout, filters and stored bytes of an open dataset. */
static int check_array(hid_t ds, const char *path, h5io_type t, size_t rows, size_t cols, char *err, size_t errlen)
{
    int rc = check_shape(ds, path, rows, cols, err, errlen);
    if (rc == 0) {
        hid_t ft = H5Dget_type(ds);
        if (ft < 0)
            rc = fail_h5(err, errlen, "cannot read the type of dataset %s", path);
        else if (!type_matches(ft, t))
            rc = fail_msg(err, errlen, "dataset %s is not of type %s", path, type_name(t));
        if (ft >= 0)
            H5Tclose(ft);
    }
    uint64_t row_bytes = (uint64_t)type_size(t) * (cols ? (uint64_t)cols : 1u);
    if (rc == 0 && cols != 0 && row_bytes / cols != type_size(t))
        rc = fail_msg(err, errlen, "dataset %s: rows of %zu columns are too large", path, cols);
    if (rc == 0)
        rc = check_stored(ds, path, rows, cols, row_bytes, err, errlen);
    return rc;
}

int h5io_check_array(hid_t file, const char *path, h5io_type t, size_t rows, size_t cols, char *err, size_t errlen)
{
    hid_t ds = open_dataset(file, path, err, errlen);
    if (ds < 0)
        return -1;
    int rc = check_array(ds, path, t, rows, cols, err, errlen);
    H5Dclose(ds);
    return rc;
}

int h5io_read_array(hid_t file, const char *path, h5io_type t, size_t rows, size_t cols, void *data, char *err,
                    size_t errlen)
{
    hid_t ds = open_dataset(file, path, err, errlen);
    if (ds < 0)
        return -1;
    int rc = check_array(ds, path, t, rows, cols, err, errlen);
    if (rc == 0 && rows > 0 && H5Dread(ds, mem_type(t), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
        rc = fail_h5(err, errlen, "dataset %s cannot be read (damaged: checksum or structure)", path);
    H5Dclose(ds);
    return rc;
}

/* Checks that an open string dataset holds n fixed-length strings of at
 * most max_width bytes; returns the stored width or 0 with a message. */
static size_t string_dataset_width(hid_t ds, const char *path, size_t n, size_t max_width, char *err, size_t errlen)
{
    if (check_shape(ds, path, n, 0, err, errlen) != 0)
        return 0;
    hid_t ft = H5Dget_type(ds);
    if (ft < 0) {
        fail_h5(err, errlen, "cannot read the type of dataset %s", path);
        return 0;
    }
    size_t w = 0;
    if (H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) != 0)
        fail_msg(err, errlen, "dataset %s is not of fixed-length strings", path);
    else if (H5Tget_size(ft) > max_width)
        fail_msg(err, errlen, "dataset %s holds strings of %zu bytes, more than %zu", path, H5Tget_size(ft),
                 max_width);
    else
        w = H5Tget_size(ft);
    H5Tclose(ft);
    if (w > 0 && check_stored(ds, path, n, 0, w, err, errlen) != 0)
        return 0;
    return w;
}

int h5io_read_text(hid_t file, const char *path, size_t max_len, char **text, size_t *len, char *err, size_t errlen)
{
    *text = NULL;
    *len = 0;
    hid_t ds = open_dataset(file, path, err, errlen);
    if (ds < 0)
        return -1;
    size_t w = string_dataset_width(ds, path, 1, max_len + 1, err, errlen);
    int rc = w == 0 ? -1 : 0;
    char *buf = NULL;
    if (rc == 0 && (buf = calloc(1, w + 1)) == NULL)
        rc = fail_msg(err, errlen, "cannot read dataset %s: out of memory", path);
    hid_t mt = rc == 0 ? string_type(w) : -1;
    if (rc == 0 && (mt < 0 || H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0))
        rc = fail_h5(err, errlen, "dataset %s cannot be read (damaged: checksum or structure)", path);
    if (mt >= 0)
        H5Tclose(mt);
    H5Dclose(ds);
    if (rc != 0) {
        free(buf);
        return rc;
    }
    *text = buf;
    *len = strlen(buf);
    return 0;
}

int h5io_read_strings(hid_t file, const char *path, size_t n, size_t width, char *out, char *err, size_t errlen)
{
    hid_t ds = open_dataset(file, path, err, errlen);
    if (ds < 0)
        return -1;
    size_t w = string_dataset_width(ds, path, n, width, err, errlen);
    int rc = w == 0 ? -1 : 0;
    char *buf = NULL;
    if (rc == 0 && (buf = calloc(n ? n : 1, w)) == NULL)
        rc = fail_msg(err, errlen, "cannot read dataset %s: out of memory", path);
    hid_t mt = rc == 0 ? string_type(w) : -1;
    if (rc == 0 && n > 0 && (mt < 0 || H5Dread(ds, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0))
        rc = fail_h5(err, errlen, "dataset %s cannot be read (damaged: checksum or structure)", path);
    if (mt >= 0)
        H5Tclose(mt);
    H5Dclose(ds);
    if (rc == 0) {
        memset(out, 0, n * width);
        for (size_t i = 0; i < n; i++) {
            const char *s = buf + i * w;
            size_t len = strnlen(s, w);
            if (len >= width) {
                rc = fail_msg(err, errlen, "dataset %s: string %zu is longer than %zu bytes", path, i, width - 1);
                break;
            }
            memcpy(out + i * width, s, len);
        }
    }
    free(buf);
    return rc;
}

/* Opens attribute name of the object at path. */
static hid_t open_attr(hid_t file, const char *path, const char *name, char *err, size_t errlen)
{
    if (!h5io_exists(file, path)) {
        fail_msg(err, errlen, "%s is missing (looking for its attribute %s)", path, name);
        return -1;
    }
    htri_t ex = H5Aexists_by_name(file, path, name, H5P_DEFAULT);
    if (ex <= 0) {
        if (ex < 0)
            fail_h5(err, errlen, "cannot look up attribute %s of %s", name, path);
        else
            fail_msg(err, errlen, "attribute %s of %s is missing", name, path);
        return -1;
    }
    hid_t a = H5Aopen_by_name(file, path, name, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0)
        fail_h5(err, errlen, "cannot open attribute %s of %s", name, path);
    return a;
}

static hssize_t attr_points(hid_t a)
{
    hid_t space = H5Aget_space(a);
    if (space < 0)
        return -1;
    hssize_t np = H5Sget_simple_extent_npoints(space);
    H5Sclose(space);
    return np;
}

int h5io_read_attr_string(hid_t file, const char *path, const char *name, char *buf, size_t cap, char *err,
                          size_t errlen)
{
    hid_t a = open_attr(file, path, name, err, errlen);
    if (a < 0)
        return -1;
    int rc = 0;
    hid_t ft = H5Aget_type(a);
    if (ft < 0 || H5Tget_class(ft) != H5T_STRING || attr_points(a) != 1) {
        rc = fail_msg(err, errlen, "attribute %s of %s is not a string", name, path);
    } else if (H5Tis_variable_str(ft) > 0) {
        hid_t mt = H5Tcopy(H5T_C_S1);
        char *s = NULL;
        if (mt < 0 || H5Tset_size(mt, H5T_VARIABLE) < 0 || H5Aread(a, mt, &s) < 0)
            rc = fail_h5(err, errlen, "cannot read attribute %s of %s", name, path);
        else
            snprintf(buf, cap, "%s", s ? s : "");
        if (s)
            H5free_memory(s);
        if (mt >= 0)
            H5Tclose(mt);
    } else if (H5Tget_size(ft) > H5IO_ATTR_MAX_BYTES) {
        rc = fail_msg(err, errlen, "attribute %s of %s is a string of %zu bytes, more than %u", name, path,
                      H5Tget_size(ft), (unsigned)H5IO_ATTR_MAX_BYTES);
    } else {
        size_t w = H5Tget_size(ft);
        char *tmp = calloc(1, w + 1);
        hid_t mt = string_type(w);
        if (tmp == NULL || mt < 0 || H5Aread(a, mt, tmp) < 0)
            rc = fail_h5(err, errlen, "cannot read attribute %s of %s", name, path);
        else
            snprintf(buf, cap, "%s", tmp);
        if (mt >= 0)
            H5Tclose(mt);
        free(tmp);
    }
    if (ft >= 0)
        H5Tclose(ft);
    H5Aclose(a);
    return rc;
}

int h5io_read_attr_numbers(hid_t file, const char *path, const char *name, h5io_type t, void *values, size_t n,
                           char *err, size_t errlen)
{
    hid_t a = open_attr(file, path, name, err, errlen);
    if (a < 0)
        return -1;
    int rc = 0;
    hid_t ft = H5Aget_type(a);
    hssize_t np = attr_points(a);
    if (ft < 0 || !type_matches(ft, t))
        rc = fail_msg(err, errlen, "attribute %s of %s is not of type %s", name, path, type_name(t));
    else if (np != (hssize_t)n)
        rc = fail_msg(err, errlen, "attribute %s of %s holds %lld values, expected %zu", name, path, (long long)np, n);
    else if (H5Aread(a, mem_type(t), values) < 0)
        rc = fail_h5(err, errlen, "cannot read attribute %s of %s", name, path);
    if (ft >= 0)
        H5Tclose(ft);
    H5Aclose(a);
    return rc;
}

int h5io_read_attr_strings(hid_t file, const char *path, const char *name, size_t n, size_t width, char *out,
                           char *err, size_t errlen)
{
    hid_t a = open_attr(file, path, name, err, errlen);
    if (a < 0)
        return -1;
    int rc = 0;
    hid_t ft = H5Aget_type(a);
    size_t w = ft >= 0 ? H5Tget_size(ft) : 0;
    char *buf = NULL;
    hid_t mt = -1;
    if (ft < 0 || H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) != 0 || attr_points(a) != (hssize_t)n)
        rc = fail_msg(err, errlen, "attribute %s of %s is not %zu fixed-length strings", name, path, n);
    else if (w == 0 || w > H5IO_ATTR_MAX_BYTES || n > H5IO_ATTR_MAX_BYTES / w)
        rc = fail_msg(err, errlen, "attribute %s of %s holds %zu strings of %zu bytes, more than %u bytes", name, path,
                      n, w, (unsigned)H5IO_ATTR_MAX_BYTES);
    else if ((buf = calloc(n ? n : 1, w)) == NULL)
        rc = fail_msg(err, errlen, "cannot read attribute %s of %s: out of memory", name, path);
    else if ((mt = string_type(w)) < 0 || H5Aread(a, mt, buf) < 0)
        rc = fail_h5(err, errlen, "cannot read attribute %s of %s", name, path);
    if (rc == 0) {
        memset(out, 0, n * width);
        for (size_t i = 0; i < n; i++) {
            size_t len = strnlen(buf + i * w, w);
            if (len >= width) {
                rc = fail_msg(err, errlen, "attribute %s of %s: string %zu is too long", name, path, i);
                break;
            }
            memcpy(out + i * width, buf + i * w, len);
        }
    }
    if (mt >= 0)
        H5Tclose(mt);
    if (ft >= 0)
        H5Tclose(ft);
    free(buf);
    H5Aclose(a);
    return rc;
}
