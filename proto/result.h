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
 *   steps, time, dt, t_c, wall_seconds, stopped_because, engine (cpu, cuda, gpu-host:
 *   the engine that ran the last steps),
 *   coordination_initial,
 *   aggregates [target, projectile] (collisions: the CPE reports, §14.6),
 *   energy {initial {...}, final {...}, drift} with the terms of §12,
 *   counters {contacts, created, deleted, inelastic_*, neighbour_builds},
 *   relative_velocity_after, restitution, stuck (pair scenes).
 *
 * wall_seconds is the only field that depends on the machine; two runs of
 * the same scene give files that differ in that line only.
 */
#ifndef PROTO_RESULT_H
#define PROTO_RESULT_H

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

#ifdef __cplusplus
}
#endif
#endif /* PROTO_RESULT_H */
