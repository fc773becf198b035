/*
 * aggregates/registry.c -- the registry of aggregate methods (like effects/registry.c
 * for the contact effects) and what the methods share (aggregates/aggregates.h).
 *
 * Registry.  One row per method: its name, build function, check function,
 * whether it reads a particle set, and a one-line description.  Adding a
 * method is a file aggregates/<name>.c with its build and check functions and
 * a row here; the scene format (proto/scene.c) lists the registered names
 * and the result records the name (proto/result.c).  Every build function
 * has the signature dust_aggregate_build_fn (dust.h).
 *
 * Structure report (every method):
 *   X    = sum m_i x_i / sum m_i                        centre of mass, m
 *   R_g  = sqrt(sum m_i |x_i - X|^2 / sum m_i)          radius of gyration, m
 *   R_c  = sqrt(5/3) R_g                                characteristic radius, m
 *          (a homogeneous sphere of radius R_c has the radius of gyration
 *          R_g; Mukai et al. 1992, A&A 262, 315)
 *   phi  = sum r_i^3 / R_c^3                            filling factor by R_c
 *          (N (r1/R_c)^3 for equal grains; 0 when R_c = 0, i.e. N = 1)
 *   C    = 2 N_contacts / N                             coordination number (§14)
 * with m_i = (4/3) pi rho r_i^3 of the particle's material.
 *
 * Hash grid and ray cast: see aggregates/aggregates.h.  The cell edge is at
 * least the contact distance D, so a sphere centre within D of a point lies
 * in one of the 27 cells around the point's cell; the ray walk uses the
 * 3-D DDA of Amanatides & Woo (1987, Eurographics, "A fast voxel traversal
 * algorithm for ray tracing").
 *
 * Neighbour pairs: a cell list sorted by packed cell key; each particle
 * looks up the 27 cells around its own by binary search.  O(N log N).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"

/* ------------------------------------------------------------ registry */

static const agg_method methods[] = {
    {"cpe", agg_cpe_build, agg_cpe_check, false,
     "close packing and particle extraction: fcc lattice cut to a sphere, random connectivity-preserving "
     "extraction to the filling factor, optionally tuned to a coordination number (docs/model.md §14)"},
    {"bpca", agg_bpca_build, agg_ballistic_check, false,
     "ballistic particle-cluster aggregation: single grains on straight lines from random directions stick "
     "where they first touch (fractal dimension about 3)"},
    {"bcca", agg_bcca_build, agg_ballistic_check, false,
     "ballistic cluster-cluster aggregation: equal clusters from random directions stick where they first "
     "touch (fractal dimension about 1.9-2.0)"},
    {"compressed", agg_compressed_build, agg_compressed_check, false,
     "a bpca or bcca aggregate compressed by a spherical wall closing in at a slow speed, with the full "
     "contact model running, released and relaxed, to a target filling factor phi(R_c) within 0.01"},
    {"file", agg_file_build, agg_file_check, true,
     "positions (and radii, species, contacts) read from a CSV file, an H5MD snapshot or a checkpoint, "
     "optionally only the largest connected cluster (a remnant)"},
};
#define N_METHODS (sizeof methods / sizeof methods[0])

const agg_method *agg_method_find(const char *name)
{
    if (name == NULL || name[0] == '\0')
        return &methods[0];
    for (size_t i = 0; i < N_METHODS; i++)
        if (strcmp(methods[i].name, name) == 0)
            return &methods[i];
    return NULL;
}

const char *dust_aggregate_method_registered(int i)
{
    return (i >= 0 && (size_t)i < N_METHODS) ? methods[i].name : NULL;
}

const char *dust_aggregate_method_description(const char *name)
{
    const agg_method *m = agg_method_find(name);
    return m ? m->description : NULL;
}

bool dust_aggregate_needs_file(const dust_aggregate_params *p)
{
    const agg_method *m = agg_method_find(p->method);
    return m != NULL && m->needs_file;
}

static const agg_method *find_or_fail(const dust_aggregate_params *p, const char *path, char *err, size_t errlen)
{
    if (memchr(p->method, '\0', sizeof p->method) == NULL) {
        if (err)
            snprintf(err, errlen, "%s.method is not a terminated string", path);
        return NULL;
    }
    const agg_method *m = agg_method_find(p->method);
    if (m == NULL && err) {
        int k = snprintf(err, errlen, "%s.method: unknown method '%s' (known:", path, p->method);
        for (size_t i = 0; i < N_METHODS && k >= 0 && (size_t)k < errlen; i++)
            k += snprintf(err + k, errlen - (size_t)k, " %s", methods[i].name);
        if (k >= 0 && (size_t)k < errlen)
            snprintf(err + k, errlen - (size_t)k, ")");
    }
    return m;
}

dust_status dust_aggregate_check(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                 char *err, size_t errlen)
{
    const agg_method *am = find_or_fail(p, path, err, errlen);
    if (am == NULL)
        return DUST_EINVAL;
    char sub[160];
    snprintf(sub, sizeof sub, "%s.material", path);
    dust_status st = dust_material_check(m, sub, err, errlen);
    if (st != DUST_OK)
        return st;
    return am->check(p, m, path, err, errlen);
}

dust_status dust_aggregate_build(const dust_aggregate_params *p, const dust_material *m,
                                 const dust_particle_set *loaded, dust_rng *rng, dust_system *sys,
                                 dust_aggregate_report *rep, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!p || !m || !rng || !sys) {
        if (err)
            snprintf(err, errlen, "dust_aggregate_build: NULL argument");
        return DUST_EINVAL;
    }
    const agg_method *am = find_or_fail(p, "aggregate", err, errlen);
    if (am == NULL)
        return DUST_EINVAL;
    if (am->needs_file && loaded == NULL) {
        if (err)
            snprintf(err, errlen, "aggregate: method '%s' needs the particle set read from its file (the caller "
                                  "reads it; see dust_job_new_loaded)",
                     am->name);
        return DUST_EINVAL;
    }
    dust_aggregate_report local;
    dust_aggregate_report *r = rep ? rep : &local;
    memset(r, 0, sizeof *r);
    dust_status st = am->build(p, m, am->needs_file ? loaded : NULL, rng, sys, r, err, errlen);
    if (st != DUST_OK || !p->relax)
        return st;
    /* "relax": true (any method): to rest, then the structure measured again
     * (cpe keeps its profile radius R_agg; the method's own numbers stay) */
    dust_relax_report rr;
    char sub[400];
    st = dust_aggregate_relax(sys, NULL, &rr, sub, sizeof sub);
    if (st == DUST_OK) {
        double rp = strcmp(am->name, "cpe") == 0 ? r->profile_radius : 0.0;
        st = agg_report_structure(sys, r);
        if (st == DUST_OK)
            agg_report_profile(sys, rp, r);
        if (st == DUST_OK && r->components != 1) {
            snprintf(sub, sizeof sub, "aggregate: the relaxation left %zu connected components", r->components);
            st = DUST_EINVAL;
        }
        r->relax_steps = (size_t)rr.steps;
        r->relax_kinetic = rr.energy_scale > 0.0 ? rr.kinetic_per_grain / rr.energy_scale : 0.0;
    }
    if (st != DUST_OK) {
        dust_system_free(sys);
        if (err)
            snprintf(err, errlen, "%s (relax)", sub);
    }
    return st;
}

/* Measured fits of the characteristic radius (tests/unit/test_ballistic.c
 * measures them again): R_c / r1 = a N^(1/D) over N = 64..4096, equilibrium
 * spacing. */
#define AGG_BPCA_RC_A 1.94
#define AGG_BPCA_RC_D 3.0
#define AGG_BCCA_RC_A 1.24
#define AGG_BCCA_RC_D 1.9

double dust_aggregate_radius_estimate(const dust_aggregate_params *p, double r1)
{
    const agg_method *am = agg_method_find(p->method);
    if (am == NULL)
        return 0.0;
    if (strcmp(am->name, "cpe") == 0)
        return p->radius_over_r1 * r1;
    double n = (double)p->n_particles;
    if (strcmp(am->name, "bpca") == 0)
        return AGG_BPCA_RC_A * r1 * pow(n, 1.0 / AGG_BPCA_RC_D);
    if (strcmp(am->name, "bcca") == 0)
        return AGG_BCCA_RC_A * r1 * pow(n, 1.0 / AGG_BCCA_RC_D);
    if (strcmp(am->name, "compressed") == 0 && p->filling_factor > 0.0)
        return r1 * cbrt((double)p->from_n_particles / p->filling_factor); /* phi(R_c) = N (r1/R_c)^3 */
    return 0.0;
}

double agg_bond_length(const dust_material *m, dust_spacing spacing)
{
    if (spacing == DUST_SPACING_TOUCHING)
        return 2.0 * m->radius;
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    return 2.0 * m->radius - pc.delta0;
}

dust_status agg_ballistic_check(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                char *err, size_t errlen)
{
    (void)m;
    if (p->n_particles < 1 || p->n_particles > AGG_BALLISTIC_MAX_N) {
        if (err)
            snprintf(err, errlen, "%s.n_particles must be in [1, %u], got %llu", path, AGG_BALLISTIC_MAX_N,
                     (unsigned long long)p->n_particles);
        return DUST_EINVAL;
    }
    if (p->spacing != DUST_SPACING_EQUILIBRIUM && p->spacing != DUST_SPACING_TOUCHING) {
        if (err)
            snprintf(err, errlen, "%s.spacing must be equilibrium (0) or touching (1), got %d", path, (int)p->spacing);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

dust_status agg_ballistic_finish(const char *method, dust_status st, size_t n, double *x, int32_t *pairs,
                                 size_t n_pairs, const dust_material *m, size_t misses, dust_system *sys,
                                 dust_aggregate_report *rep, char *err, size_t errlen)
{
    memset(sys, 0, sizeof *sys);
    if (st == DUST_OK && n_pairs > (size_t)INT32_MAX)
        st = DUST_EINVAL;
    if (st == DUST_OK)
        st = dust_system_alloc(sys, n, n_pairs);
    if (st != DUST_OK) {
        free(x);
        free(pairs);
        if (err)
            snprintf(err, errlen, "aggregate: %s building a %s aggregate of %zu grains",
                     st == DUST_EINVAL ? "a position outside the grid's range" : "out of memory", method, n);
        return st;
    }
    memcpy(sys->x, x, 3 * n * sizeof *x);
    free(x);
    agg_sort_contacts(pairs, n_pairs);
    if (n_pairs)
        memcpy(sys->contacts, pairs, 2 * n_pairs * sizeof *pairs);
    free(pairs);
    sys->n_materials = 1;
    sys->materials[0] = *m;
    memset(sys->material, 0, n);
    memset(sys->v, 0, 3 * n * sizeof *sys->v);
    memset(sys->w, 0, 3 * n * sizeof *sys->w);
    agg_centre(sys);
    st = agg_report_structure(sys, rep);
    rep->misses = misses;
    if (st == DUST_OK && rep->components != 1) {
        st = DUST_EINTERNAL;
        if (err)
            snprintf(err, errlen, "aggregate: %s left %zu connected components", method, rep->components);
    }
    if (st != DUST_OK)
        dust_system_free(sys);
    return st;
}

/* ----------------------------------------------------------- structure */

static double particle_mass(const dust_system *sys, size_t i)
{
    const dust_material *m = &sys->materials[sys->material[i]];
    return m->density * m->radius * m->radius * m->radius; /* (4/3) pi cancels in every ratio */
}

void agg_centre_of_mass(const dust_system *sys, double c[3])
{
    double s[3] = {0.0, 0.0, 0.0}, mt = 0.0;
    for (size_t i = 0; i < sys->n; i++) {
        double mi = particle_mass(sys, i);
        mt += mi;
        for (int d = 0; d < 3; d++)
            s[d] += mi * sys->x[3 * i + d];
    }
    for (int d = 0; d < 3; d++)
        c[d] = mt > 0.0 ? s[d] / mt : 0.0;
}

void agg_centre(dust_system *sys)
{
    for (int pass = 0; pass < 2; pass++) {
        double c[3];
        agg_centre_of_mass(sys, c);
        for (size_t i = 0; i < sys->n; i++)
            for (int d = 0; d < 3; d++)
                sys->x[3 * i + d] -= c[d];
    }
}

dust_status agg_report_structure(const dust_system *sys, dust_aggregate_report *rep)
{
    size_t n = sys->n;
    rep->n = n;
    rep->contacts = sys->n_contacts;
    rep->coordination = dust_coordination(n, sys->n_contacts);
    memset(rep->histogram, 0, sizeof rep->histogram);
    uint32_t *deg = calloc(n ? n : 1, sizeof *deg);
    if (deg == NULL)
        return DUST_ENOMEM;
    for (size_t k = 0; k < sys->n_contacts; k++) {
        deg[sys->contacts[2 * k]]++;
        deg[sys->contacts[2 * k + 1]]++;
    }
    for (size_t i = 0; i < n; i++)
        rep->histogram[deg[i] < 12 ? deg[i] : 12]++;
    free(deg);
    dust_fragments f;
    dust_status st = dust_fragments_compute(n, sys->contacts, sys->n_contacts, &f);
    if (st != DUST_OK)
        return st;
    rep->components = f.n_fragments;
    dust_fragments_free(&f);

    double c[3], mt = 0.0, s2 = 0.0, vol = 0.0;
    agg_centre_of_mass(sys, c);
    for (size_t i = 0; i < n; i++) {
        double mi = particle_mass(sys, i), r = sys->materials[sys->material[i]].radius;
        double dx = sys->x[3 * i] - c[0], dy = sys->x[3 * i + 1] - c[1], dz = sys->x[3 * i + 2] - c[2];
        mt += mi;
        s2 += mi * (dx * dx + dy * dy + dz * dz);
        vol += r * r * r;
    }
    rep->radius_of_gyration = mt > 0.0 ? sqrt(s2 / mt) : 0.0;
    rep->characteristic_radius = sqrt(5.0 / 3.0) * rep->radius_of_gyration;
    double rc = rep->characteristic_radius;
    rep->filling_factor = rc > 0.0 ? vol / (rc * rc * rc) : 0.0;
    agg_report_profile(sys, 0.0, rep);
    return DUST_OK;
}

void agg_report_profile(const dust_system *sys, double rp, dust_aggregate_report *rep)
{
    double c[3];
    agg_centre_of_mass(sys, c);
    if (!(rp > 0.0)) {
        double r2max = 0.0;
        for (size_t i = 0; i < sys->n; i++) {
            double dx = sys->x[3 * i] - c[0], dy = sys->x[3 * i + 1] - c[1], dz = sys->x[3 * i + 2] - c[2];
            r2max = fmax(r2max, dx * dx + dy * dy + dz * dz);
        }
        rp = sqrt(r2max);
    }
    double vol[5] = {0.0};
    memset(rep->profile, 0, sizeof rep->profile);
    rep->profile_radius = rp;
    double rp3 = rp * rp * rp;
    for (size_t i = 0; i < sys->n; i++) {
        double dx = sys->x[3 * i] - c[0], dy = sys->x[3 * i + 1] - c[1], dz = sys->x[3 * i + 2] - c[2];
        double r2 = dx * dx + dy * dy + dz * dz;
        int s = rp3 > 0.0 ? (int)floor(5.0 * r2 * sqrt(r2) / rp3) : 4;
        s = s < 0 ? 0 : (s > 4 ? 4 : s);
        double ri = sys->materials[sys->material[i]].radius;
        rep->profile[s]++;
        vol[s] += ri * ri * ri;
    }
    for (int s = 0; s < 5; s++)
        rep->profile_filling[s] = rp3 > 0.0 ? vol[s] / (rp3 / 5.0) : 0.0;
}

static int cmp_pair(const void *a, const void *b)
{
    const int32_t *p = a, *q = b;
    if (p[0] != q[0])
        return p[0] < q[0] ? -1 : 1;
    return (p[1] > q[1]) - (p[1] < q[1]);
}

void agg_sort_contacts(int32_t *pairs, size_t n_contacts)
{
    if (n_contacts > 1)
        qsort(pairs, n_contacts, 2 * sizeof *pairs, cmp_pair);
}

/* ------------------------------------------------------------ geometry */

void agg_random_rotation(dust_rng *rng, double r[9])
{
    const double two_pi = 6.283185307179586476925287;
    double u1 = dust_rng_uniform(rng), u2 = dust_rng_uniform(rng), u3 = dust_rng_uniform(rng);
    double a = sqrt(1.0 - u1), b = sqrt(u1);
    double qx = a * sin(two_pi * u2), qy = a * cos(two_pi * u2);
    double qz = b * sin(two_pi * u3), qw = b * cos(two_pi * u3);
    r[0] = 1.0 - 2.0 * (qy * qy + qz * qz);
    r[1] = 2.0 * (qx * qy - qw * qz);
    r[2] = 2.0 * (qx * qz + qw * qy);
    r[3] = 2.0 * (qx * qy + qw * qz);
    r[4] = 1.0 - 2.0 * (qx * qx + qz * qz);
    r[5] = 2.0 * (qy * qz - qw * qx);
    r[6] = 2.0 * (qx * qz - qw * qy);
    r[7] = 2.0 * (qy * qz + qw * qx);
    r[8] = 1.0 - 2.0 * (qx * qx + qy * qy);
}

void agg_random_direction(dust_rng *rng, double d[3])
{
    const double two_pi = 6.283185307179586476925287;
    double z = 2.0 * dust_rng_uniform(rng) - 1.0;
    double ph = two_pi * dust_rng_uniform(rng);
    double s = sqrt(fmax(0.0, 1.0 - z * z));
    d[0] = s * cos(ph);
    d[1] = s * sin(ph);
    d[2] = z;
}

void agg_basis(const double d[3], double e1[3], double e2[3])
{
    /* e1: d x (the axis least aligned with d), normalised; e2 = d x e1 */
    double a[3] = {0.0, 0.0, 0.0};
    int k = fabs(d[0]) <= fabs(d[1]) ? (fabs(d[0]) <= fabs(d[2]) ? 0 : 2) : (fabs(d[1]) <= fabs(d[2]) ? 1 : 2);
    a[k] = 1.0;
    e1[0] = d[1] * a[2] - d[2] * a[1];
    e1[1] = d[2] * a[0] - d[0] * a[2];
    e1[2] = d[0] * a[1] - d[1] * a[0];
    double l = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int c = 0; c < 3; c++)
        e1[c] /= l;
    e2[0] = d[1] * e1[2] - d[2] * e1[1];
    e2[1] = d[2] * e1[0] - d[0] * e1[2];
    e2[2] = d[0] * e1[1] - d[1] * e1[0];
}

/* --------------------------------------------------- hash grid of spheres */

#define GRID_BIAS 1048576       /* 2^20: cell coordinates in (-2^20, 2^20) */
#define GRID_LIMIT 1048575

static uint64_t grid_pack(long ix, long iy, long iz)
{
    return ((uint64_t)(ix + GRID_BIAS) << 42) | ((uint64_t)(iy + GRID_BIAS) << 21) | (uint64_t)(iz + GRID_BIAS);
}

static size_t grid_slot(const agg_grid *g, uint64_t key)
{
    uint64_t h = key * 0x9E3779B97F4A7C15ull;
    h ^= h >> 29;
    return (size_t)(h & (uint64_t)(g->cap - 1));
}

dust_status agg_grid_init(agg_grid *g, double h, size_t n_hint)
{
    memset(g, 0, sizeof *g);
    g->h = h;
    size_t cap = 64;
    while (cap < 2 * n_hint + 64)
        cap *= 2;
    g->cap = cap;
    g->key = calloc(cap, sizeof *g->key);
    g->head = malloc(cap * sizeof *g->head);
    g->next_cap = n_hint ? n_hint : 16;
    g->next = malloc(g->next_cap * sizeof *g->next);
    if (!g->key || !g->head || !g->next) {
        agg_grid_free(g);
        return DUST_ENOMEM;
    }
    return DUST_OK;
}

void agg_grid_free(agg_grid *g)
{
    free(g->key);
    free(g->head);
    free(g->next);
    memset(g, 0, sizeof *g);
}

static dust_status grid_grow(agg_grid *g)
{
    size_t nc = 2 * g->cap;
    uint64_t *nk = calloc(nc, sizeof *nk);
    int32_t *nh = malloc(nc * sizeof *nh);
    if (!nk || !nh) {
        free(nk);
        free(nh);
        return DUST_ENOMEM;
    }
    uint64_t *ok = g->key;
    int32_t *oh = g->head;
    size_t oc = g->cap;
    g->key = nk;
    g->head = nh;
    g->cap = nc;
    for (size_t s = 0; s < oc; s++) {
        if (ok[s] == 0)
            continue;
        size_t t = grid_slot(g, ok[s]);
        while (g->key[t] != 0)
            t = (t + 1) & (g->cap - 1);
        g->key[t] = ok[s];
        g->head[t] = oh[s];
    }
    free(ok);
    free(oh);
    return DUST_OK;
}

static bool grid_cell_of(const agg_grid *g, const double p[3], long c[3])
{
    for (int d = 0; d < 3; d++) {
        double f = floor(p[d] / g->h);
        if (!(f > -(double)GRID_LIMIT && f < (double)GRID_LIMIT))
            return false;
        c[d] = (long)f;
    }
    return true;
}

static int32_t grid_head(const agg_grid *g, long ix, long iy, long iz)
{
    if (ix <= -GRID_LIMIT || ix >= GRID_LIMIT || iy <= -GRID_LIMIT || iy >= GRID_LIMIT || iz <= -GRID_LIMIT ||
        iz >= GRID_LIMIT)
        return -1;
    uint64_t key = grid_pack(ix, iy, iz);
    size_t s = grid_slot(g, key);
    while (g->key[s] != 0) {
        if (g->key[s] == key)
            return g->head[s];
        s = (s + 1) & (g->cap - 1);
    }
    return -1;
}

dust_status agg_grid_insert(agg_grid *g, int32_t i, const double p[3])
{
    long c[3];
    if (i < 0 || !grid_cell_of(g, p, c))
        return DUST_EINVAL;
    if ((size_t)i >= g->next_cap) {
        size_t nc = g->next_cap;
        while (nc <= (size_t)i)
            nc *= 2;
        int32_t *nn = realloc(g->next, nc * sizeof *nn);
        if (nn == NULL)
            return DUST_ENOMEM;
        g->next = nn;
        g->next_cap = nc;
    }
    if (2 * (g->used + 1) > g->cap && grid_grow(g) != DUST_OK)
        return DUST_ENOMEM;
    uint64_t key = grid_pack(c[0], c[1], c[2]);
    size_t s = grid_slot(g, key);
    while (g->key[s] != 0 && g->key[s] != key)
        s = (s + 1) & (g->cap - 1);
    if (g->key[s] == 0) {
        g->key[s] = key;
        g->head[s] = -1;
        g->used++;
    }
    g->next[i] = g->head[s];
    g->head[s] = i;
    return DUST_OK;
}

void agg_grid_near(const agg_grid *g, const double p[3], void (*fn)(int32_t j, void *ctx), void *ctx)
{
    long c[3];
    if (!grid_cell_of(g, p, c))
        return;
    for (long a = c[0] - 1; a <= c[0] + 1; a++)
        for (long b = c[1] - 1; b <= c[1] + 1; b++)
            for (long e = c[2] - 1; e <= c[2] + 1; e++)
                for (int32_t j = grid_head(g, a, b, e); j >= 0; j = g->next[j])
                    fn(j, ctx);
}

void agg_grid_ray(const agg_grid *g, const double *x, const double o[3], const double d[3], double D, double t0,
                  double t1, double *t_hit, int32_t *hit)
{
    *hit = -1;
    *t_hit = INFINITY;
    if (!(t0 <= t1))
        return;
    double p[3] = {o[0] + t0 * d[0], o[1] + t0 * d[1], o[2] + t0 * d[2]};
    long c[3];
    if (!grid_cell_of(g, p, c))
        return;
    const double h = g->h, D2 = D * D;
    long step[3];
    double tmax[3], tdelta[3];
    for (int a = 0; a < 3; a++) {
        if (d[a] > 0.0) {
            step[a] = 1;
            tmax[a] = t0 + ((double)(c[a] + 1) * h - p[a]) / d[a];
            tdelta[a] = h / d[a];
        } else if (d[a] < 0.0) {
            step[a] = -1;
            tmax[a] = t0 + ((double)c[a] * h - p[a]) / d[a];
            tdelta[a] = -h / d[a];
        } else {
            step[a] = 0;
            tmax[a] = INFINITY;
            tdelta[a] = INFINITY;
        }
    }
    double t_entry = t0, best = INFINITY;
    int32_t best_j = -1;
    /* a safety bound: the walk crosses at most this many cells */
    long max_cells = (long)(3.0 * (t1 - t0) / h) + 8;
    for (long walked = 0; walked < max_cells; walked++) {
        if (t_entry > t1 || t_entry >= best + D)
            break;
        for (long a = c[0] - 1; a <= c[0] + 1; a++)
            for (long b = c[1] - 1; b <= c[1] + 1; b++)
                for (long e = c[2] - 1; e <= c[2] + 1; e++)
                    for (int32_t j = grid_head(g, a, b, e); j >= 0; j = g->next[j]) {
                        const double *xj = x + 3 * (size_t)j;
                        double w0 = xj[0] - o[0], w1 = xj[1] - o[1], w2 = xj[2] - o[2];
                        double s = w0 * d[0] + w1 * d[1] + w2 * d[2];
                        double b2 = w0 * w0 + w1 * w1 + w2 * w2 - s * s;
                        if (!(b2 < D2))
                            continue;
                        double t = s - sqrt(D2 - b2);
                        if (t < t0 || t > t1)
                            continue;
                        if (t < best || (t == best && j < best_j)) {
                            best = t;
                            best_j = j;
                        }
                    }
        int a = tmax[0] <= tmax[1] ? (tmax[0] <= tmax[2] ? 0 : 2) : (tmax[1] <= tmax[2] ? 1 : 2);
        if (!isfinite(tmax[a]))
            break;
        t_entry = tmax[a];
        c[a] += step[a];
        tmax[a] += tdelta[a];
    }
    *hit = best_j;
    *t_hit = best;
}

/* ------------------------------------------------------ neighbour pairs */

typedef struct cell_rec {
    uint64_t key;
    int32_t idx;
} cell_rec;

static int cmp_cell_rec(const void *a, const void *b)
{
    const cell_rec *p = a, *q = b;
    if (p->key != q->key)
        return p->key < q->key ? -1 : 1;
    return (p->idx > q->idx) - (p->idx < q->idx);
}

/* First record with key >= k. */
static size_t lower_bound(const cell_rec *r, size_t n, uint64_t k)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (r[mid].key < k)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

typedef struct pair_buf {
    int32_t *pairs;
    double *dist;
    size_t n, cap;
} pair_buf;

static dust_status pair_push(pair_buf *b, int32_t i, int32_t j, double d)
{
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 1024;
        int32_t *np = realloc(b->pairs, 2 * nc * sizeof *np);
        if (np == NULL)
            return DUST_ENOMEM;
        b->pairs = np;
        double *nd = realloc(b->dist, nc * sizeof *nd);
        if (nd == NULL)
            return DUST_ENOMEM;
        b->dist = nd;
        b->cap = nc;
    }
    b->pairs[2 * b->n] = i;
    b->pairs[2 * b->n + 1] = j;
    b->dist[b->n] = d;
    b->n++;
    return DUST_OK;
}

typedef struct pair_dist {
    int32_t i, j;
    double d;
} pair_dist;

static int cmp_pair_dist(const void *a, const void *b)
{
    const pair_dist *p = a, *q = b;
    if (p->i != q->i)
        return p->i < q->i ? -1 : 1;
    return (p->j > q->j) - (p->j < q->j);
}

dust_status agg_pairs_within(size_t n, const double *x, const double *radius, double r_all, double extra,
                             int32_t **pairs, double **dist, size_t *n_pairs)
{
    *pairs = NULL;
    *dist = NULL;
    *n_pairs = 0;
    if (n < 2)
        return DUST_OK;
    double rmax = r_all;
    if (radius != NULL) {
        rmax = 0.0;
        for (size_t i = 0; i < n; i++)
            rmax = fmax(rmax, radius[i]);
    }
    const double h = 2.0 * rmax + extra;
    if (!(h > 0.0) || !isfinite(h))
        return DUST_EINVAL;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 3; d++) {
            lo[d] = fmin(lo[d], x[3 * i + d]);
            hi[d] = fmax(hi[d], x[3 * i + d]);
        }
    for (int d = 0; d < 3; d++)
        if (!((hi[d] - lo[d]) / h < 2.0e6))
            return DUST_EINVAL; /* 21 bits per coordinate */
    cell_rec *rec = malloc(n * sizeof *rec);
    long *cell = malloc(3 * n * sizeof *cell);
    if (!rec || !cell) {
        free(rec);
        free(cell);
        return DUST_ENOMEM;
    }
    for (size_t i = 0; i < n; i++) {
        for (int d = 0; d < 3; d++)
            cell[3 * i + d] = (long)floor((x[3 * i + d] - lo[d]) / h);
        rec[i].key = ((uint64_t)cell[3 * i] << 42) | ((uint64_t)cell[3 * i + 1] << 21) | (uint64_t)cell[3 * i + 2];
        rec[i].idx = (int32_t)i;
    }
    qsort(rec, n, sizeof *rec, cmp_cell_rec);
    pair_buf b = {NULL, NULL, 0, 0};
    dust_status st = DUST_OK;
    for (size_t i = 0; i < n && st == DUST_OK; i++) {
        const long *ci = cell + 3 * i;
        double ri = radius ? radius[i] : r_all;
        for (long a = ci[0] - 1; a <= ci[0] + 1 && st == DUST_OK; a++)
            for (long bb = ci[1] - 1; bb <= ci[1] + 1 && st == DUST_OK; bb++)
                for (long e = ci[2] - 1; e <= ci[2] + 1 && st == DUST_OK; e++) {
                    if (a < 0 || bb < 0 || e < 0)
                        continue;
                    uint64_t k = ((uint64_t)a << 42) | ((uint64_t)bb << 21) | (uint64_t)e;
                    for (size_t r = lower_bound(rec, n, k); r < n && rec[r].key == k; r++) {
                        size_t j = (size_t)rec[r].idx;
                        if (j <= i)
                            continue;
                        double dx = x[3 * j] - x[3 * i], dy = x[3 * j + 1] - x[3 * i + 1],
                               dz = x[3 * j + 2] - x[3 * i + 2];
                        double dd = sqrt(dx * dx + dy * dy + dz * dz);
                        double rj = radius ? radius[j] : r_all;
                        if (dd < ri + rj + extra)
                            st = pair_push(&b, (int32_t)i, (int32_t)j, dd);
                    }
                }
    }
    free(rec);
    free(cell);
    if (st != DUST_OK) {
        free(b.pairs);
        free(b.dist);
        return st;
    }
    /* ascending by (i, j): i already ascends, j within an i does not */
    pair_dist *pd = malloc((b.n ? b.n : 1) * sizeof *pd);
    if (pd == NULL) {
        free(b.pairs);
        free(b.dist);
        return DUST_ENOMEM;
    }
    for (size_t k = 0; k < b.n; k++) {
        pd[k].i = b.pairs[2 * k];
        pd[k].j = b.pairs[2 * k + 1];
        pd[k].d = b.dist[k];
    }
    qsort(pd, b.n, sizeof *pd, cmp_pair_dist);
    for (size_t k = 0; k < b.n; k++) {
        b.pairs[2 * k] = pd[k].i;
        b.pairs[2 * k + 1] = pd[k].j;
        b.dist[k] = pd[k].d;
    }
    free(pd);
    *pairs = b.pairs;
    *dist = b.dist;
    *n_pairs = b.n;
    return DUST_OK;
}

/* -------------------------------------------------------- particle sets */

void dust_particle_set_free(dust_particle_set *s)
{
    if (s == NULL)
        return;
    free(s->x);
    free(s->radius);
    free(s->species);
    free(s->contacts);
    free(s->line);
    free(s->cluster);
    memset(s, 0, sizeof *s);
}

uint64_t dust_particle_set_hash(const dust_particle_set *s)
{
    uint64_t h = dust_fnv1a(DUST_FNV1A_BASIS, "dustdem particle set 1", 22);
    uint64_t n = s->n, nc = s->has_contacts ? s->n_contacts : 0;
    const unsigned char present[4] = {s->x != NULL, s->radius != NULL, s->species != NULL, s->has_contacts};
    h = dust_fnv1a(h, &n, sizeof n);
    h = dust_fnv1a(h, present, sizeof present);
    if (s->x)
        h = dust_fnv1a(h, s->x, 3 * s->n * sizeof *s->x);
    if (s->radius)
        h = dust_fnv1a(h, s->radius, s->n * sizeof *s->radius);
    if (s->species)
        h = dust_fnv1a(h, s->species, s->n);
    if (s->has_materials) {
        for (int a = 0; a < s->n_species && a < DUST_MAX_MATERIALS; a++) {
            const dust_material *m = &s->materials[a];
            double v[DUST_MATERIAL_FIELDS];
            dust_material_values(m, v);
            h = dust_fnv1a(h, v, sizeof v);
        }
    }
    h = dust_fnv1a(h, &nc, sizeof nc);
    if (nc && s->contacts)
        h = dust_fnv1a(h, s->contacts, 2 * nc * sizeof *s->contacts);
    return h;
}
