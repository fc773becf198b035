/*
 * damping_viscoelastic.h -- viscoelastic normal damping of Krijt et al.
 * (2013, J. Phys. D: Appl. Phys. 46, 435303), docs/model.md §9.
 *
 *     F_damp = (2 T_vis / nu^2) E* a ddelta/dt            (N)
 *
 * with T_vis the viscoelastic relaxation time (s, >= 0), a the current JKR
 * contact radius (m), E* the effective modulus (Pa); for unlike materials
 * nu^2 -> nu_i nu_j.  Needs the contact radius from the normal model (so it
 * requires normal = jkr).  For ice the implied damping ratio at a = a0 is
 * 6.859e10 s^-1 * T_vis.  Published T_vis values are silicate calibrations.
 */
#ifndef DUST_DAMPING_VISCOELASTIC_H
#define DUST_DAMPING_VISCOELASTIC_H
#include "hostdev.h"

/* The coefficient c' (Pa s) with F = c' a ddelta/dt. */
static inline DUST_HD double damping_viscoelastic_coefficient(double t_vis, double nu_i, double nu_j, double estar)
{
    return 2.0 * t_vis / (nu_i * nu_j) * estar;
}

static inline DUST_HD double damping_viscoelastic_force(double c, double a, double rate) { return c * a * rate; }
#endif
