/*
 * engine.inc -- the device engine, written once for every backend (gpu.h):
 * the device data and the host orchestration (allocation, upload and
 * download, the neighbour rebuild, the step loop); the device kernels it
 * launches are kernels.inc, included below the data.
 *
 * Included by engine_host.c (C11, the algorithms executed serially on the
 * host) and engine_cuda.cu (CUDA C++).  The includer defines the backend
 * layer first:
 *
 *   GPU_SYM(name)            external symbol of this backend (gpu_host_name, ...)
 *   GPU_DEVFN                qualifiers of a device helper function
 *   GPU_KERNEL(name)         opens the definition of a per-thread kernel; the
 *                            body sees `int64_t tid` and `const gdev *d`
 *   GPU_LAUNCH(g, name, n)   runs kernel `name` for tid = 0 .. n-1 with g->d
 *   GPU_ATOMIC_ADD(p, v)     integer atomics (long long): exact in any order
 *   GPU_ATOMIC_MIN(p, v)
 *   and the host functions dev_alloc, dev_free, dev_h2d, dev_d2h,
 *   dev_sort_pairs (stable LSD radix sort of (uint64 key, int32 value)),
 *   dev_scan (exclusive prefix sum of int32), dev_sync, dev_error.
 *
 * The code is the common subset of C11 and C++: no designated initialisers,
 * compound literals or VLAs, and explicit casts of void pointers.
 *
 * Every kernel is one thread per particle or per slot and never depends on
 * the order in which threads run: each writes only its own outputs, reads
 * what no other thread of the same kernel writes, and combines with other
 * threads only through integer atomics.  Floating-point sums have a fixed
 * order (the gather: slot order; booked energies: the CPU's blocks, k_book_*).
 * That is what makes the engine deterministic on a device, and what lets the
 * host backend stand for the device code in the tests.
 *
 * The arithmetic of a slot is the CPU engine's (engine/contact_pass.c), line for
 * line, through the same kernel headers (core/effects): the header there
 * explains the equations, the sub-step creation and the trapezoid booking
 * of the inelastic and damping work.  SI units throughout.
 */

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "effects/damping_viscoelastic.h"
#include "effects/damping_viscous.h"
#include "effects/inelastic_wada.h"
#include "effects/normal_jkr.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "effects/twisting_wada.h"
#include "engine/layout.h"
#include "vec3.h"
#include "engine/gpu/backends.h"

/* This backend's engine object (gpu_host_impl, gpu_cuda_impl). */
#define gpu_sim GPU_SYM(impl)
typedef struct gpu_sim gpu_sim;

/* The backend layer, defined by the includer after this file: device
 * memory (0 or -1), a stable LSD radix sort of (uint64 key, int32 value)
 * pairs on the low `bits` bits, an exclusive prefix sum of int32, a barrier
 * that reports earlier asynchronous failures, and the last error's text. */
static int dev_alloc(void **p, size_t bytes);
static void dev_free(void *p);
static int dev_h2d(void *dst, const void *src, size_t bytes);
static int dev_d2h(void *dst, const void *src, size_t bytes);
static int dev_sync(gpu_sim *g);
static const char *dev_error(void);
static int dev_sort_pairs(gpu_sim *g, const uint64_t *kin, uint64_t *kout, const int32_t *vin, int32_t *vout,
                          int64_t n, int bits);
static int dev_scan(gpu_sim *g, const int32_t *in, int32_t *out, int64_t n);

/* Centres closer than this fraction of r_i + r_j are coincident (as in
 * engine/contact_pass.c). */
#define GPU_COINCIDENT_FRACTION 1e-3
/* Items summed by one thread of a reduction level. */
#define GPU_CHUNK 64
/* Cell keys: 21 bits per axis (as nlist.c). */
#define GPU_KEY_BITS 21
#define GPU_KEY_OFF (1LL << (GPU_KEY_BITS - 1))
#define GPU_NO_SLOT 0x7fffffffffffffffLL

/* Channels of the per-slot booked energies, packed: formation (its two
 * terms: the creation energy and the sub-step correction, which the CPU
 * adds to its sum one after the other) and breaking always, then damping,
 * sliding, rolling, twisting when the effect is on.  The step's sums
 * (gdev.sums) have one channel less: the two formation terms sum into one,
 * so sum channel = book channel - 1 from CH_BROKEN on. */
enum { CH_FORMED = 0, CH_FORMED_SUB = 1, CH_BROKEN = 2, CH_MAX = 7 };

/* Counters and flags of the device state, read back in one copy. */
typedef struct gstat {
    /* per step, folded into the totals by k_accumulate */
    long long created, deleted, n_inel_s, n_inel_r, n_inel_t, contacts;
    /* sticky errors: the first slot with coincident centres (or GPU_NO_SLOT),
     * a non-finite velocity, a lost contact in a rebuild, a position out of
     * the cell range; with the step at which each happened */
    long long bad_slot, bad_slot_step;
    long long nonfinite, nonfinite_step;
    long long lost_key; /* (i << 32) | j of the lost contact with the smallest key */
    long long bad_position;
    /* the largest squared displacement since the last build (m^2; +inf for
     * a non-finite position) */
    double maxd2;
    /* the neighbour build: occupied cells, the new list's slot count */
    long long ncells, m_new;
    /* cumulative bookkeeping (J) and counters */
    double e_formed, e_broken, e_inel_s, e_inel_r, e_inel_t, e_damp;
    long long t_created, t_deleted, t_inel_s, t_inel_r, t_inel_t, t_contacts;
} gstat;

/* What every kernel reads: sizes, constants and device pointers, passed by
 * value at each launch (well below the 4 KiB of kernel parameters). */
typedef struct gdev {
    int64_t n, m, m_old, ncells, step;
    int64_t ss, o_ss; /* component strides of the per-slot 3-vectors, current and old list */
    int nm, pointers, torque, creation, nbook;
    int ch_damp, ch_s, ch_r, ch_t; /* packed channel of each booking, or -1 */
    double dt, hdt, dt_book, inv_edge;
    double inv_mass[DUST_MAX_MATERIALS], inv_inertia[DUST_MAX_MATERIALS];
    const pair_kernel *pk;
    /* particles */
    double *x, *v, *w, *f, *t, *x_ref, *d2;
    const uint8_t *mat;
    /* the current list */
    int32_t *start, *si, *sj, *rev_start, *rev_slot;
    uint8_t *inc;
    double *sq, *ni, *nj, *phi, *ncp, *fdp, *sf, *sti, *stj;
    double *book; /* nbook channels of m doubles, channel-major */
    /* the previous list during a rebuild */
    const int32_t *o_start, *o_sj;
    const uint8_t *o_inc;
    const double *o_sq, *o_ni, *o_nj, *o_phi, *o_ncp, *o_fdp;
    int64_t o_n_contact_slots;
    /* neighbour-build scratch */
    uint64_t *key, *skey, *ukey;
    int32_t *ord_in, *order, *head, *cellpos, *ufirst, *count;
    uint64_t *rkey, *rskey;
    int32_t *rval, *rsval;
    /* reductions: input, output, length per channel, channels */
    const double *red_in;
    double *red_out;
    int64_t red_len, red_out_len;
    int red_channels;
    double *sums; /* the step's booked sums, nbook doubles */
    gstat *st;
} gdev;

/* One list generation on the device (capacity in slots).  Per-slot
 * 3-vectors are stored by component as on the CPU (engine/layout.h):
 * component c of slot k at [c * stride + k], stride = cap + 1. */
typedef struct glist {
    int64_t cap, stride;
    int32_t *start, *si, *sj, *rev_slot;
    uint8_t *inc;
    double *sq, *ni, *nj, *phi, *ncp, *fdp, *sf, *sti, *stj;
} glist;

struct gpu_sim {
    gdev d;
    unsigned flags;
    int jkr;
    int contact_kernel; /* index into the table of contact passes */
    double half_skin2;
    int64_t n_builds;        /* neighbour-list builds, CPU's and the device's */
    glist cur, old;
    int64_t cap_n; /* particle capacity of the scratch */
    int64_t cap_red;
    double *red_a, *red_b;
    double *pk_dev;
    gstat host; /* the last copy read back */
    void *sort_tmp;
    size_t sort_tmp_bytes;
};

/* The device kernels (kernels.inc); below them, the host side that launches them. */
#include "engine/gpu/kernels.inc"

/* ------------------------------------------------------------ host side */

#define GPU_ERR(...)                                                                                             \
    do {                                                                                                         \
        if (err && errlen)                                                                                       \
            snprintf(err, errlen, __VA_ARGS__);                                                                  \
    } while (0)

static void glist_free(glist *l)
{
    dev_free(l->start);
    dev_free(l->si);
    dev_free(l->sj);
    dev_free(l->rev_slot);
    dev_free(l->inc);
    dev_free(l->sq);
    dev_free(l->ni);
    dev_free(l->nj);
    dev_free(l->phi);
    dev_free(l->ncp);
    dev_free(l->fdp);
    dev_free(l->sf);
    dev_free(l->sti);
    dev_free(l->stj);
    memset(l, 0, sizeof *l);
}

/* Allocates a list of capacity cap slots for n particles, with the arrays
 * the effects need (as nlist.c). */
static int glist_alloc(glist *l, int64_t n, int64_t cap, unsigned flags, int jkr)
{
    memset(l, 0, sizeof *l);
    size_t c = (size_t)cap + 1, d8 = sizeof(double);
    int bad = dev_alloc((void **)&l->start, ((size_t)n + 1) * sizeof(int32_t)) ||
              dev_alloc((void **)&l->si, c * sizeof(int32_t)) || dev_alloc((void **)&l->sj, c * sizeof(int32_t)) ||
              dev_alloc((void **)&l->rev_slot, c * sizeof(int32_t)) || dev_alloc((void **)&l->inc, c) ||
              dev_alloc((void **)&l->sf, 3 * c * d8);
    if (!bad && jkr)
        bad = dev_alloc((void **)&l->sq, c * d8);
    if (!bad && (flags & EFFECT_NEEDS_POINTERS))
        bad = dev_alloc((void **)&l->ni, 3 * c * d8) || dev_alloc((void **)&l->nj, 3 * c * d8);
    if (!bad && (flags & EFFECT_NEEDS_TWIST))
        bad = dev_alloc((void **)&l->phi, c * d8) || dev_alloc((void **)&l->ncp, 3 * c * d8);
    if (!bad && (flags & EFFECT_NEEDS_FORCE_HISTORY))
        bad = dev_alloc((void **)&l->fdp, c * d8);
    if (!bad && (flags & EFFECT_TORQUE))
        bad = dev_alloc((void **)&l->sti, 3 * c * d8) || dev_alloc((void **)&l->stj, 3 * c * d8);
    if (bad) {
        glist_free(l);
        return -1;
    }
    l->cap = cap;
    l->stride = cap + 1;
    return 0;
}

/* Points the kernels' view at the current and the old list. */
static void gpu_bind_lists(gpu_sim *g)
{
    gdev *d = &g->d;
    glist *c = &g->cur, *o = &g->old;
    d->ss = c->stride;
    d->o_ss = o->stride;
    d->start = c->start;
    d->si = c->si;
    d->sj = c->sj;
    d->rev_slot = c->rev_slot;
    d->inc = c->inc;
    d->sq = c->sq;
    d->ni = c->ni;
    d->nj = c->nj;
    d->phi = c->phi;
    d->ncp = c->ncp;
    d->fdp = c->fdp;
    d->sf = c->sf;
    d->sti = c->sti;
    d->stj = c->stj;
    d->o_start = o->start;
    d->o_sj = o->sj;
    d->o_inc = o->inc;
    d->o_sq = o->sq;
    d->o_ni = o->ni;
    d->o_nj = o->nj;
    d->o_phi = o->phi;
    d->o_ncp = o->ncp;
    d->o_fdp = o->fdp;
}

/* Scratch sized for n particles and m slots: bookings, reductions, the
 * reverse-index sort. */
static int gpu_ensure_slot_scratch(gpu_sim *g, int64_t m)
{
    gdev *d = &g->d;
    int64_t mm = m + 1;
    if (mm <= g->cap_red)
        return 0;
    int64_t cap = mm + mm / 4 + 1024;
    dev_free(d->book);
    dev_free(g->red_a);
    dev_free(g->red_b);
    dev_free(d->rkey);
    dev_free(d->rskey);
    dev_free(d->rval);
    dev_free(d->rsval);
    d->book = NULL;
    g->red_a = g->red_b = NULL;
    d->rkey = d->rskey = NULL;
    d->rval = d->rsval = NULL;
    int64_t lvl1 = (cap + GPU_CHUNK - 1) / GPU_CHUNK + 1;
    if (dev_alloc((void **)&d->book, (size_t)(CH_MAX * cap) * sizeof(double)) ||
        dev_alloc((void **)&g->red_a, (size_t)(CH_MAX * lvl1) * sizeof(double)) ||
        dev_alloc((void **)&g->red_b, (size_t)(CH_MAX * lvl1) * sizeof(double)) ||
        dev_alloc((void **)&d->rkey, (size_t)cap * sizeof(uint64_t)) ||
        dev_alloc((void **)&d->rskey, (size_t)cap * sizeof(uint64_t)) ||
        dev_alloc((void **)&d->rval, (size_t)cap * sizeof(int32_t)) ||
        dev_alloc((void **)&d->rsval, (size_t)cap * sizeof(int32_t)))
        return -1;
    g->cap_red = cap;
    return 0;
}

/* The step's booked sums into g->d.sums (k_book_blocks, k_book_total). */
static void gpu_book_sums(gpu_sim *g)
{
    gdev *d = &g->d;
    d->red_in = d->book;
    d->red_out = g->red_a;
    d->red_len = d->m;
    d->red_out_len = (d->m + SIM_BLOCK - 1) / SIM_BLOCK;
    d->red_channels = d->nbook - 1;
    if (d->red_out_len > 0)
        GPU_LAUNCH(g, k_book_blocks, d->red_out_len * d->red_channels);
    GPU_LAUNCH(g, k_book_total, d->red_channels);
}

/* The largest squared displacement, into st->maxd2. */
static void gpu_reduce_max(gpu_sim *g)
{
    gdev *d = &g->d;
    const double *src = d->d2;
    double *bufs[2] = {g->red_a, g->red_b};
    int which = 0;
    int64_t len = d->n;
    for (;;) {
        int64_t out_len = (len + GPU_CHUNK - 1) / GPU_CHUNK;
        d->red_in = src;
        d->red_out = bufs[which];
        d->red_len = len;
        d->red_out_len = out_len;
        GPU_LAUNCH(g, k_reduce_max, out_len);
        src = bufs[which];
        which ^= 1;
        len = out_len;
        if (out_len == 1)
            break;
    }
    d->red_out = (double *)src;
    GPU_LAUNCH(g, k_store_max, 1);
}

static int gpu_read_stat(gpu_sim *g, char *err, size_t errlen)
{
    if (dev_sync(g) || dev_d2h(&g->host, g->d.st, sizeof g->host)) {
        GPU_ERR("device error: %s", dev_error());
        return -1;
    }
    return 0;
}

/* Rebuilds the neighbour list on the device from the current positions and
 * moves the contact history (nlist.c, on the device). */
static dust_status gpu_rebuild(gpu_sim *g, char *err, size_t errlen)
{
    gdev *d = &g->d;
    int64_t n = d->n, m = 0;
    GPU_LAUNCH(g, k_cell_keys, n);
    if (dev_sort_pairs(g, d->key, d->skey, d->ord_in, d->order, n, 3 * GPU_KEY_BITS))
        goto dev_fail;
    GPU_LAUNCH(g, k_cell_heads, n);
    if (dev_scan(g, d->head, d->cellpos, n))
        goto dev_fail;
    GPU_LAUNCH(g, k_cell_table, n);
    if (gpu_read_stat(g, err, errlen))
        return DUST_EINTERNAL;
    if (g->host.bad_position) {
        GPU_ERR("a particle position is non-finite or beyond the cell range at step %lld", (long long)d->step);
        return DUST_ENONFINITE;
    }
    d->ncells = g->host.ncells;
    GPU_LAUNCH(g, k_count, n);
    /* the new list goes into `old`'s storage after a swap: cur becomes old */
    {
        glist t = g->old;
        g->old = g->cur;
        g->cur = t;
    }
    /* the starts are needed before the capacity is known: use the old
     * list's start array of the spare generation if it exists, else allocate */
    if (!g->cur.start && dev_alloc((void **)&g->cur.start, ((size_t)n + 1) * sizeof(int32_t)))
        goto oom;
    if (dev_scan(g, d->count, g->cur.start, n))
        goto dev_fail;
    d->start = g->cur.start;
    GPU_LAUNCH(g, k_slot_total, 1);
    if (gpu_read_stat(g, err, errlen))
        return DUST_EINTERNAL;
    m = g->host.m_new;
    if (m > (int64_t)INT32_MAX - 1) {
        GPU_ERR("neighbour list too large (%lld pairs)", (long long)m);
        return DUST_ENOMEM;
    }
    if (m > g->cur.cap) {
        int32_t *keep = g->cur.start;
        g->cur.start = NULL;
        glist_free(&g->cur);
        glist nl;
        if (glist_alloc(&nl, n, m + m / 4 + 1024, g->flags, g->jkr)) {
            dev_free(keep);
            goto oom;
        }
        dev_free(nl.start);
        nl.start = keep;
        g->cur = nl;
    }
    if (gpu_ensure_slot_scratch(g, m))
        goto oom;
    gpu_bind_lists(g);
    d->m_old = d->m;
    d->m = m;
    GPU_LAUNCH(g, k_fill, n);
    GPU_LAUNCH(g, k_rev_keys, m);
    if (dev_sort_pairs(g, d->rkey, d->rskey, d->rval, g->cur.rev_slot, m, 32))
        goto dev_fail;
    GPU_LAUNCH(g, k_rev_start, n + 1);
    GPU_LAUNCH(g, k_copy_xref, n);
    if (gpu_read_stat(g, err, errlen))
        return DUST_EINTERNAL;
    if (g->host.lost_key != GPU_NO_SLOT) {
        long long key = g->host.lost_key;
        GPU_ERR("contact (%lld, %lld) moved beyond its breaking distance plus the skin within one step at "
                "step %lld: the time step is too large for these velocities",
                key >> 32, key & 0xffffffffLL, (long long)d->step);
        return DUST_ESTABILITY;
    }
    d->o_start = NULL; /* the old list is spare storage from now on */
    return DUST_OK;
dev_fail:
    GPU_ERR("device error in the neighbour build: %s", dev_error());
    return DUST_EINTERNAL;
oom:
    GPU_ERR("out of device memory for the neighbour list of %lld particles", (long long)n);
    return DUST_ENOMEM;
}

/* Uploads an array of `count` items of `size` bytes when both exist. */
static int gpu_put(void *dst, const void *src, size_t bytes)
{
    if (!dst || !src || bytes == 0)
        return 0;
    return dev_h2d(dst, src, bytes);
}

static int gpu_get(void *dst, const void *src, size_t bytes)
{
    if (!dst || !src || bytes == 0)
        return 0;
    return dev_d2h(dst, src, bytes);
}

/* A per-slot 3-vector array of m slots, component by component, between a
 * host array of stride hs and a device array of stride ds. */
static int gpu_put3(double *dev, size_t ds, const double *host, size_t hs, size_t m)
{
    int bad = 0;
    for (size_t c = 0; c < 3 && dev && host && !bad; c++)
        bad = gpu_put(dev + c * ds, host + c * hs, m * sizeof(double));
    return bad;
}

static int gpu_get3(double *host, size_t hs, const double *dev, size_t ds, size_t m)
{
    int bad = 0;
    for (size_t c = 0; c < 3 && dev && host && !bad; c++)
        bad = gpu_get(host + c * hs, dev + c * ds, m * sizeof(double));
    return bad;
}

static void gpu_free_all(gpu_sim *g)
{
    gdev *d = &g->d;
    glist_free(&g->cur);
    glist_free(&g->old);
    dev_free(d->x);
    dev_free(d->v);
    dev_free(d->w);
    dev_free(d->f);
    dev_free(d->t);
    dev_free(d->x_ref);
    dev_free(d->d2);
    dev_free((void *)d->mat);
    dev_free(d->rev_start);
    dev_free(d->key);
    dev_free(d->skey);
    dev_free(d->ukey);
    dev_free(d->ord_in);
    dev_free(d->order);
    dev_free(d->head);
    dev_free(d->cellpos);
    dev_free(d->ufirst);
    dev_free(d->count);
    dev_free(d->rkey);
    dev_free(d->rskey);
    dev_free(d->rval);
    dev_free(d->rsval);
    dev_free(d->book);
    dev_free(g->red_a);
    dev_free(g->red_b);
    dev_free(d->sums);
    dev_free(d->st);
    dev_free((void *)d->pk);
    dev_free(g->sort_tmp);
}

dust_status GPU_SYM(sim_upload)(gpu_sim *g, const struct dust_sim *s, char *err, size_t errlen)
{
    gdev *d = &g->d;
    int64_t n = (int64_t)s->n, m = (int64_t)s->n_slots;
    size_t n3 = 3 * (size_t)n * sizeof(double);
    size_t c1 = (size_t)m, d8 = sizeof(double), ds, hs; /* the strides, device and host */
    if (!g->cur.start || m > g->cur.cap) {
        glist_free(&g->cur);
        if (glist_alloc(&g->cur, n, m + m / 4 + 1024, g->flags, g->jkr))
            goto oom;
    }
    if (gpu_ensure_slot_scratch(g, m))
        goto oom;
    gpu_bind_lists(g);
    d->m = m;
    d->o_start = NULL;
    d->step = s->step;
    ds = (size_t)g->cur.stride;
    hs = s->stride;
    if (gpu_put(d->x, s->x, n3) || gpu_put(d->v, s->v, n3) || gpu_put(d->w, s->w, n3) || gpu_put(d->f, s->f, n3) ||
        gpu_put(d->t, s->t, n3) || gpu_put(d->x_ref, s->x_ref, n3) || gpu_put((void *)d->mat, s->mat, (size_t)n) ||
        gpu_put(g->cur.start, s->slot_start, ((size_t)n + 1) * sizeof(int32_t)) ||
        gpu_put(g->cur.si, s->slot_i, c1 * sizeof(int32_t)) || gpu_put(g->cur.sj, s->slot_j, c1 * sizeof(int32_t)) ||
        gpu_put(g->cur.inc, s->in_contact, c1) || gpu_put(g->cur.sq, s->sq, c1 * d8) ||
        gpu_put3(g->cur.ni, ds, s->ni, hs, c1) || gpu_put3(g->cur.nj, ds, s->nj, hs, c1) ||
        gpu_put(g->cur.phi, s->phi, c1 * d8) || gpu_put3(g->cur.ncp, ds, s->ncp, hs, c1) ||
        gpu_put(g->cur.fdp, s->fdp, c1 * d8) || gpu_put3(g->cur.sf, ds, s->sf, hs, c1) ||
        gpu_put3(g->cur.sti, ds, s->sti, hs, c1) || gpu_put3(g->cur.stj, ds, s->stj, hs, c1) ||
        gpu_put(d->rev_start, s->rev_start, ((size_t)n + 1) * sizeof(int32_t)) ||
        gpu_put(g->cur.rev_slot, s->rev_slot, c1 * sizeof(int32_t)))
        goto dev_fail;
    memset(&g->host, 0, sizeof g->host);
    g->host.bad_slot = GPU_NO_SLOT;
    g->host.bad_slot_step = GPU_NO_SLOT;
    g->host.nonfinite_step = GPU_NO_SLOT;
    g->host.lost_key = GPU_NO_SLOT;
    g->host.e_formed = s->e_formed;
    g->host.e_broken = s->e_broken;
    g->host.e_inel_s = s->e_inel_s;
    g->host.e_inel_r = s->e_inel_r;
    g->host.e_inel_t = s->e_inel_t;
    g->host.e_damp = s->e_damp;
    g->host.t_created = s->cnt.created;
    g->host.t_deleted = s->cnt.deleted;
    g->host.t_inel_s = s->cnt.inel_sliding;
    g->host.t_inel_r = s->cnt.inel_rolling;
    g->host.t_inel_t = s->cnt.inel_twisting;
    g->host.t_contacts = s->cnt.contacts;
    if (dev_h2d(d->st, &g->host, sizeof g->host) || dev_sync(g))
        goto dev_fail;
    g->n_builds = s->cnt.nlist_builds;
    return DUST_OK;
oom:
    GPU_ERR("out of device memory for %lld particles and %lld neighbour slots", (long long)n, (long long)m);
    return DUST_ENOMEM;
dev_fail:
    GPU_ERR("device error while uploading the state: %s", dev_error());
    return DUST_EINTERNAL;
}

dust_status GPU_SYM(sim_new)(gpu_sim **out, const struct dust_sim *s, char *err, size_t errlen)
{
    *out = NULL;
    gpu_sim *g = (gpu_sim *)calloc(1, sizeof *g);
    if (!g)
        return DUST_ENOMEM;
    gdev *d = &g->d;
    int64_t n = (int64_t)s->n;
    d->n = n;
    d->nm = s->n_materials;
    g->flags = s->flags;
    g->jkr = s->id_normal == NORMAL_JKR;
    d->pointers = (s->flags & EFFECT_NEEDS_POINTERS) != 0;
    d->torque = (s->flags & EFFECT_TORQUE) != 0;
    d->creation = (int)s->creation;
    d->dt = s->dt;
    d->hdt = 0.5 * s->dt;
    d->dt_book = s->dt;
    for (int a = 0; a < s->n_materials; a++) {
        d->inv_mass[a] = s->inv_mass[a];
        d->inv_inertia[a] = s->inv_inertia[a];
    }
    double edge2 = 0.0;
    for (int a = 0; a < d->nm * d->nm; a++)
        if (s->pk[a].cut2 > edge2)
            edge2 = s->pk[a].cut2;
    d->inv_edge = 1.0 / sqrt(edge2);
    g->half_skin2 = 0.25 * s->skin * s->skin;
    /* packed booking channels */
    int ch = CH_BROKEN + 1;
    d->ch_damp = s->id_damping != DAMPING_NONE ? ch++ : -1;
    d->ch_s = s->id_sliding != TANGENTIAL_NONE ? ch++ : -1;
    d->ch_r = s->id_rolling != TANGENTIAL_NONE ? ch++ : -1;
    d->ch_t = s->id_twisting != TANGENTIAL_NONE ? ch++ : -1;
    d->nbook = ch;
    g->contact_kernel =
        (((s->id_normal * DAMPING_COUNT + s->id_damping) * 2 + s->id_sliding) * 2 + s->id_rolling) * 2 + s->id_twisting;
    size_t n1 = (size_t)n + 1, n3 = 3 * (size_t)n * sizeof(double);
    size_t pkb = (size_t)(d->nm * d->nm) * sizeof(pair_kernel);
    int bad = dev_alloc((void **)&d->x, n3) || dev_alloc((void **)&d->v, n3) || dev_alloc((void **)&d->w, n3) ||
              dev_alloc((void **)&d->f, n3) || dev_alloc((void **)&d->t, n3) || dev_alloc((void **)&d->x_ref, n3) ||
              dev_alloc((void **)&d->d2, n1 * sizeof(double)) || dev_alloc((void **)&d->mat, n1) ||
              dev_alloc((void **)&d->rev_start, (n1 + 1) * sizeof(int32_t)) ||
              dev_alloc((void **)&d->key, n1 * sizeof(uint64_t)) || dev_alloc((void **)&d->skey, n1 * sizeof(uint64_t)) ||
              dev_alloc((void **)&d->ukey, n1 * sizeof(uint64_t)) || dev_alloc((void **)&d->ord_in, n1 * sizeof(int32_t)) ||
              dev_alloc((void **)&d->order, n1 * sizeof(int32_t)) || dev_alloc((void **)&d->head, n1 * sizeof(int32_t)) ||
              dev_alloc((void **)&d->cellpos, n1 * sizeof(int32_t)) ||
              dev_alloc((void **)&d->ufirst, (n1 + 1) * sizeof(int32_t)) ||
              dev_alloc((void **)&d->count, n1 * sizeof(int32_t)) ||
              dev_alloc((void **)&d->sums, CH_MAX * sizeof(double)) || dev_alloc((void **)&d->st, sizeof(gstat)) ||
              dev_alloc((void **)&d->pk, pkb);
    if (bad) {
        gpu_free_all(g);
        free(g);
        GPU_ERR("out of device memory for %lld particles", (long long)n);
        return DUST_ENOMEM;
    }
    if (dev_h2d((void *)d->pk, s->pk, pkb)) {
        GPU_ERR("device error: %s", dev_error());
        gpu_free_all(g);
        free(g);
        return DUST_EINTERNAL;
    }
    dust_status st = GPU_SYM(sim_upload)(g, s, err, errlen);
    if (st) {
        gpu_free_all(g);
        free(g);
        return st;
    }
    *out = g;
    return DUST_OK;
}

void GPU_SYM(sim_destroy)(gpu_sim **gp)
{
    if (!gp || !*gp)
        return;
    gpu_free_all(*gp);
    free(*gp);
    *gp = NULL;
}

/* The sticky errors of the last copy read back, as the CPU engine reports
 * them (sim.c, engine/contact_pass.c). */
static dust_status gpu_check_errors(gpu_sim *g, char *err, size_t errlen)
{
    const gstat *h = &g->host;
    if (h->bad_slot != GPU_NO_SLOT) {
        int32_t ij[2] = {-1, -1};
        if (dev_d2h(&ij[0], &g->cur.si[h->bad_slot], sizeof(int32_t)) ||
            dev_d2h(&ij[1], &g->cur.sj[h->bad_slot], sizeof(int32_t)))
            ij[0] = ij[1] = -1;
        GPU_ERR("particles %d and %d have (nearly) coincident centres at step %lld", ij[0], ij[1], h->bad_slot_step);
        return DUST_ECOINCIDENT;
    }
    if (h->nonfinite_step != GPU_NO_SLOT) {
        GPU_ERR("non-finite force or velocity at step %lld", h->nonfinite_step);
        return DUST_ENONFINITE;
    }
    return DUST_OK;
}

dust_status GPU_SYM(sim_step)(gpu_sim *g, int64_t nsteps, char *err, size_t errlen)
{
    gdev *d = &g->d;
    gpu_pass_launcher pass = gpu_passes[g->contact_kernel];
    for (int64_t it = 0; it < nsteps; it++) {
        d->dt_book = d->dt;
        GPU_LAUNCH(g, k_kick_drift, d->n);
        gpu_reduce_max(g);
        if (gpu_read_stat(g, err, errlen))
            return DUST_EINTERNAL;
        gstat *h = &g->host;
        dust_status st = gpu_check_errors(g, err, errlen);
        if (st)
            return st;
        if (!(h->maxd2 < INFINITY)) {
            GPU_ERR("non-finite position or velocity at step %lld", (long long)d->step + 1);
            return DUST_ENONFINITE;
        }
        if (h->maxd2 > g->half_skin2) {
            if ((st = gpu_rebuild(g, err, errlen)))
                return st;
            g->n_builds++;
        }
        pass(g);
        gpu_book_sums(g);
        GPU_LAUNCH(g, k_accumulate, 1);
        GPU_LAUNCH(g, k_gather, d->n);
        d->step++;
    }
    if (gpu_read_stat(g, err, errlen))
        return DUST_EINTERNAL;
    return gpu_check_errors(g, err, errlen);
}

/* Resizes a mirror array to count items of size bytes (NULL stays NULL:
 * the mirror has only the arrays its effects need). */
static int mirror_resize(void **p, size_t bytes)
{
    if (!*p)
        return 0;
    void *q = realloc(*p, bytes ? bytes : 1);
    if (!q)
        return -1;
    *p = q;
    return 0;
}

dust_status GPU_SYM(sim_download)(gpu_sim *g, struct dust_sim *s, char *err, size_t errlen)
{
    gdev *d = &g->d;
    if (gpu_read_stat(g, err, errlen))
        return DUST_EINTERNAL;
    int64_t n = d->n, m = d->m;
    size_t d8 = sizeof(double);
    if ((size_t)m != s->n_slots) {
        /* the layout of nlist.c: a stride above m, a multiple of 8 doubles */
        size_t c = ((size_t)m + 8) & ~(size_t)7;
        if (mirror_resize((void **)&s->slot_i, c * sizeof(int32_t)) ||
            mirror_resize((void **)&s->slot_j, c * sizeof(int32_t)) || mirror_resize((void **)&s->in_contact, c) ||
            mirror_resize((void **)&s->sq, c * d8) || mirror_resize((void **)&s->ni, 3 * c * d8) ||
            mirror_resize((void **)&s->nj, 3 * c * d8) || mirror_resize((void **)&s->phi, c * d8) ||
            mirror_resize((void **)&s->ncp, 3 * c * d8) || mirror_resize((void **)&s->fdp, c * d8) ||
            mirror_resize((void **)&s->sf, 3 * c * d8) || mirror_resize((void **)&s->sti, 3 * c * d8) ||
            mirror_resize((void **)&s->stj, 3 * c * d8) || mirror_resize((void **)&s->rev_slot, c * sizeof(int32_t))) {
            GPU_ERR("out of host memory for the mirror of %lld neighbour slots", (long long)m);
            return DUST_ENOMEM;
        }
        size_t nb = ((size_t)m + SIM_BLOCK - 1) / SIM_BLOCK + 1;
        if (nb > s->cap_blocks) {
            block_acc *b = (block_acc *)realloc(s->blocks, nb * sizeof *b);
            if (!b) {
                GPU_ERR("out of host memory for the mirror of %lld neighbour slots", (long long)m);
                return DUST_ENOMEM;
            }
            s->blocks = b;
            s->cap_blocks = nb;
        }
        s->n_slots = (size_t)m;
        s->stride = c;
    }
    size_t n3 = 3 * (size_t)n * d8, c1 = (size_t)m;
    const size_t ds = (size_t)g->cur.stride, hs = s->stride;
    if (gpu_get(s->x, d->x, n3) || gpu_get(s->v, d->v, n3) || gpu_get(s->w, d->w, n3) || gpu_get(s->f, d->f, n3) ||
        gpu_get(s->t, d->t, n3) || gpu_get(s->x_ref, d->x_ref, n3) ||
        gpu_get(s->slot_start, g->cur.start, ((size_t)n + 1) * sizeof(int32_t)) ||
        gpu_get(s->slot_i, g->cur.si, c1 * sizeof(int32_t)) || gpu_get(s->slot_j, g->cur.sj, c1 * sizeof(int32_t)) ||
        gpu_get(s->in_contact, g->cur.inc, c1) || gpu_get(s->sq, g->cur.sq, c1 * d8) ||
        gpu_get3(s->ni, hs, g->cur.ni, ds, c1) || gpu_get3(s->nj, hs, g->cur.nj, ds, c1) ||
        gpu_get(s->phi, g->cur.phi, c1 * d8) || gpu_get3(s->ncp, hs, g->cur.ncp, ds, c1) ||
        gpu_get(s->fdp, g->cur.fdp, c1 * d8) || gpu_get3(s->sf, hs, g->cur.sf, ds, c1) ||
        gpu_get3(s->sti, hs, g->cur.sti, ds, c1) || gpu_get3(s->stj, hs, g->cur.stj, ds, c1) ||
        gpu_get(s->rev_start, d->rev_start, ((size_t)n + 1) * sizeof(int32_t)) ||
        gpu_get(s->rev_slot, g->cur.rev_slot, c1 * sizeof(int32_t))) {
        GPU_ERR("device error while reading the state back: %s", dev_error());
        return DUST_EINTERNAL;
    }
    const gstat *h = &g->host;
    s->step = d->step;
    s->time = (double)s->step * s->dt;
    s->e_formed = h->e_formed;
    s->e_broken = h->e_broken;
    s->e_inel_s = h->e_inel_s;
    s->e_inel_r = h->e_inel_r;
    s->e_inel_t = h->e_inel_t;
    s->e_damp = h->e_damp;
    s->cnt.created = h->t_created;
    s->cnt.deleted = h->t_deleted;
    s->cnt.inel_sliding = h->t_inel_s;
    s->cnt.inel_rolling = h->t_inel_r;
    s->cnt.inel_twisting = h->t_inel_t;
    s->cnt.contacts = h->t_contacts;
    s->cnt.nlist_builds = g->n_builds;
    return DUST_OK;
}

int64_t GPU_SYM(sim_steps)(const gpu_sim *g) { return g->d.step; }

void GPU_SYM(sim_counters)(const gpu_sim *g, dust_counters *c)
{
    const gstat *h = &g->host; /* read back at every step: no transfer here */
    c->contacts = h->t_contacts;
    c->created = h->t_created;
    c->deleted = h->t_deleted;
    c->inel_sliding = h->t_inel_s;
    c->inel_rolling = h->t_inel_r;
    c->inel_twisting = h->t_inel_t;
    c->nlist_builds = g->n_builds;
}

void GPU_SYM(sim_booked)(const gpu_sim *g, dust_energy *e)
{
    const gstat *h = &g->host; /* read back at every step: no transfer here */
    memset(e, 0, sizeof *e);
    e->formed = h->e_formed;
    e->broken = h->e_broken;
    e->inel_sliding = h->e_inel_s;
    e->inel_rolling = h->e_inel_r;
    e->inel_twisting = h->e_inel_t;
    e->damping = h->e_damp;
}
