/*
 * normal_jkr.h -- JKR adhesive normal force (Johnson, Kendall & Roberts 1971,
 * Proc. R. Soc. A 324, 301), in the form of Wada et al. (2007, ApJ 661, 320)
 * and docs/model.md §3.
 *
 * Geometry: overlap delta = r_i + r_j - d (m, positive = compressed).  With
 * the equilibrium contact radius a0 = (9 pi gamma R^2 / E*)^(1/3) and overlap
 * delta_0 = a0^2 / (3R), the contact radius a = q a0 is the stable root of
 *
 *     delta / delta_0 = 3 q^2 - 2 q^(1/2),          q >= 6^(-2/3).
 *
 * We solve for s = q^(1/2): g(s) = 3 s^4 - 2 s - D = 0 with D = delta/delta_0.
 * g is convex and increasing for s > s_min = 6^(-1/3), so Newton from any
 * point right of the root converges monotonically, and from the left lands
 * right of it in one step.  A jump from the left that lands beyond the bound
 * root <= max(1, D^(1/4)) is clipped to that bound, so a start near s_min
 * (where g' -> 0) cannot fly off.  Stop when |dq| <= 1e-14 q (|ds| <= 5e-15 s),
 * or one step earlier when quadratic convergence guarantees the next step is
 * below that (|ds| <= 1e-9 s with g' >= 1), at most 60 iterations (convergence is only linear right at D = D_min =
 * -delta_c/delta_0 where g' = 0 at the root).  Below D_min no root exists;
 * the solver returns s_min (the contact breaks there, §3 hysteresis).
 *
 *     F_N = 4 F_c (q^3 - q^(3/2))             N, > 0 repulsive, on i along n_c
 *     U_N = F_c delta_c 4 6^(1/3) ((4/5) q^5 - (4/3) q^(7/2) + (1/3) q^2)   J
 *
 * with F_c = 3 pi gamma R and delta_c = a0^2 / (2 6^(1/3) R); dU_N/ddelta = F_N.
 * Pure functions: no state, no allocation.
 */
#ifndef DUST_NORMAL_JKR_H
#define DUST_NORMAL_JKR_H
#include <math.h>

#include "hostdev.h"

#define JKR_S_MIN 0.55032120814910446   /* 6^(-1/3) */
#define JKR_D_MIN (-0.82548181222365669) /* 3 s^4 - 2 s at s_min = -1.5 * 6^(-1/3) */
#define JKR_CBRT6 1.8171205928321397     /* 6^(1/3) */
#define JKR_MAX_ITER 60

/* The solver's set-up: the start value from the guess s0 (the previous
 * step's value, or 1) and the bound `upper` of the root. */
static inline DUST_HD double jkr_start(double D, double s0, double *upper)
{
    *upper = (D > 1.0) ? sqrt(sqrt(D)) : 1.0;
    return (s0 > JKR_S_MIN) ? s0 : 1.0;
}

/* One Newton step of the solver from s; *done is set when it has converged.
 * Branch-free (every quotient is formed, then selected), so that the contact
 * pass can iterate many contacts at once with the very same arithmetic. */
static inline DUST_HD double jkr_newton_step(double D, double upper, double s, int *done)
{
    double s2 = s * s;
    double g = 3.0 * s2 * s2 - 2.0 * s - D;
    double gp = 12.0 * s2 * s - 2.0;
    double sn = s - g / gp;
    sn = (sn > upper && g < 0.0) ? upper : sn; /* left of the root with a flat slope: restart from the bound */
    sn = (sn < JKR_S_MIN) ? JKR_S_MIN : sn;
    sn = (gp > 0.0) ? sn : upper; /* at or left of s_min: restart from the right */
    double ds = sn - s;
    /* Newton's next error is about (g''/2g') ds^2 <= 18 s^2 ds^2 / gp: below
     * the tolerance already when |ds| <= 1e-9 s away from s_min (gp >= 1). */
    *done = (fabs(ds) <= 5e-15 * sn) | ((gp >= 1.0) & (fabs(ds) <= 1e-9 * sn));
    return sn;
}

/* Root s = sqrt(a/a0) of 3 s^4 - 2 s = D, starting from the guess s0
 * (the previous step's value, or 1). */
static inline DUST_HD double jkr_solve_s(double D, double s0)
{
    if (!(D > JKR_D_MIN))
        return JKR_S_MIN;
    double upper, s = jkr_start(D, s0, &upper);
    for (int it = 0; it < JKR_MAX_ITER; it++) {
        int done;
        s = jkr_newton_step(D, upper, s, &done);
        if (done)
            break;
    }
    return s;
}

/* F_N / F_c as a function of s = sqrt(q): 4 (s^6 - s^3). */
static inline DUST_HD double jkr_force_over_fc(double s)
{
    double s3 = s * s * s;
    return 4.0 * (s3 * s3 - s3);
}

/* U_N / (F_c delta_c) as a function of s: 4 6^(1/3) (4/5 s^10 - 4/3 s^7 + 1/3 s^4). */
static inline DUST_HD double jkr_energy_over_fcdc(double s)
{
    double s2 = s * s, s4 = s2 * s2, s3 = s2 * s;
    return 4.0 * JKR_CBRT6 * s4 * ((4.0 / 5.0) * s3 * s3 - (4.0 / 3.0) * s3 + 1.0 / 3.0);
}
#endif
