/*
 * diagnostics.c -- a time-series sample of a running collision (dust.h,
 * dust_sim_diagnostics; definitions in docs/diagnostics.md).
 *
 * One serial pass over the particles in index order and one over the
 * contact slots (O(N + slots), no allocation),
 * so the numbers are the same for any thread count; the energies are
 * dust_sim_energy's, the very call a result's energy_final comes from.
 */
#include <math.h>
#include <string.h>

#include "dust.h"
#include "engine/sim.h"

dust_status dust_sim_diagnostics(const dust_sim *s, size_t n_target, dust_diag *out)
{
    if (s == NULL || out == NULL)
        return DUST_EINVAL;
    const size_t n = dust_sim_n(s);
    if (n_target > n)
        return DUST_EINVAL;
    dust_diag d;
    memset(&d, 0, sizeof d);
    d.step = dust_sim_steps(s);
    d.time = dust_sim_time(s);
    d.n = n;
    dust_counters cnt;
    dust_sim_counters(s, &cnt);
    d.contacts = cnt.contacts > 0 ? (size_t)cnt.contacts : 0;
    d.coordination = dust_coordination(n, d.contacts);

    /* per origin (0 target, 1 projectile): mass, mass moment, and the
     * interval [lo - r, hi + r] the grains cover along the axis x */
    const double *x = dust_sim_positions(s);
    double m[2] = {0.0, 0.0}, c[2][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++) {
        const int o = i < n_target ? 0 : 1;
        const double mi = dust_sim_mass(s, i), ri = dust_sim_radius(s, i);
        m[o] += mi;
        for (int k = 0; k < 3; k++)
            c[o][k] += mi * x[3 * i + k];
        const double a = x[3 * i] - ri, b = x[3 * i] + ri;
        if (a < lo[o])
            lo[o] = a;
        if (b > hi[o])
            hi[o] = b;
    }
    /* contacts between a target and a projectile grain, slot order */
    const struct dust_sim *h = sim_host(s);
    for (size_t k = 0; k < h->n_slots; k++)
        if (h->in_contact[k] && ((size_t)h->slot_i[k] < n_target) != ((size_t)h->slot_j[k] < n_target))
            d.contacts_between++;
    if (m[0] > 0.0 && m[1] > 0.0) {
        double d2 = 0.0;
        for (int k = 0; k < 3; k++) {
            const double e = c[1][k] / m[1] - c[0][k] / m[0];
            d2 += e * e;
        }
        d.separation = sqrt(d2);
        /* the span the two would have just touching, less the span they cover */
        const double l0 = (hi[0] - lo[0]) + (hi[1] - lo[1]);
        const double l = (hi[0] > hi[1] ? hi[0] : hi[1]) - (lo[0] < lo[1] ? lo[0] : lo[1]);
        d.compression_length = d.contacts_between > 0 && l0 > l ? l0 - l : 0.0;
    } else {
        d.separation = NAN;
        d.compression_length = NAN;
    }
    dust_sim_energy(s, &d.energy);
    *out = d;
    return DUST_OK;
}

dust_status dust_job_diagnostics(const dust_job *j, dust_diag *out)
{
    if (j == NULL || out == NULL)
        return DUST_EINVAL;
    return dust_sim_diagnostics(dust_job_sim(j), dust_job_n_target(j), out);
}
