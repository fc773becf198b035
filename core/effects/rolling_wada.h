/*
 * rolling_wada.h -- rolling spring of Wada et al. (2007, ApJ 661, 320),
 * docs/model.md §6.
 *
 *     xi  = R (n_i + n_j)                    rolling displacement, m
 *     U_r = (1/2) k_r |xi|^2                 J
 *     M_i = -k_r R^2 (n_i x n_j),  M_j = -M_i,  no force        N m
 *
 * k_r = 4 F_c / R (N/m), R the reduced radius.  For pure rolling
 * |xi| = R * (relative rotation angle).  Past xi_crit (a material input,
 * 0.8 nm for ice) the tangential part of xi saturates (inelastic_wada.h).
 */
#ifndef DUST_ROLLING_WADA_H
#define DUST_ROLLING_WADA_H
#include "vec3.h"

/* Adds the rolling torques on i and j. */
static inline DUST_HD void rolling_wada_torque(double kr, double R, const double ni[3], const double nj[3], double mi[3],
                                       double mj[3])
{
    double c[3];
    v3_cross(ni, nj, c);
    double k = kr * R * R;
    mi[0] -= k * c[0];
    mi[1] -= k * c[1];
    mi[2] -= k * c[2];
    mj[0] += k * c[0];
    mj[1] += k * c[1];
    mj[2] += k * c[2];
}

static inline DUST_HD double rolling_wada_energy(double kr, double R, const double ni[3], const double nj[3])
{
    double xi[3] = {R * (ni[0] + nj[0]), R * (ni[1] + nj[1]), R * (ni[2] + nj[2])};
    return 0.5 * kr * v3_norm2(xi);
}
#endif
