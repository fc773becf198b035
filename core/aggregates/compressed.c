/*
 * aggregates/compressed.c -- the "compressed" method: a fluffy BPCA or BCCA
 * aggregate compressed by a spherical wall closing in, with the full contact
 * model running, then released and relaxed to rest, until its filling
 * factor phi(R_c) is within 0.01 of the target (issue 24).
 *
 *   {"method": "compressed", "from": {"method": "bpca", "n_particles": 2048},
 *    "filling_factor": 0.30, "wall_speed": 1.0}
 *
 * The procedure.  The static compression of fluffy aggregates in the
 * literature shrinks a periodic box slowly, with the full contact model
 * running, and records the pressure against the filling factor (Kataoka et
 * al. 2013, A&A 554, A4; Tatsuuma et al. 2023, arXiv:2306.09259, ApJ).  The
 * engine has no periodic boundary, so here a spherical wall of radius R_w
 * about the aggregate's centre of mass (the origin) closes in at the
 * constant speed v_w (wall_speed, default 2 m/s, in [0.01, 100]): a third
 * of the sticking speed of two ice monomers (5.95 m/s, docs/model.md §9),
 * 0.6 10^5 to 1.4 10^5 steps for N = 10^2 to 10^4.  The pressure it
 * measures changes by 13-37 % between 0.5 and 2 m/s at N = 10^3 and hardly
 * between 1 and 2 m/s at N = 10^4 (docs/aggregates.md).
 *
 *   1. Build the fluffy aggregate (from.method, from.n_particles,
 *      from.spacing) from the rng stream the method is given; phi_0 =
 *      phi(R_c) of it.  A target not above phi_0 is refused.
 *   2. A pass: a simulation of the aggregate alone (dust_sim_new; the full
 *      model of Wada et al. 2007 plus viscous normal damping, zeta = 0.3,
 *      h = dt/t_c = 0.05, one thread; aggregates/relax.c).  The wall starts
 *      at R_w = max_i (|x_i| + r_i), just touching the outermost grain, and
 *      after every engine step moves in by v_w dt and acts on every grain i
 *      whose surface passes it, p_i = |x_i| + r_i - R_w > 0, with the stiff
 *      frictionless linear repulsion
 *          F_i = -k_w p_i x_i / |x_i|,   k_w = m_1 (2 pi / (5 t_c))^2
 *      (a contact period of 5 t_c, about the JKR normal period 4.46 t_c),
 *      applied as a velocity kick v_i += F_i dt / m_i through
 *      dust_sim_velocities_mut.  Operator splitting (Lie-Trotter): one
 *      velocity-Verlet step of the contact model, then the wall's impulse
 *      over the same dt at the step boundary; first order in dt for the
 *      wall force, the engine untouched (a scene that does not ask for a
 *      compressed aggregate runs no wall code at all).  Every 20 steps
 *      phi(R_c) of the grains is measured; the wall stops once it reaches
 *      the pass's goal (first pass: the target).  Then it moves out again at
 *      the same speed (unloading) until no grain has touched it for 20
 *      steps: released at once, the grains pressed against a wall under
 *      high pressure spring off and tear the aggregate apart (a BPCA 500
 *      compressed to 0.60 came apart in 34 pieces that way).
 *   3. The wall is gone and the aggregate relaxed to rest in the same
 *      simulation (agg_relax_sim: drag and the kinetic-energy criterion of
 *      relax.c), so its tangential springs keep their state; then written
 *      back (positions, the contacts existing then, centred, at rest).
 *   4. The relaxed aggregate springs back: phi(R_c) drops below the goal.
 *      While it is below the target by more than 0.005, the goal is raised
 *      by the shortfall, goal <- goal + (target - phi), and the next pass
 *      (2-3) starts from the relaxed state with a new wall just outside it;
 *      at most 12 passes.  The result must lie within 0.01 of the target,
 *      else the build fails saying so (e.g. it overshot: a lower wall_speed
 *      helps).  All of it is serial, in a fixed order: bit for bit
 *      reproducible from (parameters, rng state).
 *
 * The record (dust_aggregate_report): phi_0 (source_filling_factor), the
 * passes and steps, the relaxation's steps and final kinetic energy, and
 * the pressure-filling factor table of the loading (DUST_COMPRESS_ROWS rows):
 *     P = sum_i |F_i| / (4 pi R_w^2)    (Pa; averaged over each 20 steps)
 *     phi_w = sum_i r_i^3 / R_w^3       (the grains' volume fraction inside the wall)
 * with phi(R_c) beside it.  Samples count only while phi_w exceeds every
 * earlier pass's largest (the virgin loading curve: a later pass reloads an
 * aggregate relaxed from a higher pressure), binned into rows equally spaced
 * in phi_w, each row the mean of its samples.  phi_w is the analogue of a
 * periodic box's N V_1 / V; phi(R_c) is larger, since R_c is a radius of
 * centres (a uniform sphere of grains touching the wall has R_c = R_w - r1).
 * Units SI.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"

#define COMP_MAX_PASSES 12
#define COMP_CHECK 20         /* steps between measurements */
#define COMP_WALL_PERIOD 5.0  /* 2 pi sqrt(m_1 / k_w) in t_c */
#define COMP_AIM 0.005        /* passes go on while phi < target - COMP_AIM */
#define COMP_TOL 0.01         /* the result's tolerance */
#define COMP_WALL_MIN 0.01    /* m/s, the slowest wall accepted (bounds the steps) */
#define COMP_WALL_MAX 100.0   /* m/s, the fastest */
#define COMP_PHI_W_MAX 0.74   /* the wall never closes past close packing */

static const double comp_pi = 3.14159265358979323846;

static double wall_speed(const dust_aggregate_params *p)
{
    return (isfinite(p->wall_speed) && p->wall_speed > 0.0) ? p->wall_speed : DUST_COMPRESS_WALL_SPEED;
}

dust_status agg_compressed_check(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                 char *err, size_t errlen)
{
    (void)m;
    if (memchr(p->from_method, '\0', sizeof p->from_method) == NULL ||
        (strcmp(p->from_method, "bpca") != 0 && strcmp(p->from_method, "bcca") != 0)) {
        if (err)
            snprintf(err, errlen, "%s.from.method must be \"bpca\" or \"bcca\" (the fluffy aggregate compressed), "
                                  "got '%.15s'",
                     path, memchr(p->from_method, '\0', sizeof p->from_method) ? p->from_method : "?");
        return DUST_EINVAL;
    }
    if (p->from_n_particles < 2 || p->from_n_particles > AGG_BALLISTIC_MAX_N) {
        if (err)
            snprintf(err, errlen, "%s.from.n_particles must be in [2, %u], got %llu", path, AGG_BALLISTIC_MAX_N,
                     (unsigned long long)p->from_n_particles);
        return DUST_EINVAL;
    }
    if (p->from_spacing != DUST_SPACING_EQUILIBRIUM && p->from_spacing != DUST_SPACING_TOUCHING) {
        if (err)
            snprintf(err, errlen, "%s.from.spacing must be equilibrium (0) or touching (1), got %d", path,
                     (int)p->from_spacing);
        return DUST_EINVAL;
    }
    if (!(p->filling_factor > 0.0 && p->filling_factor <= DUST_COMPRESS_PHI_MAX)) {
        if (err)
            snprintf(err, errlen, "%s.filling_factor must be in (0, %g] (random close packing), got %g", path,
                     DUST_COMPRESS_PHI_MAX, p->filling_factor);
        return DUST_EINVAL;
    }
    if (!(isnan(p->wall_speed) || p->wall_speed == 0.0 ||
          (p->wall_speed >= COMP_WALL_MIN && p->wall_speed <= COMP_WALL_MAX))) {
        if (err)
            snprintf(err, errlen, "%s.wall_speed must be in [%g, %g] m/s, got %g", path, COMP_WALL_MIN, COMP_WALL_MAX,
                     p->wall_speed);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

/* phi(R_c) of the simulation's grains (as agg_report_structure computes it). */
static double sim_phi_rc(const dust_sim *s)
{
    const double *x = dust_sim_positions(s);
    size_t n = dust_sim_n(s);
    double c[3] = {0.0, 0.0, 0.0}, mt = 0.0, vol = 0.0;
    for (size_t i = 0; i < n; i++) {
        double mi = dust_sim_mass(s, i);
        mt += mi;
        for (int d = 0; d < 3; d++)
            c[d] += mi * x[3 * i + d];
    }
    for (int d = 0; d < 3; d++)
        c[d] /= mt;
    double s2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        double r = dust_sim_radius(s, i), dx = x[3 * i] - c[0], dy = x[3 * i + 1] - c[1], dz = x[3 * i + 2] - c[2];
        s2 += dust_sim_mass(s, i) * (dx * dx + dy * dy + dz * dz);
        vol += r * r * r;
    }
    double rc = sqrt(5.0 / 3.0) * sqrt(s2 / mt);
    return rc > 0.0 ? vol / (rc * rc * rc) : 0.0;
}

typedef struct comp_sample {
    double phi_w, phi_rc, p;
} comp_sample;

typedef struct comp_samples {
    comp_sample *s;
    size_t n, cap;
} comp_samples;

static bool samples_push(comp_samples *b, comp_sample v)
{
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 256;
        comp_sample *ns = realloc(b->s, nc * sizeof *ns);
        if (ns == NULL)
            return false;
        b->s = ns;
        b->cap = nc;
    }
    b->s[b->n++] = v;
    return true;
}

/* The table of rep from the samples: DUST_COMPRESS_ROWS bins equally
 * spaced in phi_w from the first sample's to the last's, each row the mean
 * of its samples, empty bins left out. */
static void fill_table(const comp_samples *b, dust_aggregate_report *rep)
{
    rep->compress_rows = 0;
    if (b->n == 0)
        return;
    double lo = b->s[0].phi_w, hi = b->s[b->n - 1].phi_w;
    double sum[DUST_COMPRESS_ROWS][3];
    size_t cnt[DUST_COMPRESS_ROWS];
    memset(sum, 0, sizeof sum);
    memset(cnt, 0, sizeof cnt);
    for (size_t k = 0; k < b->n; k++) {
        int r = hi > lo ? (int)floor((b->s[k].phi_w - lo) / (hi - lo) * DUST_COMPRESS_ROWS) : 0;
        r = r < 0 ? 0 : (r >= DUST_COMPRESS_ROWS ? DUST_COMPRESS_ROWS - 1 : r);
        sum[r][0] += b->s[k].phi_w;
        sum[r][1] += b->s[k].phi_rc;
        sum[r][2] += b->s[k].p;
        cnt[r]++;
    }
    for (int r = 0; r < DUST_COMPRESS_ROWS; r++) {
        if (cnt[r] == 0)
            continue;
        size_t o = rep->compress_rows++;
        rep->compress_phi[o] = sum[r][0] / (double)cnt[r];
        rep->compress_phi_rc[o] = sum[r][1] / (double)cnt[r];
        rep->compress_pressure[o] = sum[r][2] / (double)cnt[r];
    }
}

/* One pass: wall from just outside sys to phi(R_c) >= goal, then relaxed;
 * sys replaced by the relaxed state.  Samples above phi_w_floor are kept;
 * *phi_w_top gets the largest phi_w of the pass. */
static dust_status compress_pass(dust_system *sys, double vw, double goal, double phi_w_floor, double *phi_w_top,
                                 comp_samples *samples, dust_aggregate_report *rep, char *err, size_t errlen)
{
    dust_relax_params rp;
    agg_relax_resolve(NULL, &rp);
    dust_sim *s = NULL;
    dust_status st = agg_setup_sim_new(sys, &rp, "compression", &s, err, errlen);
    if (st != DUST_OK)
        return st;
    char sub[400] = "";
    const size_t n = sys->n;
    const double dt = dust_sim_dt(s), tc = dust_sim_t_c(s);
    const double om = 2.0 * comp_pi / (COMP_WALL_PERIOD * tc);
    const double kw = dust_sim_mass(s, 0) * om * om;
    double vol = 0.0, rw = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double *xi = sys->x + 3 * i;
        double r = dust_sim_radius(s, i);
        vol += r * r * r;
        rw = fmax(rw, sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]) + r);
    }
    const double rw_min = cbrt(vol / COMP_PHI_W_MAX), rw0 = rw;
    double fsum = 0.0, top = 0.0;
    int64_t steps = 0;
    bool unloading = false; /* the goal is reached: the wall moves out again */
    for (;;) {
        st = dust_sim_step(s, 1, sub, sizeof sub);
        if (st != DUST_OK)
            break;
        steps++;
        rw += unloading ? vw * dt : -vw * dt;
        const double *x = dust_sim_positions(s);
        double *v = dust_sim_velocities_mut(s);
        for (size_t i = 0; i < n; i++) {
            const double *xi = x + 3 * i;
            double r = sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
            double pen = r + dust_sim_radius(s, i) - rw;
            if (!(pen > 0.0) || !(r > 0.0))
                continue;
            double f = kw * pen, kick = f * dt / (dust_sim_mass(s, i) * r);
            for (int d = 0; d < 3; d++)
                v[3 * i + d] -= kick * xi[d];
            fsum += f;
        }
        if (steps % COMP_CHECK != 0)
            continue;
        if (unloading) {
            /* released once no grain touched the wall for COMP_CHECK steps */
            bool free = fsum == 0.0;
            fsum = 0.0;
            if (free || rw > rw0)
                break;
            continue;
        }
        double phi_rc = sim_phi_rc(s), phi_w = vol / (rw * rw * rw);
        comp_sample smp = {phi_w, phi_rc, fsum / COMP_CHECK / (4.0 * comp_pi * rw * rw)};
        fsum = 0.0;
        top = fmax(top, phi_w);
        if (phi_w > phi_w_floor && !samples_push(samples, smp)) {
            st = DUST_ENOMEM;
            snprintf(sub, sizeof sub, "out of memory");
            break;
        }
        if (phi_rc >= goal) {
            unloading = true;
            continue;
        }
        if (rw < rw_min) {
            st = DUST_EINVAL;
            snprintf(sub, sizeof sub,
                     "the wall reached the filling factor %g inside it with phi(R_c) = %.4f, below the goal %.4f",
                     COMP_PHI_W_MAX, phi_rc, goal);
            break;
        }
    }
    dust_relax_report rr;
    memset(&rr, 0, sizeof rr);
    if (st == DUST_OK) {
        st = agg_relax_cycles(&s, &rp, &sys->materials[0], &rr, sub, sizeof sub);
        if (st == DUST_OK)
            st = agg_sim_writeback(s, sys);
    }
    dust_sim_destroy(&s);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "aggregate: compression: %s", sub[0] ? sub : dust_strerror(st));
        return st;
    }
    *phi_w_top = top;
    rep->compress_steps += (size_t)(steps + rr.steps);
    rep->relax_steps = (size_t)rr.steps;
    rep->relax_kinetic = rr.energy_scale > 0.0 ? rr.kinetic_per_grain / rr.energy_scale : 0.0;
    return DUST_OK;
}

dust_status agg_compressed_build(const dust_aggregate_params *p, const dust_material *m,
                                 const dust_particle_set *loaded, dust_rng *rng, dust_system *sys,
                                 dust_aggregate_report *rep, char *err, size_t errlen)
{
    (void)loaded;
    memset(sys, 0, sizeof *sys);
    dust_status st = agg_compressed_check(p, m, "aggregate", err, errlen);
    if (st != DUST_OK)
        return st;
    dust_aggregate_params fp;
    memset(&fp, 0, sizeof fp);
    snprintf(fp.method, sizeof fp.method, "%s", p->from_method);
    fp.n_particles = p->from_n_particles;
    fp.spacing = p->from_spacing;
    fp.coordination_number = NAN;
    fp.contact_tolerance = NAN;
    dust_aggregate_report fr;
    memset(&fr, 0, sizeof fr);
    st = dust_aggregate_build(&fp, m, NULL, rng, sys, &fr, err, errlen);
    if (st != DUST_OK)
        return st;
    const double target = p->filling_factor, phi0 = fr.filling_factor;
    if (!(target > phi0)) {
        dust_system_free(sys);
        if (err)
            snprintf(err, errlen,
                     "aggregate.filling_factor %g is not above the filling factor of the uncompressed %s aggregate "
                     "of %llu grains, phi(R_c) = %.4f: a compression cannot lower it",
                     target, p->from_method, (unsigned long long)p->from_n_particles, phi0);
        return DUST_EINVAL;
    }
    rep->source_filling_factor = phi0;
    rep->misses = fr.misses;
    const double vw = wall_speed(p);
    comp_samples samples = {NULL, 0, 0};
    double goal = target, floor_w = 0.0, phi = phi0;
    for (int pass = 0; pass < COMP_MAX_PASSES; pass++) {
        double top = 0.0;
        st = compress_pass(sys, vw, goal, floor_w, &top, &samples, rep, err, errlen);
        if (st != DUST_OK)
            break;
        rep->compress_passes++;
        floor_w = fmax(floor_w, top);
        st = agg_report_structure(sys, rep);
        if (st != DUST_OK)
            break;
        phi = rep->filling_factor;
        if (rep->components != 1) {
            st = DUST_EINVAL;
            if (err)
                snprintf(err, errlen,
                         "aggregate: the compression broke the aggregate into %zu pieces (pass %d); a lower "
                         "aggregate.wall_speed may keep it whole",
                         rep->components, pass + 1);
            break;
        }
        if (phi >= target - COMP_AIM)
            break;
        goal += target - phi;
    }
    if (st == DUST_OK && !(fabs(phi - target) <= COMP_TOL)) {
        st = DUST_EINVAL;
        if (err)
            snprintf(err, errlen,
                     "aggregate: the compression ended at phi(R_c) = %.4f after %zu passes, not within %g of "
                     "aggregate.filling_factor %g (%s); a lower aggregate.wall_speed (now %g m/s) overshoots less",
                     phi, rep->compress_passes, COMP_TOL, target, phi > target ? "overshot" : "springback", vw);
    }
    if (st == DUST_OK)
        fill_table(&samples, rep);
    free(samples.s);
    if (st != DUST_OK) {
        dust_system_free(sys);
        return st;
    }
    return DUST_OK;
}
