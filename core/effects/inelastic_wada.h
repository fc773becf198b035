/*
 * inelastic_wada.h -- the exact inelastic correction of the contact pointers
 * for sliding and rolling, valid for any pair of radii (physics.md §8).
 *
 * The tangential parts of the pointers map one-to-one onto the sliding and
 * the tangential rolling displacement:
 *
 *     tau_i = n_i - (n_i.n_c) n_c,  tau_j = n_j - (n_j.n_c) n_c
 *     s     = r_i tau_i - r_j tau_j           (= s of §5)
 *     xi_t  = R (tau_i + tau_j)
 *
 * If |s| > s_crit or |xi_t| > xi_crit, each is clipped to its limit,
 *     s' = s min(1, s_crit/|s|),  xi' = xi_t min(1, xi_crit/|xi_t|),
 * and the pointers are rebuilt from the clipped displacements:
 *     tau_i' = s'/(r_i + r_j) + xi'/r_i,   tau_j' = xi'/r_j - s'/(r_i + r_j)
 *     n_i' = tau_i' - sqrt(1 - |tau_i'|^2) n_c,  n_j' = tau_j' + sqrt(1 - |tau_j'|^2) n_c
 * (this inverts the map exactly: r_i tau_i' - r_j tau_j' = s' and
 * R (tau_i' + tau_j') = xi').  The pointers stay unit, |s'| = s_crit and
 * |xi_t'| = xi_crit to round-off, and a displacement within its limit is
 * unchanged.  The caller books the exact potential drop W_before - W_after
 * with W = U_s + U_r (U_r with the full xi = R (n_i + n_j)).
 *
 * A limit of +infinity switches a mode's saturation off (used when the
 * corresponding spring is not part of the scene).
 */
#ifndef DUST_INELASTIC_WADA_H
#define DUST_INELASTIC_WADA_H
#include "../vec3.h"

enum { INELASTIC_NONE = 0, INELASTIC_SLIDING = 1, INELASTIC_ROLLING = 2 };

/* Applies the correction in place and returns a mask of the clipped modes.
 * Also hands back what the sliding force needs, so that it is computed once:
 * s_pre, the sliding displacement before the correction; s, after it (the
 * same vector when nothing was clipped); and b_num = r_j (n_j.n_c) -
 * r_i (n_i.n_c) after it, the numerator of the factor b of §5 (b = b_num/d). */
static inline DUST_HD int inelastic_wada_update(double ni[3], double nj[3], const double nc[3], double ri, double rj,
                                        double s_crit, double xi_crit, double s_pre[3], double s[3],
                                        double *b_num)
{
    double ti[3], tj[3];
    double cni = v3_dot(ni, nc), cnj = v3_dot(nj, nc);
    for (int k = 0; k < 3; k++) {
        ti[k] = ni[k] - cni * nc[k];
        tj[k] = nj[k] - cnj * nc[k];
    }
    double R = ri * rj / (ri + rj);
    double xi[3] = {R * (ti[0] + tj[0]), R * (ti[1] + tj[1]), R * (ti[2] + tj[2])};
    for (int k = 0; k < 3; k++) {
        s_pre[k] = ri * ti[k] - rj * tj[k];
        s[k] = s_pre[k];
    }
    *b_num = rj * cnj - ri * cni;
    double s2 = v3_norm2(s), x2 = v3_norm2(xi);
    int mask = 0;
    if (s2 > s_crit * s_crit) {
        v3_scale(s, s_crit / sqrt(s2));
        mask |= INELASTIC_SLIDING;
    }
    if (x2 > xi_crit * xi_crit) {
        v3_scale(xi, xi_crit / sqrt(x2));
        mask |= INELASTIC_ROLLING;
    }
    if (!mask)
        return 0;
    double isum = 1.0 / (ri + rj), iri = 1.0 / ri, irj = 1.0 / rj;
    for (int k = 0; k < 3; k++) {
        ti[k] = s[k] * isum + xi[k] * iri;
        tj[k] = xi[k] * irj - s[k] * isum;
    }
    double ci = sqrt(1.0 - v3_norm2(ti)), cj = sqrt(1.0 - v3_norm2(tj));
    for (int k = 0; k < 3; k++) {
        ni[k] = ti[k] - ci * nc[k];
        nj[k] = tj[k] + cj * nc[k];
    }
    *b_num = rj * cj + ri * ci;
    return mask;
}

/* The correction alone (see inelastic_wada_update). */
static inline DUST_HD int inelastic_wada_correct(double ni[3], double nj[3], const double nc[3], double ri, double rj,
                                         double s_crit, double xi_crit)
{
    double s_pre[3], s[3], b_num;
    return inelastic_wada_update(ni, nj, nc, ri, rj, s_crit, xi_crit, s_pre, s, &b_num);
}
#endif
