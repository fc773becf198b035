/*
 * report_search.h -- threshold-search campaigns (issue 20; proto/campaign.h
 * "Threshold search"; docs/search.md) in libdustreport: the search spec
 * of a group as every driver builds it (the offline `dustdemd campaign
 * next` and the report; the server should build the same so that the same
 * outcomes choose the same points everywhere), the reading of one slot's
 * result, and the report of a search campaign (report_write calls
 * report_search_write when c->search.on).
 *
 * Files of a search report (beside the grid report's conventions: every
 * number the shortest text that reads back the same double):
 *   runs.csv        one row per slot: job, point, the varied keys, the
 *                   search key (its x; empty while not known), run, seed,
 *                   state, n_total, n_target, n_largest, f_gro, outcome,
 *                   success (1, 0, empty: no outcome), steps, time,
 *                   wall_seconds.
 *   threshold.csv   one row per group: group (p<point>), point, the varied
 *                   keys, x_c (posterior mean), sd, median, ci68_lo,
 *                   ci68_hi, ci95_lo, ci95_hi, sigma (posterior mean),
 *                   sigma_lo, sigma_hi (16/84 % on the grid), p_falling,
 *                   runs_used (chosen slots), outcomes (finished with a
 *                   success or not), void, unfinished, precision,
 *                   precision_reached (sd <= precision: 1/0), p_edge_lo,
 *                   p_edge_hi.
 *   pooled.csv      with "pooled": true: g_ref, a, a_sd, a_ci95_lo,
 *                   a_ci95_hi, b, b_sd, b_ci68_lo, b_ci68_hi, b_ci95_lo,
 *                   b_ci95_hi, p_b_negative (x_c = a + b ln(g / g_ref)).
 *   report.md       the tables for people, per group the runs.
 *   search_p<point>.png  P(success) against x: posterior mean and 95 %
 *                   band, the runs as points at 1 (success) and 0, x_c and
 *                   its 95 % interval.
 *   threshold.png   x_c against the group key (point index when there is
 *                   no single numeric varied key) with 68 % and 95 % error
 *                   bars, and the pooled fit when asked.
 *   figures.gp and its .dat files, to restyle the figures.
 */
#ifndef REPORT_REPORT_SEARCH_H
#define REPORT_REPORT_SEARCH_H

#include <stdbool.h>
#include <stddef.h>

#include "campaign.h"
#include "report.h"
#include "search.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The cost context of a group's spec: cost(x) = proto_campaign_search_cost(c, point, x). */
typedef struct report_search_cost {
    const proto_campaign *c;
    size_t point;
} report_search_cost;

/* The spec of group `point` of search campaign c: lo, hi, target, budget,
 * batch, precision, min_runs from c->search, every other field the default of
 * dust_search_spec_init, and the cost of a run at x from the server's cost
 * model (particles x steps of the slot's scene, proto_campaign_search_cost)
 * through *ctx, which must outlive the spec.  Pass ctx NULL for no cost
 * (the posterior does not use it). */
void report_search_spec(const proto_campaign *c, size_t point, report_search_cost *ctx, dust_search_spec *spec);

/* What one slot's result says.  run: the index into c->runs;
 * json/len its result.json.  *x gets the search key's value in the
 * result's scene, *state SUCCESS or FAILURE by the outcome class
 * (proto_campaign_search_outcome) or VOID for an outcome of no class, and
 * outcome (16 bytes) the class's name.  REPORT_EINVAL (err names the run)
 * when it is no result, or its scene is not the slot's resolved scene at
 * that x (seed, point or key differ). */
report_status report_search_result(const proto_campaign *c, size_t run, const char *json, size_t len, double *x,
                                   dust_search_state *state, char outcome[16], char *err, size_t errlen);

/* The search key's value in a scene object (a scene.json, or a result's
 * "scene"): true and *x when it is there as a finite number. */
bool report_search_scene_x(const proto_campaign *c, const void *scene_cjson, double *x);

/* The report of a search campaign (the files above) from runs[0 ..
 * c->n_runs), the slots in c->runs order.  States: a run with a result
 * (state "done") gives an outcome; "failed" and "cancelled" runs are void
 * (finished without an outcome); NULL, "" and "unchosen": the slot was not
 * chosen; any other state ("pending", "started", "queued", "running"):
 * chosen, not finished.  Same statuses as report_write. */
report_status report_search_write(const proto_campaign *c, const report_run *runs, const char *out_dir,
                                  const report_options *o, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif /* REPORT_REPORT_SEARCH_H */
