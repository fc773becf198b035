/*
 * campaign.c -- parse, validate and expand campaign files (format, seeds and
 * run ids: campaign.h).
 *
 * proto_campaign_parse reads as the rule:
 *   1. the document: one JSON object of at most PROTO_CAMPAIGN_MAX_BYTES;
 *      top-level keys from `top_keys` (unknown and repeated keys refused);
 *   2. name, base_seed, description;
 *   3. vary: each key checked against the scene field table
 *      (proto_scene_key_find), its values read from a list or a generator;
 *      the product of the counts checked against PROTO_CAMPAIGN_MAX_RUNS
 *      before anything is expanded;
 *   4. scene: an object that sets neither a varied key nor setup.seed;
 *   5. report: group_by and x, each one of the varied keys;
 *   6. every point: the base scene with the point's values set (dotted paths,
 *      creating the objects on the way), then every run with its seed; each
 *      run's scene printed exactly and parsed back with proto_scene_parse and
 *      resolved with dust_scene_resolve: the first failure refuses the whole
 *      campaign, so nothing is accepted unless every point is a valid scene;
 *   7. seeds distinct, the canonical text kept.
 * The campaign is built in a working object that the caller only receives
 * when every step passed.
 */
#define _POSIX_C_SOURCE 200809L /* strtok_r */

#include "campaign.h"

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "json.h"

#define SEED_MASK ((UINT64_C(1) << 53) - 1)

static const char *const top_keys[] = {"name", "base_seed", "description", "scene", "vary", "report", "search"};
#define N_TOP_KEYS (sizeof top_keys / sizeof top_keys[0])

#if defined(__GNUC__)
#define PRINTF_LIKE(a, b) __attribute__((format(printf, a, b)))
#else
#define PRINTF_LIKE(a, b)
#endif

typedef struct ctx {
    proto_campaign *c;
    char *err;
    size_t errlen;
    dust_status st; /* EINVAL, or ENOMEM once memory ran out */
    bool runs_given; /* vary.runs was in the file */
    bool searching;  /* the file has a search block */
} ctx;

static dust_status fail(ctx *x, const char *fmt, ...) PRINTF_LIKE(2, 3);
static dust_status fail(ctx *x, const char *fmt, ...)
{
    if (x->err != NULL && x->errlen > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(x->err, x->errlen, fmt, ap);
        va_end(ap);
    }
    x->st = DUST_EINVAL;
    return DUST_EINVAL;
}

static dust_status no_memory(ctx *x, const char *what)
{
    if (x->err != NULL && x->errlen > 0)
        snprintf(x->err, x->errlen, "out of memory %s", what);
    x->st = DUST_ENOMEM;
    return DUST_ENOMEM;
}

/* ---------------------------------------------------------------- hashes */

uint64_t proto_campaign_hash(const char *s)
{
    uint64_t h = UINT64_C(14695981039346656037);
    for (; *s; s++) {
        h ^= (unsigned char)*s;
        h *= UINT64_C(1099511628211);
    }
    return h;
}

static uint64_t splitmix64(uint64_t x)
{
    x += UINT64_C(0x9e3779b97f4a7c15);
    x = (x ^ (x >> 30)) * UINT64_C(0xbf58476d1ce4e5b9);
    x = (x ^ (x >> 27)) * UINT64_C(0x94d049bb133111eb);
    return x ^ (x >> 31);
}

uint64_t proto_campaign_seed(uint64_t base, const char *point_text, unsigned k)
{
    uint64_t s = splitmix64(base ^ splitmix64(proto_campaign_hash(point_text)));
    return splitmix64(s + (uint64_t)k) & SEED_MASK;
}

/* ------------------------------------------------------------ accessors */

const char *proto_campaign_value(const proto_campaign *c, size_t point, size_t key)
{
    return c->keys[key].values[c->point_values[point * c->n_keys + key]];
}

double proto_campaign_number(const proto_campaign *c, size_t point, size_t key)
{
    return c->keys[key].numbers[c->point_values[point * c->n_keys + key]];
}

const char *proto_campaign_point_text(const proto_campaign *c, size_t point, char *buf, size_t cap)
{
    size_t n = 0;
    if (cap > 0)
        buf[0] = '\0';
    if (c->n_keys == 0)
        snprintf(buf, cap, "the scene");
    for (size_t k = 0; k < c->n_keys && n < cap; k++) {
        int w = snprintf(buf + n, cap - n, "%s%s = %s", k ? ", " : "", c->keys[k].path,
                         proto_campaign_value(c, point, k));
        n += w > 0 ? (size_t)w : 0;
    }
    return buf;
}

const proto_campaign_run *proto_campaign_find_run(const proto_campaign *c, const char *id)
{
    /* ids are "<name>-p<point>-r<k>": read the point and k instead of scanning */
    size_t nl = strlen(c->name);
    if (strncmp(id, c->name, nl) != 0 || strncmp(id + nl, "-p", 2) != 0)
        return NULL;
    char *end = NULL;
    unsigned long p = strtoul(id + nl + 2, &end, 10);
    if (end == id + nl + 2 || strncmp(end, "-r", 2) != 0)
        return NULL;
    unsigned long k = strtoul(end + 2, &end, 10);
    if (*end != '\0' || p >= c->n_points || k < 1 || k > c->runs_per_point)
        return NULL;
    const proto_campaign_run *r = &c->runs[p * c->runs_per_point + (k - 1)];
    return strcmp(r->id, id) == 0 ? r : NULL;
}

void proto_campaign_destroy(proto_campaign **cp)
{
    if (cp == NULL || *cp == NULL)
        return;
    proto_campaign *c = *cp;
    for (size_t k = 0; k < c->n_keys; k++) {
        for (size_t i = 0; i < c->keys[k].n_values; i++)
            free(c->keys[k].values[i]);
        free(c->keys[k].values);
        free(c->keys[k].numbers);
    }
    for (size_t i = 0; c->runs != NULL && i < c->n_runs; i++)
        free(c->runs[i].scene_json);
    free(c->runs);
    for (size_t p = 0; c->point_scenes != NULL && p < c->n_points; p++)
        free(c->point_scenes[p]);
    free(c->point_scenes);
    free(c->point_values);
    free(c->text);
    free(c);
    *cp = NULL;
}

/* ----------------------------------------------------------- the header */

static bool id_char(char ch, bool first)
{
    bool alnum = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9');
    return alnum || (!first && (ch == '_' || ch == '-'));
}

static dust_status read_name(ctx *x, const cJSON *v)
{
    char q[48];
    if (v == NULL)
        return fail(x, "campaign.name is required (1 to %d characters of A-Z a-z 0-9 _ -)", PROTO_CAMPAIGN_NAME_MAX);
    if (!cJSON_IsString(v) || v->valuestring == NULL)
        return fail(x, "campaign.name must be a string, got %s", proto_json_type_name(v));
    const char *s = v->valuestring;
    size_t n = strlen(s);
    if (n == 0 || n > PROTO_CAMPAIGN_NAME_MAX)
        return fail(x, "campaign.name must be 1 to %d characters long, got %zu", PROTO_CAMPAIGN_NAME_MAX, n);
    for (size_t i = 0; i < n; i++)
        if (!id_char(s[i], i == 0))
            return fail(x, "campaign.name %s, got '%s'",
                        i == 0 ? "must start with a letter or digit" : "may hold only letters, digits, '_' and '-'",
                        proto_json_quote(q, sizeof q, s));
    memcpy(x->c->name, s, n + 1);
    return DUST_OK;
}

static dust_status read_base_seed(ctx *x, const cJSON *v)
{
    if (v == NULL)
        return DUST_OK;
    char num[40];
    if (!cJSON_IsNumber(v))
        return fail(x, "campaign.base_seed must be an integer, got %s", proto_json_type_name(v));
    double d = v->valuedouble; /* never valueint: it saturates */
    if (!isfinite(d) || d != floor(d) || d < 0 || d > (double)SEED_MASK)
        return fail(x, "campaign.base_seed must be an integer in [0, 9007199254740991], got %s",
                    proto_json_format_double(num, sizeof num, d));
    x->c->base_seed_set = true;
    x->c->base_seed = (uint64_t)d;
    return DUST_OK;
}

static dust_status read_description(ctx *x, const cJSON *v)
{
    if (v == NULL)
        return DUST_OK;
    if (!cJSON_IsString(v) || v->valuestring == NULL)
        return fail(x, "campaign.description must be a string, got %s", proto_json_type_name(v));
    size_t n = strlen(v->valuestring);
    if (n > PROTO_CAMPAIGN_TEXT_MAX)
        return fail(x, "campaign.description must be at most %d bytes long, got %zu", PROTO_CAMPAIGN_TEXT_MAX, n);
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)v->valuestring[i] < 0x20)
            return fail(x, "campaign.description may not hold control characters");
    memcpy(x->c->description, v->valuestring, n + 1);
    return DUST_OK;
}

/* ----------------------------------------------------------------- vary */

/* Appends a value (exact text of v, or of the number d when v is NULL). */
static dust_status add_value(ctx *x, proto_campaign_key *k, const cJSON *v, double d, size_t cap)
{
    if (k->values == NULL) {
        k->values = calloc(cap, sizeof *k->values);
        k->numbers = calloc(cap, sizeof *k->numbers);
        if (k->values == NULL || k->numbers == NULL)
            return no_memory(x, "reading campaign.vary");
    }
    char *text;
    if (v != NULL) {
        text = proto_json_exact_text(v, false);
        d = cJSON_IsNumber(v) ? v->valuedouble : NAN;
    } else {
        char num[40];
        snprintf(num, sizeof num, "%.17g", d); /* as proto_json_exact_text writes a number */
        text = malloc(strlen(num) + 1);
        if (text != NULL)
            memcpy(text, num, strlen(num) + 1);
    }
    if (text == NULL)
        return no_memory(x, "reading campaign.vary");
    for (size_t i = 0; i < k->n_values; i++)
        if (strcmp(k->values[i], text) == 0) {
            char q[48];
            dust_status st = fail(x, "campaign.vary.%s: value %s appears twice (entries %zu and %zu)", k->path,
                                  proto_json_quote(q, sizeof q, text), i, k->n_values);
            free(text);
            return st;
        }
    k->values[k->n_values] = text;
    k->numbers[k->n_values] = d;
    k->n_values++;
    return DUST_OK;
}

static dust_status read_count(ctx *x, const char *where, const cJSON *v, size_t *out)
{
    char num[40];
    if (v == NULL)
        return fail(x, "%s.count is required", where);
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble != floor(v->valuedouble) ||
        v->valuedouble < 1 || v->valuedouble > PROTO_CAMPAIGN_MAX_RUNS)
        return fail(x, "%s.count must be an integer in [1, %d], got %s", where, PROTO_CAMPAIGN_MAX_RUNS,
                    cJSON_IsNumber(v) ? proto_json_format_double(num, sizeof num, v->valuedouble)
                                      : proto_json_type_name(v));
    *out = (size_t)v->valuedouble;
    return DUST_OK;
}

static dust_status read_end(ctx *x, const char *where, const char *key, const cJSON *v, double *out)
{
    if (v == NULL)
        return fail(x, "%s.%s is required", where, key);
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble))
        return fail(x, "%s.%s must be a finite number, got %s", where, key, proto_json_type_name(v));
    *out = v->valuedouble;
    return DUST_OK;
}

/* A range generator {from, to, count} or {log10_from, log10_to, count}. */
static dust_status read_generator(ctx *x, proto_campaign_key *k, const cJSON *g, const char *where)
{
    if (k->info.type != PROTO_KEY_NUMBER && k->info.type != PROTO_KEY_INTEGER)
        return fail(x, "%s: a range generator needs a numeric key; give a list of values", where);
    bool lin = cJSON_GetObjectItemCaseSensitive(g, "from") != NULL || cJSON_GetObjectItemCaseSensitive(g, "to") != NULL;
    bool lg = cJSON_GetObjectItemCaseSensitive(g, "log10_from") != NULL ||
              cJSON_GetObjectItemCaseSensitive(g, "log10_to") != NULL;
    if (lin == lg)
        return fail(x, "%s must be {\"from\", \"to\", \"count\"} or {\"log10_from\", \"log10_to\", \"count\"}", where);
    const char *kf = lin ? "from" : "log10_from", *kt = lin ? "to" : "log10_to";
    for (const cJSON *m = g->child; m != NULL; m = m->next) {
        char q[48];
        const char *key = m->string != NULL ? m->string : "";
        int times = 0;
        for (const cJSON *o = g->child; o != NULL; o = o->next)
            times += o->string != NULL && strcmp(o->string, key) == 0;
        if (strcmp(key, kf) != 0 && strcmp(key, kt) != 0 && strcmp(key, "count") != 0)
            return fail(x, "%s: unknown key '%s' (known: %s, %s, count)", where, proto_json_quote(q, sizeof q, key), kf,
                        kt);
        if (times > 1)
            return fail(x, "%s: duplicate key '%s'", where, proto_json_quote(q, sizeof q, key));
    }
    double a = 0, b = 0;
    size_t n = 0;
    dust_status st;
    if ((st = read_end(x, where, kf, cJSON_GetObjectItemCaseSensitive(g, kf), &a)) != DUST_OK ||
        (st = read_end(x, where, kt, cJSON_GetObjectItemCaseSensitive(g, kt), &b)) != DUST_OK ||
        (st = read_count(x, where, cJSON_GetObjectItemCaseSensitive(g, "count"), &n)) != DUST_OK)
        return st;
    if (!lin && (fabs(a) > 300 || fabs(b) > 300))
        return fail(x, "%s: log10_from and log10_to must be in [-300, 300]", where);
    for (size_t i = 0; i < n; i++) {
        double t = n > 1 ? (double)i / (double)(n - 1) : 0.0;
        double e = i + 1 == n && n > 1 ? b : a + (b - a) * t; /* the last value exactly `to` */
        double v = lin ? e : pow(10.0, e);
        if (k->info.type == PROTO_KEY_INTEGER && v != floor(v)) {
            char num[40];
            return fail(x, "%s: value %zu is %s, not an integer (%s takes integers)", where, i,
                        proto_json_format_double(num, sizeof num, v), k->path);
        }
        if ((st = add_value(x, k, NULL, v, n)) != DUST_OK)
            return st;
    }
    return DUST_OK;
}

static dust_status read_key(ctx *x, const cJSON *m)
{
    proto_campaign *c = x->c;
    const char *path = m->string != NULL ? m->string : "";
    char q[48], where[160], known[400];
    proto_json_quote(q, sizeof q, path);
    if (c->n_keys == PROTO_CAMPAIGN_MAX_KEYS)
        return fail(x, "campaign.vary: at most %d keys may vary", PROTO_CAMPAIGN_MAX_KEYS);
    if (strlen(path) == 0 || strlen(path) > PROTO_CAMPAIGN_PATH_MAX)
        return fail(x, "campaign.vary: '%s' is not a scene key", q);
    proto_campaign_key *k = &c->keys[c->n_keys];
    memset(k, 0, sizeof *k);
    if (!proto_scene_key_find(path, &k->info)) {
        /* say what exists under the longest prefix that is a key (or the top) */
        char parent[PROTO_CAMPAIGN_PATH_MAX + 1];
        snprintf(parent, sizeof parent, "%s", path);
        proto_scene_key pk;
        char *dot;
        while ((dot = strrchr(parent, '.')) != NULL) {
            *dot = '\0';
            if (proto_scene_key_find(parent, &pk))
                break;
        }
        if (dot == NULL)
            parent[0] = '\0';
        return fail(x, "campaign.vary: '%s' is not a scene key (keys %s%s%s: %s; and \"runs\")", q,
                    parent[0] ? "under " : "at the top", parent, parent[0] ? "" : " level",
                    proto_scene_keys_under(parent, known, sizeof known));
    }
    if (k->info.run_option)
        return fail(x, "campaign.vary: '%s' is a run option (how a run is driven, not what it simulates); set it "
                       "in campaign.scene", q);
    if (k->info.type == PROTO_KEY_OBJECT)
        return fail(x, "campaign.vary: '%s' is an object; vary its keys (%s)", q,
                    proto_scene_keys_under(path, known, sizeof known));
    if (strcmp(path, "setup.seed") == 0)
        return fail(x, "campaign.vary: 'setup.seed' cannot vary: each run's seed is derived from the campaign "
                       "(campaign.base_seed sets the base, campaign.vary.runs the number of runs)");
    for (size_t i = 0; i < c->n_keys; i++) {
        const char *o = c->keys[i].path;
        size_t lo = strlen(o), lp = strlen(path);
        if (strcmp(o, path) == 0)
            return fail(x, "campaign.vary: duplicate key '%s'", q);
        if ((lo < lp && strncmp(path, o, lo) == 0 && path[lo] == '.') ||
            (lp < lo && strncmp(o, path, lp) == 0 && o[lp] == '.'))
            return fail(x, "campaign.vary: '%s' and '%s' overlap (one is inside the other)", o, q);
    }
    snprintf(k->path, sizeof k->path, "%s", path);
    c->n_keys++; /* from here on destroy() frees its values */
    snprintf(where, sizeof where, "campaign.vary.%s", path);
    if (cJSON_IsArray(m)) {
        int n = cJSON_GetArraySize(m);
        if (n == 0)
            return fail(x, "%s is an empty list: give at least one value", where);
        if (n > PROTO_CAMPAIGN_MAX_RUNS)
            return fail(x, "%s has %d values, more than the limit of %d", where, n, PROTO_CAMPAIGN_MAX_RUNS);
        for (const cJSON *e = m->child; e != NULL; e = e->next) {
            if (cJSON_IsNull(e))
                return fail(x, "%s[%zu] is null: give a value", where, k->n_values);
            dust_status st = add_value(x, k, e, 0.0, (size_t)n);
            if (st != DUST_OK)
                return st;
        }
        return DUST_OK;
    }
    if (cJSON_IsObject(m))
        return read_generator(x, k, m, where);
    return fail(x, "%s must be a list of values or a range {\"from\", \"to\", \"count\"} / {\"log10_from\", "
                   "\"log10_to\", \"count\"}, got %s",
                where, proto_json_type_name(m));
}

static dust_status read_vary(ctx *x, const cJSON *v)
{
    proto_campaign *c = x->c;
    if (v == NULL && x->searching) { /* one group */
        c->runs_per_point = 1;
        c->n_points = c->n_runs = 1;
        return DUST_OK;
    }
    if (v == NULL)
        return fail(x, "campaign.vary is required (an object of scene paths and \"runs\")");
    if (!cJSON_IsObject(v))
        return fail(x, "campaign.vary must be an object, got %s", proto_json_type_name(v));
    c->runs_per_point = 1;
    bool runs_seen = false;
    for (const cJSON *m = v->child; m != NULL; m = m->next) {
        if (m->string != NULL && strcmp(m->string, "runs") == 0) {
            char num[40];
            if (runs_seen)
                return fail(x, "campaign.vary: duplicate key 'runs'");
            runs_seen = true;
            x->runs_given = true;
            if (!cJSON_IsNumber(m) || !isfinite(m->valuedouble) || m->valuedouble != floor(m->valuedouble) ||
                m->valuedouble < 1 || m->valuedouble > PROTO_CAMPAIGN_MAX_RUNS_PER_POINT)
                return fail(x, "campaign.vary.runs must be an integer in [1, %d], got %s",
                            PROTO_CAMPAIGN_MAX_RUNS_PER_POINT,
                            cJSON_IsNumber(m) ? proto_json_format_double(num, sizeof num, m->valuedouble)
                                              : proto_json_type_name(m));
            c->runs_per_point = (size_t)m->valuedouble;
            continue;
        }
        dust_status st = read_key(x, m);
        if (st != DUST_OK)
            return st;
    }
    /* the size, before anything is expanded */
    double points = 1.0;
    for (size_t k = 0; k < c->n_keys; k++)
        points *= (double)c->keys[k].n_values;
    double runs = points * (double)c->runs_per_point;
    if (runs > PROTO_CAMPAIGN_MAX_RUNS)
        return fail(x, "campaign.vary: %.0f points x %zu runs = %.0f runs, more than the limit of %d", points,
                    c->runs_per_point, runs, PROTO_CAMPAIGN_MAX_RUNS);
    c->n_points = (size_t)points;
    c->n_runs = (size_t)runs;
    return DUST_OK;
}

/* --------------------------------------------------------------- search */

static const char *const search_keys[] = {"key",      "range",   "target",  "budget", "batch",
                                          "precision", "min_runs", "success", "pooled"};
#define N_SEARCH_KEYS (sizeof search_keys / sizeof search_keys[0])
#define SEARCH_KNOWN "key, range, target, budget, batch, precision, min_runs, success, pooled"

static const char *const outcome_names[] = {"sticking", "bouncing", "fragmentation"}; /* dust_outcome order */
#define N_OUTCOMES (sizeof outcome_names / sizeof outcome_names[0])

static const char *number_or_type(char *buf, size_t cap, const cJSON *v)
{
    if (cJSON_IsNumber(v))
        return proto_json_format_double(buf, cap, v->valuedouble);
    snprintf(buf, cap, "%s", proto_json_type_name(v));
    return buf;
}

/* An integer member in [lo, hi]; absent: *out = dflt, or an error when required. */
static dust_status search_integer(ctx *x, const cJSON *v, const char *name, size_t lo, size_t hi, bool required,
                                  size_t dflt, const char *why, size_t *out)
{
    char num[40];
    if (v == NULL) {
        if (required)
            return fail(x, "campaign.search.%s is required (%s)", name, why);
        *out = dflt;
        return DUST_OK;
    }
    if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble) || v->valuedouble != floor(v->valuedouble) ||
        v->valuedouble < (double)lo || v->valuedouble > (double)hi)
        return fail(x, "campaign.search.%s: must be an integer in [%zu, %zu], got %s", name, lo, hi,
                    number_or_type(num, sizeof num, v));
    *out = (size_t)v->valuedouble;
    return DUST_OK;
}

static dust_status search_key(ctx *x, const cJSON *v)
{
    proto_campaign *c = x->c;
    proto_campaign_search *s = &c->search;
    char q[48];
    if (v == NULL)
        return fail(x, "campaign.search.key is required (the real-valued scene key along which the threshold is "
                       "searched, e.g. \"setup.relative_velocity\")");
    if (!cJSON_IsString(v) || v->valuestring == NULL)
        return fail(x, "campaign.search.key must be a string (a scene key), got %s", proto_json_type_name(v));
    const char *path = v->valuestring;
    proto_json_quote(q, sizeof q, path);
    if (strlen(path) == 0 || strlen(path) > PROTO_CAMPAIGN_PATH_MAX || !proto_scene_key_find(path, &s->info))
        return fail(x, "campaign.search.key: '%s' is not a scene key (docs/scene.md lists them)", q);
    if (strcmp(path, "setup.seed") == 0)
        return fail(x, "campaign.search.key: 'setup.seed' cannot be searched: each run's seed is derived from the "
                       "campaign");
    if (s->info.run_option)
        return fail(x, "campaign.search.key: '%s' is a run option (how a run is driven, not what it simulates)", q);
    if (s->info.type != PROTO_KEY_NUMBER)
        return fail(x, "campaign.search.key: '%s' is not a real-valued key (it takes %s); search a numeric scene key "
                       "such as setup.relative_velocity",
                    q,
                    s->info.type == PROTO_KEY_INTEGER ? "integers"
                    : s->info.type == PROTO_KEY_OBJECT ? "an object"
                    : s->info.type == PROTO_KEY_BOOL   ? "true or false"
                    : s->info.type == PROTO_KEY_VEC3   ? "3 numbers"
                                                       : "names");
    for (size_t i = 0; i < c->n_keys; i++) {
        const char *o = c->keys[i].path;
        size_t lo = strlen(o), lp = strlen(path);
        if (strcmp(o, path) == 0)
            return fail(x, "campaign.search.key: '%s' is also varied (campaign.vary.%s); a key is either varied (it "
                           "makes the groups) or searched",
                        q, o);
        if ((lo < lp && strncmp(path, o, lo) == 0 && path[lo] == '.') ||
            (lp < lo && strncmp(o, path, lp) == 0 && o[lp] == '.'))
            return fail(x, "campaign.search.key: '%s' and campaign.vary.%s overlap (one is inside the other)", q, o);
    }
    snprintf(s->key, sizeof s->key, "%s", path);
    return DUST_OK;
}

static dust_status search_range(ctx *x, const cJSON *v)
{
    proto_campaign_search *s = &x->c->search;
    char a[40], b[40], mn[40], mx[40];
    if (v == NULL)
        return fail(x, "campaign.search.range is required ([lo, hi]: where to look)");
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) != 2 || !cJSON_IsNumber(v->child) ||
        !cJSON_IsNumber(v->child->next) || !isfinite(v->child->valuedouble) ||
        !isfinite(v->child->next->valuedouble))
        return fail(x, "campaign.search.range must be [lo, hi], two finite numbers, got %s%s",
                    cJSON_IsArray(v) ? "a list of " : "", cJSON_IsArray(v) ? "other values" : proto_json_type_name(v));
    s->lo = v->child->valuedouble;
    s->hi = v->child->next->valuedouble;
    proto_json_format_double(a, sizeof a, s->lo);
    proto_json_format_double(b, sizeof b, s->hi);
    if (!(s->lo < s->hi))
        return fail(x, "campaign.search.range: lo must be below hi, got [%s, %s]", a, b);
    if (s->lo < s->info.min || s->hi > s->info.max)
        return fail(x, "campaign.search.range: [%s, %s] is outside the limits of %s, [%s, %s]%s%s", a, b, s->key,
                    proto_json_format_double(mn, sizeof mn, s->info.min),
                    proto_json_format_double(mx, sizeof mx, s->info.max), s->info.unit[0] ? " " : "", s->info.unit);
    return DUST_OK;
}

static dust_status search_success(ctx *x, const cJSON *v)
{
    proto_campaign_search *s = &x->c->search;
    s->success = 1u << DUST_OUTCOME_STICKING;
    if (v == NULL)
        return DUST_OK;
    if (!cJSON_IsArray(v) || cJSON_GetArraySize(v) == 0)
        return fail(x, "campaign.search.success must be a non-empty list of outcome classes (sticking, bouncing, "
                       "fragmentation), got %s",
                    cJSON_IsArray(v) ? "an empty list" : proto_json_type_name(v));
    s->success = 0;
    size_t i = 0;
    for (const cJSON *e = v->child; e != NULL; e = e->next, i++) {
        char q[48];
        size_t o = 0;
        if (!cJSON_IsString(e) || e->valuestring == NULL)
            return fail(x, "campaign.search.success[%zu] must be an outcome class name, got %s", i,
                        proto_json_type_name(e));
        while (o < N_OUTCOMES && strcmp(outcome_names[o], e->valuestring) != 0)
            o++;
        if (o == N_OUTCOMES)
            return fail(x, "campaign.search.success[%zu]: '%s' is not an outcome class (sticking, bouncing, "
                           "fragmentation)",
                        i, proto_json_quote(q, sizeof q, e->valuestring));
        if (s->success & (1u << o))
            return fail(x, "campaign.search.success[%zu]: '%s' appears twice", i, outcome_names[o]);
        s->success |= 1u << o;
    }
    if (s->success == (1u << N_OUTCOMES) - 1)
        return fail(x, "campaign.search.success: every outcome class counts as a success, so there is no threshold; "
                       "leave one out");
    return DUST_OK;
}

static dust_status search_pooled(ctx *x, const cJSON *v)
{
    proto_campaign *c = x->c;
    c->search.pooled = false;
    if (v == NULL)
        return DUST_OK;
    if (!cJSON_IsBool(v))
        return fail(x, "campaign.search.pooled must be true or false, got %s", proto_json_type_name(v));
    c->search.pooled = cJSON_IsTrue(v) != 0;
    if (!c->search.pooled)
        return DUST_OK;
    if (c->n_keys != 1)
        return fail(x, "campaign.search.pooled: the pooled fit x_c(g) = a + b ln g needs exactly one varied key (g), "
                       "got %zu",
                    c->n_keys);
    const proto_campaign_key *k = &c->keys[0];
    if (k->n_values < 2)
        return fail(x, "campaign.search.pooled: the pooled fit needs at least two values of campaign.vary.%s",
                    k->path);
    for (size_t i = 0; i < k->n_values; i++)
        if (!(k->numbers[i] > 0))
            return fail(x, "campaign.search.pooled: the pooled fit takes ln of campaign.vary.%s, whose value %zu (%s) "
                           "is not a positive number",
                        k->path, i, k->values[i]);
    return DUST_OK;
}

static dust_status read_search(ctx *x, const cJSON *v)
{
    proto_campaign *c = x->c;
    proto_campaign_search *s = &c->search;
    if (v == NULL)
        return DUST_OK;
    if (!cJSON_IsObject(v))
        return fail(x, "campaign.search must be an object, got %s", proto_json_type_name(v));
    for (const cJSON *m = v->child; m != NULL; m = m->next) {
        char q[48];
        const char *key = m->string != NULL ? m->string : "";
        size_t i = 0;
        while (i < N_SEARCH_KEYS && strcmp(search_keys[i], key) != 0)
            i++;
        if (i == N_SEARCH_KEYS)
            return fail(x, "campaign.search: unknown key '%s' (known: " SEARCH_KNOWN ")",
                        proto_json_quote(q, sizeof q, key));
        for (const cJSON *o = v->child; o != m; o = o->next)
            if (o->string != NULL && strcmp(o->string, key) == 0)
                return fail(x, "campaign.search: duplicate key '%s'", key);
    }
    if (x->runs_given)
        return fail(x, "campaign.vary.runs cannot be used with campaign.search: a group's runs are the search's "
                       "(campaign.search.budget)");
    s->on = true;
    char num[40], w[40];
    dust_status st;
    if ((st = search_key(x, cJSON_GetObjectItemCaseSensitive(v, "key"))) != DUST_OK ||
        (st = search_range(x, cJSON_GetObjectItemCaseSensitive(v, "range"))) != DUST_OK)
        return st;
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(v, "target");
    s->target = 0.5;
    if (t != NULL) {
        if (!cJSON_IsNumber(t) || !(t->valuedouble > 0 && t->valuedouble < 1))
            return fail(x, "campaign.search.target: must be a number in (0, 1), got %s",
                        number_or_type(num, sizeof num, t));
        s->target = t->valuedouble;
    }
    if ((st = search_integer(x, cJSON_GetObjectItemCaseSensitive(v, "budget"), "budget", 1,
                             PROTO_CAMPAIGN_SEARCH_MAX_BUDGET, true, 0, "the most runs per group", &s->budget)) !=
            DUST_OK ||
        (st = search_integer(x, cJSON_GetObjectItemCaseSensitive(v, "batch"), "batch", 1,
                             s->budget < PROTO_CAMPAIGN_SEARCH_MAX_BATCH ? s->budget : PROTO_CAMPAIGN_SEARCH_MAX_BATCH,
                             false, 1, "", &s->batch)) != DUST_OK)
        return st;
    const cJSON *p = cJSON_GetObjectItemCaseSensitive(v, "precision");
    if (p == NULL)
        return fail(x, "campaign.search.precision is required (a group stops once the posterior sd of its threshold "
                       "is at or below it)");
    double width = s->hi - s->lo;
    if (!cJSON_IsNumber(p) || !(p->valuedouble > 0 && p->valuedouble < width))
        return fail(x, "campaign.search.precision: must be a number in (0, %s) (0 to the width of the range), got %s",
                    proto_json_format_double(w, sizeof w, width), number_or_type(num, sizeof num, p));
    s->precision = p->valuedouble;
    size_t min_dflt = s->budget < PROTO_CAMPAIGN_SEARCH_MIN_RUNS ? s->budget : PROTO_CAMPAIGN_SEARCH_MIN_RUNS;
    if ((st = search_integer(x, cJSON_GetObjectItemCaseSensitive(v, "min_runs"), "min_runs", 0, s->budget, false,
                             min_dflt, "", &s->min_runs)) != DUST_OK)
        return st;
    if ((st = search_success(x, cJSON_GetObjectItemCaseSensitive(v, "success"))) != DUST_OK ||
        (st = search_pooled(x, cJSON_GetObjectItemCaseSensitive(v, "pooled"))) != DUST_OK)
        return st;
    /* the size: groups x budget slots */
    double runs = (double)c->n_points * (double)s->budget;
    if (runs > PROTO_CAMPAIGN_MAX_RUNS)
        return fail(x, "campaign.search.budget: %zu groups x %zu runs = %.0f runs, more than the limit of %d",
                    c->n_points, s->budget, runs, PROTO_CAMPAIGN_MAX_RUNS);
    c->runs_per_point = s->budget;
    c->n_runs = c->n_points * s->budget;
    return DUST_OK;
}

double proto_campaign_search_round(const proto_campaign *c, double x)
{
    /* the same arithmetic as dust_search_round (search/search.c), so that both give the same double */
    const proto_campaign_search *s = &c->search;
    if (isnan(x))
        return x;
    double q = (s->hi - s->lo) * PROTO_CAMPAIGN_SEARCH_QUANTUM;
    if (!(x > s->lo))
        return s->lo;
    if (!(x < s->hi))
        return s->hi;
    double r = s->lo + nearbyint((x - s->lo) / q) * q;
    return r > s->hi ? s->hi : r;
}

int proto_campaign_search_outcome(const proto_campaign *c, const char *outcome)
{
    for (size_t o = 0; outcome != NULL && o < N_OUTCOMES; o++)
        if (strcmp(outcome, outcome_names[o]) == 0)
            return (c->search.success & (1u << o)) ? 1 : 0;
    return -1;
}

/* --------------------------------------------------------------- scene */

/* The member at a dotted path of obj, or NULL. */
static cJSON *path_get(cJSON *obj, const char *path)
{
    char buf[PROTO_CAMPAIGN_PATH_MAX + 1];
    snprintf(buf, sizeof buf, "%s", path);
    cJSON *at = obj;
    for (char *save = NULL, *part = strtok_r(buf, ".", &save); part != NULL && at != NULL;
         part = strtok_r(NULL, ".", &save))
        at = cJSON_IsObject(at) ? cJSON_GetObjectItemCaseSensitive(at, part) : NULL;
    return at;
}

/* Sets a dotted path of obj to item (taking it), creating the objects on the
 * way; false with err when a step on the way is not an object. */
static bool path_set(cJSON *obj, const char *path, cJSON *item, char *err, size_t errlen)
{
    char buf[PROTO_CAMPAIGN_PATH_MAX + 1];
    snprintf(buf, sizeof buf, "%s", path);
    cJSON *at = obj;
    char *save = NULL, *part = strtok_r(buf, ".", &save);
    while (part != NULL) {
        char *next = strtok_r(NULL, ".", &save);
        if (next == NULL) {
            cJSON_DeleteItemFromObjectCaseSensitive(at, part);
            if (!cJSON_AddItemToObject(at, part, item)) {
                cJSON_Delete(item);
                snprintf(err, errlen, "out of memory");
                return false;
            }
            return true;
        }
        cJSON *sub = cJSON_GetObjectItemCaseSensitive(at, part);
        if (sub == NULL) {
            sub = cJSON_AddObjectToObject(at, part);
            if (sub == NULL) {
                cJSON_Delete(item);
                snprintf(err, errlen, "out of memory");
                return false;
            }
        } else if (!cJSON_IsObject(sub)) {
            size_t upto = (size_t)(part - buf) + strlen(part);
            snprintf(err, errlen, "campaign.scene.%.*s is %s, so %s cannot be set in it", (int)upto, path,
                     proto_json_type_name(sub), path);
            cJSON_Delete(item);
            return false;
        }
        at = sub;
        part = next;
    }
    cJSON_Delete(item);
    snprintf(err, errlen, "empty path");
    return false;
}

static dust_status check_scene(ctx *x, cJSON *scene)
{
    if (scene == NULL)
        return fail(x, "campaign.scene is required (the scene every point starts from)");
    if (!cJSON_IsObject(scene))
        return fail(x, "campaign.scene must be an object, got %s", proto_json_type_name(scene));
    if (path_get(scene, "setup.seed") != NULL)
        return fail(x, "campaign.scene.setup.seed: each run's seed is derived from the campaign; leave it out "
                       "(campaign.base_seed sets the base)");
    for (size_t k = 0; k < x->c->n_keys; k++)
        if (path_get(scene, x->c->keys[k].path) != NULL)
            return fail(x, "campaign.scene.%s is varied (campaign.vary.%s); leave it out of the scene",
                        x->c->keys[k].path, x->c->keys[k].path);
    if (x->c->search.on && path_get(scene, x->c->search.key) != NULL)
        return fail(x, "campaign.scene.%s is searched (campaign.search.key); leave it out of the scene",
                    x->c->search.key);
    return DUST_OK;
}

static dust_status read_report(ctx *x, const cJSON *r)
{
    proto_campaign *c = x->c;
    c->group_key = c->n_keys >= 2 ? 0 : -1;
    c->x_key = c->n_keys >= 1 ? (int)c->n_keys - 1 : -1;
    if (r == NULL)
        return DUST_OK;
    if (!cJSON_IsObject(r))
        return fail(x, "campaign.report must be an object, got %s", proto_json_type_name(r));
    bool seen_g = false, seen_x = false;
    for (const cJSON *m = r->child; m != NULL; m = m->next) {
        char q[48];
        const char *key = m->string != NULL ? m->string : "";
        bool g = strcmp(key, "group_by") == 0;
        if (!g && strcmp(key, "x") != 0)
            return fail(x, "campaign.report: unknown key '%s' (known: group_by, x)", proto_json_quote(q, sizeof q, key));
        if ((g && seen_g) || (!g && seen_x))
            return fail(x, "campaign.report: duplicate key '%s'", key);
        if (g)
            seen_g = true;
        else
            seen_x = true;
        int *slot = g ? &c->group_key : &c->x_key;
        if (g && cJSON_IsNull(m)) {
            *slot = -1;
            continue;
        }
        if (!cJSON_IsString(m) || m->valuestring == NULL)
            return fail(x, "campaign.report.%s must be a varied key%s, got %s", key, g ? " or null" : "",
                        proto_json_type_name(m));
        int found = -1;
        for (size_t k = 0; k < c->n_keys; k++)
            if (strcmp(c->keys[k].path, m->valuestring) == 0)
                found = (int)k;
        if (found < 0)
            return fail(x, "campaign.report.%s: '%s' is not a key of campaign.vary", key,
                        proto_json_quote(q, sizeof q, m->valuestring));
        *slot = found;
    }
    return DUST_OK;
}

/* ------------------------------------------------------------- expand */

static void point_values(const proto_campaign *c, size_t p, size_t *idx)
{
    /* the first key varies slowest */
    for (size_t k = c->n_keys; k-- > 0;) {
        idx[k] = p % c->keys[k].n_values;
        p /= c->keys[k].n_values;
    }
}

/* "path=value\n" for each key: the point's identity in its seeds. */
static char *point_identity(const proto_campaign *c, size_t p)
{
    size_t cap = 1;
    for (size_t k = 0; k < c->n_keys; k++)
        cap += strlen(c->keys[k].path) + strlen(proto_campaign_value(c, p, k)) + 2;
    char *s = malloc(cap);
    if (s == NULL)
        return NULL;
    size_t n = 0;
    s[0] = '\0';
    for (size_t k = 0; k < c->n_keys; k++)
        n += (size_t)snprintf(s + n, cap - n, "%s=%s\n", c->keys[k].path, proto_campaign_value(c, p, k));
    return s;
}

static int digits(size_t v)
{
    int d = 1;
    while (v >= 10) {
        v /= 10;
        d++;
    }
    return d;
}

/* A run's scene from its point's scene ps: the search key set to x (when
 * key is not NULL) and setup.seed to seed (when collision), printed exactly
 * into r->scene_json, parsed back into r->scene and resolved into
 * r->resolved.  The message (err) names the scene field, without a prefix;
 * *refused says whether the resolve (not the parse) refused it. */
static dust_status build_scene(const cJSON *ps, const char *key, double x, bool collision, uint64_t seed,
                               proto_campaign_run *r, bool *refused, char *err, size_t errlen)
{
    *refused = false;
    cJSON *sc = cJSON_Duplicate(ps, 1);
    if (sc == NULL)
        return DUST_ENOMEM;
    if (key != NULL) {
        cJSON *xv = proto_json_number(x);
        if (xv == NULL || !path_set(sc, key, xv, err, errlen)) {
            cJSON_Delete(sc);
            return xv == NULL ? DUST_ENOMEM : DUST_EINVAL;
        }
    }
    if (collision && !path_set(sc, "setup.seed", proto_json_uint(seed), err, errlen)) {
        cJSON_Delete(sc);
        return DUST_ENOMEM;
    }
    r->scene_json = proto_json_exact_text(sc, false);
    cJSON_Delete(sc);
    if (r->scene_json == NULL)
        return DUST_ENOMEM;
    dust_status st = proto_scene_parse(r->scene_json, strlen(r->scene_json), &r->scene, err, errlen);
    if (st != DUST_OK)
        return st;
    r->resolved = r->scene;
    st = dust_scene_resolve(&r->resolved, err, errlen);
    if (st != DUST_OK) {
        *refused = true;
        char why[PROTO_TEXT_MAX];
        snprintf(why, sizeof why, "%s", err);
        snprintf(err, errlen, "the scene is refused (%s): %.400s", dust_strerror(st), why);
        return st == DUST_ENOMEM ? st : DUST_EINVAL;
    }
    return DUST_OK;
}

static void run_id(const proto_campaign *c, size_t p, unsigned k, proto_campaign_run *r)
{
    r->point = p;
    r->run = k;
    r->x = NAN;
    /* at most 40 + 2 + 5 + 2 + 4 bytes: the limits of campaign.h keep it below PROTO_JOB_ID_MAX */
    char pt[24];
    snprintf(pt, sizeof pt, "%0*zu", digits(c->n_points - 1) % 8, p);
    snprintf(r->id, sizeof r->id, "%.*s-p%.12s-r%u", PROTO_CAMPAIGN_NAME_MAX, c->name, pt, k % 100000u);
}

static uint64_t run_seed(const proto_campaign *c, const char *identity, unsigned k)
{
    uint64_t base = c->base_seed_set ? c->base_seed : proto_campaign_hash(c->name);
    return proto_campaign_seed(base, identity, k);
}

/* The scene of one run: builds, prints exactly, parses back, resolves. */
static dust_status expand_run(ctx *x, const cJSON *point_scene, size_t p, unsigned k, const char *identity,
                              bool collision)
{
    proto_campaign *c = x->c;
    proto_campaign_run *r = &c->runs[p * c->runs_per_point + (k - 1)];
    run_id(c, p, k, r);
    r->seed = collision ? run_seed(c, identity, k) : 0;
    char err[PROTO_TEXT_MAX], where[600];
    bool refused = false;
    dust_status st = build_scene(point_scene, NULL, NAN, collision, r->seed, r, &refused, err, sizeof err);
    if (st == DUST_ENOMEM)
        return no_memory(x, "expanding the campaign");
    proto_campaign_point_text(c, p, where, sizeof where);
    if (st != DUST_OK)
        return fail(x, "campaign point %zu (%s): %s", p, where, err);
    return DUST_OK;
}

/* The slots of a search group: ids and seeds; the group's scene validated
 * at lo and hi (the slots keep the one at lo, for estimates). */
static dust_status expand_search(ctx *x, const cJSON *ps, size_t p, const char *identity, bool collision)
{
    proto_campaign *c = x->c;
    const proto_campaign_search *s = &c->search;
    c->point_scenes[p] = proto_json_exact_text(ps, false);
    if (c->point_scenes[p] == NULL)
        return no_memory(x, "expanding the campaign");
    proto_campaign_run at[2];
    memset(at, 0, sizeof at);
    dust_status st = DUST_OK;
    for (int e = 0; e < 2 && st == DUST_OK; e++) {
        char err[PROTO_TEXT_MAX], where[600], num[40];
        bool refused = false;
        double v = e == 0 ? s->lo : s->hi;
        st = build_scene(ps, s->key, v, collision, 1, &at[e], &refused, err, sizeof err);
        if (st == DUST_ENOMEM)
            st = no_memory(x, "expanding the campaign");
        else if (st != DUST_OK)
            st = fail(x, "campaign.search.range: group %zu (%s) at %s = %s (range %s): %s", p,
                      proto_campaign_point_text(c, p, where, sizeof where), s->key,
                      proto_json_format_double(num, sizeof num, v), e == 0 ? "lo" : "hi", err);
    }
    for (unsigned k = 1; k <= s->budget && st == DUST_OK; k++) {
        proto_campaign_run *r = &c->runs[p * c->runs_per_point + (k - 1)];
        run_id(c, p, k, r);
        r->seed = collision ? run_seed(c, identity, k) : 0;
        r->scene = at[0].scene;
        r->resolved = at[0].resolved;
        if (collision)
            r->scene.collision.seed = r->resolved.collision.seed = r->seed;
    }
    free(at[0].scene_json);
    free(at[1].scene_json);
    return st;
}

static dust_status expand(ctx *x, const cJSON *scene)
{
    proto_campaign *c = x->c;
    c->point_values = calloc(c->n_points * (c->n_keys ? c->n_keys : 1), sizeof *c->point_values);
    c->runs = calloc(c->n_runs, sizeof *c->runs);
    if (c->search.on)
        c->point_scenes = calloc(c->n_points, sizeof *c->point_scenes);
    if (c->point_values == NULL || c->runs == NULL || (c->search.on && c->point_scenes == NULL))
        return no_memory(x, "expanding the campaign");
    for (size_t p = 0; p < c->n_points; p++)
        point_values(c, p, &c->point_values[p * c->n_keys]);
    for (size_t p = 0; p < c->n_points; p++) {
        cJSON *ps = cJSON_Duplicate(scene, 1);
        if (ps == NULL)
            return no_memory(x, "expanding the campaign");
        char err[PROTO_TEXT_MAX];
        for (size_t k = 0; k < c->n_keys; k++) {
            const char *vt = proto_campaign_value(c, p, k);
            cJSON *val = cJSON_CreateRaw(vt);
            if (val == NULL || !path_set(ps, c->keys[k].path, val, err, sizeof err)) {
                cJSON_Delete(ps);
                if (val == NULL)
                    return no_memory(x, "expanding the campaign");
                return fail(x, "campaign.vary.%s: %s", c->keys[k].path, err);
            }
        }
        /* a pair draws no random numbers: no seed, one run; any other kind gets its seed and the
         * scene's own rules judge it (an unknown kind is refused there, naming setup.kind) */
        const cJSON *kind = path_get(ps, "setup.kind");
        bool collision = !(cJSON_IsString(kind) && strcmp(kind->valuestring, "pair") == 0);
        if (!collision && c->runs_per_point > 1 && !c->search.on) {
            cJSON_Delete(ps);
            return fail(x, "campaign.vary.runs must be 1 for pair scenes (they draw no random numbers, so their "
                           "runs would be identical)");
        }
        char *identity = point_identity(c, p);
        if (identity == NULL) {
            cJSON_Delete(ps);
            return no_memory(x, "expanding the campaign");
        }
        dust_status st = DUST_OK;
        if (c->search.on)
            st = expand_search(x, ps, p, identity, collision);
        for (unsigned k = 1; !c->search.on && k <= c->runs_per_point && st == DUST_OK; k++)
            st = expand_run(x, ps, p, k, identity, collision);
        free(identity);
        cJSON_Delete(ps);
        if (st != DUST_OK)
            return st;
    }
    return DUST_OK;
}

static int by_seed(const void *a, const void *b)
{
    const proto_campaign_run *x = *(const proto_campaign_run *const *)a, *y = *(const proto_campaign_run *const *)b;
    return x->seed < y->seed ? -1 : (x->seed > y->seed ? 1 : 0);
}

static dust_status check_seeds(ctx *x)
{
    proto_campaign *c = x->c;
    const proto_campaign_run **v = malloc((c->n_runs + 1) * sizeof *v);
    if (v == NULL)
        return no_memory(x, "checking the seeds");
    size_t n = 0;
    for (size_t i = 0; i < c->n_runs; i++)
        if (c->runs[i].seed != 0) /* pair scenes draw no random numbers */
            v[n++] = &c->runs[i];
    qsort(v, n, sizeof *v, by_seed);
    dust_status st = DUST_OK;
    for (size_t i = 1; i < n && st == DUST_OK; i++)
        if (v[i]->seed == v[i - 1]->seed)
            st = fail(x, "campaign: runs %s and %s would get the same seed %" PRIu64 "; choose another "
                         "campaign.base_seed", v[i - 1]->id, v[i]->id, v[i]->seed);
    free(v);
    return st;
}

/* ---------------------------------------------------------------- parse */

static dust_status parse_root(ctx *x, cJSON *root)
{
    for (const cJSON *m = root->child; m != NULL; m = m->next) {
        char q[48];
        const char *key = m->string != NULL ? m->string : "";
        size_t i = 0;
        while (i < N_TOP_KEYS && strcmp(top_keys[i], key) != 0)
            i++;
        if (i == N_TOP_KEYS)
            return fail(x, "campaign: unknown key '%s' (known: name, base_seed, description, scene, vary, report, "
                           "search)",
                        proto_json_quote(q, sizeof q, key));
        for (const cJSON *o = root->child; o != m; o = o->next)
            if (o->string != NULL && strcmp(o->string, key) == 0)
                return fail(x, "campaign: duplicate key '%s'", key);
    }
    dust_status st;
    cJSON *scene = cJSON_GetObjectItemCaseSensitive(root, "scene");
    x->searching = cJSON_GetObjectItemCaseSensitive(root, "search") != NULL;
    if ((st = read_name(x, cJSON_GetObjectItemCaseSensitive(root, "name"))) != DUST_OK ||
        (st = read_base_seed(x, cJSON_GetObjectItemCaseSensitive(root, "base_seed"))) != DUST_OK ||
        (st = read_description(x, cJSON_GetObjectItemCaseSensitive(root, "description"))) != DUST_OK ||
        (st = read_vary(x, cJSON_GetObjectItemCaseSensitive(root, "vary"))) != DUST_OK ||
        (st = read_search(x, cJSON_GetObjectItemCaseSensitive(root, "search"))) != DUST_OK ||
        (st = check_scene(x, scene)) != DUST_OK ||
        (st = read_report(x, cJSON_GetObjectItemCaseSensitive(root, "report"))) != DUST_OK ||
        (st = expand(x, scene)) != DUST_OK || (st = check_seeds(x)) != DUST_OK)
        return st;
    x->c->text = proto_json_exact_text(root, false);
    return x->c->text != NULL ? DUST_OK : no_memory(x, "keeping the campaign's text");
}

dust_status proto_campaign_parse(const char *json, size_t len, proto_campaign **out, char *err, size_t errlen)
{
    ctx x = {NULL, err, errlen, DUST_OK, false, false};
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    if (len > PROTO_CAMPAIGN_MAX_BYTES)
        return fail(&x, "campaign is %zu bytes, more than the limit of %u", len, (unsigned)PROTO_CAMPAIGN_MAX_BYTES);
    char perr[200];
    cJSON *root = proto_json_parse_document(json, len, "campaign", perr, sizeof perr);
    if (root == NULL)
        return fail(&x, "%s", perr);
    x.c = calloc(1, sizeof *x.c);
    if (x.c == NULL) {
        cJSON_Delete(root);
        return no_memory(&x, "reading the campaign");
    }
    dust_status st = parse_root(&x, root);
    cJSON_Delete(root);
    if (st != DUST_OK) {
        proto_campaign_destroy(&x.c);
        return st;
    }
    *out = x.c;
    return DUST_OK;
}

/* -------------------------------------------------------- search slots */

void proto_campaign_run_clear(proto_campaign_run *r)
{
    if (r == NULL)
        return;
    free(r->scene_json);
    memset(r, 0, sizeof *r);
    r->x = NAN;
}

dust_status proto_campaign_slot(const proto_campaign *c, size_t run, double x, proto_campaign_run *out, char *err,
                                size_t errlen)
{
    memset(out, 0, sizeof *out);
    out->x = NAN;
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    char num[40], where[600], why[PROTO_TEXT_MAX];
    if (!c->search.on || c->point_scenes == NULL) {
        snprintf(err, errlen, "campaign '%s' is not a search (it has no campaign.search)", c->name);
        return DUST_EINVAL;
    }
    if (run >= c->n_runs) {
        snprintf(err, errlen, "campaign '%s' has %zu search slots, not %zu", c->name, c->n_runs, run + 1);
        return DUST_EINVAL;
    }
    if (!isfinite(x)) {
        snprintf(err, errlen, "campaign.search: x = %s is not a finite number", proto_json_format_double(num, sizeof num, x));
        return DUST_EINVAL;
    }
    const proto_campaign_run *slot = &c->runs[run];
    double v = proto_campaign_search_round(c, x);
    cJSON *ps = cJSON_Parse(c->point_scenes[slot->point]);
    if (ps == NULL)
        return DUST_ENOMEM; /* the text was printed by proto_json_exact_text: only memory can fail */
    const cJSON *kind = path_get(ps, "setup.kind");
    bool collision = !(cJSON_IsString(kind) && strcmp(kind->valuestring, "pair") == 0);
    proto_campaign_run r;
    memset(&r, 0, sizeof r);
    snprintf(r.id, sizeof r.id, "%s", slot->id);
    r.point = slot->point;
    r.run = slot->run;
    r.seed = slot->seed;
    bool refused = false;
    dust_status st = build_scene(ps, c->search.key, v, collision, slot->seed, &r, &refused, why, sizeof why);
    cJSON_Delete(ps);
    if (st != DUST_OK) {
        free(r.scene_json);
        if (st != DUST_ENOMEM)
            snprintf(err, errlen, "campaign group %zu (%s) at %s = %s: %s", slot->point,
                     proto_campaign_point_text(c, slot->point, where, sizeof where), c->search.key,
                     proto_json_format_double(num, sizeof num, v), why);
        else
            snprintf(err, errlen, "out of memory building search slot %s", slot->id);
        return st;
    }
    r.x = v;
    *out = r;
    return DUST_OK;
}

double proto_campaign_search_cost(const proto_campaign *c, size_t point, double x)
{
    if (!c->search.on || point >= c->n_points)
        return 1.0;
    proto_campaign_run r;
    char err[PROTO_TEXT_MAX];
    if (proto_campaign_slot(c, point * c->runs_per_point, x, &r, err, sizeof err) != DUST_OK)
        return 1.0;
    const dust_scene *sc = &r.resolved;
    double n = dust_scene_particle_estimate(sc);
    double dt = sc->time_step * dust_time_unit(&sc->material);
    double steps = dt > 0 ? ceil(sc->stop.max_time / dt) : 1.0;
    proto_campaign_run_clear(&r);
    double cost = n * (steps >= 1 ? steps : 1.0);
    return isfinite(cost) && cost > 0 ? cost : 1.0;
}
