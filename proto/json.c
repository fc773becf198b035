/*
 * json.c -- exact number formatting for cJSON output (see json.h for why).
 *
 * Layout: number constructors, add/append helpers with the "delete on
 * failure" ownership rule, array builders, and the shortest round-trip
 * formatter used in error messages.
 *
 * "%.17g" always reproduces a double exactly when read back with strtod (17
 * significant digits suffice for IEEE binary64).  The C locale is assumed
 * (the programs of this project never call setlocale), so the decimal point
 * is '.'.
 */
#include "json.h"

#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

cJSON *proto_json_number(double v)
{
    char buf[40];
    if (!isfinite(v))
        return cJSON_CreateNull();
    snprintf(buf, sizeof buf, "%.17g", v);
    return cJSON_CreateRaw(buf);
}

cJSON *proto_json_int(int64_t v)
{
    char buf[32];
    snprintf(buf, sizeof buf, "%" PRId64, v);
    return cJSON_CreateRaw(buf);
}

cJSON *proto_json_uint(uint64_t v)
{
    char buf[32];
    snprintf(buf, sizeof buf, "%" PRIu64, v);
    return cJSON_CreateRaw(buf);
}

cJSON *proto_json_add(cJSON *obj, const char *key, cJSON *item)
{
    if (item == NULL)
        return NULL;
    if (obj == NULL || !cJSON_AddItemToObject(obj, key, item)) {
        cJSON_Delete(item);
        return NULL;
    }
    return item;
}

cJSON *proto_json_append(cJSON *arr, cJSON *item)
{
    if (item == NULL)
        return NULL;
    if (arr == NULL || !cJSON_AddItemToArray(arr, item)) {
        cJSON_Delete(item);
        return NULL;
    }
    return item;
}

cJSON *proto_json_add_number(cJSON *obj, const char *key, double v)
{
    return proto_json_add(obj, key, proto_json_number(v));
}

cJSON *proto_json_add_int(cJSON *obj, const char *key, int64_t v)
{
    return proto_json_add(obj, key, proto_json_int(v));
}

cJSON *proto_json_add_uint(cJSON *obj, const char *key, uint64_t v)
{
    return proto_json_add(obj, key, proto_json_uint(v));
}

cJSON *proto_json_number_array(const double *v, size_t n)
{
    cJSON *arr = cJSON_CreateArray();
    if (arr == NULL)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        if (proto_json_append(arr, proto_json_number(v[i])) == NULL) {
            cJSON_Delete(arr);
            return NULL;
        }
    }
    return arr;
}

cJSON *proto_json_size_array(const size_t *v, size_t n)
{
    cJSON *arr = cJSON_CreateArray();
    if (arr == NULL)
        return NULL;
    for (size_t i = 0; i < n; i++) {
        if (proto_json_append(arr, proto_json_uint((uint64_t)v[i])) == NULL) {
            cJSON_Delete(arr);
            return NULL;
        }
    }
    return arr;
}

char *proto_json_format_double(char *buf, size_t cap, double v)
{
    if (cap == 0)
        return buf;
    if (!isfinite(v)) {
        snprintf(buf, cap, "%s", isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf"));
        return buf;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, cap, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            break;
    }
    /* Whole numbers read better without an exponent when that is no longer
     * ("100", not "1e+02"; but "1e+13"). */
    if (fabs(v) < 1e15 && v == floor(v)) {
        char plain[32];
        snprintf(plain, sizeof plain, "%.0f", v);
        if (strlen(plain) <= strlen(buf) && strlen(plain) < cap)
            snprintf(buf, cap, "%s", plain);
    }
    return buf;
}

const char *proto_json_type_name(const cJSON *v)
{
    if (cJSON_IsObject(v))
        return "an object";
    if (cJSON_IsArray(v))
        return "an array";
    if (cJSON_IsString(v))
        return "a string";
    if (cJSON_IsNumber(v))
        return "a number";
    if (cJSON_IsBool(v))
        return "a boolean";
    if (cJSON_IsNull(v))
        return "null";
    return "an invalid value";
}

const char *proto_json_quote(char *buf, size_t cap, const char *s)
{
    size_t n = 0;
    for (; s[n] != '\0' && n + 4 < cap && n < 40; n++)
        buf[n] = ((unsigned char)s[n] < 0x20 || (unsigned char)s[n] >= 0x7f) ? '?' : s[n];
    if (s[n] != '\0' && n + 4 <= cap) {
        memcpy(buf + n, "...", 3);
        n += 3;
    }
    buf[n] = '\0';
    return buf;
}

char *proto_format_duration(char *buf, size_t cap, double s)
{
    if (!isfinite(s) || s < 0)
        snprintf(buf, cap, "--");
    else if (s < 10)
        snprintf(buf, cap, "%.1fs", s);
    else if (s < 60)
        snprintf(buf, cap, "%.0fs", s);
    else if (s < 3600)
        snprintf(buf, cap, "%dm%02ds", (int)(s / 60), (int)fmod(s, 60));
    else if (s < 86400)
        snprintf(buf, cap, "%dh%02dm", (int)(s / 3600), (int)fmod(s / 60, 60));
    else
        snprintf(buf, cap, "%.0fd%02dh", floor(s / 86400), (int)fmod(s / 3600, 24));
    return buf;
}

char *proto_format_eta(char *buf, size_t cap, int64_t step, int64_t decidable_step, double decidable_time,
                       double eta_decidable_s, double eta_s)
{
    char latest[32], first[32];
    proto_format_duration(latest, sizeof latest, eta_s);
    if (decidable_step < 0)
        snprintf(buf, cap, "ETA %s", latest);
    else if (step < decidable_step)
        snprintf(buf, cap, "decidable from t %.4g s (ETA %s), at the latest ETA %s", decidable_time,
                 proto_format_duration(first, sizeof first, eta_decidable_s), latest);
    else
        snprintf(buf, cap, "rule checking since t %.4g s, at the latest ETA %s", decidable_time, latest);
    return buf;
}

/* Replaces every number below item by raw "%.17g" text (in place). */
static bool exact_numbers(cJSON *item)
{
    for (cJSON *ch = item->child; ch != NULL;) {
        cJSON *next = ch->next;
        if (cJSON_IsNumber(ch)) {
            char buf[40];
            double v = ch->valuedouble;
            if (isfinite(v))
                snprintf(buf, sizeof buf, "%.17g", v);
            else /* "1e999" in the input: keep it out of range, for the field's own message */
                snprintf(buf, sizeof buf, "%s", v > 0 ? "1e999" : "-1e999");
            cJSON *raw = cJSON_CreateRaw(buf);
            if (raw == NULL)
                return false;
            /* ReplaceItemViaPointer keeps the links, not the key: move it. */
            raw->string = ch->string;
            raw->type |= ch->type & cJSON_StringIsConst;
            ch->string = NULL;
            cJSON_ReplaceItemViaPointer(item, ch, raw); /* cannot fail: item has children */
        } else if ((cJSON_IsObject(ch) || cJSON_IsArray(ch)) && !exact_numbers(ch)) {
            return false;
        }
        ch = next;
    }
    return true;
}

char *proto_json_exact_text(const cJSON *item, bool formatted)
{
    if (cJSON_IsNumber(item)) {
        char buf[40];
        double v = item->valuedouble;
        if (isfinite(v))
            snprintf(buf, sizeof buf, "%.17g", v);
        else
            snprintf(buf, sizeof buf, "%s", v > 0 ? "1e999" : "-1e999");
        size_t n = strlen(buf);
        char *out = malloc(n + 1);
        if (out != NULL)
            memcpy(out, buf, n + 1);
        return out;
    }
    cJSON *copy = cJSON_Duplicate(item, 1);
    if (copy == NULL)
        return NULL;
    char *out = NULL;
    if (exact_numbers(copy)) {
        char *t = formatted ? cJSON_Print(copy) : cJSON_PrintUnformatted(copy);
        if (t != NULL) {
            size_t n = strlen(t);
            out = malloc(n + 1);
            if (out != NULL)
                memcpy(out, t, n + 1);
            cJSON_free(t);
        }
    }
    cJSON_Delete(copy);
    return out;
}

char *proto_json_file_text(const cJSON *o)
{
    char *t = proto_json_exact_text(o, true);
    if (t == NULL)
        return NULL;
    size_t n = strlen(t);
    char *out = realloc(t, n + 2);
    if (out == NULL) {
        free(t);
        return NULL;
    }
    out[n] = '\n';
    out[n + 1] = '\0';
    return out;
}

cJSON *proto_json_parse_document(const char *text, size_t len, const char *what, char *err, size_t errlen)
{
    if (text == NULL || len == 0) {
        snprintf(err, errlen, "%s is empty", what);
        return NULL;
    }
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &end, 0);
    if (root == NULL) {
        size_t at = end != NULL && end >= text ? (size_t)(end - text) : 0;
        snprintf(err, errlen, "%s is not valid JSON (error at byte %zu)", what, at);
        return NULL;
    }
    for (size_t at = (size_t)(end - text); at < len; at++) {
        char ch = text[at];
        if (ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r') {
            cJSON_Delete(root);
            snprintf(err, errlen, "%s has trailing content after the JSON value (at byte %zu)", what, at);
            return NULL;
        }
    }
    if (!cJSON_IsObject(root)) {
        snprintf(err, errlen, "%s must be a JSON object, got %s", what, proto_json_type_name(root));
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}
