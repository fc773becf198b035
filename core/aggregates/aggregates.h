/*
 * aggregates/aggregates.h -- what the aggregate methods share (registry.c):
 * the registry row of a method, the structure report, centring, a hash grid
 * of spheres with a ray cast (the ballistic methods), the neighbour pairs of
 * a particle set within a cut-off (the file method), random rotations and
 * directions, and contact sorting.  Not part of the public API (dust.h).
 *
 * Units SI (m).  Every function is deterministic: the same inputs give the
 * same outputs bit for bit, and the rng is consumed in a documented order.
 *
 * Room core/aggregates/ (LAYERS): includes only core/ and core/effects/;
 * used by job/ (collision.c) and the unit tests.
 */
#ifndef DUST_AGGREGATE_INTERNAL_H
#define DUST_AGGREGATE_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

/* ------------------------------------------------------------ registry */

/* Checks the method's own fields of p (material and common fields are
 * checked by dust_aggregate_check); names them "<path>.<field>". */
typedef dust_status (*agg_check_fn)(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                    char *err, size_t errlen);

typedef struct agg_method {
    const char *name;
    dust_aggregate_build_fn build;
    agg_check_fn check;
    bool needs_file;          /* reads a dust_particle_set */
    const char *description;
} agg_method;

/* The registry row of a method name ("" is "cpe"), or NULL. */
const agg_method *agg_method_find(const char *name);

/* The methods' entry points (aggregates/<name>.c). */
dust_status agg_cpe_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                          dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen);
dust_status agg_cpe_check(const dust_aggregate_params *p, const dust_material *m, const char *path, char *err,
                          size_t errlen);
dust_status agg_bpca_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                           dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen);
dust_status agg_bcca_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                           dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen);
dust_status agg_ballistic_check(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                char *err, size_t errlen);
dust_status agg_file_build(const dust_aggregate_params *p, const dust_material *m, const dust_particle_set *loaded,
                           dust_rng *rng, dust_system *sys, dust_aggregate_report *rep, char *err, size_t errlen);
dust_status agg_file_check(const dust_aggregate_params *p, const dust_material *m, const char *path, char *err,
                           size_t errlen);

dust_status agg_compressed_build(const dust_aggregate_params *p, const dust_material *m,
                                 const dust_particle_set *loaded, dust_rng *rng, dust_system *sys,
                                 dust_aggregate_report *rep, char *err, size_t errlen);
dust_status agg_compressed_check(const dust_aggregate_params *p, const dust_material *m, const char *path,
                                 char *err, size_t errlen);

/* ------------------------------------------------- set-up simulations */
/* (aggregates/relax.c; used by relax and compressed) */

/* p with its unset fields (<= 0, NaN) replaced by dust_relax_defaults(). */
void agg_relax_resolve(const dust_relax_params *in, dust_relax_params *out);

/* The simulation of a set-up run of sys: the full model with viscous
 * normal damping of p's ratio, p's step, one thread, SUBSTEP creation,
 * CPU.  On failure err says "aggregate: <what>: " and the engine's reason. */
dust_status agg_setup_sim_new(const dust_system *sys, const dust_relax_params *p, const char *what, dust_sim **s,
                              char *err, size_t errlen);

/* F_c delta_c of two grains of material m, J (the relaxation's energy scale). */
double agg_energy_scale(const dust_material *m);

/* Kinetic energy (translational + rotational) of a simulation, J. */
double agg_sim_kinetic(const dust_sim *s);

/* Multiplies every velocity and spin by factor (the drag of relax.c). */
void agg_sim_drag(dust_sim *s, double factor);

/* Runs s until at rest by p (resolved) with energy scale E_s (J);
 * fills rep->steps, kinetic_per_grain, energy_scale. */
dust_status agg_relax_sim(dust_sim *s, const dust_relax_params *p, double energy_scale, dust_relax_report *rep,
                          char *err, size_t errlen);

/* Sets every contact's tangential springs unstrained (pointers along the
 * bond, twist 0), as dust_sim_new starts the initial contacts, keeping
 * positions, velocities and the normal state: an export, the edit, an
 * import (*s replaced). */
dust_status agg_sim_reset_springs(dust_sim **s, char *err, size_t errlen);

/* The largest overlap r_i + r_j - d of the existing contacts, m. */
double agg_sim_max_overlap(const dust_sim *s);

/* The relaxation of a write-back: agg_relax_sim, then (springs reset,
 * agg_relax_sim again) until at least one reset is done and no contact
 * overlaps by more than AGG_RELAX_OVERLAP delta_0 (the engine refuses
 * initial contacts beyond 3 delta_0), at most AGG_RELAX_CYCLES rounds;
 * rep->steps is the total.  m: the material of the energy scale. */
#define AGG_RELAX_CYCLES 4
#define AGG_RELAX_OVERLAP 2.9
dust_status agg_relax_cycles(dust_sim **s, const dust_relax_params *p, const dust_material *m, dust_relax_report *rep,
                             char *err, size_t errlen);

/* Replaces sys (same n, materials) by the state of s: positions, zero
 * velocities and spins, its current contacts; centred. */
dust_status agg_sim_writeback(const dust_sim *s, dust_system *sys);

/* Largest N a ballistic method builds (registry.c checks it). */
#define AGG_BALLISTIC_MAX_N (1u << 20)

/* The end of a ballistic build (bpca, bcca): takes the n positions x and
 * the n_pairs contacts (both malloc'd; freed here), sorts the contacts,
 * builds sys with every grain of material m, centred and at rest, and fills
 * rep (misses included).  st is the status of the growth: on a failure the
 * arrays are freed and it is returned with a message naming the method. */
dust_status agg_ballistic_finish(const char *method, dust_status st, size_t n, double *x, int32_t *pairs,
                                 size_t n_pairs, const dust_material *m, size_t misses, dust_system *sys,
                                 dust_aggregate_report *rep, char *err, size_t errlen);

/* The bond length of two touching monomers of material m: 2 r1 - delta_0
 * (DUST_SPACING_EQUILIBRIUM, JKR equilibrium, zero force) or 2 r1. */
double agg_bond_length(const dust_material *m, dust_spacing spacing);

/* ----------------------------------------------------------- structure */

/* Mass-weighted centre of mass of sys (particle masses from their
 * materials), m. */
void agg_centre_of_mass(const dust_system *sys, double c[3]);

/* Moves sys so that its centre of mass is the origin (twice, the second
 * pass removing the round-off of the first). */
void agg_centre(dust_system *sys);

/* Fills the fields of rep every method reports (n, contacts, coordination,
 * histogram, components, R_g, R_c, phi(R_c)) from sys; the others are left
 * as they are.  DUST_ENOMEM when the component count cannot be computed. */
dust_status agg_report_structure(const dust_system *sys, dust_aggregate_report *rep);

/* The radial profile of rep (profile_radius, profile, profile_filling) in
 * five equal-volume shells of radius rp about the centre of mass of sys;
 * rp <= 0: the largest centre distance (what agg_report_structure uses). */
void agg_report_profile(const dust_system *sys, double rp, dust_aggregate_report *rep);

/* Sorts n_contacts pairs (2 int32 each, i < j) ascending by (i, j). */
void agg_sort_contacts(int32_t *pairs, size_t n_contacts);

/* ------------------------------------------------------------ geometry */

/* A uniform random rotation matrix (row-major; Shoemake's quaternion, three
 * uniforms from rng). */
void agg_random_rotation(dust_rng *rng, double r[9]);

/* A uniform random unit vector (two uniforms: z = 2u - 1, phi = 2 pi u). */
void agg_random_direction(dust_rng *rng, double d[3]);

/* Two unit vectors e1, e2 completing the unit vector d to a right-handed
 * orthonormal basis (deterministic in d). */
void agg_basis(const double d[3], double e1[3], double e2[3]);

/* --------------------------------------------------- hash grid of spheres */

/* Cells of edge h keyed by their integer coordinates (open addressing);
 * each cell holds a linked list of particle indices into the caller's
 * position array x (3 doubles per particle). */
typedef struct agg_grid {
    double h;            /* cell edge, m */
    size_t cap;          /* table slots, a power of two */
    size_t used;         /* occupied slots */
    uint64_t *key;       /* packed cell coordinates, 0 = empty */
    int32_t *head;       /* first particle of the cell */
    int32_t *next;       /* next particle in the same cell, -1 ends; indexed by particle */
    size_t next_cap;
} agg_grid;

dust_status agg_grid_init(agg_grid *g, double h, size_t n_hint);
void agg_grid_free(agg_grid *g);

/* Adds particle i at position p (i < INT32_MAX). */
dust_status agg_grid_insert(agg_grid *g, int32_t i, const double p[3]);

/* First sphere hit by a sphere of the same contact distance moving along a
 * ray: the smallest t in [t0, t1] with |o + t d - x_j| = D for a particle
 * j of the grid (d a unit vector; the cell edge must be >= D).  *hit = -1
 * when there is none.  The walk visits the cells the ray crosses between t0
 * and t1 (3-D DDA) and examines their 27 neighbourhoods; it stops once the
 * ray is a contact distance past the best hit. */
void agg_grid_ray(const agg_grid *g, const double *x, const double o[3], const double d[3], double D, double t0,
                  double t1, double *t_hit, int32_t *hit);

/* Calls fn(j, ctx) for every particle j in the 27 cells around p. */
void agg_grid_near(const agg_grid *g, const double p[3], void (*fn)(int32_t j, void *ctx), void *ctx);

/* ------------------------------------------------------ neighbour pairs */

/* Every pair (i < j) of n particles with centre distance below
 * cut(i, j) = radius[i] + radius[j] + extra, found with a sorted cell list of
 * edge max(2 r_max + extra): *pairs (malloc'd, 2 per pair, ascending by
 * (i, j)) and the distances d (malloc'd, one per pair).  radius may be NULL
 * (all radii r_all).  DUST_ENOMEM on allocation failure, DUST_EINVAL when
 * the extent needs more cells than fit. */
dust_status agg_pairs_within(size_t n, const double *x, const double *radius, double r_all, double extra,
                             int32_t **pairs, double **dist, size_t *n_pairs);

#endif /* DUST_AGGREGATE_INTERNAL_H */
