/*
 * nlist.h -- the half neighbour list of the CPU engine (nlist.c; the slot
 * layout is layout.h's).  Private to core/engine/: sim.c and state.c.
 */
#ifndef DUST_ENGINE_NLIST_H
#define DUST_ENGINE_NLIST_H
#include "engine/layout.h"

/* Rebuilds the list from the current positions, carrying the history of
 * every existing contact to its new slot. */
dust_status nlist_build(struct dust_sim *s, char *err, size_t errlen);

/* The slot of the pair (i, j), i < j, or -1 if it is not in the list. */
int64_t nlist_find_slot(const struct dust_sim *s, int32_t i, int32_t j);

#endif
