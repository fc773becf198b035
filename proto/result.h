/*
 * result.h -- the result file format (result.json): dust_result -> JSON.
 *
 * One JSON object, SI units throughout ("units": "SI"), doubles written with
 * 17 significant digits so that stored results compare bit for bit.  Keys:
 *
 *   version, units, scene (the resolved scene, proto_scene_to_json),
 *   effects {normal, damping, sliding, rolling, twisting, coefficients{}}
 *   n_total, n_target, n_projectile, n_largest, f_gro, outcome,
 *   n_fragments, fragments [sizes, descending], n_monomers,
 *   largest [{size, com_velocity [3]}] (up to 3),
 *   steps, time, dt, t_c, wall_seconds, stopped_because,
 *   decision {step, time, n_largest, n_fragments, f_gro, outcome}: the
 *     first check at which the outcome was decided (dust.h dust_stop),
 *     also when the run went on to max_time; null when never decided,
 *   engine (cpu, cuda, gpu-host: the engine that ran the last steps),
 *   coordination_initial,
 *   materials [{name, the six constants}] (the particles' species in index
 *     order; name: the preset whose constants they are, else "custom"),
 *   aggregates [target, projectile] (collisions): role, method, material
 *     {name, the six constants}, n, contacts, coordination,
 *     radius_of_gyration, characteristic_radius (sqrt(5/3) R_g),
 *     filling_factor (by the characteristic radius), histogram, components,
 *     the radial profile: profile_radius R_p (cpe R_agg, else the largest
 *     centre distance), profile [5] (particles in five equal-volume shells
 *     of R_p about the centre of mass, inner to outer) and
 *     profile_filling_factor [5] (their filling factors);
 *     cpe also sites, coordination_interior, removal_skips (§14.6) and, with
 *     a coordination target, coordination_target and extraction_bias;
 *     bpca and bcca misses; file path or job, select, source_particles and
 *     source_hash (16 hex digits of dust_particle_set_hash); compressed
 *     misses, source_filling_factor, compress_passes, compress_steps and
 *     compression {phi_wall [], phi_rc [], pressure []} (the P(phi) table,
 *     Pa); relaxed aggregates ("relax": true, and compressed) relax_steps and
 *     relax_kinetic (E_kin per grain / (F_c delta_c)),
 *   energy {initial {...}, final {...}, drift} with the terms of §12:
 *     kinetic_translational, kinetic_rotational, u_normal, u_sliding,
 *     u_rolling, u_twisting, formed, broken, inelastic_sliding,
 *     inelastic_rolling, inelastic_twisting, damping, total.
 *     inelastic_* and damping are the work of the step's trapezoid, not
 *     the per-step drops §8 and §12 define: inelastic_* books the exact
 *     potential drop of each correction minus the overshoot term
 *     (1/2) k (x_u - x_c).(x_u - x_n) (the part of the drop the step's
 *     drift put into a saturated spring and the motion never paid), and
 *     damping books (F_d(n) + F_d(n+1))/2 times the half-step rate times
 *     dt instead of F_d(n+1) rate dt.  Both have the §8/§12 quantities as
 *     their dt -> 0 limit, and with them drift closes to O(dt) at
 *     contact events (core/engine/contact_pass.c, docs/model.md),
 *   counters {contacts, created, deleted, inelastic_*, neighbour_builds},
 *   relative_velocity_after, restitution, stuck (pair scenes).
 *
 * wall_seconds is the only field that depends on the machine; two runs of
 * the same scene give files that differ in that line only.
 */
#ifndef PROTO_RESULT_H
#define PROTO_RESULT_H

#include <stdbool.h>
#include <stddef.h>

#include <cjson/cJSON.h>

#include "dust.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The result as a cJSON tree (NULL when out of memory); free with
 * cJSON_Delete.  resolved is the scene the job ran (dust_job_scene). */
cJSON *proto_result_to_cjson(const dust_result *r, const dust_scene *resolved, double wall_seconds);

/* The same, printed with indentation and a final newline; malloc'd, free
 * with free().  NULL when out of memory. */
char *proto_result_to_json(const dust_result *r, const dust_scene *resolved, double wall_seconds);

/* An energy book (the "initial" and "final" objects of "energy") as JSON,
 * and back: every term of docs/model.md §12 by its key (kinetic_translational,
 * kinetic_rotational, u_normal, u_sliding, u_rolling, u_twisting, formed,
 * broken, inelastic_sliding, inelastic_rolling, inelastic_twisting,
 * damping, total), J.  The decoder refuses unknown and missing terms and
 * non-finite values, with the term named in err. */
cJSON *proto_energy_to_cjson(const dust_energy *e);
bool proto_energy_from_cjson(const cJSON *o, dust_energy *out, char *err, size_t errlen);

/* The largest energy scale of a run: the largest magnitude of any term but
 * the total in its initial and final books (the kinetic energy of the
 * impact, the binding energy of the aggregates' contacts, or what was
 * dissipated), J.  The energy drift is judged relative to it. */
double proto_energy_scale(const dust_energy *initial, const dust_energy *final);

#ifdef __cplusplus
}
#endif
#endif /* PROTO_RESULT_H */
