/*
 * stab_util.h -- helpers of the hard-case suite (tests/stability; issue 5
 * item 4).  Header-only, every function static inline; builds on the physics
 * test helpers (support/pair_util.h, cluster_util.h).
 *
 *   su_collision_scene  a head-on (or offset) collision scene of two equal CPE
 *                       aggregates, full model, no damping
 *   su_watch            runs a job to its end in chunks and checks at every
 *                       chunk the invariants that hold in any run:
 *                         - every position, velocity and spin is finite;
 *                         - total momentum and angular momentum stay at their
 *                           initial values to round-off;
 *                         - no energy appears from nowhere: the kinetic energy
 *                           never exceeds its initial value plus the adhesion
 *                           energy that the contacts created so far can have
 *                           released, E_kin(t) <= E_kin(0) + n_created *
 *                           (U_N(0) - U_N(delta_0)), with U_N(0) - U_N(delta_0)
 *                           = (1.453696 - 0.846614) F_c delta_c = 0.607082
 *                           F_c delta_c (docs/model.md §3 table).  Initial
 *                           contacts start at the minimum of U_N (delta_0) and
 *                           the tangential springs at zero, so they can only
 *                           take energy; a contact created at overlap
 *                           delta_form > 0 releases at most U_N(delta_form) -
 *                           U_N(delta_0) <= U_N(0) - U_N(delta_0) (the jump to
 *                           U_N(delta_form) at creation is booked in E_form, it
 *                           never becomes motion).  A margin of 1e-3 E_kin(0)
 *                           covers the bounded velocity-Verlet oscillation;
 *                         - hence no particle is faster than
 *                           sqrt(2 E_kin,bound / m_i) (checked on its own: it
 *                           is the per-particle form of the same statement);
 *                       and records E_tot (§12) at the start and the end.
 *   su_pair_bounces     one head-on pair of a material, touching at phase p
 *                       of a step (gap v dt (10 + p), §13.3): bounced or stuck
 *
 * Ice material of docs/model.md §2 unless stated; SI units.
 */
#ifndef DUST_TESTS_STAB_UTIL_H
#define DUST_TESTS_STAB_UTIL_H
#include "cluster_util.h"

/* U_N(0) - U_N(delta_0) in units of F_c delta_c (docs/model.md §3 special points). */
#define SU_RELEASE_PER_CONTACT (1.453696 - 0.846614)

static inline dust_scene su_collision_scene(double radius_over_r1, double v, double b_over_r1, uint64_t seed, double h)
{
    dust_scene sc = dust_scene_default();
    sc.kind = DUST_SETUP_COLLISION;
    sc.collision.relative_velocity = v;
    sc.collision.impact_parameter = b_over_r1 * sc.material.radius;
    sc.collision.seed = seed;
    sc.collision.aggregate.radius_over_r1 = radius_over_r1;
    sc.collision.aggregate.filling_factor = 0.4;
    sc.time_step = h;
    return sc;
}

typedef struct su_watch_result {
    int ok;              /* the job ran to its end without an engine error */
    int finite;          /* every sampled state finite */
    int samples;
    double ekin0;        /* E_kin(0), J */
    double ekin_excess;  /* max over samples of E_kin(t) - E_kin,bound(t), J (<= 0 expected) */
    double speed_ratio;  /* max over samples and particles of |v_i| / sqrt(2 E_kin,bound / m_i) */
    double vmax;         /* fastest particle seen, m/s */
    double p_err, l_err; /* max relative momentum / angular momentum error */
    double etot0, etot1; /* E_tot at start and end, J */
    double etot_maxdev;  /* max |E_tot(t) - E_tot(0)|, J */
    dust_result res;     /* the job's result (caller frees with dust_result_free) */
} su_watch_result;

static inline double su_ekin(const dust_sim *s)
{
    dust_energy e;
    dust_sim_energy(s, &e);
    return e.kin_trans + e.kin_rot;
}

/* One sample of the invariants at the current state. */
static inline void su_sample(const dust_sim *s, const pu_mom *m0, double release_unit, su_watch_result *w)
{
    size_t n = dust_sim_n(s);
    const double *x = dust_sim_positions(s), *v = dust_sim_velocities(s), *om = dust_sim_spins(s);
    for (size_t i = 0; i < 3 * n; i++)
        if (!isfinite(x[i]) || !isfinite(v[i]) || !isfinite(om[i]))
            w->finite = 0;
    dust_energy e;
    dust_sim_energy(s, &e);
    dust_counters c;
    dust_sim_counters(s, &c);
    double bound = w->ekin0 + (double)c.created * release_unit + 1e-3 * w->ekin0;
    w->ekin_excess = fmax(w->ekin_excess, e.kin_trans + e.kin_rot - bound);
    for (size_t i = 0; i < n; i++) {
        double sp = sqrt(v[3 * i] * v[3 * i] + v[3 * i + 1] * v[3 * i + 1] + v[3 * i + 2] * v[3 * i + 2]);
        w->vmax = fmax(w->vmax, sp);
        w->speed_ratio = fmax(w->speed_ratio, sp / sqrt(2.0 * bound / dust_sim_mass(s, i)));
    }
    pu_mom m = pu_momentum(s);
    for (int k = 0; k < 3; k++) {
        w->p_err = fmax(w->p_err, fabs(m.P[k] - m0->P[k]) / m0->p_scale);
        w->l_err = fmax(w->l_err, fabs(m.L[k] - m0->L[k]) / m0->l_scale);
    }
    w->etot_maxdev = fmax(w->etot_maxdev, fabs(e.total - w->etot0));
    w->etot1 = e.total;
    w->samples++;
}

/* Runs the scene to its end (stopping rule of §16), sampling every `chunk`
 * steps; creation scheme cr, one thread. */
static inline su_watch_result su_watch(const dust_scene *sc, dust_creation cr, int64_t chunk)
{
    su_watch_result w;
    memset(&w, 0, sizeof w);
    w.finite = 1;
    dust_scene s2 = *sc;
    s2.creation = cr;
    dust_job *j = NULL;
    char err[512] = "";
    if (dust_job_new(&j, &s2, 1, err, sizeof err) != DUST_OK) {
        fprintf(stderr, "dust_job_new: %s\n", err);
        return w;
    }
    const dust_sim *s = dust_job_sim(j);
    dust_pair_constants pc;
    dust_pair_constants_compute(&s2.material, &s2.material, &pc);
    double release_unit = SU_RELEASE_PER_CONTACT * pc.fc * pc.deltac;
    dust_energy e0;
    dust_sim_energy(s, &e0);
    w.ekin0 = e0.kin_trans + e0.kin_rot;
    w.etot0 = e0.total;
    w.ekin_excess = -INFINITY;
    pu_mom m0 = pu_momentum(s);
    su_sample(s, &m0, release_unit, &w);
    bool fin = false;
    while (!fin) {
        dust_status st = dust_job_advance(j, chunk, &fin, err, sizeof err);
        if (st != DUST_OK) {
            fprintf(stderr, "dust_job_advance: %s: %s\n", dust_strerror(st), err);
            dust_job_destroy(&j);
            return w;
        }
        su_sample(s, &m0, release_unit, &w);
    }
    if (dust_job_result(j, &w.res, err, sizeof err) == DUST_OK)
        w.ok = 1;
    else
        fprintf(stderr, "dust_job_result: %s\n", err);
    dust_job_destroy(&j);
    return w;
}
/* Head-on pair of material m at relative speed v, touching at phase p of the
 * step after 10 free steps, full model, creation scheme cr: 1 bounced (the
 * contact was deleted), 0 stuck (turned back while in contact, or still in
 * contact after 400 t_c), -1 engine error. */
static inline int su_pair_bounces(const dust_material *m, double v, double h, double p, dust_creation cr)
{
    double dt = h * dust_time_unit(m), d = 2.0 * m->radius + v * dt * (10.0 + p);
    dust_system sys;
    if (dust_system_alloc(&sys, 2, 0) != DUST_OK)
        return -1;
    sys.n_materials = 1;
    sys.materials[0] = *m;
    sys.x[0] = -0.5 * d;
    sys.x[3] = 0.5 * d;
    sys.v[0] = 0.5 * v;
    sys.v[3] = -0.5 * v;
    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = dust_effects_default();
    sp.time_step = h;
    sp.threads = 1;
    sp.creation = cr;
    dust_sim *s = NULL;
    char err[256] = "";
    dust_status st = dust_sim_new(&s, &sys, &sp, err, sizeof err);
    dust_system_free(&sys);
    if (st != DUST_OK) {
        fprintf(stderr, "dust_sim_new: %s\n", err);
        return -1;
    }
    int r = 0, receded = 0;
    for (int64_t n = 0; n < 12 + (int64_t)(400.0 / h); n++) {
        if (dust_sim_step(s, 1, err, sizeof err) != DUST_OK) {
            r = -1;
            break;
        }
        dust_counters c;
        dust_sim_counters(s, &c);
        double vr = dust_sim_velocities(s)[3] - dust_sim_velocities(s)[0];
        if (c.deleted > 0) {
            r = 1;
            break;
        }
        if (c.contacts > 0) {
            if (vr > 0.0)
                receded = 1;
            else if (receded && vr < 0.0)
                break;
        }
    }
    dust_sim_destroy(&s);
    return r;
}

/* Sticking threshold of su_pair_bounces by bisection in [lo, hi] (lo must
 * stick, hi bounce), 22 halvings; NAN when the bracket does not hold. */
static inline double su_pair_threshold(const dust_material *m, double lo, double hi, double h, double p,
                                       dust_creation cr)
{
    if (su_pair_bounces(m, lo, h, p, cr) != 0 || su_pair_bounces(m, hi, h, p, cr) != 1)
        return NAN;
    for (int it = 0; it < 22; it++) {
        double mid = 0.5 * (lo + hi);
        int r = su_pair_bounces(m, mid, h, p, cr);
        if (r < 0)
            return NAN;
        if (r)
            hi = mid;
        else
            lo = mid;
    }
    return 0.5 * (lo + hi);
}
#endif
