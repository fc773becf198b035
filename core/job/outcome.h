/*
 * outcome.h -- the outcome test of a collision (job/outcome.c,
 * docs/model.md §16), private to core/job/: job.c calls it; the unit tests
 * core_fragments and core_job_outcome reach it too.  Not part of the public API
 * (dust.h); every symbol keeps the dust_ prefix.  Units SI, as in dust.h.
 *
 * Room core/job/ (LAYERS): the top of core/; includes core/, effects/ and
 * aggregates/, and reaches the engine only through dust.h's dust_sim API.
 */
#ifndef DUST_JOB_OUTCOME_H
#define DUST_JOB_OUTCOME_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dust.h"

/* Classification of §16 from N_lar, N_tar and N_pro. */
dust_outcome dust_outcome_classify(size_t n_largest, size_t n_target, size_t n_projectile);

/* Mass-weighted centre-of-mass position (m) and velocity (m/s) of every
 * fragment label < n_want; com_x and com_v hold 3 n_want doubles, mass
 * n_want (kg). */
void dust_fragment_moments(const dust_sim *s, const dust_fragments *f, size_t n_want, double *mass,
                           double *com_x, double *com_v);

/* Smallest surface gap min(|x_a - x_b| - r_a - r_b) over a in fragment la
 * and b in fragment lb, or in any other fragment when lb < 0 (m).  Only
 * pairs with a gap below `reach` are
 * examined (a hash grid of cell edge 2 r_max + reach, O(N)); when no pair
 * comes that close the result is +INFINITY, meaning "at least reach".
 * Returns DUST_ENOMEM when the grid cannot be allocated. */
dust_status dust_fragment_gap(const dust_sim *s, const dust_fragments *f, int32_t la, int32_t lb, double reach,
                              double *gap);

/* The outcome test at one check (outcome.c): (a) t >= min_time, (b) no
 * event since the check at t_last_event, the latest of the contact,
 * stretch and dissipation events the job tracks (t - t_last_event >=
 * quiet_window), (c) one fragment, or every other fragment receding from
 * the largest and none within separation_gap of it.  *decided receives
 * the verdict; DUST_ENOMEM when scratch memory is short. */
dust_status dust_outcome_decided(const dust_sim *s, const dust_fragments *f, const dust_stop *stop,
                                 double t_last_event, bool *decided);

#endif /* DUST_JOB_OUTCOME_H */
