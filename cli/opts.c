/*
 * opts.c -- the option tables' parser of libdustcli (dustcli.h): finding a
 * row, splitting "NAME=VALUE" or "NAME VALUE", storing a value with its
 * range check.
 */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "dustcli.h"

const cli_opt *cli_opt_find(const cli_opt *table, size_t n, const char *name, size_t len)
{
    for (size_t k = 0; k < n; k++)
        if (strlen(table[k].name) == len && strncmp(table[k].name, name, len) == 0)
            return &table[k];
    return NULL;
}

int cli_opt_next(const cli_opt *table, size_t n, int argc, char **argv, int *i, const cli_opt **o, const char **val)
{
    const char *a = argv[*i], *eq = strchr(a, '=');
    *val = NULL;
    *o = cli_opt_find(table, n, a, eq != NULL ? (size_t)(eq - a) : strlen(a));
    if (*o == NULL)
        return CLI_E_UNKNOWN;
    if ((*o)->kind == CLI_FLAG) {
        if (eq != NULL)
            return CLI_E_VALUE;
        *val = "";
        return CLI_OK;
    }
    if (eq != NULL)
        *val = eq + 1;
    else if (*i + 1 < argc)
        *val = argv[++*i];
    else
        return CLI_E_NO_VALUE;
    return CLI_OK;
}

/* The size a kind stores, 0 for none. */
static size_t kind_size(cli_kind k)
{
    switch (k) {
    case CLI_FLAG:
        return sizeof(bool);
    case CLI_STRING:
        return sizeof(const char *);
    case CLI_INT:
        return sizeof(int);
    case CLI_LONG:
        return sizeof(long);
    case CLI_INT64:
        return sizeof(int64_t);
    case CLI_DOUBLE:
    case CLI_DOUBLE_WHOLE:
        return sizeof(double);
    case CLI_CHARS:
    case CLI_CUSTOM:
        break;
    }
    return 0;
}

int cli_opt_set(const cli_opt *o, void *base, const char *val)
{
    char *at = (char *)base + o->off;
    if (o->kind == CLI_CUSTOM || (o->kind == CLI_CHARS ? o->size == 0 : o->size != kind_size(o->kind)))
        return CLI_E_KIND;
    if (o->kind == CLI_FLAG) {
        bool t = true;
        memcpy(at, &t, sizeof t);
        return CLI_OK;
    }
    if (o->kind == CLI_STRING) {
        memcpy(at, &val, sizeof val);
        return CLI_OK;
    }
    if (o->kind == CLI_CHARS) {
        size_t len = strlen(val);
        if (len >= o->size)
            return CLI_E_LONG;
        memcpy(at, val, len + 1);
        return CLI_OK;
    }
    char *end = NULL;
    errno = 0;
    double v = strtod(val, &end);
    bool whole = o->kind == CLI_DOUBLE || v == floor(v);
    if (errno != 0 || end == val || *end != '\0' || !isfinite(v) || !whole || v < o->min || v > o->max)
        return CLI_E_NUMBER;
    if (o->kind == CLI_INT) {
        int iv = (int)v;
        memcpy(at, &iv, sizeof iv);
    } else if (o->kind == CLI_LONG) {
        long lv = (long)v;
        memcpy(at, &lv, sizeof lv);
    } else if (o->kind == CLI_INT64) {
        int64_t qv = (int64_t)v;
        memcpy(at, &qv, sizeof qv);
    } else {
        memcpy(at, &v, sizeof v);
    }
    return CLI_OK;
}
