/*
 * aggregates/file.c -- the "file" aggregate method: an aggregate made of a
 * particle set read from a file (dust_particle_set, dust.h).
 *
 * Where the reading happens (dependencies point down): core/ reads no
 * files.  The caller resolves the scene's "path" or "job" and fills a
 * dust_particle_set -- daemon/state/particles.c reads CSV text with
 * proto/particles_csv.c and dustdem's own HDF5 files (H5MD snapshots and
 * checkpoints) with daemon/state/h5io.c -- then hands it to the job
 * (dust_job_new_loaded).  This file checks the set and turns it into one
 * aggregate; the checks name the particle by its file line (CSV) or its
 * dataset row (HDF5), through dust_particle_set.line and .origin.
 *
 * Materials.  A particle's radius is the set's radius (CSV column r, a
 * snapshot's /particles/all/radius, a checkpoint species' radius) or else
 * the material's.  Its constants are its species' own when the set carries
 * them (a checkpoint: a remnant keeps its materials) and the aggregate does
 * not set a material; otherwise the aggregate's material (or the scene's)
 * with the particle's radius.  Each distinct (constants, radius) is one
 * entry of the system's material table: at most DUST_MAX_MATERIALS.
 *
 * Checks, in order (each refusal names the particles):
 *   1. every position finite; every radius finite and > 0 (with the
 *      material's other ranges, dust_material_check);
 *   2. no two grains overlap by more than MAX_OVERLAP delta_0 of their pair
 *      (the engine's own limit for initial overlaps, sim.c): coincident or
 *      interpenetrating grains are not an aggregate;
 *   3. contacts: the set's contact list when it has one (a checkpoint: the
 *      contacts as the run left them, each within its breaking distance
 *      r_i + r_j + delta_c), else every pair with centre distance
 *      d < r_i + r_j + tol, tol = contact_tolerance (it must stay below
 *      delta_c of the pair, or such a contact would start past breaking).
 *      Default: 0.1 delta_c of the pair.  Positions written with few digits
 *      put touching grains a little apart; the tolerance takes them in (a
 *      contact found at a gap g starts stretched by g: the default keeps it
 *      within a tenth of its range before breaking; bonds at the
 *      equilibrium overlap delta_0 need no tolerance).  The default is
 *      relative to delta_c, not to the radius: delta_c grows only as
 *      R^(1/3) and is about 1e-3 r1 at r1 = 0.1 um (ice 8.4e-4 r1, silicate
 *      8.8e-4 r1), so any fixed fraction of the radius is above delta_c for
 *      some material (1e-3 of the mean radius, the old default, refused
 *      every file of 0.1 um silicate: 1.0e-10 m > delta_c = 8.76e-11 m).
 *      0.1 delta_c takes in positions written with 9 significant digits up
 *      to an extent of about 1e3 r1.  A simulation's state (a snapshot:
 *      run_state) has contacts
 *      stretched up to delta_c: there the default is 0.99 delta_c of the
 *      pair, which keeps every contact the run had (they break beyond
 *      delta_c) and adds the rare near pair that never touched;
 *   4. connectivity: with select "all" the contact graph must be one
 *      connected cluster; with "largest" only its largest cluster is kept
 *      (ties: the one holding the lowest particle index), renumbered in file
 *      order -- or, when the file labels its clusters (a snapshot's
 *      fragments, computed by the run from its real contacts), the
 *      particles of its cluster 0, which must then be connected by the
 *      contacts found.
 * The aggregate keeps its orientation, is centred on its centre of mass
 * and is at rest; pointers start along the bonds (the engine's default for
 * initial contacts: the tangential springs of a remnant start unstrained).
 * No random numbers are drawn.  Units SI (m).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"

#define MAX_OVERLAP 3.0        /* delta_0, as sim.c's MAX_INITIAL_OVERLAP */
#define DEFAULT_TOL_REL 0.1    /* of the pair's delta_c */
#define STATE_TOL_REL 0.99     /* of the pair's delta_c, for a simulation's state */

static bool job_id_ok(const char *s)
{
    const char *end = memchr(s, '\0', DUST_JOB_ID_MAX);
    size_t n = end ? (size_t)(end - s) : DUST_JOB_ID_MAX;
    if (n == 0 || n >= DUST_JOB_ID_MAX)
        return false;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
            return false;
    }
    return true;
}

dust_status agg_file_check(const dust_aggregate_params *p, const dust_material *m, const char *path, char *err,
                           size_t errlen)
{
    bool has_path = memchr(p->path, '\0', sizeof p->path) != NULL && p->path[0] != '\0';
    bool has_job = memchr(p->job, '\0', sizeof p->job) != NULL && p->job[0] != '\0';
    if (memchr(p->path, '\0', sizeof p->path) == NULL || memchr(p->job, '\0', sizeof p->job) == NULL) {
        if (err)
            snprintf(err, errlen, "%s: path or job is not a terminated string", path);
        return DUST_EINVAL;
    }
    if (has_path == has_job) {
        if (err)
            snprintf(err, errlen, "%s: method 'file' needs exactly one of \"path\" (a file or run directory) and "
                                  "\"job\" (a job of the job server)%s",
                     path, has_path ? ", not both" : "");
        return DUST_EINVAL;
    }
    if (has_job && !job_id_ok(p->job)) {
        if (err)
            snprintf(err, errlen, "%s.job must be 1-64 characters of [A-Za-z0-9_-]", path);
        return DUST_EINVAL;
    }
    if (p->select != DUST_SELECT_ALL && p->select != DUST_SELECT_LARGEST) {
        if (err)
            snprintf(err, errlen, "%s.select must be all (0) or largest (1), got %d", path, (int)p->select);
        return DUST_EINVAL;
    }
    double tol = p->contact_tolerance;
    if (!isnan(tol)) {
        dust_pair_constants pc;
        dust_pair_constants_compute(m, m, &pc);
        if (!(tol >= 0.0 && tol < pc.deltac)) {
            if (err)
                snprintf(err, errlen,
                         "%s.contact_tolerance must be in [0, delta_c) = [0, %.4g) m for this material (a contact "
                         "beyond delta_c would start past breaking), got %g",
                         path, pc.deltac, tol);
            return DUST_EINVAL;
        }
    }
    return DUST_OK;
}

/* "agg.csv line 12" or "x.h5: /particles/all/position row 11". */
static const char *who(char *buf, size_t cap, const dust_particle_set *s, size_t i)
{
    if (s->line != NULL)
        snprintf(buf, cap, "%s line %u", s->origin, (unsigned)s->line[i]);
    else
        snprintf(buf, cap, "%s row %zu", s->origin, i);
    return buf;
}

static const char *who_short(char *buf, size_t cap, const dust_particle_set *s, size_t i)
{
    if (s->line != NULL)
        snprintf(buf, cap, "line %u", (unsigned)s->line[i]);
    else
        snprintf(buf, cap, "row %zu", i);
    return buf;
}


typedef struct file_work {
    uint8_t *mat;        /* material index per particle */
    double *radius;      /* per particle, m */
    int32_t *pairs;      /* neighbour pairs within reach */
    double *dist;
    size_t n_pairs;
    int32_t *contacts;   /* the contact list */
    size_t n_contacts;
    int32_t *newidx;
} file_work;

static void file_work_free(file_work *w)
{
    free(w->mat);
    free(w->radius);
    free(w->pairs);
    free(w->dist);
    free(w->contacts);
    free(w->newidx);
}

#define FAIL(code, ...)                                                                                          \
    do {                                                                                                         \
        if (err)                                                                                                 \
            snprintf(err, errlen, __VA_ARGS__);                                                                  \
        st = (code);                                                                                             \
        goto out;                                                                                                \
    } while (0)

dust_status agg_file_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *s,
                           dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen)
{
    (void)rng;
    dust_status st = DUST_OK;
    file_work w;
    memset(&w, 0, sizeof w);
    memset(sys, 0, sizeof *sys);
    char a[400], b[64], c[64];
    const size_t n = s->n;
    if (n == 0 || s->x == NULL)
        FAIL(DUST_EINVAL, "%s holds no particles", s->origin);
    if (n > (size_t)INT32_MAX)
        FAIL(DUST_EINVAL, "%s holds %zu particles, more than %d", s->origin, n, INT32_MAX);

    /* 1. materials and radii */
    w.mat = malloc(n);
    w.radius = malloc(n * sizeof *w.radius);
    if (!w.mat || !w.radius)
        FAIL(DUST_ENOMEM, "out of memory reading %zu particles", n);
    const bool own = s->has_materials && !p->material_set;
    dust_material table[DUST_MAX_MATERIALS];
    int nt = 0;
    for (size_t i = 0; i < n; i++) {
        const double *xi = s->x + 3 * i;
        if (!isfinite(xi[0]) || !isfinite(xi[1]) || !isfinite(xi[2]))
            FAIL(DUST_EINVAL, "%s: the position is not finite", who(a, sizeof a, s, i));
        int sp = s->species ? s->species[i] : 0;
        if (own && sp >= s->n_species)
            FAIL(DUST_EINVAL, "%s: species %d, but the file defines %d", who(a, sizeof a, s, i), sp, s->n_species);
        dust_material mi = own ? s->materials[sp] : *m;
        if (s->radius != NULL)
            mi.radius = s->radius[i];
        if (!(isfinite(mi.radius) && mi.radius > 0.0))
            FAIL(DUST_EINVAL, "%s: the radius %g is not a finite number > 0", who(a, sizeof a, s, i), mi.radius);
        int k = 0;
        while (k < nt && !dust_material_same(&table[k], &mi))
            k++;
        if (k == nt) {
            if (nt == DUST_MAX_MATERIALS)
                FAIL(DUST_EINVAL, "%s: more than %d distinct materials and radii (at %s)", s->origin,
                     DUST_MAX_MATERIALS, who_short(b, sizeof b, s, i));
            char path[96];
            snprintf(path, sizeof path, "material of %s", who_short(b, sizeof b, s, i));
            if ((st = dust_material_check(&mi, path, a, sizeof a)) != DUST_OK)
                FAIL(st, "%s: %s", s->origin, a);
            table[nt++] = mi;
        }
        w.mat[i] = (uint8_t)k;
        w.radius[i] = mi.radius;
    }
    dust_pair_constants pcs[DUST_MAX_MATERIALS][DUST_MAX_MATERIALS];
    for (int i = 0; i < nt; i++)
        for (int j = 0; j < nt; j++)
            dust_pair_constants_compute(&table[i], &table[j], &pcs[i][j]);

    /* 2-3. neighbour pairs, overlaps, contacts by distance */
    const bool tol_set = !isnan(p->contact_tolerance);
    double dc_max = 0.0;
    for (int i = 0; i < nt; i++)
        for (int j = 0; j < nt; j++)
            dc_max = fmax(dc_max, pcs[i][j].deltac);
    const double reach = tol_set ? p->contact_tolerance : (s->run_state ? STATE_TOL_REL : DEFAULT_TOL_REL) * dc_max;
    st = agg_pairs_within(n, s->x, w.radius, 0.0, reach, &w.pairs, &w.dist, &w.n_pairs);
    if (st == DUST_ENOMEM)
        FAIL(st, "out of memory finding the neighbours of %zu particles", n);
    if (st != DUST_OK)
        FAIL(st, "%s: the particles spread over more than 2e6 grain diameters; not an aggregate", s->origin);
    for (size_t k = 0; k < w.n_pairs; k++) {
        size_t i = (size_t)w.pairs[2 * k], j = (size_t)w.pairs[2 * k + 1];
        const dust_pair_constants *pc = &pcs[w.mat[i]][w.mat[j]];
        double ov = w.radius[i] + w.radius[j] - w.dist[k];
        if (ov > MAX_OVERLAP * pc->delta0)
            FAIL(DUST_EOVERLAP,
                 "%s and %s: grains overlap by %.4g m (centres %.6g m apart), more than %g delta_0 = %.4g m; "
                 "not an aggregate of touching grains",
                 who(a, sizeof a, s, i), who_short(b, sizeof b, s, j), ov, w.dist[k], MAX_OVERLAP,
                 MAX_OVERLAP * pc->delta0);
    }
    if (s->has_contacts) {
        w.n_contacts = s->n_contacts;
        w.contacts = malloc((w.n_contacts ? w.n_contacts : 1) * 2 * sizeof *w.contacts);
        if (!w.contacts)
            FAIL(DUST_ENOMEM, "out of memory");
        for (size_t k = 0; k < w.n_contacts; k++) {
            int32_t i = s->contacts[2 * k], j = s->contacts[2 * k + 1];
            if (i < 0 || j < 0 || (size_t)i >= n || (size_t)j >= n || i == j)
                FAIL(DUST_EINVAL, "%s: contact %zu is (%d, %d), outside 0..%zu or a self-contact", s->origin, k, i, j,
                     n - 1);
            w.contacts[2 * k] = i < j ? i : j;
            w.contacts[2 * k + 1] = i < j ? j : i;
        }
        agg_sort_contacts(w.contacts, w.n_contacts);
        for (size_t k = 0; k < w.n_contacts; k++) {
            size_t i = (size_t)w.contacts[2 * k], j = (size_t)w.contacts[2 * k + 1];
            if (k > 0 && w.contacts[2 * k] == w.contacts[2 * k - 2] && w.contacts[2 * k + 1] == w.contacts[2 * k - 1])
                FAIL(DUST_EINVAL, "%s: the contact (%zu, %zu) is listed twice", s->origin, i, j);
            const dust_pair_constants *pc = &pcs[w.mat[i]][w.mat[j]];
            const double *xi = s->x + 3 * i, *xj = s->x + 3 * j;
            double d = sqrt((xi[0] - xj[0]) * (xi[0] - xj[0]) + (xi[1] - xj[1]) * (xi[1] - xj[1]) +
                            (xi[2] - xj[2]) * (xi[2] - xj[2]));
            if (d > w.radius[i] + w.radius[j] + pc->deltac)
                FAIL(DUST_EINVAL, "%s and %s: listed as a contact, but %.6g m apart, beyond the breaking distance "
                                  "r_i + r_j + delta_c = %.6g m",
                     who(a, sizeof a, s, i), who_short(b, sizeof b, s, j), d, w.radius[i] + w.radius[j] + pc->deltac);
        }
    } else {
        w.contacts = malloc((w.n_pairs ? w.n_pairs : 1) * 2 * sizeof *w.contacts);
        if (!w.contacts)
            FAIL(DUST_ENOMEM, "out of memory");
        for (size_t k = 0; k < w.n_pairs; k++) {
            size_t i = (size_t)w.pairs[2 * k], j = (size_t)w.pairs[2 * k + 1];
            const dust_pair_constants *pc = &pcs[w.mat[i]][w.mat[j]];
            double tol = tol_set ? p->contact_tolerance : (s->run_state ? STATE_TOL_REL : DEFAULT_TOL_REL) * pc->deltac;
            if (!(tol < pc->deltac))
                FAIL(DUST_EINVAL, "%s: contact_tolerance %g m is not below delta_c = %.4g m of the pair at %s and %s",
                     s->origin, tol, pc->deltac, who_short(b, sizeof b, s, i), who_short(c, sizeof c, s, j));
            if (w.dist[k] < w.radius[i] + w.radius[j] + tol) {
                w.contacts[2 * w.n_contacts] = (int32_t)i;
                w.contacts[2 * w.n_contacts + 1] = (int32_t)j;
                w.n_contacts++;
            }
        }
    }

    /* 4. connectivity: the file's own clusters decide which particles form
     * the largest (a snapshot's fragments: exactly the run's N_lar); the
     * kept particles must be connected by the contacts found */
    dust_fragments f;
    if (p->select == DUST_SELECT_LARGEST && s->cluster != NULL) {
        size_t kept_n = 0;
        for (size_t i = 0; i < n; i++)
            kept_n += s->cluster[i] == 0;
        if (kept_n == 0)
            FAIL(DUST_EINVAL, "%s: no particle is in cluster 0 (the largest) of the file", s->origin);
        size_t nk = 0;
        for (size_t k = 0; k < w.n_contacts; k++) {
            int32_t i = w.contacts[2 * k], j = w.contacts[2 * k + 1];
            if (s->cluster[i] == 0 && s->cluster[j] == 0) {
                w.contacts[2 * nk] = i;
                w.contacts[2 * nk + 1] = j;
                nk++;
            }
        }
        w.n_contacts = nk;
    }
    if ((st = dust_fragments_compute(n, w.contacts, w.n_contacts, &f)) != DUST_OK)
        FAIL(st, "out of memory computing the clusters of %zu particles", n);
    if (p->select == DUST_SELECT_LARGEST && s->cluster != NULL) {
        /* every particle of cluster 0 must be in one component of the contacts found */
        int32_t lab = -1;
        bool one = true;
        for (size_t i = 0; i < n && one; i++) {
            if (s->cluster[i] != 0)
                continue;
            if (lab < 0)
                lab = f.label[i];
            one = f.label[i] == lab;
        }
        if (!one) {
            dust_fragments_free(&f);
            FAIL(DUST_EINVAL,
                 "%s: the particles of the file's largest cluster are not connected by the contacts found from "
                 "distances (contact_tolerance too small?)",
                 s->origin);
        }
        for (size_t i = 0; i < n; i++) /* label 0: cluster 0 of the file; the rest out */
            f.label[i] = s->cluster[i] == 0 ? 0 : 1;
        f.sizes[0] = 0;
        for (size_t i = 0; i < n; i++)
            f.sizes[0] += s->cluster[i] == 0;
    }
    size_t keep = f.n_fragments ? f.sizes[0] : 0;
    if (f.n_fragments > 1 && p->select == DUST_SELECT_ALL) {
        size_t first_out = 0;
        while (first_out < n && f.label[first_out] == f.label[0])
            first_out++;
        size_t nf = f.n_fragments, big = f.sizes[0];
        dust_fragments_free(&f);
        FAIL(DUST_EINVAL,
             "%s: the particles form %zu separate clusters, not one (the largest has %zu of %zu; %s is not "
             "connected to %s); to keep only the largest, set \"select\": \"largest\"",
             s->origin, nf, big, n, who_short(b, sizeof b, s, first_out), who_short(c, sizeof c, s, 0));
    }
    w.newidx = malloc(n * sizeof *w.newidx);
    if (!w.newidx) {
        dust_fragments_free(&f);
        FAIL(DUST_ENOMEM, "out of memory");
    }
    size_t kept = 0, kept_c = 0;
    for (size_t i = 0; i < n; i++)
        w.newidx[i] = f.label[i] == 0 ? (int32_t)kept++ : -1;
    dust_fragments_free(&f);
    for (size_t k = 0; k < w.n_contacts; k++)
        kept_c += w.newidx[w.contacts[2 * k]] >= 0;
    if (kept != keep)
        FAIL(DUST_EINTERNAL, "aggregate: kept %zu particles of a cluster of %zu", kept, keep);
    if ((st = dust_system_alloc(sys, kept, kept_c)) != DUST_OK)
        FAIL(st, "out of memory for an aggregate of %zu particles", kept);
    sys->n_materials = nt;
    memcpy(sys->materials, table, (size_t)nt * sizeof table[0]);
    for (size_t i = 0; i < n; i++) {
        int32_t q = w.newidx[i];
        if (q < 0)
            continue;
        for (int d = 0; d < 3; d++) {
            sys->x[3 * (size_t)q + d] = s->x[3 * i + d];
            sys->v[3 * (size_t)q + d] = 0.0;
            sys->w[3 * (size_t)q + d] = 0.0;
        }
        sys->material[q] = w.mat[i];
    }
    size_t ck = 0;
    for (size_t k = 0; k < w.n_contacts; k++) {
        int32_t i = w.newidx[w.contacts[2 * k]], j = w.newidx[w.contacts[2 * k + 1]];
        if (i < 0)
            continue;
        sys->contacts[2 * ck] = i;
        sys->contacts[2 * ck + 1] = j; /* the renumbering keeps the order */
        ck++;
    }
    agg_centre(sys);
    if ((st = agg_report_structure(sys, rep)) != DUST_OK)
        FAIL(st, "out of memory");
    rep->source_particles = n;
    rep->source_hash = dust_particle_set_hash(s);
out:
    if (st != DUST_OK)
        dust_system_free(sys);
    file_work_free(&w);
    return st;
}
