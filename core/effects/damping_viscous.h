/*
 * damping_viscous.h -- linear viscous normal damping (docs/model.md §9).
 *
 *     F_damp = c ddelta/dt,   c = 2 zeta sqrt(mu k_n)     (N; kg/s)
 *
 * on particle i along n_c (positive pushes apart), while the contact exists,
 * also in tension.  zeta (dimensionless, >= 0) is the ratio to critical
 * damping of the linearised contact at equilibrium, k_n = 1.2 E* a0.  For ice
 * 2 sqrt(mu k_n) = 2.1548e-8 kg/s.  The rate ddelta/dt = -(v_i - v_j).n_c uses
 * the half-step velocities of the integrator.  The work is booked per step
 * with the trapezoid of engine/contact_pass.c (the §9 rule F_damp ddelta/dt dt made
 * second order).  Whether the target study used a
 * damping force is unknown (docs/model.md §18.1); the default scene uses none.
 */
#ifndef DUST_DAMPING_VISCOUS_H
#define DUST_DAMPING_VISCOUS_H
#include <math.h>

#include "hostdev.h"

/* The coefficient c (kg/s) from zeta, reduced mass mu (kg) and k_n (N/m). */
static inline DUST_HD double damping_viscous_coefficient(double zeta, double mu, double kn)
{
    return 2.0 * zeta * sqrt(mu * kn);
}

/* Damping force (N) for the rate ddelta/dt (m/s). */
static inline DUST_HD double damping_viscous_force(double c, double rate) { return c * rate; }
#endif
