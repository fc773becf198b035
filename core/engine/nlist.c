/*
 * nlist.c -- the O(N) neighbour search: a hashed cell list and the half
 * neighbour list whose slots carry the contacts (layout in layout.h).
 *
 * Algorithm of one build:
 *   1. Cell edge = the largest pair cutoff r_i + r_j + delta_c + skin.  Each
 *      particle gets the integer cell (floor(x/edge), ...) packed into a 63-bit
 *      key (21 bits per axis, so space is unbounded in practice: 2^20 cells
 *      of 0.2 um each way).  Hashing the occupied cells, rather than a dense
 *      grid over the bounding box, keeps memory O(N) when fragments fly apart.
 *   2. Particles are ordered by key with a stable LSD radix sort (ties keep
 *      index order: deterministic); occupied cells go into an open-addressing
 *      hash table of (key, first, count).
 *   3. For every particle i, the 27 neighbouring cells give the j > i within
 *      the cutoff, sorted by j.  One search in parallel over chunks of the
 *      particles in cell order (the 27 cells are looked up once per cell)
 *      collects the lists into per-chunk buffers; a prefix sum of the counts
 *      places them, and a pass in parallel over i copies them into the slots.
 *      The lists do not depend on the chunking: deterministic.
 *   4. Existing contacts move from the old slots to the new ones by merging
 *      the two sorted lists of each i.  A contact missing from the new list
 *      would be one that moved beyond its own breaking distance plus the skin
 *      within a step: reported as an error, never dropped silently.
 *   5. The reverse index (slots where a particle is j) is filled in slot order.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/mem.h"
#include "engine/nlist.h"

#define KEY_BITS 21
#define KEY_OFF (1LL << (KEY_BITS - 1))
#define KEY_MASK ((1LL << KEY_BITS) - 1)

/* Stable LSD radix sort of order[] by keys[order[]], 16 bits per pass. */
static int radix_sort(const int64_t *keys, int32_t *order, size_t n)
{
    int32_t *tmp = malloc((n + 1) * sizeof *tmp);
    size_t *count = malloc(65536 * sizeof *count);
    if (!tmp || !count) {
        free(tmp);
        free(count);
        return -1;
    }
    for (size_t i = 0; i < n; i++)
        order[i] = (int32_t)i;
    for (int pass = 0; pass < 4; pass++) {
        int shift = 16 * pass;
        memset(count, 0, 65536 * sizeof *count);
        for (size_t i = 0; i < n; i++)
            count[((uint64_t)keys[order[i]] >> shift) & 0xFFFF]++;
        size_t sum = 0;
        for (size_t b = 0; b < 65536; b++) {
            size_t c = count[b];
            count[b] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++)
            tmp[count[((uint64_t)keys[order[i]] >> shift) & 0xFFFF]++] = order[i];
        memcpy(order, tmp, n * sizeof *order);
    }
    free(tmp);
    free(count);
    return 0;
}

/* Per-slot arrays of one list generation. */
typedef struct slot_arrays {
    size_t stride; /* of the 3-vectors: component c of slot k at [c * stride + k] */
    int32_t *start, *si, *sj;
    uint8_t *in_contact;
    double *sq, *ni, *nj, *phi, *ncp, *fdp, *sf, *sti, *stj;
} slot_arrays;

static void slot_arrays_free(slot_arrays *a)
{
    free(a->start);
    free(a->si);
    free(a->sj);
    free(a->in_contact);
    free(a->sq);
    free(a->ni);
    free(a->nj);
    free(a->phi);
    free(a->ncp);
    free(a->fdp);
    free(a->sf);
    free(a->sti);
    free(a->stj);
    memset(a, 0, sizeof *a);
}

/* Allocates the slot arrays for m slots; only those the effects need.  The
 * history arrays start zeroed: the contact pass reads every slot's history in
 * its vector loops, contact or not, and discards what a free slot holds. */
static int slot_arrays_alloc(slot_arrays *a, size_t m, unsigned flags, int jkr)
{
    memset(a, 0, sizeof *a);
    /* > m, a multiple of 512: the components of a 3-vector then lie whole
     * pages apart (a multiple of 4096 bytes), at the same place within a page
     * as every other per-slot array, which the contact pass's scratch avoids
     * (SCRATCH_PAGE_OFFSET, engine/contact_pass.c) */
    size_t mm = (m + 512) & ~(size_t)511;
    a->stride = mm;
    a->si = engine_malloc(mm, sizeof *a->si);
    a->sj = engine_malloc(mm, sizeof *a->sj);
    a->in_contact = engine_calloc(mm, 1);
    a->sf = engine_malloc(3 * mm, sizeof *a->sf);
    int ok = a->si && a->sj && a->in_contact && a->sf;
    if (jkr)
        ok = ok && (a->sq = engine_calloc(mm, sizeof *a->sq)) != NULL;
    if (flags & EFFECT_NEEDS_POINTERS)
        ok = ok && (a->ni = engine_calloc(3 * mm, sizeof *a->ni)) && (a->nj = engine_calloc(3 * mm, sizeof *a->nj));
    if (flags & EFFECT_NEEDS_TWIST)
        ok = ok && (a->phi = engine_calloc(mm, sizeof *a->phi)) && (a->ncp = engine_calloc(3 * mm, sizeof *a->ncp));
    if (flags & EFFECT_NEEDS_FORCE_HISTORY)
        ok = ok && (a->fdp = engine_calloc(mm, sizeof *a->fdp)) != NULL;
    if (flags & EFFECT_TORQUE)
        ok = ok && (a->sti = engine_malloc(3 * mm, sizeof *a->sti)) && (a->stj = engine_malloc(3 * mm, sizeof *a->stj));
    if (!ok) {
        slot_arrays_free(a);
        return -1;
    }
    return 0;
}

/* Moves the history of old slot o to new slot k. */
static inline void move_history(const slot_arrays *o, size_t ko, slot_arrays *nw, size_t k)
{
    nw->in_contact[k] = 1;
    if (o->sq)
        nw->sq[k] = o->sq[ko];
    for (int c = 0; c < 3; c++) {
        if (o->ni) {
            nw->ni[c * nw->stride + k] = o->ni[c * o->stride + ko];
            nw->nj[c * nw->stride + k] = o->nj[c * o->stride + ko];
        }
        if (o->phi)
            nw->ncp[c * nw->stride + k] = o->ncp[c * o->stride + ko];
    }
    if (o->phi)
        nw->phi[k] = o->phi[ko];
    if (o->fdp)
        nw->fdp[k] = o->fdp[ko];
}

static inline int64_t pack_key(int64_t cx, int64_t cy, int64_t cz)
{
    return ((cx + KEY_OFF) << (2 * KEY_BITS)) | ((cy + KEY_OFF) << KEY_BITS) | (cz + KEY_OFF);
}

/* What a neighbour query needs: positions, materials, cutoffs, the sorted
 * particle order and the keys in that order. */
typedef struct nlist_grid {
    const double *x;
    const uint8_t *mat;
    const pair_kernel *pk;
    int nm;
    const int32_t *order;
    const int64_t *skey; /* skey[q] = key of particle order[q], nondecreasing */
    size_t n;
} nlist_grid;

/* The nine columns (dx, dy) of the 27 cells around a cell of key K: keys
 * K + COL(t) - 1 .. K + COL(t) + 1 (no carry: keys stay 2 cells from the
 * ends of their range, key_chunk). */
#define NCOL 9
static inline int64_t col_offset(int t)
{
    int64_t dx = t / 3 - 1, dy = t % 3 - 1;
    return dx * (1LL << (2 * KEY_BITS)) + dy * (1LL << KEY_BITS);
}

/* The first position q with skey[q] >= v (n if none). */
static size_t key_lower_bound(const nlist_grid *g, int64_t v)
{
    size_t lo = 0, hi = g->n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (g->skey[mid] < v)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Appends the j > i within the pair cutoff of i, from the positions
 * lo[t] .. hi[t] - 1 of the sorted order, sorted by j, to buf (growing it);
 * returns their count, or -1 when out of memory. */
static int32_t neighbours_into(const nlist_grid *g, size_t i, const size_t *lo, const size_t *hi, int32_t **buf,
                               size_t *len, size_t *cap)
{
    const double *x = g->x;
    const pair_kernel *row = &g->pk[g->mat[i] * g->nm];
    size_t base = *len;
    for (int t = 0; t < NCOL; t++) {
        for (size_t q = lo[t]; q < hi[t]; q++) {
            size_t j = (size_t)g->order[q];
            if (j <= i)
                continue;
            double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1], d2 = x[3 * i + 2] - x[3 * j + 2];
            if (!(d0 * d0 + d1 * d1 + d2 * d2 < row[g->mat[j]].cut2))
                continue;
            if (*len == *cap) {
                size_t nc = *cap ? 2 * *cap : 4096;
                int32_t *nb = realloc(*buf, nc * sizeof *nb);
                if (!nb)
                    return -1;
                *buf = nb;
                *cap = nc;
            }
            size_t p = (*len)++;
            int32_t *o = *buf;
            while (p > base && o[p - 1] > (int32_t)j) { /* insertion keeps the list sorted by j */
                o[p] = o[p - 1];
                p--;
            }
            o[p] = (int32_t)j;
        }
    }
    return (int32_t)(*len - base);
}

int64_t nlist_find_slot(const struct dust_sim *s, int32_t i, int32_t j)
{
    int32_t lo = s->slot_start[i], hi = s->slot_start[i + 1];
    while (lo < hi) {
        int32_t mid = lo + (hi - lo) / 2;
        if (s->slot_j[mid] < j)
            lo = mid + 1;
        else
            hi = mid;
    }
    return (lo < s->slot_start[i + 1] && s->slot_j[lo] == j) ? lo : -1;
}

/* Cell keys of one chunk of particles; flags positions beyond the key range. */
typedef struct key_pass {
    struct dust_sim *s;
    double inv_edge;
} key_pass;

static void key_chunk(void *ctx, size_t ch)
{
    const key_pass *kp = ctx;
    struct dust_sim *s = kp->s;
    const double *x = s->x;
    size_t p0 = ch * SIM_PARTICLE_CHUNK, p1 = p0 + SIM_PARTICLE_CHUNK < s->n ? p0 + SIM_PARTICLE_CHUNK : s->n;
    int bad = 0;
    for (size_t p = p0; p < p1; p++) {
        int64_t c[3];
        for (int a = 0; a < 3; a++) {
            double q = x[3 * p + a] * kp->inv_edge;
            if (!(fabs(q) < (double)(KEY_OFF - 2))) {
                bad = 1;
                q = 0.0;
            }
            c[a] = (int64_t)floor(q);
        }
        s->cell_key[p] = pack_key(c[0], c[1], c[2]);
    }
    s->chunk_bad[ch] = bad;
}

/* The neighbour search and the placement of its lists.  The search runs
 * over chunks of the particles in cell order, so the 27 cells around a cell
 * are looked up once per cell, not once per particle; each chunk keeps its
 * lists in a buffer of its own, particle i's at off[i] in the buffer of the
 * chunk that holds its cell position pos[i].  The placement then copies them
 * in particle order into the new slots and moves the contact history. */
typedef struct search_pass {
    struct dust_sim *s;
    const nlist_grid *g;
    int32_t *count, *off, *pos;
    int32_t **buf;
    size_t *len, *cap;
    int *nomem;
    slot_arrays *nw;
    const slot_arrays *old;
    int64_t *lost_at; /* per chunk: the first contact (i, j) missing from the new list, or -1 */
} search_pass;

static void search_chunk(void *ctx, size_t ch)
{
    const search_pass *sp = ctx;
    const nlist_grid *g = sp->g;
    size_t n = sp->s->n, q0 = ch * SIM_PARTICLE_CHUNK, q1 = q0 + SIM_PARTICLE_CHUNK < n ? q0 + SIM_PARTICLE_CHUNK : n;
    size_t lo[NCOL], hi[NCOL];
    int64_t cur = 0;
    sp->len[ch] = 0;
    sp->nomem[ch] = 0;
    for (size_t q = q0; q < q1; q++) {
        size_t i = (size_t)g->order[q];
        int64_t key = g->skey[q];
        if (q == q0 || key != cur) {
            for (int t = 0; t < NCOL; t++) {
                int64_t first = key + col_offset(t) - 1, last = key + col_offset(t) + 1;
                if (q == q0) {
                    lo[t] = key_lower_bound(g, first);
                    hi[t] = key_lower_bound(g, last + 1);
                } else { /* keys grow along the walk: the ranges only move on */
                    while (lo[t] < n && g->skey[lo[t]] < first)
                        lo[t]++;
                    if (hi[t] < lo[t])
                        hi[t] = lo[t];
                    while (hi[t] < n && g->skey[hi[t]] <= last)
                        hi[t]++;
                }
            }
            cur = key;
        }
        sp->pos[i] = (int32_t)q;
        sp->off[i] = (int32_t)sp->len[ch];
        int32_t k = neighbours_into(g, i, lo, hi, &sp->buf[ch], &sp->len[ch], &sp->cap[ch]);
        if (k < 0) {
            sp->nomem[ch] = 1;
            return;
        }
        sp->count[i] = k;
    }
}

static void place_chunk(void *ctx, size_t ch)
{
    const search_pass *sp = ctx;
    slot_arrays *nw = sp->nw;
    const slot_arrays *old = sp->old;
    size_t n = sp->s->n, p0 = ch * SIM_PARTICLE_CHUNK, p1 = p0 + SIM_PARTICLE_CHUNK < n ? p0 + SIM_PARTICLE_CHUNK : n;
    int64_t lost_i = -1, lost_j = -1;
    for (size_t i = p0; i < p1; i++) {
        const int32_t *src = sp->buf[(size_t)sp->pos[i] / SIM_PARTICLE_CHUNK];
        if (sp->count[i] > 0) /* an empty chunk has no buffer: memcpy from NULL is undefined even for 0 bytes */
            memcpy(&nw->sj[nw->start[i]], src + sp->off[i], (size_t)sp->count[i] * sizeof *src);
        for (int32_t k = nw->start[i]; k < nw->start[i + 1]; k++)
            nw->si[k] = (int32_t)i;
        if (!old->start)
            continue;
        int32_t k = nw->start[i], ke = nw->start[i + 1];
        for (int32_t ko = old->start[i]; ko < old->start[i + 1]; ko++) {
            if (!old->in_contact[ko])
                continue;
            int32_t j = old->sj[ko];
            while (k < ke && nw->sj[k] < j)
                k++;
            if (k < ke && nw->sj[k] == j) {
                move_history(old, (size_t)ko, nw, (size_t)k);
            } else if (lost_i < 0) {
                lost_i = (int64_t)i;
                lost_j = j;
            }
        }
    }
    sp->lost_at[2 * ch] = lost_i;
    sp->lost_at[2 * ch + 1] = lost_j;
}

/* Frees the search buffers. */
static void search_free(search_pass *sp, size_t nch)
{
    if (sp->buf)
        for (size_t c = 0; c < nch; c++)
            free(sp->buf[c]);
    free(sp->buf);
    free(sp->len);
    free(sp->cap);
    free(sp->nomem);
    free(sp->off);
    free(sp->pos);
    free(sp->lost_at);
}

dust_status nlist_build(struct dust_sim *s, char *err, size_t errlen)
{
    size_t n = s->n;
    int nm = s->n_materials;
    double edge2 = 0.0;
    for (int a = 0; a < nm * nm; a++)
        if (s->pk[a].cut2 > edge2)
            edge2 = s->pk[a].cut2;
    double edge = sqrt(edge2), inv_edge = 1.0 / edge;
    const double *x = s->x;
    size_t nch = (n + SIM_PARTICLE_CHUNK - 1) / SIM_PARTICLE_CHUNK;
    key_pass kp = {s, inv_edge};
    pool_for(s->team, nch, key_chunk, &kp);
    int bad = 0;
    for (size_t c = 0; c < nch; c++)
        bad |= s->chunk_bad[c];
    if (bad) {
        if (err && errlen)
            snprintf(err, errlen, "a particle position is non-finite or beyond %.3g m of the origin at step %lld",
                     (double)(KEY_OFF - 2) * edge, (long long)s->step);
        return DUST_ENONFINITE;
    }
    if (radix_sort(s->cell_key, s->cell_order, n))
        return DUST_ENOMEM;

    /* the keys in sorted order */
    int64_t *skey = malloc((n + 1) * sizeof *skey);
    int32_t *count = malloc((n + 1) * sizeof *count);
    if (!skey || !count) {
        free(skey);
        free(count);
        return DUST_ENOMEM;
    }
    for (size_t k = 0; k < n; k++)
        skey[k] = s->cell_key[s->cell_order[k]];

    const uint8_t *mat = s->mat;
    const pair_kernel *pk = s->pk;
    const int32_t *order = s->cell_order;

    /* the search: every particle's j > i within the cutoff */
    nlist_grid g = {x, mat, pk, nm, order, skey, n};
    search_pass sp = {s, &g, count, malloc(n * sizeof(int32_t)), malloc(n * sizeof(int32_t)),
                      calloc(nch, sizeof(int32_t *)), calloc(nch, sizeof(size_t)), calloc(nch, sizeof(size_t)),
                      calloc(nch, sizeof(int)), NULL, NULL, malloc(2 * nch * sizeof(int64_t))};
    int nomem = !sp.off || !sp.pos || !sp.buf || !sp.len || !sp.cap || !sp.nomem || !sp.lost_at;
    if (!nomem)
        pool_for(s->team, nch, search_chunk, &sp);
    for (size_t c = 0; c < nch && !nomem; c++)
        nomem |= sp.nomem[c];
    if (nomem) {
        search_free(&sp, nch);
        free(skey);
        free(count);
        return DUST_ENOMEM;
    }

    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        m += (size_t)count[i];
    if (m > (size_t)INT32_MAX) {
        search_free(&sp, nch);
        free(skey);
        free(count);
        if (err && errlen)
            snprintf(err, errlen, "neighbour list too large (%zu pairs)", m);
        return DUST_ENOMEM;
    }
    slot_arrays nw, old = {s->stride, s->slot_start, s->slot_i, s->slot_j, s->in_contact, s->sq, s->ni, s->nj,
                           s->phi, s->ncp, s->fdp, s->sf, s->sti, s->stj};
    if (slot_arrays_alloc(&nw, m, s->flags, s->id_normal == NORMAL_JKR) ||
        !(nw.start = malloc((n + 1) * sizeof *nw.start))) {
        slot_arrays_free(&nw);
        search_free(&sp, nch);
        free(skey);
        free(count);
        return DUST_ENOMEM;
    }
    nw.start[0] = 0;
    for (size_t i = 0; i < n; i++)
        nw.start[i + 1] = nw.start[i] + count[i];

    /* placement in particle order; then move the history */
    sp.nw = &nw;
    sp.old = &old;
    pool_for(s->team, nch, place_chunk, &sp);
    int lost = 0;
    int64_t lost_i = -1, lost_j = -1;
    for (size_t c = 0; c < nch && !lost; c++)
        if (sp.lost_at[2 * c] >= 0) {
            lost = 1;
            lost_i = sp.lost_at[2 * c];
            lost_j = sp.lost_at[2 * c + 1];
        }
    search_free(&sp, nch);
    free(skey);
    free(count);
    if (lost) {
        slot_arrays_free(&nw);
        if (err && errlen)
            snprintf(err, errlen,
                     "contact (%lld, %lld) moved beyond its breaking distance plus the skin within one step at "
                     "step %lld: the time step is too large for these velocities",
                     (long long)lost_i, (long long)lost_j, (long long)s->step);
        return DUST_ESTABILITY;
    }

    /* reverse index, in slot order */
    int32_t *rev_start = calloc(n + 2, sizeof *rev_start);
    int32_t *rev_slot = engine_malloc(m + 1, sizeof *rev_slot);
    if (!rev_start || !rev_slot) {
        free(rev_start);
        free(rev_slot);
        slot_arrays_free(&nw);
        return DUST_ENOMEM;
    }
    for (size_t k = 0; k < m; k++)
        rev_start[nw.sj[k] + 1]++;
    for (size_t p = 0; p < n; p++)
        rev_start[p + 1] += rev_start[p];
    int32_t *fill = malloc((n + 1) * sizeof *fill);
    if (!fill) {
        free(rev_start);
        free(rev_slot);
        slot_arrays_free(&nw);
        return DUST_ENOMEM;
    }
    memcpy(fill, rev_start, n * sizeof *fill);
    for (size_t k = 0; k < m; k++)
        rev_slot[fill[nw.sj[k]]++] = (int32_t)k;
    free(fill);

    slot_arrays_free(&old);
    free(s->rev_start);
    free(s->rev_slot);
    s->slot_start = nw.start;
    s->slot_i = nw.si;
    s->slot_j = nw.sj;
    s->in_contact = nw.in_contact;
    s->sq = nw.sq;
    s->ni = nw.ni;
    s->nj = nw.nj;
    s->phi = nw.phi;
    s->ncp = nw.ncp;
    s->fdp = nw.fdp;
    s->sf = nw.sf;
    s->sti = nw.sti;
    s->stj = nw.stj;
    s->rev_start = rev_start;
    s->rev_slot = rev_slot;
    s->n_slots = m;
    s->stride = nw.stride;
    memcpy(s->x_ref, s->x, 3 * n * sizeof(double));
    s->cnt.nlist_builds++;
    s->nlist_gen++;

    size_t nb = (m + SIM_BLOCK - 1) / SIM_BLOCK + 1;
    if (nb > s->cap_blocks) {
        block_acc *b = realloc(s->blocks, nb * sizeof *b);
        if (!b)
            return DUST_ENOMEM;
        s->blocks = b;
        s->cap_blocks = nb;
    }
    return DUST_OK;
}
