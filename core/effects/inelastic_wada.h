/*
 * inelastic_wada.h -- the exact inelastic correction of the contact pointers
 * for sliding and rolling, valid for any pair of radii (docs/model.md §8).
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
 * with W = U_s + U_r (U_r with the full xi = R (n_i + n_j)), or the work
 * of the step's trapezoid (core/engine/contact_pass.c).
 *
 * Bound on the tilt.  The rebuild needs |tau'| < 1 (§8), and it puts n_i'
 * on the -n_c side and n_j' on the +n_c side, so it is right only for
 * pointers within 90 degrees of -n_c and +n_c.  The clipped displacements
 * give |tau_i'| <= s_crit/(r_i + r_j) + xi_crit/r_i (and the same with r_j):
 * 0.0102 for ice (§8).  dust_sim_new refuses a material pair whose bound
 * is 1 or more (core/engine/sim.c, pointer_tilt_bound).
 *
 * Partial effect sets (the guard).  With one of the two springs off, say
 * sliding on and rolling off, nothing resists the free mode: the spheres
 * roll on each other freely, the pointers, fixed in the bodies, turn with
 * them, and their tilt grows without bound.  Past 90 degrees the rebuild
 * gives NaN (|tau'| > 1) or folds a pointer back into the other hemisphere,
 * and long before that the tilted pointers project the displacement of the
 * spring that is on with a factor cos(tilt).  The pointers of §4 mark the
 * material points that touched when the contact formed; a displacement
 * without a spring stores no energy and exerts no force or torque, so the
 * material point it tracks carries no physics and may be re-chosen.  The
 * caller therefore passes the pair's limit of the free mode too (s_crit or
 * xi_crit, §2), and this function holds the free displacement at it exactly
 * like a saturated one: the pointers are re-anchored on the material now
 * at the contact, the displacement of the spring that is on is unchanged
 * (the rebuild is exact), and the tilt keeps the bound above.  The caller
 * books nothing for the free mode and counts no event for it; what the
 * rebuild changes in the energy of the spring that is on (second order:
 * the normal parts of the pointers, and so the full rolling vector xi,
 * move with |tau'|) is booked as that spring's drop, so the §12 balance
 * stays closed.
 */
#ifndef DUST_INELASTIC_WADA_H
#define DUST_INELASTIC_WADA_H
#include "vec3.h"

enum { INELASTIC_NONE = 0, INELASTIC_SLIDING = 1, INELASTIC_ROLLING = 2 };

/* The tangential displacements of a contact before any correction: s_pre
 * (sliding), xi (tangential rolling), their squared norms, and b_num =
 * r_j (n_j.n_c) - r_i (n_i.n_c).  Branch-free, so that the contact pass can
 * evaluate it for many contacts at once and correct only those that clip. */
static inline DUST_HD void inelastic_wada_measure(const double ni[3], const double nj[3], const double nc[3], double ri,
                                          double rj, double s_pre[3], double xi[3], double *s2, double *x2,
                                          double *b_num)
{
    double cni = v3_dot(ni, nc), cnj = v3_dot(nj, nc);
    double ti[3], tj[3];
    for (int k = 0; k < 3; k++) {
        ti[k] = ni[k] - cni * nc[k];
        tj[k] = nj[k] - cnj * nc[k];
    }
    double R = ri * rj / (ri + rj);
    for (int k = 0; k < 3; k++) {
        xi[k] = R * (ti[k] + tj[k]);
        s_pre[k] = ri * ti[k] - rj * tj[k];
    }
    *b_num = rj * cnj - ri * cni;
    *s2 = v3_norm2(s_pre);
    *x2 = v3_norm2(xi);
}

/* Applies the correction in place and returns a mask of the clipped modes.
 * Also hands back what the sliding force needs, so that it is computed once:
 * s_pre, the sliding displacement before the correction; s, after it (the
 * same vector when nothing was clipped); and b_num = r_j (n_j.n_c) -
 * r_i (n_i.n_c) after it, the numerator of the factor b of §5 (b = b_num/d). */
static inline DUST_HD int inelastic_wada_update(double ni[3], double nj[3], const double nc[3], double ri, double rj,
                                        double s_crit, double xi_crit, double s_pre[3], double s[3],
                                        double *b_num)
{
    double xi[3], s2, x2;
    inelastic_wada_measure(ni, nj, nc, ri, rj, s_pre, xi, &s2, &x2, b_num);
    for (int k = 0; k < 3; k++)
        s[k] = s_pre[k];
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
    double isum = 1.0 / (ri + rj), iri = 1.0 / ri, irj = 1.0 / rj, ti[3], tj[3];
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
