/*
 * search_campaigns.h -- threshold-search campaigns in `dustdemd serve`
 * (issue 20; the file format: proto/campaign.h "Threshold search"; the
 * method: search/search.h; for users: docs/campaigns.md).
 *
 * A search campaign is a campaign (campaigns.h) whose runs are slots:
 * budget per group (point of vary), with their ids and seeds fixed by the
 * file, but a slot's scene (its value x of the search key) known only once
 * the search chooses it.  A slot becomes an ordinary job of the job table
 * when chosen ("released"), through the same creation path as any campaign
 * job (create_job, the store's bulk lane).
 *
 * Releasing.  Per group the server keeps the chosen prefix of its slots
 * (their x).  The group is planned with dust_search_plan on the slots'
 * states: chosen slots whose job is queued or running, or done with its
 * result not read yet, are pending; a done run's outcome class is a
 * success or not (proto_campaign_search_outcome); a failed or cancelled
 * run, a result that cannot be read, or a slot whose job could not be made
 * is void (finished without an outcome).  Whatever slots the plan chooses
 * are released at once, and the group is planned again until it chooses
 * none.  This happens on submit (the first batch of every group), and on
 * every turn of the loop for each group whose count of finished slots
 * changed since it was last planned (a run ended, its result was read).
 *
 * Restart.  A restarted server forgets every choice: at load the jobs whose
 * ids are slots of the campaign are tied to it again when their scene is a
 * slot scene (the key's value read from it), but every group is then
 * planned again from its first slot, using only the outcomes of the
 * finished runs: each slot the plan chooses is matched against the job
 * already there (same scene text, so the same x), and only a slot without
 * one becomes a new job.  A job whose scene differs from the one the plan
 * chose (another build of the search, a hand-edited folder) is left out of
 * the campaign and its slot counts as void, logged.  Since the plan is a
 * function of outcomes alone, the resumed search makes the same runs, with
 * the same x, as an uninterrupted one.
 *
 * Status: per group the runs chosen and finished, the posterior's x_c with
 * its sd and 68/95 % intervals (dust_search_posterior over the finished
 * runs), the phase, stopped and done; per run its x.  The campaign is done
 * once every group is done (stopped, every chosen run ended).
 *
 * Owned by the event loop, like the campaign table.
 */
#ifndef DAEMON_SEARCH_CAMPAIGNS_H
#define DAEMON_SEARCH_CAMPAIGNS_H

#include <stdbool.h>
#include <stddef.h>

#include "campaign.h"
#include "messages.h"

struct campaign;
struct jobs;
struct server;

/* The search state of a campaign (search_campaigns.c); NULL for a grid
 * campaign. */
typedef struct search_state search_state;

/* ---- the table (used by campaigns.c) */

/* A new state for a search campaign (def->search.on); NULL when out of
 * memory. */
search_state *search_state_new(const proto_campaign *def);
void search_state_free(search_state *ss);

/* Whether run `run` of a search campaign has been chosen (it has its x);
 * true for every run of a grid campaign. */
bool search_run_chosen(const struct campaign *c, size_t run);

/* The chosen x of a run (NaN when not chosen or not a search). */
double search_run_x(const struct campaign *c, size_t run);

/* Every group stopped and every chosen run ended. */
bool search_done(const struct campaign *c);

/* At load: ties the jobs of js whose ids are slots of c and whose scene is
 * that slot's scene at the x written in it (see above); returns how many. */
size_t search_tie_loaded(struct campaign *c, struct jobs *js);

/* Fills reply->groups (malloc'd) of a campaign_status reply; -1 when out
 * of memory. */
int search_status_groups(const struct campaign *c, proto_msg *reply);

/* ---- the server (used by on_campaigns.c) */

/* The checks of a campaign_submit of a new search campaign before anything
 * is created: the search's parameters (dust_search_check), the slot ids
 * free, each group's scene at both ends of the range served (engine, no
 * paths, particles under max-particles), and the first batch of every group
 * within max-queued.  0, or -1 with *code and err. */
int search_check_submit(struct server *s, const proto_campaign *def, proto_error_code *code, char *err,
                        size_t errlen);

/* Plans every group of c whose finished slots changed since it was last
 * planned (or that was never planned) and releases the slots chosen;
 * recreate: also makes again the job of a chosen slot that lost it (its
 * folder could not be written; on a repeated submit and at start).
 * A cancelled campaign is planned (its status) but gets no new job; a
 * stopping server plans nothing.  At most a few groups are planned per
 * call: true when some are left for the next turn of the loop. */
bool search_advance(struct server *s, struct campaign *c, bool recreate);

#endif /* DAEMON_SEARCH_CAMPAIGNS_H */
