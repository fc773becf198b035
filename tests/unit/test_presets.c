/*
 * test_presets.c -- the material presets (core/effects/material.c) hold exactly the
 * constants docs/materials.md documents, each from its stated source, so a
 * silent change of a preset fails here (the docs' tables are checked against
 * the code by docs_current; this pins the code to the sources).
 *
 *   ice             docs/model.md §2 (Wada et al. 2007)
 *   silicate        Wada et al. 2009 Table 1 / Chokshi et al. 1993, xi_crit 8 A
 *   silicate_0.6um  Materials/Silicate.mat of Seizinger's code (CGS there:
 *                   6e-5 cm, 2.65 g/cm^3, 20 erg/cm^2, 0.17, 5.4e11 dyn/cm^2,
 *                   2e-7 cm), without its spring multipliers.  Issue 19,
 *                   defect 3: the preset had gamma = 0.025 J/m^2 (the code's
 *                   fallback for a missing file, whose xi_crit is 0.4 nm, not
 *                   2 nm), a mix of two sources that matched neither.
 */
#include <string.h>

#include "dust.h"
#include "testlib.h"

static void pin(const char *name, double r, double rho, double e, double nu, double gamma, double xi,
                const char *source_has)
{
    const dust_material_preset *p = dust_material_preset_find(name);
    CHECK(p != NULL);
    if (p == NULL)
        return;
    const dust_material *m = &p->material;
    /* exact: the presets are decimal constants, written once */
    CHECK(m->radius == r);
    CHECK(m->density == rho);
    CHECK(m->youngs_modulus == e);
    CHECK(m->poisson_ratio == nu);
    CHECK(m->surface_energy == gamma);
    CHECK(m->critical_rolling_displacement == xi);
    CHECK(p->source != NULL && strstr(p->source, source_has) != NULL);
    if (m->surface_energy != gamma || m->critical_rolling_displacement != xi)
        fprintf(stderr, "%s: gamma %g (want %g), xi_crit %g (want %g)\n", name, m->surface_energy, gamma,
                m->critical_rolling_displacement, xi);
}

TEST(presets_are_their_sources)
{
    pin("ice", 1.0e-7, 1000.0, 7.0e9, 0.25, 0.1, 8.0e-10, "docs/model.md");
    pin("silicate", 1.0e-7, 2650.0, 5.4e10, 0.17, 0.025, 8.0e-10, "Wada et al. 2009");
    pin("silicate_0.6um", 6.0e-7, 2650.0, 5.4e10, 0.17, 0.020, 2.0e-9, "Silicate.mat");
    /* the list is these three, in this order (the docs' tables list them so) */
    const char *want[] = {"ice", "silicate", "silicate_0.6um"};
    int i = 0;
    for (; dust_material_preset_at(i) != NULL; i++)
        CHECK(i < 3 && strcmp(dust_material_preset_at(i)->name, want[i]) == 0);
    CHECK(i == 3);
    CHECK(dust_material_is_preset(&dust_material_preset_find("ice")->material, dust_material_preset_at(0)));
}

int main(void)
{
    RUN(presets_are_their_sources);
    return test_summary();
}
