/*
 * vec3.h -- tiny inline helpers for 3-vectors stored as double[3].
 * Pure functions, no allocation; used by every kernel.
 */
#ifndef DUST_VEC3_H
#define DUST_VEC3_H
#include <math.h>

static inline double v3_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline void v3_cross(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}
static inline double v3_norm2(const double a[3]) { return v3_dot(a, a); }
static inline double v3_norm(const double a[3]) { return sqrt(v3_dot(a, a)); }
static inline void v3_scale(double a[3], double s)
{
    a[0] *= s;
    a[1] *= s;
    a[2] *= s;
}
/* out = a - (a.n) n : the part of a perpendicular to the unit vector n */
static inline void v3_tangential(const double a[3], const double n[3], double out[3])
{
    double an = v3_dot(a, n);
    out[0] = a[0] - an * n[0];
    out[1] = a[1] - an * n[1];
    out[2] = a[2] - an * n[2];
}
static inline void v3_normalise(double a[3])
{
    double inv = 1.0 / sqrt(v3_dot(a, a));
    v3_scale(a, inv);
}
/* Renormalises a vector that is unit up to round-off (|a|^2 = 1 + e, |e| <<
 * 1e-8): one Newton step for 1/sqrt, a *= (3 - |a|^2)/2, leaves |a| - 1 at
 * O(e^2), i.e. at round-off, without a square root or a division. */
static inline void v3_renormalise_near_unit(double a[3])
{
    double f = 0.5 * (3.0 - v3_dot(a, a));
    v3_scale(a, f);
}

/* out = M a for a row-major 3x3 matrix M */
static inline void m3_apply(const double m[9], const double a[3], double out[3])
{
    double x = m[0] * a[0] + m[1] * a[1] + m[2] * a[2];
    double y = m[3] * a[0] + m[4] * a[1] + m[5] * a[2];
    double z = m[6] * a[0] + m[7] * a[1] + m[8] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}
/* Rodrigues rotation matrix for the rotation vector theta (rad), the
 * rotation by t = |theta| about theta/t:
 *     M = cos t I + B theta theta^T + A [theta]x,
 *     A = sin t / t,  B = (1 - cos t)/t^2,  cos t = 1 - B t^2.
 * Per-step angles are tiny (omega dt ~ 1e-4 rad or less), and for t^2 < 1e-2
 * A and B come from their Taylor series to t^8, whose first omitted terms
 * (t^10/11! and t^10/12!) are below 3e-18 there, under half an ulp of A and B:
 * no square root, division or sine, the same bits on every machine.  Larger
 * angles use sin, with 1 - cos t = 2 sin^2(t/2) for full relative precision. */
static inline void m3_rodrigues(const double theta[3], double m[9])
{
    double u = v3_dot(theta, theta), A, B;
    if (u < 1e-2) {
        A = 1.0 + u * (-1.0 / 6.0 + u * (1.0 / 120.0 + u * (-1.0 / 5040.0 + u * (1.0 / 362880.0))));
        B = 0.5 + u * (-1.0 / 24.0 + u * (1.0 / 720.0 + u * (-1.0 / 40320.0 + u * (1.0 / 3628800.0))));
    } else {
        double th = sqrt(u), sh = sin(0.5 * th);
        A = sin(th) / th;
        B = 2.0 * sh * sh / u;
    }
    double c = 1.0 - B * u;
    double t0 = theta[0], t1 = theta[1], t2 = theta[2];
    m[0] = c + B * t0 * t0;
    m[1] = B * t0 * t1 - A * t2;
    m[2] = B * t0 * t2 + A * t1;
    m[3] = B * t1 * t0 + A * t2;
    m[4] = c + B * t1 * t1;
    m[5] = B * t1 * t2 - A * t0;
    m[6] = B * t2 * t0 - A * t1;
    m[7] = B * t2 * t1 + A * t0;
    m[8] = c + B * t2 * t2;
}
#endif
