/*
 * material.c -- materials (dust.h): the presets with their sources, the
 * range check of a material, its one list of fields (dust_material_values,
 * by which materials are compared and hashed), and the derived pair
 * constants of docs/model.md §2 (the formulas and the mixing rules of
 * unlike surfaces are there; the presets and their sources are
 * docs/materials.md).  All SI.
 */
#include "dust.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "effects/normal_jkr.h"

/* Presets: one monomer kind per row as the literature simulates it, with
 * its source.  docs/materials.md ("Notes on the presets") says what each is
 * and what was left out of it; dustdemd materials prints its table from
 * these rows, and tests/unit/test_presets.c pins them. */
static const dust_material_preset presets[] = {
    {"ice",
     {.radius = 1.0e-7,
      .density = 1000.0,
      .youngs_modulus = 7.0e9,
      .poisson_ratio = 0.25,
      .surface_energy = 0.1,
      .critical_rolling_displacement = 8.0e-10},
     "docs/model.md §2; Wada et al. 2007, ApJ 661, 320; Arakawa et al. 2023, ApJL (arXiv 2306.04070)"},
    {"silicate",
     {.radius = 1.0e-7,
      .density = 2650.0,
      .youngs_modulus = 5.4e10,
      .poisson_ratio = 0.17,
      .surface_energy = 0.025,
      .critical_rolling_displacement = 8.0e-10},
     "Wada et al. 2009, ApJ 702, 1490 (Table 1) and 2011, ApJ 737, 36; quartz constants of Chokshi et al. 1993, "
     "ApJ 407, 806; xi_crit of Dominik & Tielens 1997, ApJ 480, 647"},
    {"silicate_0.6um",
     {.radius = 6.0e-7,
      .density = 2650.0,
      .youngs_modulus = 5.4e10,
      .poisson_ratio = 0.17,
      .surface_energy = 0.020,
      .critical_rolling_displacement = 2.0e-9},
     "Materials/Silicate.mat of the code of Seizinger, Speith & Kley 2012, A&A 541, A59 and Seizinger & Kley 2013, "
     "A&A 551, A65 (public copy: github.com/Lumajord/DustSimulation), without its k_r x8, k_s x2.5 multipliers"},
};
#define N_PRESETS (sizeof presets / sizeof presets[0])

const dust_material_preset *dust_material_preset_at(int i)
{
    return (i >= 0 && (size_t)i < N_PRESETS) ? &presets[i] : NULL;
}

const dust_material_preset *dust_material_preset_find(const char *name)
{
    for (size_t i = 0; name != NULL && i < N_PRESETS; i++)
        if (strcmp(presets[i].name, name) == 0)
            return &presets[i];
    return NULL;
}

void dust_material_values(const dust_material *m, double v[DUST_MATERIAL_FIELDS])
{
    v[0] = m->radius;
    v[1] = m->density;
    v[2] = m->youngs_modulus;
    v[3] = m->poisson_ratio;
    v[4] = m->surface_energy;
    v[5] = m->critical_rolling_displacement;
}

bool dust_material_same(const dust_material *a, const dust_material *b)
{
    double x[DUST_MATERIAL_FIELDS], y[DUST_MATERIAL_FIELDS];
    dust_material_values(a, x);
    dust_material_values(b, y);
    return memcmp(x, y, sizeof x) == 0;
}

bool dust_material_is_preset(const dust_material *m, const dust_material_preset *p)
{
    return dust_material_same(m, &p->material);
}

dust_material dust_material_ice(void)
{
    return presets[0].material;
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

double dust_touch_break_loss(const dust_material *a, const dust_material *b)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(a, b, &pc);
    double s_touch = jkr_solve_s(0.0, 1.0); /* q = (2/3)^(2/3) at delta = 0 */
    return pc.fc * pc.deltac * (jkr_energy_over_fcdc(JKR_S_MIN) - jkr_energy_over_fcdc(s_touch));
}

double dust_sticking_velocity(const dust_material *a, const dust_material *b)
{
    dust_pair_constants pc;
    dust_pair_constants_compute(a, b, &pc);
    return sqrt(2.0 * dust_touch_break_loss(a, b) / pc.mu);
}
