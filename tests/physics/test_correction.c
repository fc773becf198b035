/*
 * test_correction.c -- the exact inelastic correction of the contact
 * pointers in decoupled coordinates (docs/model.md §8, §13.9).
 *
 * Random trials: random n_c, pointers perturbed from -n_c and +n_c by
 * rotations of 0.01-0.05 rad about random axes, random radii in [0.5, 2]
 * (any unit), limits exceeded by factors 1-20 (both, only sliding, only
 * rolling) or not at all.  The reference displacements are recomputed here
 * from the §8 definitions.  Proves:
 *   - after the correction |s| = s_crit and |xi_t| = xi_crit to 1e-12, with
 *     the directions of s and xi_t kept, and the pointers unit to 1e-15;
 *   - a displacement within its limit is unchanged to 1e-12 (both within:
 *     the pointers are untouched, bit for bit);
 *   - the returned mask names the clipped modes;
 *   - the potential drop W_before - W_after (W = U_s + U_r with the full
 *     xi = R (n_i + n_j)) is >= 0;
 *   - the ice bound |tau'| <= xi_crit/r1 + s_crit/(2 r1) = 0.0102.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "effects/inelastic_wada.h"
#include "pair_util.h"
#include "testlib.h"

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static double norm3(const double a[3]) { return sqrt(dot3(a, a)); }

/* s and xi_t of §8 from the pointers. */
static void displacements(const double ni[3], const double nj[3], const double nc[3], double ri, double rj,
                          double s[3], double xit[3])
{
    double R = ri * rj / (ri + rj), a = dot3(ni, nc), b = dot3(nj, nc);
    for (int c = 0; c < 3; c++) {
        double ti = ni[c] - a * nc[c], tj = nj[c] - b * nc[c];
        s[c] = ri * ti - rj * tj;
        xit[c] = R * (ti + tj);
    }
}

/* W = (1/2) k_s |s|^2 + (1/2) k_r |R (n_i + n_j)|^2 with unit spring constants. */
static double potential(const double ni[3], const double nj[3], const double nc[3], double ri, double rj)
{
    double s[3], xit[3], R = ri * rj / (ri + rj);
    displacements(ni, nj, nc, ri, rj, s, xit);
    double xi[3] = {R * (ni[0] + nj[0]), R * (ni[1] + nj[1]), R * (ni[2] + nj[2])};
    return 0.5 * dot3(s, s) + 0.5 * dot3(xi, xi);
}

TEST(exact_correction_random)
{
    uint64_t rng = 20070320u;
    int n_fail_limit = 0, n_fail_unit = 0, n_fail_keep = 0, n_fail_dir = 0, n_fail_drop = 0, n_fail_mask = 0;
    double worst_limit = 0.0, worst_unit = 0.0, worst_keep = 0.0;
    int n_redrawn = 0;
    const int trials = 20000;
    for (int t = 0; t < trials; t++) {
        double ri = 0.5 + 1.5 * pu_rand(&rng), rj = 0.5 + 1.5 * pu_rand(&rng);
        double nc[3], ax[3], ni[3], nj[3], m[3];
        pu_rand_unit(&rng, nc);
        for (int c = 0; c < 3; c++)
            m[c] = -nc[c];
        pu_rand_unit(&rng, ax);
        pu_rotate(ax, 0.01 + 0.04 * pu_rand(&rng), m, ni);
        pu_rand_unit(&rng, ax);
        pu_rotate(ax, 0.01 + 0.04 * pu_rand(&rng), nc, nj);
        double s[3], xit[3];
        displacements(ni, nj, nc, ri, rj, s, xit);
        int mode = t % 4; /* 0 both clipped, 1 sliding only, 2 rolling only, 3 none */
        double fs = 1.0 + 19.0 * pu_rand(&rng), fx = 1.0 + 19.0 * pu_rand(&rng);
        double s_crit = (mode == 0 || mode == 1) ? norm3(s) / fs : norm3(s) * (1.01 + pu_rand(&rng));
        double xi_crit = (mode == 0 || mode == 2) ? norm3(xit) / fx : norm3(xit) * (1.01 + pu_rand(&rng));
        /* Unit pointers carry a tangential displacement only to about
         * 1e-16 r absolute, so "1e-12 relative" is meaningful for limits
         * above ~1e-4 r.  Ice has s_crit = 4.3e-3 r1 and xi_crit = 8e-3 r1;
         * trials with a limit or displacement below 1e-3 max(r_i, r_j)
         * (random perturbations that nearly cancel in s or xi_t) are
         * redrawn. */
        double rmax = fmax(ri, rj);
        if (fmin(s_crit, xi_crit) < 1e-3 * rmax) {
            t--;
            n_redrawn++;
            continue;
        }
        double ni2[3], nj2[3];
        memcpy(ni2, ni, sizeof ni);
        memcpy(nj2, nj, sizeof nj);
        double Wb = potential(ni, nj, nc, ri, rj);
        int mask = inelastic_wada_correct(ni2, nj2, nc, ri, rj, s_crit, xi_crit);
        int want = (mode == 0 ? 3 : mode == 1 ? INELASTIC_SLIDING : mode == 2 ? INELASTIC_ROLLING : 0);
        if (mask != want)
            n_fail_mask++;
        double s2[3], xit2[3];
        displacements(ni2, nj2, nc, ri, rj, s2, xit2);
        double eu = fmax(fabs(norm3(ni2) - 1.0), fabs(norm3(nj2) - 1.0));
        if (eu > worst_unit)
            worst_unit = eu;
        if (eu > 1e-15)
            n_fail_unit++;
        /* clipped modes: at the limit, same direction */
        if (want & INELASTIC_SLIDING) {
            double e = fabs(norm3(s2) - s_crit) / s_crit;
            if (e > worst_limit)
                worst_limit = e;
            if (e > 1e-12)
                n_fail_limit++;
            if (fabs(dot3(s2, s) / (norm3(s2) * norm3(s)) - 1.0) > 1e-12)
                n_fail_dir++;
        } else {
            double dv[3] = {s2[0] - s[0], s2[1] - s[1], s2[2] - s[2]};
            double e = norm3(dv) / norm3(s);
            if (e > worst_keep)
                worst_keep = e;
            if (e > 1e-12)
                n_fail_keep++;
        }
        if (want & INELASTIC_ROLLING) {
            double e = fabs(norm3(xit2) - xi_crit) / xi_crit;
            if (e > worst_limit)
                worst_limit = e;
            if (e > 1e-12)
                n_fail_limit++;
            if (fabs(dot3(xit2, xit) / (norm3(xit2) * norm3(xit)) - 1.0) > 1e-12)
                n_fail_dir++;
        } else {
            double dv[3] = {xit2[0] - xit[0], xit2[1] - xit[1], xit2[2] - xit[2]};
            double e = norm3(dv) / norm3(xit);
            if (e > worst_keep)
                worst_keep = e;
            if (e > 1e-12)
                n_fail_keep++;
        }
        if (want == 0 && (memcmp(ni, ni2, sizeof ni) != 0 || memcmp(nj, nj2, sizeof nj) != 0))
            n_fail_keep++;
        double Wa = potential(ni2, nj2, nc, ri, rj);
        if (!(Wb - Wa >= 0.0))
            n_fail_drop++;
    }
    printf("exact correction, %d trials (%d redrawn): worst |limit| error %.2e, worst unit error %.2e, worst "
           "change of an unclipped displacement %.2e\n",
           trials, n_redrawn, worst_limit, worst_unit, worst_keep);
    CHECK(n_fail_mask == 0);
    CHECK(n_fail_limit == 0);
    CHECK(n_fail_unit == 0);
    CHECK(n_fail_keep == 0);
    CHECK(n_fail_dir == 0);
    CHECK(n_fail_drop == 0);
}

/* Ice: after a correction at both limits |tau'| stays below
 * xi_crit/r1 + s_crit/(2 r1) = 0.0102. */
TEST(ice_tau_bound)
{
    dust_pair_constants pc = pu_ice_pc();
    double bound = pc.xi_crit / pc.ri + pc.s_crit / (2.0 * pc.ri);
    CHECK_CLOSE(bound, 0.0102, 5e-3);
    uint64_t rng = 42u;
    double worst = 0.0;
    for (int t = 0; t < 2000; t++) {
        double nc[3], ax[3], m[3], ni[3], nj[3];
        pu_rand_unit(&rng, nc);
        for (int c = 0; c < 3; c++)
            m[c] = -nc[c];
        pu_rand_unit(&rng, ax);
        pu_rotate(ax, 0.2 * pu_rand(&rng), m, ni);
        pu_rand_unit(&rng, ax);
        pu_rotate(ax, 0.2 * pu_rand(&rng), nc, nj);
        inelastic_wada_correct(ni, nj, nc, pc.ri, pc.rj, pc.s_crit, pc.xi_crit);
        double a = dot3(ni, nc), b = dot3(nj, nc);
        double ti[3] = {ni[0] - a * nc[0], ni[1] - a * nc[1], ni[2] - a * nc[2]};
        double tj[3] = {nj[0] - b * nc[0], nj[1] - b * nc[1], nj[2] - b * nc[2]};
        worst = fmax(worst, fmax(norm3(ti), norm3(tj)));
    }
    printf("ice: worst |tau'| = %.6f (bound %.6f)\n", worst, bound);
    CHECK(worst <= bound * (1.0 + 1e-12));
}

int main(void)
{
    RUN(exact_correction_random);
    RUN(ice_tau_bound);
    return test_summary();
}
