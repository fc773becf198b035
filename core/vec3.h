/*
 * vec3.h -- tiny inline helpers for 3-vectors stored as double[3].
 * Pure functions, no allocation; used by every kernel.
 */
#ifndef DUST_VEC3_H
#define DUST_VEC3_H
#include <math.h>

#include "hostdev.h"

static inline DUST_HD double v3_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline DUST_HD void v3_cross(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}
static inline DUST_HD double v3_norm2(const double a[3]) { return v3_dot(a, a); }
static inline DUST_HD double v3_norm(const double a[3]) { return sqrt(v3_dot(a, a)); }
static inline DUST_HD void v3_scale(double a[3], double s)
{
    a[0] *= s;
    a[1] *= s;
    a[2] *= s;
}
/* out = a - (a.n) n : the part of a perpendicular to the unit vector n */
static inline DUST_HD void v3_tangential(const double a[3], const double n[3], double out[3])
{
    double an = v3_dot(a, n);
    out[0] = a[0] - an * n[0];
    out[1] = a[1] - an * n[1];
    out[2] = a[2] - an * n[2];
}
static inline DUST_HD void v3_normalise(double a[3])
{
    double inv = 1.0 / sqrt(v3_dot(a, a));
    v3_scale(a, inv);
}
/* Renormalises a vector that is unit up to round-off (|a|^2 = 1 + e, |e| <<
 * 1e-8): one Newton step for 1/sqrt, a *= (3 - |a|^2)/2, leaves |a| - 1 at
 * O(e^2), i.e. at round-off, without a square root or a division. */
static inline DUST_HD void v3_renormalise_near_unit(double a[3])
{
    double f = 0.5 * (3.0 - v3_dot(a, a));
    v3_scale(a, f);
}

/* Rotation of a vector n by the rotation vector theta (rad), the rotation by
 * t = |theta| about theta/t (Rodrigues, docs/model.md §4):
 *     n' = cos t n + A theta x n + B theta (theta.n),
 *     A = sin t / t,  B = (1 - cos t)/t^2,  cos t = 1 - B t^2.
 * Per-step angles are tiny (omega dt ~ 1e-4 rad or less), and for t^2 < 1e-2
 * A and B come from their Taylor series to t^8, whose first omitted terms
 * (t^10/11! and t^10/12!) are below 3e-18 there, under half an ulp of A and B:
 * no square root, division or sine, the same bits on every machine.  Larger
 * angles use sin, with 1 - cos t = 2 sin^2(t/2) for full relative precision. */
#define V3_ROTATE_SERIES_MAX 1e-2 /* t^2 below which the series is used */

/* A and B from their series in u = t^2 (u < V3_ROTATE_SERIES_MAX). */
static inline DUST_HD void v3_rotate_series(double u, double *A, double *B)
{
    *A = 1.0 + u * (-1.0 / 6.0 + u * (1.0 / 120.0 + u * (-1.0 / 5040.0 + u * (1.0 / 362880.0))));
    *B = 0.5 + u * (-1.0 / 24.0 + u * (1.0 / 720.0 + u * (-1.0 / 40320.0 + u * (1.0 / 3628800.0))));
}

/* n' from theta, u = t^2, A and B. */
static inline DUST_HD void v3_rotate_with(const double theta[3], double u, double A, double B,
                                          const double n[3], double out[3])
{
    double c = 1.0 - B * u, tn = v3_dot(theta, n), x[3];
    v3_cross(theta, n, x);
    for (int k = 0; k < 3; k++)
        out[k] = c * n[k] + A * x[k] + B * theta[k] * tn;
}

static inline DUST_HD void v3_rotate(const double theta[3], const double n[3], double out[3])
{
    double u = v3_dot(theta, theta), A, B;
    if (u < V3_ROTATE_SERIES_MAX) {
        v3_rotate_series(u, &A, &B);
    } else {
        double th = sqrt(u), sh = sin(0.5 * th);
        A = sin(th) / th;
        B = 2.0 * sh * sh / u;
    }
    v3_rotate_with(theta, u, A, B, n, out);
}
#endif
