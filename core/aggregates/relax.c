/*
 * aggregates/relax.c -- relaxation of a built aggregate to rest
 * (dust_aggregate_relax, dust.h; the "relax" key of every method; the end of
 * each pass of aggregates/compressed.c).
 *
 * The aggregate runs alone through the engine's public API (dust_sim_new,
 * dust_sim_step): the full contact model of Wada et al. (2007, ApJ 661, 320)
 * -- JKR, sliding, rolling and twisting springs with their inelastic limits
 * -- plus
 *   - viscous normal damping (docs/model.md §9): F_damp = 2 zeta sqrt(mu k_n)
 *     d(delta)/dt, zeta = damping_ratio (default 0.3);
 *   - a drag on every grain, applied between steps (operator splitting: one
 *     engine step, then the exact solution of dv/dt = -v / tau over dt):
 *         v_i <- v_i exp(-dt / tau),   w_i <- w_i exp(-dt / tau),
 *     tau = drag_time t_c (default 50 t_c, about two periods of the slowest
 *     contact mode, rolling at 21.65 t_c, docs/model.md §10: a weak drag
 *     on every mode, the kinetic energy decaying as exp(-2 t / tau)).  The normal
 *     damping reaches only the normal modes; a tree-like aggregate's rolling
 *     and sliding modes keep their energy without this drag.
 * Rest: every check_every steps the kinetic energy per grain,
 *         E_kin / N = sum (m_i |v_i|^2 + I_i |w_i|^2) / (2 N),
 * is compared with kinetic_fraction E_s, E_s = F_c delta_c of the pair of
 * materials[0] (4.0e-17 J for 0.1 um ice; the default fraction 1e-6 is a
 * grain speed of about 4 mm/s there, a thousandth of a collision's).  At
 * rest the state is written back: positions, zero velocities and spins, the
 * contacts existing then (dust_sim_contacts, canonical order), centred on
 * the centre of mass.  Past max_steps the relaxation fails with the energy
 * it reached.  Time step h = dt / t_c (default 0.05, the scenes' default),
 * one thread, contact creation SUBSTEP (the scenes' default): serial and
 * bitwise reproducible.
 *
 * What the write-back loses: dust_system has no contact history, so the
 * engine starts every written contact with its pointers along the bond
 * (sliding, rolling and twisting springs unstrained).  A relaxed aggregate
 * whose springs held it in place is therefore released at the start of the
 * next simulation; the JKR normal state (a function of the positions) is
 * kept.  To shrink that release, agg_relax_cycles resets the springs the
 * same way once at rest (dust_sim_export, the edit, dust_sim_import) and
 * relaxes again, until a reset is done and no contact overlaps by more than
 * 2.9 delta_0 (dust_sim_new refuses initial contacts beyond 3 delta_0), at
 * most 4 rounds: for a compressed BPCA 500 at phi 0.40 the kinetic energy
 * per grain the release gives falls from 0.008 to 0.003 F_c delta_c.
 * Units SI.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "aggregates/aggregates.h"

dust_relax_params dust_relax_defaults(void)
{
    dust_relax_params p;
    p.damping_ratio = 0.3;
    p.drag_time = 50.0;
    p.kinetic_fraction = 1e-6;
    p.time_step = 0.05;
    p.check_every = 200;
    p.max_steps = 2000000;
    return p;
}

void agg_relax_resolve(const dust_relax_params *in, dust_relax_params *out)
{
    dust_relax_params d = dust_relax_defaults();
    *out = d;
    if (in == NULL)
        return;
    if (isfinite(in->damping_ratio) && in->damping_ratio > 0.0)
        out->damping_ratio = in->damping_ratio;
    if (isfinite(in->drag_time) && in->drag_time > 0.0)
        out->drag_time = in->drag_time;
    if (isfinite(in->kinetic_fraction) && in->kinetic_fraction > 0.0)
        out->kinetic_fraction = in->kinetic_fraction;
    if (isfinite(in->time_step) && in->time_step > 0.0)
        out->time_step = in->time_step;
    if (in->check_every > 0)
        out->check_every = in->check_every;
    if (in->max_steps > 0)
        out->max_steps = in->max_steps;
}

dust_status agg_setup_sim_new(const dust_system *sys, const dust_relax_params *p, const char *what, dust_sim **s,
                              char *err, size_t errlen)
{
    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = dust_effects_default();
    snprintf(sp.effects.name[DUST_KIND_DAMPING], DUST_EFFECT_NAME_MAX, "%s", "viscous");
    sp.effects.damping_ratio = p->damping_ratio;
    sp.time_step = p->time_step;
    sp.threads = 1;
    sp.fixed_threads = 1;
    sp.creation = DUST_CREATION_SUBSTEP;
    sp.engine = DUST_ENGINE_CPU;
    char sub[400];
    dust_status st = dust_sim_new(s, sys, &sp, sub, sizeof sub);
    if (st != DUST_OK && err)
        snprintf(err, errlen, "aggregate: %s: %s", what, sub);
    return st;
}

double agg_energy_scale(const dust_material *m)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    return pc.fc * pc.deltac;
}

double agg_sim_kinetic(const dust_sim *s)
{
    const double *v = dust_sim_velocities(s), *w = dust_sim_spins(s);
    size_t n = dust_sim_n(s);
    double e = 0.0;
    for (size_t i = 0; i < n; i++) {
        const double *vi = v + 3 * i, *wi = w + 3 * i;
        e += dust_sim_mass(s, i) * (vi[0] * vi[0] + vi[1] * vi[1] + vi[2] * vi[2]) +
             dust_sim_inertia(s, i) * (wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]);
    }
    return 0.5 * e;
}

void agg_sim_drag(dust_sim *s, double factor)
{
    double *v = dust_sim_velocities_mut(s), *w = dust_sim_spins_mut(s);
    size_t n3 = 3 * dust_sim_n(s);
    for (size_t k = 0; k < n3; k++) {
        v[k] *= factor;
        w[k] *= factor;
    }
}

dust_status agg_relax_sim(dust_sim *s, const dust_relax_params *p, double energy_scale, dust_relax_report *rep,
                          char *err, size_t errlen)
{
    const size_t n = dust_sim_n(s);
    const double factor = exp(-dust_sim_dt(s) / (p->drag_time * dust_sim_t_c(s)));
    const double limit = p->kinetic_fraction * energy_scale * (double)n;
    int64_t steps = 0;
    double ek = agg_sim_kinetic(s);
    /* at rest: below the limit at two checks in a row, the first after one
     * interval at least (a state released at rest is not yet at rest) */
    int below = 0;
    while (below < 2) {
        if (steps >= p->max_steps) {
            if (err)
                snprintf(err, errlen,
                         "aggregate: relaxation not at rest after %lld steps: kinetic energy per grain %.3g F_c "
                         "delta_c, the criterion is %.3g (relax.kinetic_fraction)",
                         (long long)steps, ek / ((double)n * energy_scale), p->kinetic_fraction);
            return DUST_EINVAL;
        }
        for (int64_t k = 0; k < p->check_every; k++) {
            dust_status st = dust_sim_step(s, 1, err, errlen);
            if (st != DUST_OK)
                return st;
            agg_sim_drag(s, factor);
        }
        steps += p->check_every;
        ek = agg_sim_kinetic(s);
        below = ek < limit ? below + 1 : 0;
    }
    if (rep) {
        rep->steps = steps;
        rep->kinetic_per_grain = n ? ek / (double)n : 0.0;
        rep->energy_scale = energy_scale;
    }
    return DUST_OK;
}

dust_status agg_sim_reset_springs(dust_sim **s, char *err, size_t errlen)
{
    dust_state st;
    dust_status r = dust_sim_export(*s, &st);
    if (r != DUST_OK) {
        if (err)
            snprintf(err, errlen, "aggregate: relaxation: out of memory exporting the state");
        return r;
    }
    for (size_t k = 0; k < st.n_contacts; k++) {
        const double *xi = st.x + 3 * (size_t)st.pairs[2 * k], *xj = st.x + 3 * (size_t)st.pairs[2 * k + 1];
        double dx[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
        double d = sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
        for (int c = 0; c < 3; c++) {
            double nc = d > 0.0 ? dx[c] / d : 0.0;
            if (st.ni) {
                st.ni[3 * k + c] = -nc;
                st.nj[3 * k + c] = nc;
            }
            if (st.nc_prev)
                st.nc_prev[3 * k + c] = nc;
        }
        if (st.phi)
            st.phi[k] = 0.0;
    }
    dust_sim *ns = NULL;
    r = dust_sim_import(&ns, &st, 1, err, errlen);
    dust_state_free(&st);
    if (r != DUST_OK)
        return r;
    dust_sim_set_fixed_threads(ns, 1);
    dust_sim_destroy(s);
    *s = ns;
    return DUST_OK;
}

double agg_sim_max_overlap(const dust_sim *s)
{
    size_t nc = dust_sim_contacts(s, NULL, 0);
    int32_t *pairs = malloc((2 * nc + 2) * sizeof *pairs);
    if (pairs == NULL)
        return INFINITY;
    dust_sim_contacts(s, pairs, nc);
    const double *x = dust_sim_positions(s);
    double worst = 0.0;
    for (size_t k = 0; k < nc; k++) {
        size_t i = (size_t)pairs[2 * k], j = (size_t)pairs[2 * k + 1];
        double dx[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
        double d = sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]);
        worst = fmax(worst, dust_sim_radius(s, i) + dust_sim_radius(s, j) - d);
    }
    free(pairs);
    return worst;
}

dust_status agg_relax_cycles(dust_sim **s, const dust_relax_params *p, const dust_material *m, dust_relax_report *rep,
                             char *err, size_t errlen)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    const double es = pc.fc * pc.deltac;
    int64_t total = 0;
    dust_status st = DUST_OK;
    for (int cycle = 0; cycle < AGG_RELAX_CYCLES; cycle++) {
        if (cycle > 0 && (st = agg_sim_reset_springs(s, err, errlen)) != DUST_OK)
            return st;
        st = agg_relax_sim(*s, p, es, rep, err, errlen);
        if (st != DUST_OK)
            return st;
        total += rep->steps;
        if (cycle >= 1 && agg_sim_max_overlap(*s) <= AGG_RELAX_OVERLAP * pc.delta0)
            break;
        if (cycle == AGG_RELAX_CYCLES - 1) {
            if (err)
                snprintf(err, errlen,
                         "aggregate: relaxed %d times, a contact still overlaps by %.3g delta_0, more than %g "
                         "delta_0 (the engine takes initial contacts up to 3 delta_0)",
                         AGG_RELAX_CYCLES, agg_sim_max_overlap(*s) / pc.delta0, AGG_RELAX_OVERLAP);
            return DUST_EINVAL;
        }
    }
    rep->steps = total;
    return DUST_OK;
}

dust_status agg_sim_writeback(const dust_sim *s, dust_system *sys)
{
    size_t n = dust_sim_n(s);
    if (n != sys->n)
        return DUST_EINTERNAL;
    size_t nc = dust_sim_contacts(s, NULL, 0);
    dust_system out;
    dust_status st = dust_system_alloc(&out, n, nc);
    if (st != DUST_OK)
        return st;
    if (dust_sim_contacts(s, out.contacts, nc) != nc) {
        dust_system_free(&out);
        return DUST_EINTERNAL;
    }
    memcpy(out.x, dust_sim_positions(s), 3 * n * sizeof *out.x);
    memcpy(out.material, sys->material, n);
    out.n_materials = sys->n_materials;
    memcpy(out.materials, sys->materials, sizeof out.materials);
    out.n_target = sys->n_target;
    out.n_projectile = sys->n_projectile;
    agg_centre(&out);
    dust_system_free(sys);
    *sys = out;
    return DUST_OK;
}

dust_status dust_aggregate_relax(dust_system *sys, const dust_relax_params *pin, dust_relax_report *rep, char *err,
                                 size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (sys == NULL || sys->n == 0 || sys->n_materials < 1) {
        if (err)
            snprintf(err, errlen, "dust_aggregate_relax: an empty system");
        return DUST_EINVAL;
    }
    dust_relax_params p;
    agg_relax_resolve(pin, &p);
    dust_sim *s = NULL;
    dust_status st = agg_setup_sim_new(sys, &p, "relaxation", &s, err, errlen);
    if (st != DUST_OK)
        return st;
    dust_relax_report r;
    memset(&r, 0, sizeof r);
    r.contacts_before = sys->n_contacts;
    st = agg_relax_cycles(&s, &p, &sys->materials[0], &r, err, errlen);
    if (st == DUST_OK)
        st = agg_sim_writeback(s, sys);
    dust_sim_destroy(&s);
    if (st != DUST_OK) {
        if (err && err[0] == '\0')
            snprintf(err, errlen, "aggregate: relaxation failed: %s", dust_strerror(st));
        return st;
    }
    r.contacts_after = sys->n_contacts;
    if (rep)
        *rep = r;
    return DUST_OK;
}
