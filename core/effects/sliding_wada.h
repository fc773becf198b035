/*
 * sliding_wada.h -- sliding spring of Wada et al. (2007, ApJ 661, 320),
 * docs/model.md §5.
 *
 * Each contact carries unit pointers n_i, n_j fixed in the bodies of i and j
 * (§4).  With the contact normal n_c = (x_i - x_j)/d:
 *
 *     s0 = r_i n_i - r_j n_j + (r_i + r_j) n_c
 *     s  = s0 - (s0.n_c) n_c                      sliding displacement, m
 *     U_s = (1/2) k_s |s|^2                        J
 *     F_i = -k_s b s,  b = (r_i + r_j - s0.n_c)/d, F_j = -F_i      N
 *     M_i = -k_s r_i (n_i x s),  M_j = +k_s r_j (n_j x s)          N m
 *
 * k_s = 8 G* a0 (N/m).  F_i is exactly -dU_s/dx_i at fixed pointers; M_i, M_j
 * are minus the derivatives with respect to small rotations, so linear and
 * angular momentum are conserved exactly.  Past s_crit = (2 - nu) a0/(16 pi)
 * the displacement saturates (inelastic_wada.h).
 */
#ifndef DUST_SLIDING_WADA_H
#define DUST_SLIDING_WADA_H
#include "vec3.h"

/* Sliding displacement s and the factor b for one contact. */
static inline DUST_HD void sliding_wada_displacement(const double ni[3], const double nj[3], const double nc[3], double ri,
                                             double rj, double d, double s[3], double *b)
{
    double sum = ri + rj;
    double s0[3] = {ri * ni[0] - rj * nj[0] + sum * nc[0], ri * ni[1] - rj * nj[1] + sum * nc[1],
                    ri * ni[2] - rj * nj[2] + sum * nc[2]};
    double s0n = v3_dot(s0, nc);
    s[0] = s0[0] - s0n * nc[0];
    s[1] = s0[1] - s0n * nc[1];
    s[2] = s0[2] - s0n * nc[2];
    *b = (sum - s0n) / d;
}

/* Adds the sliding force on i and the torques on i and j. */
static inline DUST_HD void sliding_wada_force(double ks, const double s[3], double b, const double ni[3], const double nj[3],
                                      double ri, double rj, double fi[3], double mi[3], double mj[3])
{
    double c[3];
    fi[0] -= ks * b * s[0];
    fi[1] -= ks * b * s[1];
    fi[2] -= ks * b * s[2];
    v3_cross(ni, s, c);
    mi[0] -= ks * ri * c[0];
    mi[1] -= ks * ri * c[1];
    mi[2] -= ks * ri * c[2];
    v3_cross(nj, s, c);
    mj[0] += ks * rj * c[0];
    mj[1] += ks * rj * c[1];
    mj[2] += ks * rj * c[2];
}

static inline DUST_HD double sliding_wada_energy(double ks, const double s[3]) { return 0.5 * ks * v3_norm2(s); }
#endif
