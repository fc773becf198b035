/*
 * vec3.h -- tiny inline helpers for 3-vectors stored as double[3].
 * Pure functions, no allocation; used by every kernel.
 */
#ifndef DUST_VEC3_H
#define DUST_VEC3_H
#include <math.h>

#include "hd.h"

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

/* out = M a for a row-major 3x3 matrix M */
static inline DUST_HD void m3_apply(const double m[9], const double a[3], double out[3])
{
    double x = m[0] * a[0] + m[1] * a[1] + m[2] * a[2];
    double y = m[3] * a[0] + m[4] * a[1] + m[5] * a[2];
    double z = m[6] * a[0] + m[7] * a[1] + m[8] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}
/* Rodrigues rotation matrix for the rotation vector theta (rad): rotation by
 * |theta| about theta/|theta|.  1 - cos is computed as 2 sin^2(|theta|/2) so
 * that tiny per-step angles keep full relative precision. */
static inline DUST_HD void m3_rodrigues(const double theta[3], double m[9])
{
    double th = sqrt(v3_dot(theta, theta));
    if (th == 0.0) {
        m[0] = 1; m[1] = 0; m[2] = 0;
        m[3] = 0; m[4] = 1; m[5] = 0;
        m[6] = 0; m[7] = 0; m[8] = 1;
        return;
    }
    double k0 = theta[0] / th, k1 = theta[1] / th, k2 = theta[2] / th;
    double sn = sin(th), sh = sin(0.5 * th);
    double c = 1.0 - 2.0 * sh * sh, omc = 2.0 * sh * sh;
    m[0] = c + omc * k0 * k0;
    m[1] = omc * k0 * k1 - sn * k2;
    m[2] = omc * k0 * k2 + sn * k1;
    m[3] = omc * k1 * k0 + sn * k2;
    m[4] = c + omc * k1 * k1;
    m[5] = omc * k1 * k2 - sn * k0;
    m[6] = omc * k2 * k0 - sn * k1;
    m[7] = omc * k2 * k1 + sn * k0;
    m[8] = c + omc * k2 * k2;
}
#endif
