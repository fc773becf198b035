/*
 * outcome.c -- classification of a run and the "outcome decided" stopping
 * rule (docs/model.md §16, strengthened; the evidence is docs/stopping.md).
 *
 * Classification, with f_gro = (N_lar - N_tar) / N_pro:
 *     sticking       f_gro > 0.5   (N_lar > N_tar + N_pro / 2)
 *     fragmentation  f_gro < 0     (N_lar < N_tar)
 *     bouncing       otherwise.
 *
 * Decided, at a check time t (all three):
 *  (a) t >= min_time (default t_touch + 2 T_R);
 *  (b) no event during the last quiet_window W.  The job samples at every
 *      check and dates an event seen there at that check's time t_ev (an
 *      upper bound), so the test t - t_ev >= W is conservative.  Events:
 *      - a contact created or deleted (the cumulative counters rose);
 *      - a stretch of the largest fragment C1: d = |X_A - X_B|, the
 *        distance between the mass-weighted centres of its particles that
 *        started in the target (A) and in the projectile (B), has risen by
 *        more than stretch_tolerance since its lowest value after the last
 *        event of any kind (a contact event resets the low, since it may
 *        change C1).  Two halves that recede through a bridge keep
 *        raising d while the bridge slides and rolls at its limits without
 *        creating or deleting a contact; ringing or compacting remnants do
 *        not (their d oscillates by far less than 0.05 r1, or falls);
 *      - a check interval dt_c in which the inelastic work (sliding,
 *        rolling, twisting; dust_energy) grew by more than
 *        dissipation_rate E_kin(0) dt_c / T_R: a contact network still
 *        yielding at its limits somewhere, also where d cannot see it (a
 *        crack inside one parent aggregate, a hinge);
 *  (c) one fragment only, or every other fragment recedes from C1,
 *      (V1 - Vk) . (X1 - Xk) > 0 with X, V the mass-weighted centre-of-mass
 *      position and velocity, and no particle of another fragment is
 *      closer to C1 than separation_gap (smallest surface gap
 *      min(|x_a - x_b| - r_a - r_b)).  §16 as written asks this of C2
 *      only; a third fragment moving towards C1 would join it and change
 *      N_lar.
 * The gap uses a hash grid of cell edge 2 r_max + separation_gap over C1
 * (open addressing on the integer cell coordinates, per-particle chains),
 * queried from every particle of the other fragments over the 27
 * surrounding cells: O(N), no matter how far the fragments have spread.
 * Units SI (m, m/s, kg, s, J).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "job/outcome.h"

dust_outcome dust_outcome_classify(size_t n_largest, size_t n_target, size_t n_projectile)
{
    if (n_largest < n_target)
        return DUST_OUTCOME_FRAGMENTATION;
    /* N_lar > N_tar + N_pro / 2, in integers: 2 (N_lar - N_tar) > N_pro */
    if (2 * (n_largest - n_target) > n_projectile)
        return DUST_OUTCOME_STICKING;
    return DUST_OUTCOME_BOUNCING;
}

void dust_fragment_moments(const dust_sim *s, const dust_fragments *f, size_t n_want, double *mass,
                           double *com_x, double *com_v)
{
    const double *x = dust_sim_positions(s), *v = dust_sim_velocities(s);
    size_t n = dust_sim_n(s);
    for (size_t c = 0; c < n_want; c++) {
        mass[c] = 0.0;
        for (int d = 0; d < 3; d++)
            com_x[3 * c + d] = com_v[3 * c + d] = 0.0;
    }
    for (size_t i = 0; i < n; i++) {
        size_t c = (size_t)f->label[i];
        if (c >= n_want)
            continue;
        double m = dust_sim_mass(s, i);
        mass[c] += m;
        for (int d = 0; d < 3; d++) {
            com_x[3 * c + d] += m * x[3 * i + d];
            com_v[3 * c + d] += m * v[3 * i + d];
        }
    }
    for (size_t c = 0; c < n_want; c++) {
        if (mass[c] <= 0.0)
            continue;
        for (int d = 0; d < 3; d++) {
            com_x[3 * c + d] /= mass[c];
            com_v[3 * c + d] /= mass[c];
        }
    }
}

/* ------------------------------------------------------------ hash grid */

typedef struct gap_slot {
    int64_t key[3];
    int32_t head; /* first particle of the cell, -1 = empty slot */
} gap_slot;

static uint64_t gap_hash(const int64_t k[3])
{
    uint64_t h = (uint64_t)k[0] * 0x9E3779B97F4A7C15ULL;
    h ^= (uint64_t)k[1] * 0xC2B2AE3D27D4EB4FULL;
    h ^= (uint64_t)k[2] * 0x165667B19E3779F9ULL;
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ULL;
    return h ^ (h >> 32);
}

static gap_slot *gap_lookup(gap_slot *tab, uint64_t mask, const int64_t k[3])
{
    uint64_t p = gap_hash(k) & mask;
    for (;;) {
        gap_slot *sl = &tab[p];
        if (sl->head < 0 || (sl->key[0] == k[0] && sl->key[1] == k[1] && sl->key[2] == k[2]))
            return sl;
        p = (p + 1) & mask;
    }
}

static void gap_cell(const double *x, double inv, int64_t k[3])
{
    for (int d = 0; d < 3; d++)
        k[d] = (int64_t)floor(x[d] * inv);
}

dust_status dust_fragment_gap(const dust_sim *s, const dust_fragments *f, int32_t la, int32_t lb, double reach,
                              double *gap)
{
    *gap = INFINITY;
    size_t n = dust_sim_n(s);
    const double *x = dust_sim_positions(s);
    double rmax = 0.0;
    size_t na = 0;
    for (size_t i = 0; i < n; i++) {
        rmax = fmax(rmax, dust_sim_radius(s, i));
        if (f->label[i] == la)
            na++;
    }
    if (na == 0)
        return DUST_OK;
    const double cell = 2.0 * rmax + (reach > 0.0 ? reach : 0.0);
    const double inv = 1.0 / cell;
    size_t cap = 16;
    while (cap < 2 * na)
        cap <<= 1;
    gap_slot *tab = malloc(cap * sizeof *tab);
    int32_t *next = malloc(n * sizeof *next);
    if (!tab || !next) {
        free(tab);
        free(next);
        return DUST_ENOMEM;
    }
    const uint64_t mask = (uint64_t)cap - 1;
    for (size_t c = 0; c < cap; c++)
        tab[c].head = -1;
    for (size_t i = 0; i < n; i++) {
        if (f->label[i] != la)
            continue;
        int64_t k[3];
        gap_cell(x + 3 * i, inv, k);
        gap_slot *sl = gap_lookup(tab, mask, k);
        if (sl->head < 0)
            memcpy(sl->key, k, sizeof k);
        next[i] = sl->head;
        sl->head = (int32_t)i;
    }
    double best = INFINITY;
    for (size_t j = 0; j < n; j++) {
        if (lb >= 0 ? f->label[j] != lb : f->label[j] == la)
            continue;
        int64_t k[3];
        gap_cell(x + 3 * j, inv, k);
        const double rj = dust_sim_radius(s, j);
        for (int dx = -1; dx <= 1; dx++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dz = -1; dz <= 1; dz++) {
                    int64_t q[3] = {k[0] + dx, k[1] + dy, k[2] + dz};
                    const gap_slot *sl = gap_lookup(tab, mask, q);
                    for (int32_t i = sl->head; i >= 0; i = next[i]) {
                        double ex = x[3 * j] - x[3 * (size_t)i];
                        double ey = x[3 * j + 1] - x[3 * (size_t)i + 1];
                        double ez = x[3 * j + 2] - x[3 * (size_t)i + 2];
                        double g = sqrt(ex * ex + ey * ey + ez * ez) - rj - dust_sim_radius(s, (size_t)i);
                        if (g < best)
                            best = g;
                    }
                }
    }
    free(tab);
    free(next);
    /* Pairs beyond `reach` may lie in the scanned cells too; report only what
     * the scan is guaranteed to have seen in full. */
    *gap = best < reach ? best : INFINITY;
    return DUST_OK;
}

double dust_fragment_origin_separation(const dust_sim *s, const dust_fragments *f, size_t n_target)
{
    const double *x = dust_sim_positions(s);
    size_t n = dust_sim_n(s);
    double m[2] = {0.0, 0.0}, c[2][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    for (size_t i = 0; i < n; i++) {
        if (f->label[i] != 0)
            continue;
        int o = i < n_target ? 0 : 1;
        double mi = dust_sim_mass(s, i);
        m[o] += mi;
        for (int d = 0; d < 3; d++)
            c[o][d] += mi * x[3 * i + d];
    }
    if (!(m[0] > 0.0 && m[1] > 0.0))
        return NAN;
    double d2 = 0.0;
    for (int d = 0; d < 3; d++) {
        double e = c[0][d] / m[0] - c[1][d] / m[1];
        d2 += e * e;
    }
    return sqrt(d2);
}

dust_status dust_outcome_decided(const dust_sim *s, const dust_fragments *f, const dust_stop *stop,
                                 double t_last_event, bool *decided)
{
    *decided = false;
    const double t = dust_sim_time(s);
    if (!(t >= stop->min_time))
        return DUST_OK;
    if (!(t - t_last_event >= stop->quiet_window))
        return DUST_OK;
    if (f->n_fragments <= 1) {
        *decided = true;
        return DUST_OK;
    }
    size_t nf = f->n_fragments;
    double *mass = malloc(nf * sizeof *mass), *cx = malloc(3 * nf * sizeof *cx), *cv = malloc(3 * nf * sizeof *cv);
    if (!mass || !cx || !cv) {
        free(mass);
        free(cx);
        free(cv);
        return DUST_ENOMEM;
    }
    dust_fragment_moments(s, f, nf, mass, cx, cv);
    bool receding = true;
    for (size_t k = 1; k < nf && receding; k++) {
        double rec = 0.0;
        for (int d = 0; d < 3; d++)
            rec += (cv[d] - cv[3 * k + d]) * (cx[d] - cx[3 * k + d]);
        receding = rec > 0.0;
    }
    free(mass);
    free(cx);
    free(cv);
    if (!receding)
        return DUST_OK;
    double gap;
    dust_status st = dust_fragment_gap(s, f, 0, -1, stop->separation_gap, &gap);
    if (st != DUST_OK)
        return st;
    *decided = gap >= stop->separation_gap;
    return DUST_OK;
}
