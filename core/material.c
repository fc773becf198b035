/*
 * material.c -- material constants and the derived pair constants of
 * docs/model.md §2 (Wada et al. 2007, ApJ 661, 320; Johnson, Kendall & Roberts
 * 1971).  All SI.
 *
 *   R      = r_i r_j/(r_i + r_j)                      reduced radius, m
 *   mu     = m_i m_j/(m_i + m_j)                      reduced mass, kg
 *   1/E*   = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j      Pa
 *   G      = E/(2(1 + nu));  1/G* = (2 - nu_i)/G_i + (2 - nu_j)/G_j;  G_tw = G_i G_j/(G_i + G_j)
 *   a0     = (9 pi gamma R^2/E*)^(1/3),  delta_0 = a0^2/(3R),  delta_c = a0^2/(2 6^(1/3) R)
 *   F_c    = 3 pi gamma R
 *   k_n    = 1.2 E* a0;  k_s = 8 G* a0;  k_r = 4 F_c/R;  k_t = (16/3) G_tw a0^3
 *   s_crit = (2 - nu) a0/(16 pi) with nu -> (nu_i + nu_j)/2;  phi_t,crit = 1/(16 pi)
 *
 * Mixing of unlike surfaces (project decisions, docs/model.md does not fix them):
 * gamma_ij = sqrt(gamma_i gamma_j) (Berthelot), xi_crit,ij = (xi_i + xi_j)/2.
 */
#include "dust.h"

#include <math.h>
#include <stdio.h>

#include "effects/normal_jkr.h"

dust_material dust_material_ice(void)
{
    dust_material m = {.radius = 1.0e-7,
                       .density = 1000.0,
                       .youngs_modulus = 7.0e9,
                       .poisson_ratio = 0.25,
                       .surface_energy = 0.1,
                       .critical_rolling_displacement = 8.0e-10};
    return m;
}

static int bad_range(double v, double lo, double hi)
{
    return !(isfinite(v) && v > lo && v <= hi);
}

dust_status dust_material_check(const dust_material *m, const char *path, char *err, size_t errlen)
{
    const char *p = path ? path : "material";
    struct {
        const char *name;
        double v, lo, hi;
    } f[] = {
        {"radius", m->radius, 0.0, 1.0},
        {"density", m->density, 0.0, 1e5},
        {"youngs_modulus", m->youngs_modulus, 0.0, 1e13},
        {"poisson_ratio", m->poisson_ratio, 0.0, 0.5},
        {"surface_energy", m->surface_energy, 0.0, 1e3},
        {"critical_rolling_displacement", m->critical_rolling_displacement, 0.0, 1.0},
    };
    for (size_t k = 0; k < sizeof f / sizeof f[0]; k++) {
        if (bad_range(f[k].v, f[k].lo, f[k].hi)) {
            if (err && errlen)
                snprintf(err, errlen, "%s.%s must be in (%g, %g], got %g", p, f[k].name, f[k].lo, f[k].hi, f[k].v);
            return DUST_EINVAL;
        }
    }
    if (m->poisson_ratio >= 0.5) {
        if (err && errlen)
            snprintf(err, errlen, "%s.poisson_ratio must be < 0.5, got %g", p, m->poisson_ratio);
        return DUST_EINVAL;
    }
    return DUST_OK;
}

void dust_pair_constants_compute(const dust_material *a, const dust_material *b, dust_pair_constants *pc)
{
    const double pi = 3.14159265358979323846;
    double ri = a->radius, rj = b->radius;
    pc->ri = ri;
    pc->rj = rj;
    pc->mi = (4.0 / 3.0) * pi * a->density * ri * ri * ri;
    pc->mj = (4.0 / 3.0) * pi * b->density * rj * rj * rj;
    pc->R = ri * rj / (ri + rj);
    pc->mu = pc->mi * pc->mj / (pc->mi + pc->mj);
    double nui = a->poisson_ratio, nuj = b->poisson_ratio;
    pc->nu_i = nui;
    pc->nu_j = nuj;
    pc->estar = 1.0 / ((1.0 - nui * nui) / a->youngs_modulus + (1.0 - nuj * nuj) / b->youngs_modulus);
    double gi = a->youngs_modulus / (2.0 * (1.0 + nui)), gj = b->youngs_modulus / (2.0 * (1.0 + nuj));
    pc->gstar = 1.0 / ((2.0 - nui) / gi + (2.0 - nuj) / gj);
    pc->gtw = gi * gj / (gi + gj);
    pc->gamma = (a->surface_energy == b->surface_energy) ? a->surface_energy
                                                         : sqrt(a->surface_energy * b->surface_energy);
    double R = pc->R;
    pc->a0 = cbrt(9.0 * pi * pc->gamma * R * R / pc->estar);
    pc->delta0 = pc->a0 * pc->a0 / (3.0 * R);
    pc->deltac = pc->a0 * pc->a0 / (2.0 * JKR_CBRT6 * R);
    pc->fc = 3.0 * pi * pc->gamma * R;
    pc->kn = 1.2 * pc->estar * pc->a0;
    pc->ks = 8.0 * pc->gstar * pc->a0;
    pc->kr = 4.0 * pc->fc / R;
    pc->kt = (16.0 / 3.0) * pc->gtw * pc->a0 * pc->a0 * pc->a0;
    pc->s_crit = (2.0 - 0.5 * (nui + nuj)) * pc->a0 / (16.0 * pi);
    pc->xi_crit = 0.5 * (a->critical_rolling_displacement + b->critical_rolling_displacement);
    pc->phit_crit = 1.0 / (16.0 * pi);
    pc->un_break = pc->fc * pc->deltac * jkr_energy_over_fcdc(JKR_S_MIN);
}

double dust_time_unit(const dust_material *m)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(m, m, &pc);
    return sqrt(pc.mi * pc.deltac / pc.fc);
}
