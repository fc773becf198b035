/*
 * pair_util.h -- helpers shared by the physics validation tests
 * (docs/model.md §13).  Header-only, every function static inline.
 *
 *   pu_effects        the full Wada model with a chosen normal damping (§9)
 *   pu_pair_system    two ice spheres on the x axis, hand-built: particle 0 at
 *                     -d/2 moving +v/2, particle 1 at +d/2 moving -v/2, with
 *                     an optional initial contact (0, 1).  The contact normal
 *                     n_c = (x_0 - x_1)/d is then -e_x.
 *   pu_sim_new        dust_sim_new that prints the refusal message
 *   pu_drive          kinematic drive through the dynamic engine: velocity
 *                     Verlet first kicks v += dt/2 F/m, then drifts, so
 *                     setting v = u - dt/2 F/m (and omega = W - dt/2 M/I)
 *                     before a step moves the particle at exactly u (spins at
 *                     exactly W) during that step (§11)
 *   pu_headon         one head-on pair collision with the touching phase p of
 *                     §13.3 (initial gap v dt (k + p)): bounced or stuck, and
 *                     the restitution coefficient
 *   pu_threshold      bisection on v for the sticking threshold
 *   pu_jkr_q          an independent root of delta/delta_0 = 3 q^2 - 2 q^(1/2)
 *                     (bisection, not the engine's Newton solver)
 *
 * Ice material of §2 throughout; SI units.
 *
 * In support/: shared by tests/ and bench/ (bench/accuracy.c); includes
 * only dust.h and each other (LAYERS).
 */
#ifndef DUST_TESTS_PAIR_UTIL_H
#define DUST_TESTS_PAIR_UTIL_H
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "dust.h"

#define PU_PI 3.14159265358979323846

/* The full model (jkr + wada sliding/rolling/twisting) with damping "none",
 * "viscous" (coef = zeta) or "viscoelastic" (coef = T_vis, s). */
static inline dust_effects pu_effects(const char *damping, double coef)
{
    dust_effects e = dust_effects_default();
    snprintf(e.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "%s", damping);
    if (strcmp(damping, "viscous") == 0)
        e.damping_ratio = coef;
    else if (strcmp(damping, "viscoelastic") == 0)
        e.t_vis = coef;
    return e;
}

/* Ice pair constants (§2), from the library's material code. */
static inline dust_pair_constants pu_ice_pc(void)
{
    dust_material m = dust_material_ice();
    dust_pair_constants pc;
    dust_pair_constants_compute(&m, &m, &pc);
    return pc;
}

static inline double pu_ice_tc(void)
{
    dust_material m = dust_material_ice();
    return dust_time_unit(&m);
}

/* Two ice spheres at centre distance d along x, relative approach speed vrel,
 * with the initial contact (0, 1) when contact is nonzero. */
static inline int pu_pair_system(dust_system *sys, double d, double vrel, int contact)
{
    if (dust_system_alloc(sys, 2, contact ? 1 : 0) != DUST_OK)
        return -1;
    sys->n_materials = 1;
    sys->materials[0] = dust_material_ice();
    sys->material[0] = sys->material[1] = 0;
    sys->x[0] = -0.5 * d;
    sys->x[3] = 0.5 * d;
    sys->v[0] = 0.5 * vrel;
    sys->v[3] = -0.5 * vrel;
    if (contact) {
        sys->contacts[0] = 0;
        sys->contacts[1] = 1;
    }
    return 0;
}

static inline dust_status pu_sim_new(dust_sim **s, const dust_system *sys, const dust_effects *e, double h,
                                     int threads)
{
    dust_sim_params p;
    memset(&p, 0, sizeof p);
    p.effects = *e;
    p.time_step = h;
    p.threads = threads;
    p.parallel_min = 1; /* split even tiny systems across the threads: the tests exercise the parallel path */
    char err[256] = "";
    dust_status st = dust_sim_new(s, sys, &p, err, sizeof err);
    if (st != DUST_OK)
        fprintf(stderr, "dust_sim_new: %s: %s\n", dust_strerror(st), err);
    return st;
}

/* Before the next dust_sim_step(s, 1, ...): make particle i move at exactly
 * u and spin at exactly w during that step (NULL leaves that part alone). */
static inline void pu_drive(dust_sim *s, size_t i, const double u[3], const double w[3])
{
    double hdt = 0.5 * dust_sim_dt(s);
    const double *F = dust_sim_forces(s), *M = dust_sim_torques(s);
    double m = dust_sim_mass(s, i), I = dust_sim_inertia(s, i);
    if (u) {
        double *v = dust_sim_velocities_mut(s);
        for (int c = 0; c < 3; c++)
            v[3 * i + c] = u[c] - hdt * F[3 * i + c] / m;
    }
    if (w) {
        double *om = dust_sim_spins_mut(s);
        for (int c = 0; c < 3; c++)
            om[3 * i + c] = w[c] - hdt * M[3 * i + c] / I;
    }
}

static inline int pu_step(dust_sim *s, int64_t n)
{
    char err[256] = "";
    dust_status st = dust_sim_step(s, n, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "dust_sim_step: %s: %s\n", dust_strerror(st), err);
        return -1;
    }
    return 0;
}

/* Outcome of one head-on collision. */
typedef struct pu_headon_result {
    int ok;          /* the run completed without an engine error */
    int bounced;     /* the contact was deleted */
    int turned;      /* stuck decided by a turnaround while in contact */
    double e;        /* restitution (v_after / v) when bounced */
    int64_t steps;
} pu_headon_result;

/* Head-on pair at relative speed v (m/s), time step h (units of t_c),
 * touching phase p in (0, 1) within the step after k free steps: initial
 * surface gap v dt (k + p).  Bounced when the contact is deleted.  Stuck when,
 * still in contact, the pair turned from receding back to approaching (no
 * undamped or damped pair breaks after that: energy no longer grows), or when
 * max_tc t_c have passed after the touch (overdamped pairs never turn). */
static inline pu_headon_result pu_headon(double v, double h, double p, int k, const dust_effects *e, double max_tc)
{
    pu_headon_result r = {0, 0, 0, 0.0, 0};
    dust_material ice = dust_material_ice();
    double dt = h * dust_time_unit(&ice);
    double gap = v * dt * (k + p);
    dust_system sys;
    if (pu_pair_system(&sys, 2.0 * ice.radius + gap, v, 0))
        return r;
    dust_sim *s = NULL;
    dust_status st = pu_sim_new(&s, &sys, e, h, 1);
    dust_system_free(&sys);
    if (st != DUST_OK)
        return r;
    int64_t max_steps = k + 2 + (int64_t)(max_tc / h);
    int receded = 0;
    for (int64_t n = 0; n < max_steps; n++) {
        if (pu_step(s, 1)) {
            dust_sim_destroy(&s);
            return r;
        }
        dust_counters c;
        dust_sim_counters(s, &c);
        const double *vel = dust_sim_velocities(s);
        double vr = vel[3] - vel[0]; /* > 0: receding */
        r.steps = n + 1;
        if (c.deleted > 0) {
            r.bounced = 1;
            r.e = vr / v;
            break;
        }
        if (c.contacts > 0) {
            if (vr > 0.0)
                receded = 1;
            else if (receded && vr < 0.0) {
                r.turned = 1;
                break;
            }
        }
    }
    r.ok = 1;
    dust_sim_destroy(&s);
    return r;
}

/* Sticking threshold by bisection in [lo, hi] (lo must stick, hi bounce).
 * Returns NAN when the bracket is wrong or a run failed. */
static inline double pu_threshold(double h, double p, const dust_effects *e, double lo, double hi, int iters)
{
    pu_headon_result a = pu_headon(lo, h, p, 10, e, 400.0);
    pu_headon_result b = pu_headon(hi, h, p, 10, e, 400.0);
    if (!a.ok || !b.ok || a.bounced || !b.bounced) {
        fprintf(stderr, "pu_threshold: bad bracket [%g, %g] (lo bounced %d, hi bounced %d)\n", lo, hi, a.bounced,
                b.bounced);
        return NAN;
    }
    for (int it = 0; it < iters; it++) {
        double mid = 0.5 * (lo + hi);
        pu_headon_result m = pu_headon(mid, h, p, 10, e, 400.0);
        if (!m.ok)
            return NAN;
        if (m.bounced)
            hi = mid;
        else
            lo = mid;
    }
    return 0.5 * (lo + hi);
}

/* Independent JKR root q = a/a0 of D = 3 q^2 - 2 sqrt(q) on the stable
 * branch q >= 6^(-2/3), by bisection to full precision (no Newton). */
static inline double pu_jkr_q(double D)
{
    double lo = pow(6.0, -2.0 / 3.0), hi = 1.0;
    while (3.0 * hi * hi - 2.0 * sqrt(hi) < D)
        hi *= 2.0;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (mid == lo || mid == hi)
            break;
        if (3.0 * mid * mid - 2.0 * sqrt(mid) < D)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* F_N / F_c and U_N / (F_c delta_c) of §3 as functions of q (independent of
 * the engine's s = sqrt(q) forms). */
static inline double pu_fn_over_fc(double q) { return 4.0 * (q * q * q - pow(q, 1.5)); }
static inline double pu_un_over_fcdc(double q)
{
    return 4.0 * cbrt(6.0) * (0.8 * pow(q, 5.0) - (4.0 / 3.0) * pow(q, 3.5) + (1.0 / 3.0) * q * q);
}

/* Rotation of vector a about the unit axis k by angle t (Rodrigues). */
static inline void pu_rotate(const double k[3], double t, const double a[3], double out[3])
{
    double c = cos(t), sn = sin(t);
    double kd = k[0] * a[0] + k[1] * a[1] + k[2] * a[2];
    double kx[3] = {k[1] * a[2] - k[2] * a[1], k[2] * a[0] - k[0] * a[2], k[0] * a[1] - k[1] * a[0]};
    for (int i = 0; i < 3; i++)
        out[i] = a[i] * c + kx[i] * sn + k[i] * kd * (1.0 - c);
}

/* Small deterministic generator for test data (splitmix64). */
static inline uint64_t pu_rand_u64(uint64_t *st)
{
    uint64_t z = (*st += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static inline double pu_rand(uint64_t *st) { return (double)(pu_rand_u64(st) >> 11) * 0x1.0p-53; }
static inline double pu_rand_sym(uint64_t *st) { return 2.0 * pu_rand(st) - 1.0; }
static inline void pu_rand_unit(uint64_t *st, double u[3])
{
    double n2;
    do {
        for (int c = 0; c < 3; c++)
            u[c] = pu_rand_sym(st);
        n2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    } while (n2 > 1.0 || n2 < 1e-4);
    double inv = 1.0 / sqrt(n2);
    for (int c = 0; c < 3; c++)
        u[c] *= inv;
}
#endif
