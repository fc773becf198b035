/*
 * ckpt_tool.c -- a test helper that damages checkpoint files in precise
 * ways and checks XDMF sidecars (the shell tests of tests/checkpoint/ drive
 * it; it is not installed).
 *
 *   ckpt_tool flip-chunk FILE DATASET    flip one byte in the middle of the
 *                                        dataset's first stored chunk (its
 *                                        file address from H5Dget_chunk_info)
 *   ckpt_tool delete FILE PATH           unlink an object (a missing dataset)
 *   ckpt_tool set-i32 FILE OBJ ATTR V1 [V2]   replace an int32 attribute
 *   ckpt_tool set-str FILE OBJ ATTR TEXT      replace a string attribute
 *   ckpt_tool set-column FILE DATASET COLUMN V
 *                                        set one named column (the
 *                                        `columns` attribute) of an int64
 *                                        column dataset such as
 *                                        /dustdem/restart/integers to V
 *                                        (decimal, or 2^K), checksums and
 *                                        filters as written
 *   ckpt_tool empty-dataset FILE PATH D0 [D1]
 *                                        replace a dataset by one of the
 *                                        same type, filters and attributes
 *                                        declaring shape (D0[, D1]) (each
 *                                        decimal or 2^K) but storing no
 *                                        data: a crafted file whose shape
 *                                        lies about its bytes
 *   ckpt_tool xdmf-check FILE.xmf        every <DataItem> names an HDF5
 *                                        dataset that exists, relative to the
 *                                        .xmf, with the stated Dimensions;
 *                                        prints the number of grids and items
 *
 * Exit status 0 on success, 1 on failure (with a message on stderr).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <hdf5.h>

static int die(const char *what)
{
    fprintf(stderr, "ckpt_tool: %s\n", what);
    return 1;
}

static int flip_chunk(const char *file, const char *dataset)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        return die("cannot open the file");
    hid_t ds = H5Dopen2(f, dataset, H5P_DEFAULT);
    if (ds < 0) {
        H5Fclose(f);
        return die("cannot open the dataset");
    }
    hsize_t offset[2];
    unsigned mask = 0;
    haddr_t addr = 0;
    hsize_t size = 0;
    hid_t space = H5Dget_space(ds);
    herr_t st = H5Dget_chunk_info(ds, space, 0, offset, &mask, &addr, &size);
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(f);
    if (st < 0 || size == 0)
        return die("no stored chunk");
    int fd = open(file, O_RDWR);
    if (fd < 0)
        return die("cannot open the file for writing");
    off_t at = (off_t)(addr + size / 2);
    unsigned char b;
    if (pread(fd, &b, 1, at) != 1) {
        close(fd);
        return die("cannot read the byte");
    }
    b ^= 0x5a;
    int rc = pwrite(fd, &b, 1, at) == 1 ? 0 : die("cannot write the byte");
    close(fd);
    if (rc == 0)
        printf("flipped byte %lld of %s (chunk at %llu, %llu bytes)\n", (long long)at, dataset,
               (unsigned long long)addr, (unsigned long long)size);
    return rc;
}

static int delete_object(const char *file, const char *path)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return die("cannot open the file");
    int rc = H5Ldelete(f, path, H5P_DEFAULT) < 0 ? die("cannot delete") : 0;
    H5Fclose(f);
    return rc;
}

static int set_attr(const char *file, const char *obj, const char *name, hid_t type, hid_t space, const void *v)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return die("cannot open the file");
    hid_t o = H5Oopen(f, obj, H5P_DEFAULT);
    int rc = 1;
    if (o >= 0) {
        if (H5Aexists(o, name) > 0)
            H5Adelete(o, name);
        hid_t a = H5Acreate2(o, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
        if (a >= 0 && H5Awrite(a, type, v) >= 0)
            rc = 0;
        if (a >= 0)
            H5Aclose(a);
        H5Oclose(o);
    }
    H5Fclose(f);
    return rc ? die("cannot set the attribute") : 0;
}

/* "123" or "2^K". */
static unsigned long long parse_count(const char *s)
{
    if (s[0] == '2' && s[1] == '^')
        return 1ull << strtoul(s + 2, NULL, 10);
    return strtoull(s, NULL, 10);
}

static int set_column(const char *file, const char *dataset, const char *column, const char *value)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return die("cannot open the file");
    int rc = 1;
    hid_t ds = H5Dopen2(f, dataset, H5P_DEFAULT);
    hid_t a = ds >= 0 ? H5Aopen(ds, "columns", H5P_DEFAULT) : -1;
    hid_t at = a >= 0 ? H5Aget_type(a) : -1;
    hid_t sp = ds >= 0 ? H5Dget_space(ds) : -1;
    hssize_t n = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : -1;
    size_t w = at >= 0 ? H5Tget_size(at) : 0;
    char *names = n > 0 && w > 0 ? calloc((size_t)n, w) : NULL;
    long long *v = n > 0 ? calloc((size_t)n, sizeof *v) : NULL;
    if (names != NULL && v != NULL && H5Aread(a, at, names) >= 0 &&
        H5Dread(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0) {
        for (hssize_t c = 0; c < n; c++) {
            if (strncmp(names + (size_t)c * w, column, w) == 0 && strlen(column) < w) {
                v[c] = (long long)parse_count(value);
                rc = H5Dwrite(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0;
                break;
            }
        }
    }
    free(names);
    free(v);
    if (sp >= 0)
        H5Sclose(sp);
    if (at >= 0)
        H5Tclose(at);
    if (a >= 0)
        H5Aclose(a);
    if (ds >= 0)
        H5Dclose(ds);
    H5Fclose(f);
    return rc ? die("cannot set the column") : 0;
}

/* Copies every attribute of src onto dst. */
static herr_t copy_attr(hid_t src, const char *name, const H5A_info_t *info, void *dst_p)
{
    (void)info;
    hid_t dst = *(hid_t *)dst_p;
    hid_t a = H5Aopen(src, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
    size_t bytes = H5Tget_size(t) * (size_t)H5Sget_simple_extent_npoints(sp);
    void *buf = calloc(1, bytes ? bytes : 1);
    hid_t b = H5Acreate2(dst, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t rc = buf != NULL && H5Aread(a, t, buf) >= 0 && b >= 0 && H5Awrite(b, t, buf) >= 0 ? 0 : -1;
    free(buf);
    if (b >= 0)
        H5Aclose(b);
    H5Tclose(t);
    H5Sclose(sp);
    H5Aclose(a);
    return rc;
}

static int empty_dataset(const char *file, const char *path, int rank, const char *const *dims_text)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0)
        return die("cannot open the file");
    hid_t old = H5Dopen2(f, path, H5P_DEFAULT);
    if (old < 0) {
        H5Fclose(f);
        return die("cannot open the dataset");
    }
    hid_t type = H5Dget_type(old), dcpl = H5Dget_create_plist(old);
    hsize_t dims[2] = {parse_count(dims_text[0]), rank > 1 ? parse_count(dims_text[1]) : 1};
    /* chunks as the writer makes them (h5io.c chunk_rows) */
    hsize_t row = H5Tget_size(type) * (rank > 1 ? dims[1] : 1);
    hsize_t max_rows = (768u * 1024u) / (row ? row : 1);
    if (max_rows < 1)
        max_rows = 1;
    hsize_t chunks = dims[0] ? (dims[0] + max_rows - 1) / max_rows : 1;
    hsize_t cdims[2] = {dims[0] ? (dims[0] + chunks - 1) / chunks : 1, dims[1]};
    H5Pset_chunk(dcpl, rank, cdims);
    /* the default fill time: a read of the missing chunks writes fill
       values into the reader's buffer (the writer's NEVER would not) */
    H5Pset_fill_time(dcpl, H5D_FILL_TIME_IFSET);
    char tmp[300];
    snprintf(tmp, sizeof tmp, "%s.crafted", path);
    hid_t sp = H5Screate_simple(rank, dims, NULL);
    hid_t nw = H5Dcreate2(f, tmp, type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    int rc = nw < 0 || H5Aiterate2(old, H5_INDEX_NAME, H5_ITER_INC, NULL, copy_attr, &nw) < 0;
    if (nw >= 0)
        H5Dclose(nw);
    H5Sclose(sp);
    H5Pclose(dcpl);
    H5Tclose(type);
    H5Dclose(old);
    if (rc == 0)
        rc = H5Ldelete(f, path, H5P_DEFAULT) < 0 || H5Lmove(f, tmp, f, path, H5P_DEFAULT, H5P_DEFAULT) < 0;
    H5Fclose(f);
    return rc ? die("cannot replace the dataset") : 0;
}

/* Reads the value of attribute `key` in the tag text [tag, end). */
static int tag_attr(const char *tag, const char *end, const char *key, char *out, size_t cap)
{
    char pat[64];
    snprintf(pat, sizeof pat, " %s=\"", key);
    const char *p = strstr(tag, pat);
    if (p == NULL || p >= end)
        return -1;
    p += strlen(pat);
    const char *q = strchr(p, '"');
    if (q == NULL || q >= end || (size_t)(q - p) >= cap)
        return -1;
    memcpy(out, p, (size_t)(q - p));
    out[q - p] = '\0';
    return 0;
}

static int xdmf_check(const char *xmf)
{
    FILE *fp = fopen(xmf, "rb");
    if (fp == NULL)
        return die("cannot open the .xmf");
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *text = malloc((size_t)len + 1);
    if (text == NULL || fread(text, 1, (size_t)len, fp) != (size_t)len) {
        fclose(fp);
        free(text);
        return die("cannot read the .xmf");
    }
    fclose(fp);
    text[len] = '\0';
    char base[4096];
    snprintf(base, sizeof base, "%s", xmf);
    char *slash = strrchr(base, '/');
    if (slash)
        slash[1] = '\0';
    else
        base[0] = '\0';

    int grids = 0, items = 0, rc = 0;
    for (const char *g = strstr(text, "<Time "); g; g = strstr(g + 1, "<Time "))
        grids++;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    for (const char *p = strstr(text, "<DataItem"); p && rc == 0; p = strstr(p + 1, "<DataItem")) {
        const char *gt = strchr(p, '>');
        const char *close = gt ? strstr(gt, "</DataItem>") : NULL;
        char dims[64], ref[1024];
        if (close == NULL || tag_attr(p, gt, "Dimensions", dims, sizeof dims) != 0 ||
            (size_t)(close - gt - 1) >= sizeof ref) {
            rc = die("malformed DataItem");
            break;
        }
        memcpy(ref, gt + 1, (size_t)(close - gt - 1));
        ref[close - gt - 1] = '\0';
        char *colon = strchr(ref, ':');
        if (colon == NULL) {
            rc = die("DataItem without file:path");
            break;
        }
        *colon = '\0';
        char path[8192];
        snprintf(path, sizeof path, "%s%s", base, ref);
        unsigned long long want[2] = {0, 0}, got[2] = {0, 0};
        int want_rank = sscanf(dims, "%llu %llu", &want[0], &want[1]);
        hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
        hid_t ds = f >= 0 ? H5Dopen2(f, colon + 1, H5P_DEFAULT) : -1;
        hid_t sp = ds >= 0 ? H5Dget_space(ds) : -1;
        int rank = sp >= 0 ? H5Sget_simple_extent_ndims(sp) : -1;
        hsize_t d[8] = {0};
        if (sp >= 0)
            H5Sget_simple_extent_dims(sp, d, NULL);
        got[0] = d[0];
        got[1] = d[1];
        if (sp >= 0)
            H5Sclose(sp);
        if (ds >= 0)
            H5Dclose(ds);
        if (f >= 0)
            H5Fclose(f);
        if (ds < 0) {
            fprintf(stderr, "ckpt_tool: %s:%s does not exist\n", path, colon + 1);
            rc = 1;
        } else if (rank != want_rank || got[0] != want[0] || (rank == 2 && got[1] != want[1])) {
            fprintf(stderr, "ckpt_tool: %s:%s has rank %d dims %llu %llu, the .xmf says %s\n", path, colon + 1, rank,
                    got[0], got[1], dims);
            rc = 1;
        }
        items++;
    }
    free(text);
    if (rc == 0)
        printf("%d grids, %d data items, all present with their shapes\n", grids, items);
    return rc;
}

int main(int argc, char **argv)
{
    if (argc >= 4 && strcmp(argv[1], "flip-chunk") == 0)
        return flip_chunk(argv[2], argv[3]);
    if (argc == 4 && strcmp(argv[1], "delete") == 0)
        return delete_object(argv[2], argv[3]);
    if ((argc == 6 || argc == 7) && strcmp(argv[1], "set-i32") == 0) {
        int32_t v[2] = {(int32_t)atoi(argv[5]), argc == 7 ? (int32_t)atoi(argv[6]) : 0};
        hsize_t n = argc == 7 ? 2 : 1;
        hid_t sp = H5Screate_simple(1, &n, NULL);
        int rc = set_attr(argv[2], argv[3], argv[4], H5T_NATIVE_INT32, sp, v);
        H5Sclose(sp);
        return rc;
    }
    if (argc == 6 && strcmp(argv[1], "set-str") == 0) {
        hid_t t = H5Tcopy(H5T_C_S1);
        H5Tset_size(t, strlen(argv[5]) + 1);
        hid_t sp = H5Screate(H5S_SCALAR);
        int rc = set_attr(argv[2], argv[3], argv[4], t, sp, argv[5]);
        H5Sclose(sp);
        H5Tclose(t);
        return rc;
    }
    if (argc == 6 && strcmp(argv[1], "set-column") == 0)
        return set_column(argv[2], argv[3], argv[4], argv[5]);
    if ((argc == 5 || argc == 6) && strcmp(argv[1], "empty-dataset") == 0)
        return empty_dataset(argv[2], argv[3], argc - 4, (const char *const *)&argv[4]);
    if (argc == 3 && strcmp(argv[1], "xdmf-check") == 0)
        return xdmf_check(argv[2]);
    fprintf(stderr, "usage: ckpt_tool flip-chunk FILE DATASET | delete FILE PATH | set-i32 FILE OBJ ATTR V1 [V2] |\n"
                    "       set-str FILE OBJ ATTR TEXT | set-column FILE DATASET COLUMN V |\n"
                    "       empty-dataset FILE PATH D0 [D1] | xdmf-check FILE.xmf\n");
    return 1;
}
