/*
 * aggregates/cpe.c -- CPE aggregates: close packing and particle extraction
 * (docs/model.md §14; the recipe follows Wada et al. 2011, ApJ 737, 36, with the
 * project decisions of §14).
 *
 * 1. Lattice (§14.1; p->lattice, a cpe_lattice below).  Either lattice is
 *    integer site coordinates (i, j, k), a site at the centre (0, 0, 0), the
 *    squared distance from the centre as an exact integer key (|x|^2 =
 *    key unit2), and per site class the 12 offsets of its nearest neighbours,
 *    all at d_nn.  d_nn = 2 r1 - delta_0 (DUST_SPACING_EQUILIBRIUM; delta_0
 *    of the material with itself, §2) or 2 r1 (DUST_SPACING_TOUCHING).
 *    fcc (DUST_LATTICE_FCC, the default): the integer points with i + j + k
 *    even, at positions s (i, j, k), s = d_nn / sqrt(2); one class, the
 *    offsets (+-1, +-1, 0) and their permutations; key = i^2 + j^2 + k^2,
 *    unit2 = s^2.
 *    hcp (DUST_LATTICE_HCP): i is the layer (height i d_nn sqrt(2/3)), (j, k)
 *    the point (j + sigma/3) a1 + (k + sigma/3) a2 of the layer's triangular
 *    lattice, a1 = d_nn (1, 0), a2 = d_nn (1/2, sqrt 3/2), sigma = i mod 2:
 *    the A layers (even i, one through the centre) and the B layers (odd i,
 *    shifted to the centres of the A triangles), ABAB.  Two classes, by
 *    sigma: the six in-layer offsets (0, +-1, 0), (0, 0, +-1), (0, 1, -1),
 *    (0, -1, 1), and three in each of the layers i +- 1, the same three above
 *    and below (which makes it hcp, not fcc): (+-1, 0, 0), (+-1, -1, 0),
 *    (+-1, 0, -1) from A, (+-1, 0, 0), (+-1, 1, 0), (+-1, 0, 1) from B.
 *    key = 3 (j^2 + j k + k^2 + sigma (j + k)) + sigma + 2 i^2, unit2 =
 *    d_nn^2 / 3.  Both lattices fill space at pi / sqrt(18) = 0.7405; they
 *    differ from the third shell on (hcp has 2 sites at sqrt(8/3) d_nn).
 * 2. Cut (§14.2).  Keep the sites with |x| <= R_agg (1 + 1e-9), tested as
 *    key unit2 <= (R_agg (1 + 1e-9))^2; R_agg = radius_over_r1 r1.
 *    With cut = DUST_CUT_WHOLE the whole grain must be inside: R_agg - r1 in
 *    place of R_agg (N is still round(phi (R_agg/r1)^3)).
 *    Regression counts for R_agg/r1 = 30..70 (fcc) are listed in §14.2.
 * 3. Extraction (§14.3).  Draw a uniformly random surviving site
 *    (dust_rng_below over the list of survivors) and remove it unless that
 *    would disconnect the bond graph; repeat until exactly
 *    N = round(phi (R_agg/r1)^3) sites remain.  The connectivity test for a
 *    candidate v runs one breadth-first search from each surviving bond
 *    neighbour of v in G - v, interleaved round-robin, one expansion per
 *    group per turn.  When a search reaches a site already claimed by another
 *    group, the two groups merge (their FIFO queues are concatenated, O(1)).
 *    v is removable as soon as a single group remains; it is a cut vertex as
 *    soon as some group's queue runs empty while others remain (that group
 *    has exhausted its component of G - v).  The work is bounded by about
 *    (number of neighbours) x (size of the smaller side).  Sites live in an
 *    integer index grid padded by one layer, so a neighbour lookup is one
 *    array read (with the offsets of the site's class); "visited" is an
 *    epoch stamp per site, never cleared.
 * 4. Contacts (§14.4).  Exactly the lattice bonds between kept sites, from
 *    the integer neighbour table (no floating-point distance test).
 *    Particles are numbered in lattice order (i major, then j, then k: the
 *    grid order); contacts are stored with i < j in ascending (i, j) order.
 *    On both lattices six of a site's twelve grid offsets point to later
 *    sites (hcp: the three of layer i + 1 and three in the layer).
 * 5. Orientation (§14.5).  A uniform random rotation (unit quaternion by
 *    Shoemake's method, K. Shoemake 1992, Graphics Gems III, "Uniform random
 *    rotations") about the centre of mass; then the positions are shifted so
 *    that the centre of mass (equal masses: the mean position) is the origin.
 *    Velocities and spins are zero.  Contact pointers are set by the engine
 *    along the bond (dust.h), so nothing else needs rotating.
 * 6. Report (§14.6): N, sites, contacts, C = 2 contacts / N, C over
 *    |x| < R_agg - 4 r1 (0 when no particle is that deep), the histogram of
 *    contacts per particle, the number of connected components (1), and the
 *    structure numbers of every method (R_g, R_c, phi(R_c); registry.c).
 * 7. A target coordination number (coordination_number = C*, project
 *    decision).  The filling factor fixes N, so C = 2 E/N is set by how many
 *    bonds E the kept sites share.  The extraction is biased by the current
 *    bond count k of a site, in two stages so that the radial profile stays
 *    that of the random extraction: a cell (a sixth, by cube face, of a
 *    radial shell: the sites with one value of floor(|x|^2 / d_nn^2), on fcc
 *    the sites at one distance from the centre) is drawn in proportion to its
 *    drawable survivors, then a site of that cell with weight exp(beta k)
 *    (beta > 0 removes well-bonded sites first and lowers C, beta < 0
 *    removes poorly bonded ones first and raises it), still skipping
 *    removals that would disconnect the graph; a site found to be a cut
 *    vertex is left out of the draws until the next removal changes
 *    the graph.  (A single draw by exp(beta k) over the whole aggregate
 *    weights by depth, since surface grains have few bonds: it made a
 *    dense crust at low C* and an eroded surface at high C*; issue 19.)
 *    beta = 0 is the random extraction of step 3 in
 *    distribution.  C(beta) falls monotonically up to the noise of one
 *    aggregate; beta is found by bisection on [-CPE_BIAS_MAX, CPE_BIAS_MAX]
 *    from the same rng state for every trial (so the result depends on the
 *    seed only) until |C - C*| <= CPE_COORD_AIM, and the aggregate of the
 *    closest trial is kept; it is refused when that is farther than
 *    CPE_COORD_TOL = 0.1 or C* lies outside [C(CPE_BIAS_MAX),
 *    C(-CPE_BIAS_MAX)], with that reachable range in the message: a C* the
 *    extraction cannot reach without moving grains between shells is
 *    refused, not met by a radial bias.  Each trial is a whole extraction
 *    (about 20 trials).  The report carries the radial profile (five
 *    equal-volume shells of R_agg about the centre of mass).
 *
 * The rng is consumed in a fixed order (extraction draws, then three
 * uniforms for the rotation), so the same seed and stream give the same
 * aggregate bit for bit.  With a coordination target the caller's rng ends
 * where the kept trial left it.  Units: SI (m).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"
#include "aggregates/cpe.h"

#define CPE_CUT_TOL 1e-9
#define CPE_OWNER_BLOCKED 255u
#define CPE_BIAS_MAX 8.0   /* |beta| searched for a coordination target */
#define CPE_COORD_TOL 0.1  /* largest accepted |C - C*| */
#define CPE_COORD_AIM 0.03 /* the bisection stops this close */
#define CPE_COORD_TRIALS 24

/* ---------------------------------------------------------- parameters */

int64_t dust_cpe_target_n(const dust_aggregate_params *p)
{
    double r = p->radius_over_r1;
    return (int64_t)llround(p->filling_factor * r * r * r);
}

dust_status dust_cpe_params_check(const dust_aggregate_params *p, const char *path, char *err, size_t errlen)
{
    if (!(p->radius_over_r1 >= 1.0 && p->radius_over_r1 <= 500.0)) {
        if (err)
            snprintf(err, errlen, "%s.radius_over_r1 must be in [1, 500], got %g", path, p->radius_over_r1);
        return DUST_EINVAL;
    }
    if (!(p->filling_factor > 0.0 && p->filling_factor <= 0.74)) {
        if (err)
            snprintf(err, errlen, "%s.filling_factor must be in (0, 0.74], got %g", path, p->filling_factor);
        return DUST_EINVAL;
    }
    if (p->spacing != DUST_SPACING_EQUILIBRIUM && p->spacing != DUST_SPACING_TOUCHING) {
        if (err)
            snprintf(err, errlen, "%s.spacing must be equilibrium (0) or touching (1), got %d", path,
                     (int)p->spacing);
        return DUST_EINVAL;
    }
    if (p->cut != DUST_CUT_CENTRE && p->cut != DUST_CUT_WHOLE) {
        if (err)
            snprintf(err, errlen, "%s.cut must be centre (0) or whole (1), got %d", path, (int)p->cut);
        return DUST_EINVAL;
    }
    if (p->lattice != DUST_LATTICE_FCC && p->lattice != DUST_LATTICE_HCP) {
        if (err)
            snprintf(err, errlen, "%s.lattice must be fcc (0) or hcp (1), got %d", path, (int)p->lattice);
        return DUST_EINVAL;
    }
    int64_t n = dust_cpe_target_n(p);
    if (n < 1) {
        if (err)
            snprintf(err, errlen,
                     "%s: N = round(filling_factor * radius_over_r1^3) = %lld must be >= 1 "
                     "(filling_factor %g, radius_over_r1 %g)",
                     path, (long long)n, p->filling_factor, p->radius_over_r1);
        return DUST_EINVAL;
    }
    double c = p->coordination_number;
    if (!isnan(c) && c != 0.0 && !(c > 0.0 && c <= 12.0)) {
        if (err)
            snprintf(err, errlen, "%s.coordination_number must be in (0, 12], got %g", path, c);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

/* Whether p asks for a coordination target (NaN and 0: no). */
static bool cpe_has_target(const dust_aggregate_params *p)
{
    return isfinite(p->coordination_number) && p->coordination_number > 0.0;
}

dust_status agg_cpe_check(const dust_aggregate_params *p, const dust_material *m, const char *path, char *err,
                          size_t errlen)
{
    dust_status st = dust_cpe_params_check(p, path, err, errlen);
    if (st != DUST_OK)
        return st;
    size_t sites = dust_cpe_count_sites(p, m);
    int64_t n = dust_cpe_target_n(p);
    if ((uint64_t)n > (uint64_t)sites) {
        if (err)
            snprintf(err, errlen,
                     "%s.filling_factor %g is too large for radius_over_r1 %g: N = %lld exceeds the %zu "
                     "lattice sites",
                     path, p->filling_factor, p->radius_over_r1, (long long)n, sites);
        return DUST_EINVAL;
    }
    if (cpe_has_target(p) && p->coordination_number < 2.0 * (double)(n - 1) / (double)n) {
        if (err)
            snprintf(err, errlen,
                     "%s.coordination_number %g is below 2 (N - 1)/N = %.4g, the least a connected cluster of N = "
                     "%lld has",
                     path, p->coordination_number, 2.0 * (double)(n - 1) / (double)n, (long long)n);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

/* ------------------------------------------------------------- lattice */

/* A lattice (step 1 of the header): integer site coordinates (i, j, k) in a
 * box |i|, |j|, |k| <= L, a site filter (fcc: i + j + k even), the squared
 * distance from the centre as an exact integer key times unit2, the
 * position of a site, and the 12 neighbour offsets of each site class (fcc:
 * one class; hcp: two, the A and B layers, by the parity of i). */
typedef struct cpe_lattice {
    dust_cpe_lattice kind;
    double dnn;   /* nearest-neighbour distance d_nn, m */
    double s;     /* fcc: lattice unit d_nn / sqrt(2), m */
    double unit2; /* |x|^2 = key unit2: fcc s^2 = d_nn^2 / 2, hcp d_nn^2 / 3 */
    double rc2;   /* (R_agg (1 + tol))^2 */
    long L;       /* |i|, |j|, |k| <= L for every site inside the cut */
    int n_classes;
    int nb[2][12][3]; /* neighbour offsets (di, dj, dk) per class */
} cpe_lattice;

static const int cpe_nb_fcc[12][3] = {{1, 1, 0},  {1, -1, 0},  {-1, 1, 0}, {-1, -1, 0}, {1, 0, 1},  {1, 0, -1},
                                      {-1, 0, 1}, {-1, 0, -1}, {0, 1, 1},  {0, 1, -1},  {0, -1, 1}, {0, -1, -1}};
/* hcp, i the layer: the six in-layer neighbours, then three in each of the
 * layers i +- 1 (the same three for both: ABAB stacking). */
static const int cpe_nb_hcp[2][12][3] = {
    {{0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, 1, -1}, {0, -1, 1},
     {1, 0, 0}, {1, -1, 0}, {1, 0, -1}, {-1, 0, 0}, {-1, -1, 0}, {-1, 0, -1}},
    {{0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, 1, -1}, {0, -1, 1},
     {1, 0, 0}, {1, 1, 0}, {1, 0, 1}, {-1, 0, 0}, {-1, 1, 0}, {-1, 0, 1}}};

static void cpe_lattice_init(const dust_aggregate_params *p, const dust_material *m, cpe_lattice *lat)
{
    double dnn = agg_bond_length(m, p->spacing);
    /* the whole-grain cut keeps the centres within R_agg - r1 (the tolerance as for the centre cut) */
    double rc = (p->cut == DUST_CUT_WHOLE ? p->radius_over_r1 - 1.0 : p->radius_over_r1) * m->radius *
                (1.0 + CPE_CUT_TOL);
    memset(lat, 0, sizeof *lat);
    lat->kind = p->lattice;
    lat->dnn = dnn;
    lat->rc2 = rc * rc;
    if (p->lattice == DUST_LATTICE_HCP) {
        /* layers d_nn sqrt(2/3) apart: |i| <= sqrt(3/2) R / d_nn; in a layer
         * |j + sigma/3|, |k + sigma/3| <= (2 / sqrt 3) R / d_nn, which is less */
        lat->unit2 = dnn * dnn / 3.0;
        lat->L = (long)floor(sqrt(1.5) * sqrt(lat->rc2) / dnn) + 2;
        lat->n_classes = 2;
        memcpy(lat->nb, cpe_nb_hcp, sizeof cpe_nb_hcp);
    } else {
        lat->s = dnn / sqrt(2.0);
        lat->unit2 = 0.5 * dnn * dnn;
        lat->L = (long)floor(sqrt(lat->rc2 / lat->unit2)) + 1;
        lat->n_classes = 1;
        memcpy(lat->nb[0], cpe_nb_fcc, sizeof cpe_nb_fcc);
    }
}

/* The class of the sites of layer i: 0, or for hcp 1 on the B layers (odd i). */
static int cpe_class(const cpe_lattice *lat, long i)
{
    return lat->kind == DUST_LATTICE_HCP ? (int)(i & 1) : 0;
}

/* |x|^2 / unit2 of site (i, j, k), an integer.  hcp: a layer of class sigma
 * holds the points (j + sigma/3) a1 + (k + sigma/3) a2 of the triangular
 * lattice a1 = d_nn (1, 0), a2 = d_nn (1/2, sqrt(3)/2) at height
 * i d_nn sqrt(2/3), so 3 |x|^2 / d_nn^2 = 3 (j^2 + j k + k^2 + sigma (j + k))
 * + sigma + 2 i^2. */
static long cpe_key(const cpe_lattice *lat, long i, long j, long k)
{
    if (lat->kind != DUST_LATTICE_HCP)
        return i * i + j * j + k * k;
    long sg = i & 1;
    return 3 * (j * j + j * k + k * k + sg * (j + k)) + sg + 2 * i * i;
}

/* The cut predicate of §14.2 on the key. */
static int cpe_inside(const cpe_lattice *lat, long key)
{
    return (double)key * lat->unit2 <= lat->rc2;
}

/* The position of site (i, j, k) about the lattice centre, m. */
static void cpe_position(const cpe_lattice *lat, long i, long j, long k, double x[3])
{
    if (lat->kind != DUST_LATTICE_HCP) {
        x[0] = lat->s * (double)i;
        x[1] = lat->s * (double)j;
        x[2] = lat->s * (double)k;
        return;
    }
    double sg = (double)(i & 1);
    x[0] = lat->dnn * sqrt(2.0 / 3.0) * (double)i;
    x[1] = lat->dnn * ((double)j + 0.5 * (double)k + 0.5 * sg);
    x[2] = lat->dnn * (0.5 * sqrt(3.0)) * ((double)k + sg / 3.0);
}

/* fcc: the largest k >= 0 with (n2 + k^2) inside the cut, or -1 if there is none. */
static long cpe_kmax(const cpe_lattice *lat, long n2)
{
    if (!cpe_inside(lat, n2))
        return -1;
    double rem = lat->rc2 / lat->unit2 - (double)n2;
    long k = rem > 0.0 ? (long)floor(sqrt(rem)) : 0;
    while (cpe_inside(lat, n2 + (k + 1) * (k + 1)))
        k++;
    while (k > 0 && !cpe_inside(lat, n2 + k * k))
        k--;
    return k;
}

/* The sites of row (i, j): k in [*lo, *hi] (fcc: those with i + j + k even).
 * False when the row holds none.  hcp: the key is a convex quadratic in k,
 * smallest at k = -(j + sigma)/2, so the sites inside form one interval
 * about the integer nearest that vertex. */
static bool cpe_row(const cpe_lattice *lat, long i, long j, long *lo, long *hi)
{
    if (lat->kind != DUST_LATTICE_HCP) {
        long km = cpe_kmax(lat, i * i + j * j);
        *lo = -km;
        *hi = km;
        return km >= 0;
    }
    long k0 = -(j + (i & 1)) / 2;
    if (!cpe_inside(lat, cpe_key(lat, i, j, k0)))
        return false;
    long a = k0, b = k0;
    while (a - 1 >= -lat->L && cpe_inside(lat, cpe_key(lat, i, j, a - 1)))
        a--;
    while (b + 1 <= lat->L && cpe_inside(lat, cpe_key(lat, i, j, b + 1)))
        b++;
    *lo = a;
    *hi = b;
    return true;
}

size_t dust_cpe_count_sites(const dust_aggregate_params *p, const dust_material *m)
{
    cpe_lattice lat;
    cpe_lattice_init(p, m, &lat);
    size_t count = 0;
    for (long i = -lat.L; i <= lat.L; i++) {
        for (long j = -lat.L; j <= lat.L; j++) {
            long lo, hi;
            if (!cpe_row(&lat, i, j, &lo, &hi))
                continue;
            if (lat.kind == DUST_LATTICE_HCP)
                count += (size_t)(hi - lo + 1);
            else if (((i + j) & 1) == 0) /* fcc: k in [-km, km] with i + j + k even */
                count += (size_t)(2 * (hi / 2) + 1);
            else
                count += (size_t)(2 * ((hi + 1) / 2));
        }
    }
    return count;
}

/* ------------------------------------------------------------ the build */

/* Working storage of one build; released by cpe_work_free. */
typedef struct cpe_work {
    long P, D;          /* padding offset and grid edge (2P + 1) */
    size_t n_sites;
    int32_t *grid;      /* D^3 entries: surviving site id, or -1 */
    size_t *site_g;     /* grid index of every site (ascending) */
    int32_t *list;      /* surviving site ids, list[0..n_alive) */
    uint32_t *stamp;    /* visit epoch per site */
    uint8_t *owner;     /* search id of the visit */
    int32_t *next;      /* FIFO links of the searches */
    uint32_t epoch;
    uint8_t *cls;       /* class of every site (hcp: its layer's parity); NULL: all class 0 */
    ptrdiff_t off[2][12]; /* neighbour offsets in the grid per class, ascending: 6 negative, 6 positive */
} cpe_work;

/* The 12 grid offsets of site v's neighbours. */
static inline const ptrdiff_t *cpe_off(const cpe_work *w, int32_t v)
{
    return w->off[w->cls ? w->cls[v] : 0];
}

static void cpe_work_free(cpe_work *w)
{
    free(w->grid);
    free(w->site_g);
    free(w->list);
    free(w->stamp);
    free(w->owner);
    free(w->next);
    free(w->cls);
    memset(w, 0, sizeof *w);
}

static int cpe_cmp_ptrdiff(const void *a, const void *b)
{
    ptrdiff_t x = *(const ptrdiff_t *)a, y = *(const ptrdiff_t *)b;
    return (x > y) - (x < y);
}

/* The grid offsets of every class's neighbours, sorted ascending.  Each
 * neighbour set is that of a lattice with the bond relation symmetric, and
 * on both lattices six of the twelve point to a later site in grid order
 * (hcp: the three of layer i + 1 and three in the layer; i is the major
 * index), so off[c][6..11] are the partners later in lattice order. */
static dust_status cpe_neighbour_offsets(const cpe_lattice *lat, cpe_work *w, char *err, size_t errlen)
{
    ptrdiff_t D = (ptrdiff_t)w->D;
    for (int c = 0; c < lat->n_classes; c++) {
        for (int q = 0; q < 12; q++)
            w->off[c][q] = (ptrdiff_t)lat->nb[c][q][0] * D * D + (ptrdiff_t)lat->nb[c][q][1] * D +
                           (ptrdiff_t)lat->nb[c][q][2];
        qsort(w->off[c], 12, sizeof w->off[c][0], cpe_cmp_ptrdiff);
        if (!(w->off[c][5] < 0 && w->off[c][6] > 0)) {
            if (err)
                snprintf(err, errlen, "aggregate: lattice class %d does not have six later neighbours", c);
            return DUST_EINTERNAL;
        }
    }
    return DUST_OK;
}

/* Fills the grid and the site table with every site inside the cut, in
 * ascending grid order (i major, then j, then k). */
static dust_status cpe_fill_lattice(const cpe_lattice *lat, cpe_work *w, size_t expected, char *err,
                                    size_t errlen)
{
    w->P = lat->L + 1;
    w->D = 2 * w->P + 1;
    size_t D = (size_t)w->D;
    size_t cells = D * D * D;
    if (cells > (size_t)INT32_MAX || expected > (size_t)INT32_MAX) {
        if (err)
            snprintf(err, errlen, "aggregate: lattice of %zu cells is too large", cells);
        return DUST_EINVAL;
    }
    w->grid = malloc(cells * sizeof *w->grid);
    w->site_g = malloc((expected ? expected : 1) * sizeof *w->site_g);
    if (lat->n_classes > 1)
        w->cls = malloc(expected ? expected : 1);
    if (!w->grid || !w->site_g || (lat->n_classes > 1 && !w->cls)) {
        if (err)
            snprintf(err, errlen, "aggregate: out of memory for a lattice of %zu sites", expected);
        return DUST_ENOMEM;
    }
    for (size_t c = 0; c < cells; c++)
        w->grid[c] = -1;
    size_t n = 0;
    const bool fcc = lat->kind != DUST_LATTICE_HCP;
    for (long i = -lat->L; i <= lat->L; i++) {
        for (long j = -lat->L; j <= lat->L; j++) {
            long lo, hi;
            if (!cpe_row(lat, i, j, &lo, &hi))
                continue;
            for (long k = lo; k <= hi; k++) {
                if (fcc && ((i + j + k) & 1) != 0)
                    continue;
                size_t g = ((size_t)(i + w->P) * D + (size_t)(j + w->P)) * D + (size_t)(k + w->P);
                if (n >= expected) {
                    if (err)
                        snprintf(err, errlen, "aggregate: site enumeration overran its count %zu", expected);
                    return DUST_EINTERNAL;
                }
                w->grid[g] = (int32_t)n;
                w->site_g[n] = g;
                if (w->cls)
                    w->cls[n] = (uint8_t)cpe_class(lat, i);
                n++;
            }
        }
    }
    if (n != expected) {
        if (err)
            snprintf(err, errlen, "aggregate: enumerated %zu sites, counted %zu", n, expected);
        return DUST_EINTERNAL;
    }
    w->n_sites = n;
    return DUST_OK;
}

dust_status dust_cpe_sites(const dust_aggregate_params *p, const dust_material *m, double **x, size_t *n,
                           int32_t **bonds, size_t *n_bonds, char *err, size_t errlen)
{
    *x = NULL;
    *bonds = NULL;
    *n = *n_bonds = 0;
    dust_status st = dust_cpe_params_check(p, "aggregate", err, errlen);
    if (st != DUST_OK)
        return st;
    cpe_lattice lat;
    cpe_lattice_init(p, m, &lat);
    size_t ns = dust_cpe_count_sites(p, m);
    cpe_work w;
    memset(&w, 0, sizeof w);
    st = cpe_fill_lattice(&lat, &w, ns, err, errlen);
    if (st == DUST_OK)
        st = cpe_neighbour_offsets(&lat, &w, err, errlen);
    double *xs = NULL;
    int32_t *bs = NULL;
    if (st == DUST_OK) {
        xs = malloc((ns ? ns : 1) * 3 * sizeof *xs);
        bs = malloc((ns ? ns : 1) * 12 * sizeof *bs); /* at most 6 later partners per site */
        if (!xs || !bs) {
            if (err)
                snprintf(err, errlen, "aggregate: out of memory for %zu sites", ns);
            st = DUST_ENOMEM;
        }
    }
    if (st != DUST_OK) {
        free(xs);
        free(bs);
        cpe_work_free(&w);
        return st;
    }
    size_t D = (size_t)w.D, nb = 0;
    for (size_t v = 0; v < ns; v++) {
        size_t g = w.site_g[v];
        cpe_position(&lat, (long)(g / (D * D)) - w.P, (long)((g / D) % D) - w.P, (long)(g % D) - w.P, xs + 3 * v);
        for (int q = 6; q < 12; q++) {
            int32_t o = w.grid[(ptrdiff_t)g + cpe_off(&w, (int32_t)v)[q]];
            if (o < 0)
                continue;
            bs[2 * nb] = (int32_t)v;
            bs[2 * nb + 1] = o;
            nb++;
        }
    }
    cpe_work_free(&w);
    *x = xs;
    *n = ns;
    *bonds = bs;
    *n_bonds = nb;
    return DUST_OK;
}

static int cpe_find(int *parent, int a)
{
    while (parent[a] != a) {
        parent[a] = parent[parent[a]];
        a = parent[a];
    }
    return a;
}

/* Would removing surviving site v disconnect the surviving bond graph?
 * Interleaved breadth-first searches from v's neighbours, see the header. */
static bool cpe_is_cut_vertex(cpe_work *w, int32_t v)
{
    int32_t start[12];
    int k = 0;
    size_t gv = w->site_g[v];
    const ptrdiff_t *ov = cpe_off(w, v);
    for (int q = 0; q < 12; q++) {
        int32_t u = w->grid[(ptrdiff_t)gv + ov[q]];
        if (u >= 0)
            start[k++] = u;
    }
    if (k <= 1)
        return false; /* a leaf (or the last site): removal keeps the rest connected */

    w->epoch++;
    if (w->epoch == 0) { /* wrapped: clear the stamps once */
        memset(w->stamp, 0, w->n_sites * sizeof *w->stamp);
        w->epoch = 1;
    }
    const uint32_t ep = w->epoch;
    int32_t head[12], tail[12];
    int parent[12];
    w->stamp[v] = ep;
    w->owner[v] = CPE_OWNER_BLOCKED;
    for (int s = 0; s < k; s++) {
        int32_t u = start[s];
        w->stamp[u] = ep;
        w->owner[u] = (uint8_t)s;
        w->next[u] = -1;
        head[s] = tail[s] = u;
        parent[s] = s;
    }
    int groups = k;
    for (;;) {
        for (int s = 0; s < k; s++) {
            if (parent[s] != s)
                continue;
            int32_t u = head[s];
            if (u < 0)
                return true; /* group s exhausted its side without meeting the others */
            head[s] = w->next[u];
            if (head[s] < 0)
                tail[s] = -1;
            size_t gu = w->site_g[u];
            const ptrdiff_t *ou = cpe_off(w, u);
            for (int q = 0; q < 12; q++) {
                int32_t x = w->grid[(ptrdiff_t)gu + ou[q]];
                if (x < 0)
                    continue;
                if (w->stamp[x] != ep) {
                    w->stamp[x] = ep;
                    w->owner[x] = (uint8_t)s;
                    w->next[x] = -1;
                    if (tail[s] >= 0)
                        w->next[tail[s]] = x;
                    else
                        head[s] = x;
                    tail[s] = x;
                    continue;
                }
                if (w->owner[x] == CPE_OWNER_BLOCKED)
                    continue;
                int r = cpe_find(parent, w->owner[x]);
                if (r == s)
                    continue;
                /* merge group r into s: concatenate r's queue after s's */
                parent[r] = s;
                if (head[r] >= 0) {
                    if (tail[s] >= 0)
                        w->next[tail[s]] = head[r];
                    else
                        head[s] = head[r];
                    tail[s] = tail[r];
                }
                head[r] = tail[r] = -1;
                if (--groups == 1)
                    return false;
            }
        }
    }
}

/* Extraction of §14.3 down to n_keep survivors. */
static dust_status cpe_extract(cpe_work *w, size_t n_keep, dust_rng *rng, size_t *skips, char *err,
                               size_t errlen)
{
    size_t ns = w->n_sites;
    w->list = malloc(ns * sizeof *w->list);
    w->stamp = calloc(ns, sizeof *w->stamp);
    w->owner = malloc(ns * sizeof *w->owner);
    w->next = malloc(ns * sizeof *w->next);
    if (!w->list || !w->stamp || !w->owner || !w->next) {
        if (err)
            snprintf(err, errlen, "aggregate: out of memory for the extraction of %zu sites", ns);
        return DUST_ENOMEM;
    }
    for (size_t i = 0; i < ns; i++)
        w->list[i] = (int32_t)i;
    w->epoch = 0;
    size_t n_alive = ns;
    size_t rejected = 0;
    while (n_alive > n_keep) {
        size_t pos = (size_t)dust_rng_below(rng, (uint64_t)n_alive);
        int32_t v = w->list[pos];
        if (cpe_is_cut_vertex(w, v)) {
            rejected++;
            continue;
        }
        w->grid[w->site_g[v]] = -1;
        int32_t last = w->list[n_alive - 1];
        w->list[pos] = last;
        n_alive--;
    }
    *skips = rejected;
    return DUST_OK;
}

/* The cell of lattice site (i, j, k) for the biased extraction of step 7:
 * its radial shell, the shell index floor(|x|^2 / d_nn^2) -- on fcc exactly
 * the sites at one distance from the centre (|x|^2 / d_nn^2 = n2 / 2, n2 =
 * i^2 + j^2 + k^2 even there); on hcp, whose distances are finer
 * (|x|^2 = key d_nn^2 / 3), the sites of three consecutive keys, so that a
 * shell spans the same width in |x|^2 on both lattices and holds as many
 * sites to choose among -- split in six by the face of the cube its
 * direction points through (the axis of its largest |coordinate|, ties to
 * the first, and that coordinate's sign; the centre site is cell 0).  fcc
 * compares the integer coordinates, hcp the Cartesian ones of cpe_position
 * (no two of them are equal but for zeros, their ratios being irrational). */
static size_t cpe_cell_of(const cpe_lattice *lat, long i, long j, long k)
{
    size_t face;
    long key = cpe_key(lat, i, j, k);
    if (lat->kind != DUST_LATTICE_HCP) {
        long c[3] = {i, j, k};
        int a = 0;
        for (int d = 1; d < 3; d++)
            if (labs(c[d]) > labs(c[a]))
                a = d;
        face = c[a] == 0 ? 0 : (size_t)(2 * a + (c[a] < 0));
        return (size_t)(key / 2) * 6 + face;
    }
    double x[3];
    cpe_position(lat, i, j, k, x);
    int a = 0;
    for (int d = 1; d < 3; d++)
        if (fabs(x[d]) > fabs(x[a]))
            a = d;
    face = x[a] == 0.0 ? 0 : (size_t)(2 * a + (x[a] < 0.0));
    return (size_t)(key / 3) * 6 + face;
}

/* Fenwick tree over the cells' drawable counts: add, and find the cell
 * holding the r-th drawable site (0-based) in cell order. */
static void cpe_fen_add(int64_t *f, size_t n, size_t i, int64_t d)
{
    for (size_t x = i + 1; x <= n; x += x & (~x + 1))
        f[x - 1] += d;
}

static size_t cpe_fen_find(const int64_t *f, size_t n, int64_t r)
{
    size_t pos = 0, step = 1;
    while (step * 2 <= n)
        step *= 2;
    for (; step > 0; step /= 2) {
        if (pos + step <= n && f[pos + step - 1] <= r) {
            pos += step;
            r -= f[pos - 1];
        }
    }
    return pos; /* 0-based cell */
}

/* The biased extraction of step 7, drawn in two stages so that the bias
 * sets the bonds and not where the grains are.  Stage 1 picks a cell
 * (cpe_cell_of: a sixth of one radial shell) in proportion to its drawable
 * survivors -- the cell a uniform draw over the drawable sites would fall
 * in, as in the random extraction; stage 2 picks within that cell with
 * weight exp(beta k) by current bond count k.  Every cell therefore loses
 * sites at the rate of the random extraction whatever beta is, and beta
 * only chooses which grains of a cell go: the grains of one cell sit at
 * one distance from the centre, so the surface's missing bonds cannot
 * steer the removals inwards or outwards (a draw by k over the whole
 * aggregate is a draw by depth), and the split by face stops the bias from
 * emptying one side (which shifts the centre of mass and thins the surface
 * as seen from it).  Sites live in buckets by (cell, k) (swap-remove arrays
 * sized by the cell, with a position index); a site found to be a cut
 * vertex leaves its cell's drawable count and is held until the next
 * removal, which returns every held site.  The draws: dust_rng_below over
 * the drawable total (stage 1, a Fenwick tree over the cells), u = uniform
 * * W over the cell's 13 buckets in order k = 0..12, then dust_rng_below
 * within the bucket. */
static dust_status cpe_extract_biased(const cpe_lattice *lat, cpe_work *w, size_t n_keep, double beta, dust_rng *rng,
                                      size_t *skips, char *err, size_t errlen)
{
    size_t ns = w->n_sites;
    size_t D = (size_t)w->D;
    w->list = NULL;
    w->stamp = calloc(ns, sizeof *w->stamp);
    w->owner = malloc(ns * sizeof *w->owner);
    w->next = malloc(ns * sizeof *w->next);
    uint8_t *deg = malloc(ns);
    uint8_t *blocked = calloc(ns, 1);
    int32_t *pos = malloc(ns * sizeof *pos);
    int32_t *held = malloc(ns * sizeof *held);
    uint32_t *cell = malloc(ns * sizeof *cell);
    int32_t *store = malloc(13 * ns * sizeof *store);
    size_t n_cells = 0;
    size_t *base = NULL, *size = NULL, *cnt = NULL;
    int64_t *fen = NULL;
    dust_status st = DUST_OK;
    bool ok = w->stamp && w->owner && w->next && deg && blocked && pos && held && cell && store;
    if (ok) {
        for (size_t v = 0; v < ns; v++) {
            size_t g = w->site_g[v];
            long li = (long)(g / (D * D)) - w->P, lj = (long)((g / D) % D) - w->P, lk = (long)(g % D) - w->P;
            size_t sh = cpe_cell_of(lat, li, lj, lk);
            cell[v] = (uint32_t)sh;
            if (sh + 1 > n_cells)
                n_cells = sh + 1;
        }
        base = calloc(n_cells, sizeof *base);
        size = calloc(n_cells, sizeof *size);
        cnt = calloc(13 * n_cells, sizeof *cnt);
        fen = calloc(n_cells, sizeof *fen);
        ok = base && size && cnt && fen;
    }
    if (!ok) {
        if (err)
            snprintf(err, errlen, "aggregate: out of memory for the extraction of %zu sites", ns);
        st = DUST_ENOMEM;
        goto out;
    }
    for (size_t v = 0; v < ns; v++)
        size[cell[v]]++;
    for (size_t sh = 0, at = 0; sh < n_cells; sh++) {
        base[sh] = at;
        at += 13 * size[sh];
        cpe_fen_add(fen, n_cells, sh, (int64_t)size[sh]);
    }
#define BUCKET(sh, k) (store + base[sh] + (size_t)(k) * size[sh])
#define COUNT(sh, k) cnt[13 * (size_t)(sh) + (size_t)(k)]
    double wk[13];
    for (int k = 0; k < 13; k++)
        wk[k] = exp(beta * (double)k);
    for (size_t v = 0; v < ns; v++) {
        int k = 0;
        for (int q = 0; q < 12; q++)
            k += w->grid[(ptrdiff_t)w->site_g[v] + cpe_off(w, (int32_t)v)[q]] >= 0;
        deg[v] = (uint8_t)k;
        pos[v] = (int32_t)COUNT(cell[v], k);
        BUCKET(cell[v], k)[COUNT(cell[v], k)++] = (int32_t)v;
    }
    w->epoch = 0;
    size_t n_alive = ns, n_held = 0, rejected = 0;
    int64_t drawable = (int64_t)ns;
    while (n_alive > n_keep) {
        if (drawable <= 0) {
            if (err)
                snprintf(err, errlen, "aggregate: biased extraction found no removable site (%zu alive)", n_alive);
            st = DUST_EINTERNAL;
            goto out;
        }
        /* stage 1: the cell */
        size_t sh = cpe_fen_find(fen, n_cells, (int64_t)dust_rng_below(rng, (uint64_t)drawable));
        /* stage 2: the bond count within it, then the site */
        double total = 0.0;
        for (int k = 0; k < 13; k++)
            total += (double)COUNT(sh, k) * wk[k];
        double u = dust_rng_uniform(rng) * total, acc = 0.0;
        int k = -1;
        for (int q = 0; q < 13; q++) {
            if (COUNT(sh, q) == 0)
                continue;
            k = q;
            acc += (double)COUNT(sh, q) * wk[q];
            if (u < acc)
                break;
        }
        if (k < 0) {
            if (err)
                snprintf(err, errlen, "aggregate: biased extraction drew an empty cell");
            st = DUST_EINTERNAL;
            goto out;
        }
        int32_t *bk = BUCKET(sh, k);
        size_t at = (size_t)dust_rng_below(rng, (uint64_t)COUNT(sh, k));
        int32_t v = bk[at];
        /* take v out of its bucket and its cell's drawable count */
        int32_t last = bk[--COUNT(sh, k)];
        bk[at] = last;
        pos[last] = (int32_t)at;
        cpe_fen_add(fen, n_cells, sh, -1);
        drawable--;
        if (cpe_is_cut_vertex(w, v)) {
            rejected++;
            blocked[v] = 1;
            held[n_held++] = v;
            continue;
        }
        w->grid[w->site_g[v]] = -1;
        n_alive--;
        for (int q = 0; q < 12; q++) {
            int32_t x = w->grid[(ptrdiff_t)w->site_g[v] + cpe_off(w, v)[q]];
            if (x < 0)
                continue;
            if (!blocked[x]) { /* move x from bucket deg to deg - 1 of its cell */
                int d = deg[x];
                uint32_t sx = cell[x];
                int32_t y = BUCKET(sx, d)[--COUNT(sx, d)];
                BUCKET(sx, d)[pos[x]] = y;
                pos[y] = pos[x];
                pos[x] = (int32_t)COUNT(sx, d - 1);
                BUCKET(sx, d - 1)[COUNT(sx, d - 1)++] = x;
            }
            deg[x]--;
        }
        for (size_t h = 0; h < n_held; h++) { /* the graph changed: draw them again */
            int32_t x = held[h];
            uint32_t sx = cell[x];
            blocked[x] = 0;
            pos[x] = (int32_t)COUNT(sx, deg[x]);
            BUCKET(sx, deg[x])[COUNT(sx, deg[x])++] = x;
            cpe_fen_add(fen, n_cells, sx, 1);
            drawable++;
        }
        n_held = 0;
    }
#undef BUCKET
#undef COUNT
    *skips = rejected;
out:
    free(deg);
    free(blocked);
    free(pos);
    free(held);
    free(cell);
    free(store);
    free(base);
    free(size);
    free(cnt);
    free(fen);
    return st;
}

/* Connected components of the contact graph (union-find). */
static size_t cpe_components(size_t n, const int32_t *contacts, size_t nc, int32_t *parent)
{
    for (size_t i = 0; i < n; i++)
        parent[i] = (int32_t)i;
    size_t comps = n;
    for (size_t c = 0; c < nc; c++) {
        int32_t a = contacts[2 * c], b = contacts[2 * c + 1];
        while (parent[a] != a) {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        while (parent[b] != b) {
            parent[b] = parent[parent[b]];
            b = parent[b];
        }
        if (a != b) {
            if (a < b)
                parent[b] = a;
            else
                parent[a] = b;
            comps--;
        }
    }
    return comps;
}

static void cpe_mean_position(const double *x, size_t n, double c[3])
{
    double sx = 0.0, sy = 0.0, sz = 0.0;
    for (size_t i = 0; i < n; i++) {
        sx += x[3 * i];
        sy += x[3 * i + 1];
        sz += x[3 * i + 2];
    }
    c[0] = sx / (double)n;
    c[1] = sy / (double)n;
    c[2] = sz / (double)n;
}

/* One CPE build: the random extraction of step 3 (biased = false) or the
 * biased one of step 7 with this beta. */
static dust_status cpe_build_one(const dust_aggregate_params *p, const dust_material *m, dust_rng *rng, dust_system *sys,
                                 dust_aggregate_report *rep, bool biased, double beta, char *err, size_t errlen)
{
    dust_status st;

    cpe_lattice lat;
    cpe_lattice_init(p, m, &lat);
    size_t n_sites = dust_cpe_count_sites(p, m);
    int64_t n_keep64 = dust_cpe_target_n(p);
    if ((uint64_t)n_keep64 > (uint64_t)n_sites) {
        if (err)
            snprintf(err, errlen,
                     "aggregate: N = round(filling_factor * radius_over_r1^3) = %lld exceeds the %zu lattice "
                     "sites inside R_agg (filling_factor %g too large for radius_over_r1 %g)",
                     (long long)n_keep64, n_sites, p->filling_factor, p->radius_over_r1);
        return DUST_EINVAL;
    }
    size_t n_keep = (size_t)n_keep64;

    cpe_work w;
    memset(&w, 0, sizeof w);
    int32_t *newidx = NULL, *parent = NULL;
    uint8_t *deg = NULL;
    memset(sys, 0, sizeof *sys);
    bool sys_allocated = false;

    st = cpe_fill_lattice(&lat, &w, n_sites, err, errlen);
    if (st != DUST_OK)
        goto fail;
    st = cpe_neighbour_offsets(&lat, &w, err, errlen);
    if (st != DUST_OK)
        goto fail;
    size_t skips = 0;
    st = biased ? cpe_extract_biased(&lat, &w, n_keep, beta, rng, &skips, err, errlen)
                : cpe_extract(&w, n_keep, rng, &skips, err, errlen);
    if (st != DUST_OK)
        goto fail;

    /* Renumber the survivors in lattice order and count their bonds. */
    newidx = malloc(n_sites * sizeof *newidx);
    if (!newidx) {
        st = DUST_ENOMEM;
        if (err)
            snprintf(err, errlen, "aggregate: out of memory");
        goto fail;
    }
    size_t n = 0, n_contacts = 0;
    for (size_t site = 0; site < n_sites; site++) {
        if (w.grid[w.site_g[site]] < 0) {
            newidx[site] = -1;
            continue;
        }
        newidx[site] = (int32_t)n++;
        for (int q = 6; q < 12; q++) /* the six positive offsets: partners later in lattice order */
            if (w.grid[(ptrdiff_t)w.site_g[site] + cpe_off(&w, (int32_t)site)[q]] >= 0)
                n_contacts++;
    }
    if (n != n_keep) {
        st = DUST_EINTERNAL;
        if (err)
            snprintf(err, errlen, "aggregate: kept %zu sites, wanted %zu", n, n_keep);
        goto fail;
    }
    if (n_contacts > (size_t)INT32_MAX) {
        st = DUST_EINVAL;
        if (err)
            snprintf(err, errlen, "aggregate: %zu contacts is too many", n_contacts);
        goto fail;
    }

    st = dust_system_alloc(sys, n, n_contacts);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "aggregate: cannot allocate a system of %zu particles and %zu contacts", n,
                     n_contacts);
        goto fail;
    }
    sys_allocated = true;
    sys->n_materials = 1;
    sys->materials[0] = *m;
    sys->n_target = 0;
    sys->n_projectile = 0;

    /* Positions, and the contacts in ascending (i, j) order: for particle i
     * the partners j > i come from the positive grid offsets, which are sorted
     * ascending, and grid order equals particle order. */
    size_t D = (size_t)w.D, c = 0;
    for (size_t site = 0; site < n_sites; site++) {
        int32_t i = newidx[site];
        if (i < 0)
            continue;
        size_t g = w.site_g[site];
        long li = (long)(g / (D * D)) - w.P;
        long lj = (long)((g / D) % D) - w.P;
        long lk = (long)(g % D) - w.P;
        cpe_position(&lat, li, lj, lk, sys->x + 3 * (size_t)i);
        for (int q = 6; q < 12; q++) {
            int32_t other = w.grid[(ptrdiff_t)g + cpe_off(&w, (int32_t)site)[q]];
            if (other < 0)
                continue;
            sys->contacts[2 * c] = i;
            sys->contacts[2 * c + 1] = newidx[other];
            c++;
        }
    }
    for (size_t i = 0; i < n; i++) {
        sys->material[i] = 0;
        for (int d = 0; d < 3; d++) {
            sys->v[3 * i + d] = 0.0;
            sys->w[3 * i + d] = 0.0;
        }
    }
    cpe_work_free(&w);

    /* Random rotation about the centre of mass, then centre it on the origin
     * (the second mean removes the round-off of the first). */
    double rot[9], com[3];
    agg_random_rotation(rng, rot);
    cpe_mean_position(sys->x, n, com);
    for (size_t i = 0; i < n; i++) {
        double a = sys->x[3 * i] - com[0], b = sys->x[3 * i + 1] - com[1], e = sys->x[3 * i + 2] - com[2];
        sys->x[3 * i] = rot[0] * a + rot[1] * b + rot[2] * e;
        sys->x[3 * i + 1] = rot[3] * a + rot[4] * b + rot[5] * e;
        sys->x[3 * i + 2] = rot[6] * a + rot[7] * b + rot[8] * e;
    }
    cpe_mean_position(sys->x, n, com);
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < 3; d++)
            sys->x[3 * i + d] -= com[d];

    /* Report. */
    deg = calloc(n, sizeof *deg);
    parent = malloc(n * sizeof *parent);
    if (!deg || !parent) {
        st = DUST_ENOMEM;
        if (err)
            snprintf(err, errlen, "aggregate: out of memory");
        goto fail;
    }
    for (size_t k = 0; k < n_contacts; k++) {
        deg[sys->contacts[2 * k]]++;
        deg[sys->contacts[2 * k + 1]]++;
    }
    size_t comps = cpe_components(n, sys->contacts, n_contacts, parent);
    if (rep) {
        memset(rep, 0, sizeof *rep);
        rep->n = n;
        rep->sites = n_sites;
        rep->contacts = n_contacts;
        rep->coordination = dust_coordination(n, n_contacts);
        rep->components = comps;
        rep->removal_skips = skips;
        double r_in = p->radius_over_r1 * m->radius - 4.0 * m->radius;
        size_t n_in = 0, deg_in = 0;
        for (size_t i = 0; i < n; i++) {
            rep->histogram[deg[i] <= 12 ? deg[i] : 12]++;
            const double *xi = sys->x + 3 * i;
            if (r_in > 0.0 && sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]) < r_in) {
                n_in++;
                deg_in += deg[i];
            }
        }
        rep->coordination_interior = n_in ? (double)deg_in / (double)n_in : 0.0;
        rep->extraction_bias = biased ? beta : 0.0;
        if (comps == 1 && agg_report_structure(sys, rep) == DUST_OK)
            agg_report_profile(sys, p->radius_over_r1 * m->radius, rep);
        else if (comps == 1) {
            free(deg);
            free(parent);
            free(newidx);
            dust_system_free(sys);
            if (err)
                snprintf(err, errlen, "aggregate: out of memory");
            return DUST_ENOMEM;
        }
    }
    free(deg);
    free(parent);
    free(newidx);
    if (comps != 1) {
        if (err)
            snprintf(err, errlen, "aggregate: extraction left %zu connected components", comps);
        dust_system_free(sys);
        return DUST_EINTERNAL;
    }
    return DUST_OK;

fail:
    cpe_work_free(&w);
    free(newidx);
    free(parent);
    free(deg);
    if (sys_allocated)
        dust_system_free(sys);
    return st;
}

/* Step 7: the extraction bias that gives the target coordination number. */
static dust_status cpe_build_tuned(const dust_aggregate_params *p, const dust_material *m, dust_rng *rng,
                                   dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen)
{
    const double target = p->coordination_number;
    const dust_rng start = *rng;
    double best_beta = 0.0, best_c = NAN;
    double c_at[2];
    const double ends[2] = {-CPE_BIAS_MAX, CPE_BIAS_MAX};
    dust_aggregate_report r;
    dust_system trial;
    for (int e = 0; e < 2; e++) {
        dust_rng t = start;
        dust_status st = cpe_build_one(p, m, &t, &trial, &r, true, ends[e], err, errlen);
        if (st != DUST_OK)
            return st;
        dust_system_free(&trial);
        c_at[e] = r.coordination;
        if (isnan(best_c) || fabs(r.coordination - target) < fabs(best_c - target)) {
            best_c = r.coordination;
            best_beta = ends[e];
        }
    }
    if (target > c_at[0] + CPE_COORD_TOL || target < c_at[1] - CPE_COORD_TOL) {
        dust_rng t = start;
        dust_status st = cpe_build_one(p, m, &t, &trial, &r, false, 0.0, err, errlen);
        if (st != DUST_OK)
            return st;
        dust_system_free(&trial);
        if (err)
            snprintf(err, errlen,
                     "aggregate.coordination_number %g is out of reach for radius_over_r1 %g and filling_factor %g: "
                     "the tuned extraction reaches C in [%.3f, %.3f] without a radial bias (the random extraction "
                     "gives %.3f)",
                     target, p->radius_over_r1, p->filling_factor, c_at[1], c_at[0], r.coordination);
        return DUST_EINVAL;
    }
    double lo = ends[0], hi = ends[1]; /* C(lo) >= target >= C(hi) */
    for (int it = 0; it < CPE_COORD_TRIALS && fabs(best_c - target) > CPE_COORD_AIM; it++) {
        double mid = 0.5 * (lo + hi);
        dust_rng t = start;
        dust_status st = cpe_build_one(p, m, &t, &trial, &r, true, mid, err, errlen);
        if (st != DUST_OK)
            return st;
        dust_system_free(&trial);
        if (fabs(r.coordination - target) < fabs(best_c - target)) {
            best_c = r.coordination;
            best_beta = mid;
        }
        if (r.coordination > target)
            lo = mid;
        else
            hi = mid;
    }
    if (fabs(best_c - target) > CPE_COORD_TOL) {
        if (err)
            snprintf(err, errlen,
                     "aggregate.coordination_number %g: the closest the tuned extraction came is C = %.4f (bias %.4g); "
                     "N = %lld is too small to set C this finely, or C(bias) is too noisy here",
                     target, best_c, best_beta, (long long)dust_cpe_target_n(p));
        return DUST_EINVAL;
    }
    dust_rng t = start;
    dust_status st = cpe_build_one(p, m, &t, sys, rep, true, best_beta, err, errlen);
    if (st == DUST_OK)
        *rng = t;
    return st;
}

dust_status dust_cpe_build(const dust_aggregate_params *p, const dust_material *m, dust_rng *rng, dust_system *sys,
                           dust_aggregate_report *rep, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!p || !m || !rng || !sys) {
        if (err)
            snprintf(err, errlen, "dust_cpe_build: NULL argument");
        return DUST_EINVAL;
    }
    dust_status st = dust_material_check(m, "material", err, errlen);
    if (st != DUST_OK)
        return st;
    st = dust_cpe_params_check(p, "aggregate", err, errlen);
    if (st != DUST_OK)
        return st;
    if (cpe_has_target(p))
        return cpe_build_tuned(p, m, rng, sys, rep, err, errlen);
    return cpe_build_one(p, m, rng, sys, rep, false, 0.0, err, errlen);
}

dust_status agg_cpe_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                          dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen)
{
    (void)loaded;
    return dust_cpe_build(p, m, rng, sys, rep, err, errlen);
}
