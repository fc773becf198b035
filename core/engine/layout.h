/*
 * layout.h -- the layout of a simulation, struct dust_sim (private to
 * core/engine/: sim, contact_pass, nlist, state, diagnostics and gpu/ read
 * it; nothing outside the engine may include it, tests/unit/test_throttle.c
 * aside).  Room core/engine/ (LAYERS) includes core/ and core/effects/ and,
 * of gpu/, only gpu.h; engine/gpu/ includes of the engine only this file.  The engine's functions are declared by sim.h and nlist.h.
 *
 * Particles: structure of arrays, one array per quantity, each element a
 * packed 3-vector (x[3i+0..2]).  A particle's index is its id and never
 * changes.  Per-particle constants come from its material index.
 *
 * Contacts live in the slots of a half neighbour list (CSR by the lower
 * index i): slot k holds the pair (slot_i[k], slot_j[k]) with i < j, slots of
 * one i sorted by j, so the slot order is the canonical contact order
 * (sorted by i, then j).  The list holds every pair within
 *     r_i + r_j + delta_c + skin
 * of each other at build time; it is rebuilt when some particle has moved
 * more than skin/2 since, so between builds it contains every existing
 * contact (which breaks beyond r_i + r_j + delta_c) and every pair that can
 * come within touching distance.  A slot is in one of two states: no contact
 * (no force, no stored history) or contact.  History arrays (JKR warm start,
 * pointers, twist) exist only for the effects that need them (effect.h
 * flags).  On a rebuild the history of existing contacts moves to their new
 * slots by a merge of the two sorted lists.
 *
 * Per-slot 3-vectors (pointers, previous normal, force and torques) are
 * stored by component, a structure of arrays: component c of slot k is
 * a[c * stride + k] (slot_load3/slot_store3), so the contact pass reads and
 * writes each component of consecutive slots with unit stride.
 *
 * Forces: the contact pass can write each slot's force on i and torques on
 * i and j into per-slot outputs; the particle pass then gathers, for each
 * particle, the slots where it is j (reverse index, in slot order) and then
 * its own slots (as i) in order -- that is, all of its slots in slot order.
 * In most steps the contact pass instead adds the outputs into the
 * particles' sums directly, slot by slot in slot order (CP_ADD below, one
 * thread; on a team CP_SPLIT, by domains, with only the particles on a
 * domain's boundary gathered): the same additions in the same order.  Every
 * sum has a fixed order, independent of the thread count: results are
 * bitwise identical for any thread count.
 * Scalar sums over contacts (booked energies, counters) go through fixed
 * blocks of SIM_BLOCK slots, summed serially in block order.
 */
#ifndef DUST_ENGINE_LAYOUT_H
#define DUST_ENGINE_LAYOUT_H
#include "dust.h"
#include "effects/effect.h"
#include "hostdev.h"
#include "engine/isa.h"
#include "engine/pool.h"

#define SIM_BLOCK 1024

/* Particle passes (half kicks, drift, gather, cell keys) run in chunks of
 * this many particles; a chunk is the unit a thread claims (pool.h). */
#define SIM_PARTICLE_CHUNK 1024

/* Modes of a particle pass (sim.c): PASS_GATHER sums each particle's slot
 * forces and torques into f and t; PASS_CLOSE closes a step with the half
 * kick by them; PASS_OPEN opens the next one: half kick, drift, this step's
 * rotation matrix, the displacement since the neighbour build; PASS_ZERO
 * zeroes f and t once read, for the next contact pass to add into. */
enum { PASS_GATHER = 1, PASS_CLOSE = 2, PASS_OPEN = 4, PASS_ZERO = 8 };
/* What a particle pass reports: a non-finite value after the closing kick
 * or after the drift; a particle moved more than skin/2 since the build. */
enum { PART_BAD_KICK = 1, PART_BAD_DRIFT = 2, PART_MOVED = 4 };

/* Where the contact pass puts each slot's force and torques: CP_STORE into
 * the per-slot outputs sf, sti, stj (read by the gather, and by
 * dust_sim_contact_info); CP_ADD straight into the particles' sums f and t,
 * slot by slot in slot order, which gives the gather's bits (its order:
 * engine/contact_pass.c) without writing and reading back the 72 bytes of
 * outputs per slot.  CP_ADD needs f and t zero before, and the slots in slot
 * order: one thread (sim.c, sweep_run). */
enum { CP_STORE = 1, CP_ADD = 2, CP_SPLIT = 4, CP_INLINE = 8 };
/* CP_SPLIT is CP_ADD for one domain of a team (sim.c, team_sweep_run): the
 * sums of the domain's interior particles are added to, and a slot with a
 * boundary particle (bnd) is stored for its gather.  CP_INLINE runs the
 * pass on the calling thread, not on the team. */

/* Below this many particles the passes run on one thread even when more are
 * configured: a step then takes tens of microseconds, less than the cost of
 * waking the team, and a loaded machine makes waiting threads far slower.
 * The result does not depend on it (blocks and gathers have a fixed order). */
#define SIM_PARALLEL_MIN 4096

/* Constants of one material pair as the kernels use them. */
typedef struct pair_kernel {
    double ri, rj, sumr, R;
    double touch2;       /* (r_i + r_j)^2: contact created below */
    double break_d;      /* r_i + r_j + delta_c: contact deleted above */
    double cut2;         /* neighbour-list cutoff squared */
    double delta0, inv_delta0, deltac, a0;
    double fc, fcdc;     /* F_c, F_c delta_c */
    double un_break;     /* U_N(-delta_c) */
    double ks, kr, kt, kr_R2;
    double s_crit, xi_crit, phit_crit;
    double c_damp;       /* viscous: kg/s; viscoelastic: Pa s (times a) */
} pair_kernel;

/* Per-block partial sums of the contact pass. */
typedef struct block_acc {
    double formed, broken, inel_s, inel_r, inel_t, damp;
    int64_t created, deleted, n_inel_s, n_inel_r, n_inel_t, contacts;
    int64_t bad_slot; /* first slot with coincident centres, or -1 */
} block_acc;


/* The throttle (sim.c): on a machine shared with other work a team can be
 * slower than one thread.  The step loop times itself in windows of steps,
 * and now and then runs a short probe in the other mode (the team or one
 * thread); it stays with the faster.  Results do not depend on it. */
typedef struct sim_throttle {
    int on;           /* adaptive (a pool exists and the caller did not fix the threads) */
    int home, cur;    /* the chosen mode and the running one: 1 team, 0 one thread */
    int steps;        /* steps in the current window */
    double sum;       /* their wall time, s */
    double ema[2];    /* seconds per step of each mode (0: not measured) */
    int probe;        /* windows left in a probe of the other mode */
    int since, period; /* windows since the last probe, and between probes */
    int warm;         /* windows still to run before the first measurement counts */
    int64_t solo_steps; /* steps it ran on one thread */
} sim_throttle;

struct dust_sim {
    /* configuration */
    dust_effects effects;
    unsigned flags;           /* union of effect flags */
    int id_normal, id_damping, id_sliding, id_rolling, id_twisting;
    int threads;
    int parallel;             /* threads > 1 and the system is large enough to gain */
    sim_pool *pool;           /* the team when parallel, else NULL (passes run inline) */
    sim_pool *team;           /* what the passes use: pool, or NULL while the throttle runs solo */
    sim_throttle thr;
    dust_creation creation;   /* contact creation scheme */
    double h, dt, t_c, skin;
    int n_materials;
    dust_material materials[DUST_MAX_MATERIALS];
    double mass[DUST_MAX_MATERIALS], inv_mass[DUST_MAX_MATERIALS];
    double inertia[DUST_MAX_MATERIALS], inv_inertia[DUST_MAX_MATERIALS];
    double radius[DUST_MAX_MATERIALS];
    pair_kernel pk[DUST_MAX_MATERIALS * DUST_MAX_MATERIALS];
    contact_pass_fn contact_pass;
    particle_range_fn particle_range; /* the particle passes at the same level */
    kernels_isa isa;          /* the compilation of the contact pass it runs (engine/isa.h) */

    /* clock */
    int64_t step;
    double time;

    /* particles (3n unless noted) */
    size_t n;
    double *x, *v, *w, *f, *t;
    double *x_ref;            /* positions at the last neighbour build */
    uint8_t *mat;             /* n */

    /* slots (half neighbour list, CSR by i) */
    size_t n_slots, cap_slots;
    size_t stride;            /* component stride of the per-slot 3-vectors (>= n_slots) */
    int32_t *slot_start;      /* n + 1 */
    int32_t *slot_i, *slot_j;
    uint8_t *in_contact;
    double *sq;               /* JKR: sqrt(a/a0) of the last step (Newton start) */
    double *ni, *nj;          /* pointers: 3 per slot */
    double *phi, *ncp;        /* twist angle; previous normal (3 per slot) */
    double *fdp;              /* damping force of the previous step (N) */
    double *sf, *sti, *stj;   /* outputs: force on i, torque on i, torque on j */
    int32_t *rev_start;       /* n + 1: slots in which particle p is j */
    int32_t *rev_slot;
    int64_t nlist_gen;        /* neighbour builds of this object (not part of the state) */

    /* a team's domains for adding slot outputs into the sums (sim.c,
     * team_sweep_run), valid while dom_gen == nlist_gen */
    int n_dom;                /* domains: the team's threads */
    int64_t dom_gen;
    size_t *dom_b, *dom_p;    /* n_dom + 1: first block and first particle of each */
    uint8_t *bnd;             /* n: 1 for a boundary particle (slots in two domains) */
    int32_t *bnd_list;        /* the boundary particles, ascending */
    size_t n_bnd;
    int *dom_flags;           /* PART_* of each task: n_dom domains, then the boundary groups */

    /* bookkeeping */
    block_acc *blocks;
    size_t cap_blocks;
    double e_formed, e_broken, e_inel_s, e_inel_r, e_inel_t, e_damp;
    dust_counters cnt;

    /* per-chunk results of the particle passes (SIM_PARTICLE_CHUNK each) */
    int *chunk_moved;         /* opening: a particle moved more than skin/2 since the build */
    int *chunk_bad;           /* non-finite value seen (bit 0 closing kick, bit 1 drift) */

    /* scratch for the neighbour build */
    int64_t *cell_key;        /* n */
    int32_t *cell_order;      /* n */

    /* the device engine (engine/gpu/gpu.h): with engine != CPU, this structure is
     * the host mirror of the device state */
    dust_engine engine;
    struct gpu_sim *gpu;
    int gpu_sync;             /* SIM_GPU_IN_SYNC, _DEVICE_NEWER or _HOST_NEWER */
    dust_status gpu_err;      /* a failed read-back, reported by the next step */
    char gpu_msg[256];
};

/* Component access of the per-slot 3-vectors (layout above). */
static inline DUST_HD void slot_load3(const double *a, size_t stride, size_t k, double out[3])
{
    out[0] = a[k];
    out[1] = a[stride + k];
    out[2] = a[2 * stride + k];
}
static inline DUST_HD void slot_store3(double *a, size_t stride, size_t k, const double v[3])
{
    a[k] = v[0];
    a[stride + k] = v[1];
    a[2 * stride + k] = v[2];
}

enum { SIM_GPU_IN_SYNC = 0, SIM_GPU_DEVICE_NEWER = 1, SIM_GPU_HOST_NEWER = 2 };

#endif
