/*
 * cpe.h -- the CPE method's own entry points beyond the registry
 * (aggregates/cpe.c, docs/model.md §14): the particle count a parameter set
 * gives, for scene checks (job/scene.c) and the unit tests.  Private to
 * core/ (aggregates/ and job/).
 */
#ifndef DUST_AGGREGATES_CPE_H
#define DUST_AGGREGATES_CPE_H

#include <stddef.h>
#include <stdint.h>

#include "dust.h"

/* Checks the ranges of a CPE parameter set (docs/model.md §14): radius_over_r1
 * in [1, 500], filling_factor in (0, 0.74], a known spacing, cut and lattice, and
 * N = round(phi (R_agg/r1)^3) >= 1.  Messages name the field as
 * "<path>.<field>". */
dust_status dust_cpe_params_check(const dust_aggregate_params *p, const char *path, char *err, size_t errlen);

/* N = round(phi (R_agg/r1)^3), the particle count after extraction (§14.3). */
int64_t dust_cpe_target_n(const dust_aggregate_params *p);

/* Number of lattice sites (p->lattice: fcc or hcp) inside the cut
 * |x| <= R_agg (1 + 1e-9) (§14.1-2; R_agg - r1 for cut = whole) for
 * material m (its radius r1, and delta_0 for the equilibrium spacing);
 * O((R_agg/r1)^2) work for fcc, O(sites) for hcp, no allocation. */
size_t dust_cpe_count_sites(const dust_aggregate_params *p, const dust_material *m);

/* The lattice before extraction, for the unit tests: the *n sites inside the
 * cut, *x (malloc'd, 3 per site, in lattice order, about the lattice centre,
 * unrotated) and the *n_bonds lattice bonds among them from the integer
 * neighbour table, *bonds (malloc'd, 2 per bond, i < j).  Messages as
 * dust_cpe_params_check. */
dust_status dust_cpe_sites(const dust_aggregate_params *p, const dust_material *m, double **x, size_t *n,
                           int32_t **bonds, size_t *n_bonds, char *err, size_t errlen);

#endif
