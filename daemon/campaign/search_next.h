/*
 * search_next.h -- `dustdemd campaign next`: a threshold search (issue 20,
 * docs/search.md) driven without a server, one round at a time (a laptop,
 * a Slurm array).
 *
 *   dustdemd campaign next FILE.json --runs DIR [--out OUT]
 *
 * reads the slots' folders of the search campaign FILE under DIR (and OUT,
 * default DIR): a slot is chosen when DIR/<id>/scene.json exists (the
 * search key's value in it is the slot's x; the scene must be exactly the
 * slot's scene at that x), finished when DIR/<id>/result.json exists
 * (`dustdemd run` wrote it; its outcome class decides success or not, as
 * search.success says) or when DIR/<id>/void exists (a run given up on:
 * finished without an outcome; create it by hand).  It plans every group
 * with the slot rule of search/search.h (the same outcomes choose the same
 * points, whatever order runs finished in) and writes, for every slot it
 * chooses, OUT/<id>/scene.json; OUT/campaign.json (the file as given),
 * OUT/next.txt (the ids chosen by this call, one per line: the next array)
 * and OUT/runs.txt (every chosen id).  Nothing is written when anything
 * read contradicts the campaign (another campaign.json, a scene that is
 * not its slot's, a result of another scene, a chosen slot after an
 * unchosen one).  It prints per group the runs, the current x_c with its
 * sd and 95 % interval and whether it stopped, then what it wrote, or
 * "search done" once every group has stopped and every run finished.
 *
 * Exit statuses (exit_status.h): 0 (a batch written, nothing to do yet, or
 * done: the output says which); 1 system error; 2 usage error, a refused
 * campaign or a folder that contradicts it (nothing written).
 */
#ifndef DAEMON_CAMPAIGN_SEARCH_NEXT_H
#define DAEMON_CAMPAIGN_SEARCH_NEXT_H

#include "campaign.h"

/* The verb; file the campaign, runs the folder of runs, out where the new
 * scenes go (NULL: runs). */
int campaign_search_next(const char *file, const char *runs, const char *out);

/* The state of search slot `run` in an expanded folder, for
 * `campaign report`: "done" when DIR/<id>/result.json exists (the caller
 * reads it), "cancelled" when DIR/<id>/void exists, "pending" or "started"
 * (checkpoints) when only its scene.json does, "unchosen" otherwise. */
const char *campaign_search_slot_state(const proto_campaign *c, const char *dir, size_t run);

#endif /* DAEMON_CAMPAIGN_SEARCH_NEXT_H */
