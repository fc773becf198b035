/*
 * fragments.c -- fragments (connected components of the contact graph) and
 * the coordination number (docs/model.md §14.6, §16).
 *
 * Fragments: union-find with path halving over the contact pairs (each
 * contact is an edge, §16), O((N + contacts) alpha(N)).  Components are then
 * numbered by decreasing size; equal sizes are ordered by their smallest
 * particle index.  label[i] is the number of i's component and sizes[] the
 * component sizes, descending.  Every particle belongs to exactly one
 * component, so a monomer without contacts is a fragment of size 1.
 *
 * Coordination: C = 2 N_contacts / N (§14.6), 0 for N = 0.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dust.h"

double dust_coordination(size_t n, size_t n_contacts)
{
    return n ? 2.0 * (double)n_contacts / (double)n : 0.0;
}

static int32_t frag_find(int32_t *parent, int32_t a)
{
    while (parent[a] != a) {
        parent[a] = parent[parent[a]];
        a = parent[a];
    }
    return a;
}

typedef struct frag_comp {
    size_t size;
    size_t first; /* smallest particle index */
} frag_comp;

static int frag_cmp(const void *pa, const void *pb)
{
    const frag_comp *a = pa, *b = pb;
    if (a->size != b->size)
        return a->size > b->size ? -1 : 1;
    return (a->first > b->first) - (a->first < b->first);
}

void dust_fragments_free(dust_fragments *f)
{
    if (!f)
        return;
    free(f->sizes);
    free(f->label);
    f->sizes = NULL;
    f->label = NULL;
    f->n_fragments = 0;
}

dust_status dust_fragments_compute(size_t n, const int32_t *pairs, size_t n_pairs, dust_fragments *out)
{
    if (!out)
        return DUST_EINVAL;
    memset(out, 0, sizeof *out);
    if (n > (size_t)INT32_MAX || (n_pairs && !pairs))
        return DUST_EINVAL;
    for (size_t k = 0; k < 2 * n_pairs; k++)
        if (pairs[k] < 0 || (size_t)pairs[k] >= n)
            return DUST_EINVAL;
    if (n == 0)
        return DUST_OK;

    int32_t *parent = malloc(n * sizeof *parent);
    int32_t *label = malloc(n * sizeof *label);
    frag_comp *comp = malloc(n * sizeof *comp);
    int32_t *rank = NULL;
    if (!parent || !label || !comp)
        goto nomem;
    for (size_t i = 0; i < n; i++)
        parent[i] = (int32_t)i;
    for (size_t k = 0; k < n_pairs; k++) {
        int32_t a = frag_find(parent, pairs[2 * k]);
        int32_t b = frag_find(parent, pairs[2 * k + 1]);
        if (a == b)
            continue;
        /* the root is always the smallest index of its set */
        if (a < b)
            parent[b] = a;
        else
            parent[a] = b;
    }
    /* Provisional numbering in order of the smallest member (the root). */
    size_t nc = 0;
    for (size_t i = 0; i < n; i++) {
        int32_t r = frag_find(parent, (int32_t)i);
        if ((size_t)r == i) {
            label[i] = (int32_t)nc;
            comp[nc].size = 0;
            comp[nc].first = i;
            nc++;
        }
        label[i] = label[r];
        comp[label[i]].size++;
    }
    /* Final numbering: size descending, then smallest index. */
    qsort(comp, nc, sizeof *comp, frag_cmp);
    rank = malloc(nc * sizeof *rank);
    out->sizes = malloc(nc * sizeof *out->sizes);
    if (!rank || !out->sizes)
        goto nomem;
    for (size_t c = 0; c < nc; c++) {
        rank[label[comp[c].first]] = (int32_t)c;
        out->sizes[c] = comp[c].size;
    }
    for (size_t i = 0; i < n; i++)
        label[i] = rank[label[i]];
    out->label = label;
    out->n_fragments = nc;
    free(parent);
    free(comp);
    free(rank);
    return DUST_OK;

nomem:
    free(parent);
    free(label);
    free(comp);
    free(rank);
    free(out->sizes);
    memset(out, 0, sizeof *out);
    return DUST_ENOMEM;
}
