/*
 * materials.c -- `dustdemd materials` (materials.h).
 *
 * For each preset: the six constants and the source (table 1), and for a
 * pair of two of its monomers (docs/model.md §2, §3, §10, §13.3; dust.h):
 * m = (4/3) pi rho r1^3, E*, a0, delta_0, delta_c, F_c, F_c delta_c, k_n,
 * t_c = sqrt(m delta_c / F_c), the sticking velocity
 * v_s = sqrt(4 * 0.935503 F_c delta_c / m) (dust_sticking_velocity) and the
 * largest stable step of the full model, h_max (dust_stability_limit) --
 * all computed by libdustcore.
 */
#include "materials.h"

#include <stdio.h>
#include <string.h>

#include "dust.h"
#include "exit_status.h"

int materials_main(int argc, char **argv)
{
    if (argc > 1) {
        bool help = strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0;
        fprintf(help ? stdout : stderr,
                "usage: dustdemd materials\n"
                "prints the material presets a scene can name (\"material\": \"<name>\"), their constants\n"
                "and sources, and the derived constants of a pair of their monomers, as Markdown\n");
        return help ? DUSTDEMD_EXIT_OK : DUSTDEMD_EXIT_USAGE;
    }
    printf("| preset | r1 (m) | rho (kg m^-3) | E (Pa) | nu | gamma (J m^-2) | xi_crit (m) | source |\n"
           "|---|---|---|---|---|---|---|---|\n");
    for (int i = 0; dust_material_preset_at(i) != NULL; i++) {
        const dust_material_preset *p = dust_material_preset_at(i);
        const dust_material *m = &p->material;
        printf("| `%s` | %.6g | %.6g | %.6g | %.6g | %.6g | %.6g | %s |\n", p->name, m->radius, m->density,
               m->youngs_modulus, m->poisson_ratio, m->surface_energy, m->critical_rolling_displacement, p->source);
    }
    printf("\nA pair of two monomers of one preset:\n\n"
           "| preset | m (kg) | E* (Pa) | a0 (m) | delta_0 (m) | delta_c (m) | F_c (N) | F_c delta_c (J) | k_n (N/m) "
           "| t_c (s) | v_stick (m/s) | h_max |\n"
           "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    dust_effects full = dust_effects_default();
    for (int i = 0; dust_material_preset_at(i) != NULL; i++) {
        const dust_material_preset *p = dust_material_preset_at(i);
        dust_pair_constants pc;
        dust_pair_constants_compute(&p->material, &p->material, &pc);
        dust_system probe;
        memset(&probe, 0, sizeof probe);
        probe.n_materials = 1;
        probe.materials[0] = p->material;
        printf("| `%s` | %.6g | %.6g | %.6g | %.6g | %.6g | %.6g | %.6g | %.6g | %.6g | %.5g | %.3f |\n", p->name,
               pc.mi, pc.estar, pc.a0, pc.delta0, pc.deltac, pc.fc, pc.fc * pc.deltac, pc.kn,
               dust_time_unit(&p->material), dust_sticking_velocity(&p->material, &p->material),
               dust_stability_limit(&probe, &full));
    }
    return ferror(stdout) ? DUSTDEMD_EXIT_SYSTEM : DUSTDEMD_EXIT_OK;
}
