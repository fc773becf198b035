/*
 * twisting_wada.h -- twisting spring of Wada et al. (2007, ApJ 661, 320),
 * docs/model.md §7.
 *
 *     dphi_t/dt = (omega_i - omega_j).n_c
 *     U_t = (1/2) k_t phi_t^2,  M_i = -k_t phi_t n_c,  M_j = +k_t phi_t n_c
 *
 * k_t = (16/3) G_tw a0^3 (N m/rad), G_tw = G_i G_j/(G_i + G_j).  phi_t (rad)
 * is integrated with the midpoint rule
 *     phi_t += dt (omega_i - omega_j)_half . unit(n_c,old + n_c,new)
 * (second order).  A contact created this step starts at 0 with no increment.
 * Past phi_t,crit = 1/(16 pi) the angle is clipped (both signs).
 */
#ifndef DUST_TWISTING_WADA_H
#define DUST_TWISTING_WADA_H
#include "vec3.h"

/* Midpoint increment of the twist angle over dt.  Branch-free (the quotient
 * is formed and then discarded when the axis is undefined) so that the
 * contact pass evaluates it for many contacts at once. */
static inline DUST_HD double twisting_wada_increment(double dt, const double wi[3], const double wj[3],
                                             const double nc_old[3], const double nc_new[3])
{
    double m[3] = {nc_old[0] + nc_new[0], nc_old[1] + nc_new[1], nc_old[2] + nc_new[2]};
    double mn = sqrt(v3_norm2(m));
    double dw[3] = {wi[0] - wj[0], wi[1] - wj[1], wi[2] - wj[2]};
    double inc = dt * v3_dot(dw, m) / mn;
    return mn == 0.0 ? 0.0 : inc; /* normal flipped by pi within a step: no defined axis */
}

/* Adds the twisting torques. */
static inline DUST_HD void twisting_wada_torque(double kt, double phi, const double nc[3], double mi[3], double mj[3])
{
    double k = kt * phi;
    mi[0] -= k * nc[0];
    mi[1] -= k * nc[1];
    mi[2] -= k * nc[2];
    mj[0] += k * nc[0];
    mj[1] += k * nc[1];
    mj[2] += k * nc[2];
}

static inline DUST_HD double twisting_wada_energy(double kt, double phi) { return 0.5 * kt * phi * phi; }

/* Clips |phi| to phi_crit; returns the potential drop (J, >= 0). */
static inline DUST_HD double twisting_wada_clip(double kt, double phi_crit, double *phi)
{
    double p = *phi;
    if (fabs(p) <= phi_crit)
        return 0.0;
    double pc = (p > 0.0) ? phi_crit : -phi_crit;
    *phi = pc;
    return 0.5 * kt * (p * p - pc * pc);
}
#endif
