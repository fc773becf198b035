/*
 * registry.c -- the table of named effects (see effect.h).  Adding an effect
 * means: a kernel header in this folder, a row here, and a branch of the
 * compile-time specialisation in engine/contact_pass.c.
 */
#include "effects/effect.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const effect_desc registry[] = {
    {DUST_KIND_NORMAL, "jkr", NORMAL_JKR, EFFECT_PROVIDES_CONTACT_RADIUS, NULL,
     "JKR adhesive normal force with create/break hysteresis (Johnson et al. 1971; Wada et al. 2007)"},
    {DUST_KIND_NORMAL, "none", NORMAL_NONE, 0, NULL, "no normal force (contacts still form and break)"},
    {DUST_KIND_DAMPING, "none", DAMPING_NONE, 0, NULL, "no normal damping"},
    {DUST_KIND_DAMPING, "viscous", DAMPING_VISCOUS, EFFECT_NEEDS_FORCE_HISTORY, "ratio",
     "linear viscous damping 2 zeta sqrt(mu k_n) ddelta/dt (docs/model.md §9)"},
    {DUST_KIND_DAMPING, "viscoelastic", DAMPING_VISCOELASTIC,
     EFFECT_NEEDS_CONTACT_RADIUS | EFFECT_NEEDS_FORCE_HISTORY, "t_vis",
     "viscoelastic damping (2 T_vis/nu^2) E* a ddelta/dt (Krijt et al. 2013)"},
    {DUST_KIND_SLIDING, "wada", TANGENTIAL_WADA, EFFECT_NEEDS_POINTERS | EFFECT_TORQUE, NULL,
     "sliding spring k_s = 8 G* a0, saturating at s_crit (Wada et al. 2007)"},
    {DUST_KIND_SLIDING, "none", TANGENTIAL_NONE, 0, NULL, "no sliding resistance"},
    {DUST_KIND_ROLLING, "wada", TANGENTIAL_WADA, EFFECT_NEEDS_POINTERS | EFFECT_TORQUE, NULL,
     "rolling spring k_r = 4 F_c/R, saturating at xi_crit (Wada et al. 2007)"},
    {DUST_KIND_ROLLING, "none", TANGENTIAL_NONE, 0, NULL, "no rolling resistance"},
    {DUST_KIND_TWISTING, "wada", TANGENTIAL_WADA, EFFECT_NEEDS_TWIST | EFFECT_TORQUE, NULL,
     "twisting spring k_t = (16/3) G_tw a0^3, saturating at 1/(16 pi) (Wada et al. 2007)"},
    {DUST_KIND_TWISTING, "none", TANGENTIAL_NONE, 0, NULL, "no twisting resistance"},
};
#define REGISTRY_SIZE (sizeof registry / sizeof registry[0])

static const char *kind_names[DUST_KIND_COUNT] = {"normal", "damping", "sliding", "rolling", "twisting"};

const char *dust_effect_kind_name(dust_effect_kind k)
{
    return (k >= 0 && k < DUST_KIND_COUNT) ? kind_names[k] : "unknown";
}

const effect_desc *effect_find(dust_effect_kind k, const char *name)
{
    for (size_t i = 0; i < REGISTRY_SIZE; i++)
        if (registry[i].kind == k && strcmp(registry[i].name, name) == 0)
            return &registry[i];
    return NULL;
}

const char *dust_effect_registered(dust_effect_kind k, int i)
{
    int seen = 0;
    for (size_t r = 0; r < REGISTRY_SIZE; r++) {
        if (registry[r].kind != k)
            continue;
        if (seen++ == i)
            return registry[r].name;
    }
    return NULL;
}

dust_effects dust_effects_default(void)
{
    dust_effects e;
    memset(&e, 0, sizeof e);
    strcpy(e.name[DUST_KIND_NORMAL], "jkr");
    strcpy(e.name[DUST_KIND_DAMPING], "none");
    strcpy(e.name[DUST_KIND_SLIDING], "wada");
    strcpy(e.name[DUST_KIND_ROLLING], "wada");
    strcpy(e.name[DUST_KIND_TWISTING], "wada");
    return e;
}

unsigned effect_flags(const dust_effects *e)
{
    unsigned f = 0;
    for (int k = 0; k < DUST_KIND_COUNT; k++) {
        const effect_desc *d = effect_find((dust_effect_kind)k, e->name[k]);
        if (d)
            f |= d->flags;
    }
    return f;
}

dust_status dust_effects_check(const dust_effects *e, char *err, size_t errlen)
{
    for (int k = 0; k < DUST_KIND_COUNT; k++) {
        if (memchr(e->name[k], '\0', DUST_EFFECT_NAME_MAX) == NULL || !effect_find((dust_effect_kind)k, e->name[k])) {
            if (err && errlen) {
                int n = snprintf(err, errlen, "effects.%s: unknown effect '%.*s' (known:", kind_names[k],
                                 DUST_EFFECT_NAME_MAX - 1, e->name[k]);
                for (int i = 0; dust_effect_registered((dust_effect_kind)k, i); i++)
                    if (n >= 0 && (size_t)n < errlen)
                        n += snprintf(err + n, errlen - (size_t)n, " %s",
                                      dust_effect_registered((dust_effect_kind)k, i));
                if (n >= 0 && (size_t)n < errlen)
                    snprintf(err + n, errlen - (size_t)n, ")");
            }
            return DUST_EINVAL;
        }
    }
    const effect_desc *damp = effect_find(DUST_KIND_DAMPING, e->name[DUST_KIND_DAMPING]);
    if (damp->id == DAMPING_VISCOUS && !(isfinite(e->damping_ratio) && e->damping_ratio >= 0.0 &&
                                         e->damping_ratio <= 100.0)) {
        if (err && errlen)
            snprintf(err, errlen, "effects.damping.ratio must be in [0, 100], got %g", e->damping_ratio);
        return DUST_EINVAL;
    }
    if (damp->id == DAMPING_VISCOELASTIC && !(isfinite(e->t_vis) && e->t_vis >= 0.0 && e->t_vis <= 1e-6)) {
        if (err && errlen)
            snprintf(err, errlen, "effects.damping.t_vis must be in [0, 1e-6] s, got %g", e->t_vis);
        return DUST_EINVAL;
    }
    unsigned f = effect_flags(e);
    if ((f & EFFECT_NEEDS_CONTACT_RADIUS) && !(f & EFFECT_PROVIDES_CONTACT_RADIUS)) {
        if (err && errlen)
            snprintf(err, errlen, "effects.damping: '%s' needs the contact radius of the normal model; "
                                  "effects.normal '%s' does not provide one (use jkr)",
                     e->name[DUST_KIND_DAMPING], e->name[DUST_KIND_NORMAL]);
        return DUST_EINVAL;
    }
    return DUST_OK;
}
