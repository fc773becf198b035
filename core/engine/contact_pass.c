/*
 * contact_pass.c -- the contact pass of the CPU engine: steps 3-6 of the
 * time step (docs/model.md §11) for every neighbour slot, specialised at
 * compile time for each combination of effects, and compiled once per
 * instruction-set level (engine/isa.h).
 *
 * For a slot (i, j), with positions already drifted to step n+1 and the
 * particles' velocities and spins at the half step:
 *   3. pointers and twist angle (§4, §7)
 *   4. lifecycle: deletion beyond r_i + r_j + delta_c, creation below
 *      r_i + r_j, with their bookings (§3, §12)
 *   5. inelastic: twist clip and the exact sliding/rolling correction (§8)
 *   6. forces: JKR F_N, damping, sliding force, all torques; store n_c
 * The equations are the effect headers' (core/effects/).  What this pass
 * books and why: the trapezoid work of the inelastic corrections (§8), the
 * trapezoid damping work with the force of the last step kept per contact
 * (§9), and the sub-step creation impulse and its work, booked into E_form
 * (§10); docs/model.md derives each.
 *
 * contact_pass() is written once with the effect choices as parameters and
 * forced inline into one function per combination, so the compiler removes
 * every branch on an effect that is off: a scene that turns rolling off runs
 * code with no rolling in it.  Bookings go into the
 * partial sums of fixed blocks of SIM_BLOCK slots (engine/layout.h).
 *
 * Two paths, one result.  slot_update() is the whole of steps 3-6 for one
 * slot, every event included.  Most slots in most steps are an existing
 * contact that neither breaks nor clips; for them the pass runs short loops
 * over SUB slots at a time that the compiler vectorises (docs/performance.md):
 *   P1 geometry: d, 1/d, n_c; which slots are events (free pair, breaking,
 *      coincident centres);
 *   P2 the JKR root, Newton sweeps over the slots still iterating;
 *   P3 pointers, twist, the displacements of the inelastic check (a clip is
 *      an event), forces and torques; it writes the history only of slots
 *      that are not events;
 *   P4 in slot order: events through slot_update(), the others book their
 *      damping work and count.
 * Both paths leave a slot's force and torques in the sub-block's scratch;
 * the output stage then stores them into the per-slot outputs for the
 * gather (CP_STORE) or adds them, in slot order, into the particles' sums
 * (CP_ADD, one thread: engine/layout.h).
 * The loops use the same inline helpers in the same order as slot_update(),
 * with every quotient formed and then selected rather than branched around,
 * so a slot gets bitwise the same numbers on either path and at any vector
 * width (SSE2, AVX2, AVX-512: kernels_select in engine/isa.c, and
 * tests/unit/test_kernels.c, which compares every level with the scalar
 * reference).  Scenes with more than one material take the per-slot path
 * for every slot.  For sliding, the previous displacement the trapezoid
 * needs is recovered from the stored pointers and the previous normal,
 * itself recovered from the positions before the drift (x - dt v_half): no
 * storage, and only on the rare steps that clip.
 *
 * dt_book is dt in a normal step and 0 in the force evaluation at set-up
 * (no twist increment, no damping work booked for a step that did not
 * happen).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "effects/damping_viscoelastic.h"
#include "effects/damping_viscous.h"
#include "effects/inelastic_wada.h"
#include "effects/normal_jkr.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "effects/twisting_wada.h"
#include "engine/isa.h"
#include "engine/layout.h"
#include "vec3.h"

/* Centres closer than this fraction of r_i + r_j are treated as coincident:
 * the contact normal would be meaningless.  Physical overlaps stay far below
 * (0.14 r1 = 0.07 (r_i + r_j) at 100 m/s head-on for ice). */
#define COINCIDENT_FRACTION 1e-3

/* Slots per sub-block of the vector loops: their scratch (about 12 doubles a
 * slot) stays in the level-1 cache. */
#define SUB 128

/* The loops below carry no dependence from one slot to the next (each writes
 * only its own slot; what they read is not written in the pass). */
#if defined(__clang__)
#define VEC_LOOP _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define VEC_LOOP _Pragma("GCC ivdep")
#else
#define VEC_LOOP
#endif

/* ddelta/dt = -(v_i - v_j).n_c, m/s (positive when approaching). */
static inline double approach_rate(const double *v, size_t i, size_t j, const double nc[3])
{
    return -((v[3 * i] - v[3 * j]) * nc[0] + (v[3 * i + 1] - v[3 * j + 1]) * nc[1] +
             (v[3 * i + 2] - v[3 * j + 2]) * nc[2]);
}

/* Where within a page the scratch below starts.  The vector loops read and
 * write its arrays (SUB doubles, 1 kB each) at the same index as the
 * per-slot arrays, which start at (or 16 bytes past) a page boundary, and
 * whose 3-vector components lie whole pages apart (nlist.c).  A load whose
 * address matches that of an earlier store in bits 0-11 waits for the store
 * ("4K aliasing"): a scratch at the same place within a page as the arrays
 * made the pass up to a third slower, by where the stack happened to lie.
 * Half a kilobyte away, no index near the one being stored aliases. */
#define SCRATCH_PAGE_OFFSET 512u

/* The same holds for the registers the vector loops spill to the stack:
 * the block's worker runs in a frame moved to a fixed place within a page,
 * FRAME_PAGE_OFFSET bytes above a page boundary (a stack allocation of the
 * difference before the call), so its speed does not depend on where the
 * stack lies -- which before depended on the length of the program's path
 * and environment. */
#define FRAME_PAGE_OFFSET 2048u
#define FRAME_PAGE_ALIGN()                                                                                       \
    do {                                                                                                         \
        volatile unsigned char *pad_ =                                                                           \
            __builtin_alloca((((uintptr_t)__builtin_frame_address(0) - FRAME_PAGE_OFFSET) & 4095) + 16);         \
        pad_[0] = 0;                                                                                             \
    } while (0)

/* Scratch of one sub-block of SUB slots (below): what P1 and P2 hand to P3
 * and P4, and every slot's outputs -- the force on i (rows 0-2), the torque
 * on i (3-5) and the torque on j (6-8) -- until the block's output stage
 * stores or adds them. */
typedef struct sub_scratch {
    double d[SUB], inv_d[SUB], nc[3][SUB];
    double D[SUB], up[SUB], sq[SUB]; /* JKR: delta/delta_0, the root's bound, the iterate */
    double dw[SUB];                  /* damping work of the step */
    int64_t ev[SUB];                 /* 1: this slot goes through slot_update() */
    int64_t act[SUB];                /* JKR: still iterating */
    double out[9][SUB];              /* outputs, by component */
} sub_scratch;

/* No force, no torque from the slot whose outputs are column q of o. */
static inline void zero_outputs(double (*o)[SUB], size_t q, int torque)
{
    for (int c = 0; c < (torque ? 9 : 3); c++)
        o[c][q] = 0.0;
}

/* Steps 3-6 for slot k, every case: the reference of both paths. */
static inline __attribute__((always_inline)) void slot_update(struct dust_sim *s, double dt_book, size_t k,
                                                              block_acc *acc, double (*o)[SUB], size_t q,
                                                              const int NORMAL, const int DAMP, const int SLIDE,
                                                              const int ROLL, const int TWIST)
{
    const int PTR = SLIDE || ROLL;
    const int TORQUE = SLIDE || ROLL || TWIST;
    const size_t st = s->stride;
    const double *x = s->x, *v = s->v, *w = s->w;
    double *sq = s->sq, *ni_a = s->ni, *nj_a = s->nj, *phi_a = s->phi, *ncp_a = s->ncp, *fdp_a = s->fdp;
    block_acc A = *acc;
    const size_t i = (size_t)s->slot_i[k], j = (size_t)s->slot_j[k];
    const pair_kernel *pk = &s->pk[s->mat[i] * s->n_materials + s->mat[j]];
    double dx[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
    double d2 = v3_norm2(dx);
    int state = s->in_contact[k];
    if (!state && !(d2 < pk->touch2)) {
        zero_outputs(o, q, TORQUE);
        return;
    }
    double d = sqrt(d2);
    if (!(d > COINCIDENT_FRACTION * pk->sumr)) {
        if (acc->bad_slot < 0)
            acc->bad_slot = (int64_t)k;
        zero_outputs(o, q, TORQUE);
        return;
    }
    double inv_d = 1.0 / d;
    double nc[3] = {dx[0] * inv_d, dx[1] * inv_d, dx[2] * inv_d};
    double delta = pk->sumr - d;
    double ni[3] = {0, 0, 0}, nj[3] = {0, 0, 0}, phi = 0.0;
    double pi_[3] = {0, 0, 0}, pj_[3] = {0, 0, 0}; /* the previous step's (corrected) pointers */
    double sv[3] = {0, 0, 0}, b_num = pk->sumr;    /* sliding displacement, b d (unstrained values) */
    double sqrt_q = 1.0;
    double fd_prev = 0.0; /* damping force of the previous step (0 for a new contact) */
    double sub = 0.0;     /* sub-step creation: (fraction of the step in contact) - 1/2 */

    if (state) {
        /* 3. pointers and twist */
        if (PTR) {
            /* by this step's rotation of each particle, theta = omega_half dt */
            double thi[3] = {w[3 * i] * dt_book, w[3 * i + 1] * dt_book, w[3 * i + 2] * dt_book};
            double thj[3] = {w[3 * j] * dt_book, w[3 * j + 1] * dt_book, w[3 * j + 2] * dt_book};
            slot_load3(ni_a, st, k, pi_);
            slot_load3(nj_a, st, k, pj_);
            v3_rotate(thi, pi_, ni);
            v3_rotate(thj, pj_, nj);
            v3_renormalise_near_unit(ni); /* rotations keep |n| = 1 to round-off */
            v3_renormalise_near_unit(nj);
        }
        if (TWIST) {
            double ncp[3];
            slot_load3(ncp_a, st, k, ncp);
            phi = phi_a[k] + twisting_wada_increment(dt_book, &w[3 * i], &w[3 * j], ncp, nc);
        }
        if (NORMAL)
            sqrt_q = sq[k];
        if (DAMP)
            fd_prev = fdp_a[k];
        /* 4. break */
        if (d > pk->break_d) {
            if (DAMP) /* the last damping force acted over the first half of this step */
                A.damp += 0.5 * fd_prev * approach_rate(v, i, j, nc) * dt_book;
            double e = NORMAL ? pk->un_break : 0.0;
            if (SLIDE) {
                double s_at_break[3], bb;
                sliding_wada_displacement(ni, nj, nc, pk->ri, pk->rj, d, s_at_break, &bb);
                e += sliding_wada_energy(pk->ks, s_at_break);
            }
            if (ROLL)
                e += rolling_wada_energy(pk->kr, pk->R, ni, nj);
            if (TWIST)
                e += twisting_wada_energy(pk->kt, phi);
            A.broken += e;
            A.deleted++;
            s->in_contact[k] = 0;
            zero_outputs(o, q, TORQUE);
            *acc = A;
            return;
        }
        /* 5. inelastic corrections */
        if (TWIST) {
            double phi_u = phi;
            double drop = twisting_wada_clip(pk->kt, pk->phit_crit, &phi);
            if (drop > 0.0) {
                /* phi_a[k] still holds the previous step's angle */
                A.inel_t += drop - 0.5 * pk->kt * (phi_u - phi) * (phi_u - phi_a[k]);
                A.n_inel_t++;
            }
        }
        if (PTR) {
            double nio[3] = {ni[0], ni[1], ni[2]}, njo[3] = {nj[0], nj[1], nj[2]}, s_pre[3];
            /* both limits even when one spring is off: the guard of a partial effect set
             * (inelastic_wada.h) holds the free displacement at its limit */
            int mask = inelastic_wada_update(ni, nj, nc, pk->ri, pk->rj, pk->s_crit, pk->xi_crit, s_pre, sv, &b_num);
            if (mask) {
                /* the work of the step's trapezoid (see the header): exact drop
                 * minus the overshoot term, split by potential */
                if (SLIDE) {
                    /* the previous normal, from the positions before this drift */
                    double no[3];
                    for (int c = 0; c < 3; c++)
                        no[c] = dx[c] - dt_book * (v[3 * i + c] - v[3 * j + c]);
                    v3_normalise(no);
                    double ci = v3_dot(pi_, no), cj = v3_dot(pj_, no), ov = 0.0;
                    for (int c = 0; c < 3; c++) {
                        double sn = pk->ri * (pi_[c] - ci * no[c]) - pk->rj * (pj_[c] - cj * no[c]);
                        ov += (s_pre[c] - sv[c]) * (s_pre[c] - sn);
                    }
                    A.inel_s += sliding_wada_energy(pk->ks, s_pre) - sliding_wada_energy(pk->ks, sv) -
                                0.5 * pk->ks * ov;
                }
                if (ROLL) {
                    double ov = 0.0;
                    for (int c = 0; c < 3; c++) {
                        double xu = nio[c] + njo[c], xc = ni[c] + nj[c], xn = pi_[c] + pj_[c];
                        ov += (xu - xc) * (xu - xn);
                    }
                    A.inel_r += rolling_wada_energy(pk->kr, pk->R, nio, njo) -
                                rolling_wada_energy(pk->kr, pk->R, ni, nj) - 0.5 * pk->kr * pk->R * pk->R * ov;
                }
                /* a free mode held at its limit is not an inelastic event */
                if (SLIDE && (mask & INELASTIC_SLIDING))
                    A.n_inel_s++;
                if (ROLL && (mask & INELASTIC_ROLLING))
                    A.n_inel_r++;
            }
        }
    } else {
        /* 4. creation: unstrained pointers, phi_t = 0 */
        s->in_contact[k] = 1;
        A.created++;
        if (PTR) {
            ni[0] = -nc[0], ni[1] = -nc[1], ni[2] = -nc[2];
            nj[0] = nc[0], nj[1] = nc[1], nj[2] = nc[2];
        }
        if (NORMAL) {
            sqrt_q = jkr_solve_s(delta * pk->inv_delta0, 1.0);
            A.formed -= pk->fcdc * jkr_energy_over_fcdc(sqrt_q);
        }
        if (s->creation == DUST_CREATION_SUBSTEP && dt_book > 0.0) {
            double u = approach_rate(v, i, j, nc);
            double frac = (u > 0.0) ? delta / (u * dt_book) : 0.5;
            sub = (frac < 1.0 ? frac : 1.0) - 0.5;
        }
    }

    /* 6. forces */
    double fn = 0.0, a = 0.0;
    if (NORMAL) {
        sqrt_q = jkr_solve_s(delta * pk->inv_delta0, sqrt_q);
        sq[k] = sqrt_q;
        fn = pk->fc * jkr_force_over_fc(sqrt_q);
        a = pk->a0 * sqrt_q * sqrt_q;
        if (sub != 0.0) {
            /* the impulse of the part of the step spent in contact before detection */
            double fx = sub * fn;
            fn += fx;
            A.formed += fx * approach_rate(v, i, j, nc) * dt_book;
        }
    }
    if (DAMP) {
        double rate = approach_rate(v, i, j, nc);
        double fd = (DAMP == DAMPING_VISCOUS) ? damping_viscous_force(pk->c_damp, rate)
                                              : damping_viscoelastic_force(pk->c_damp, a, rate);
        fn += fd;
        A.damp += 0.5 * (fd_prev + fd) * rate * dt_book;
        fdp_a[k] = fd;
    }
    double fi[3] = {fn * nc[0], fn * nc[1], fn * nc[2]};
    double mi[3] = {0, 0, 0}, mj[3] = {0, 0, 0};
    if (SLIDE) /* s and b from the correction step (s = 0, b = (r_i + r_j)/d for a new contact) */
        sliding_wada_force(pk->ks, sv, b_num * inv_d, ni, nj, pk->ri, pk->rj, fi, mi, mj);
    if (ROLL)
        rolling_wada_torque(pk->kr, pk->R, ni, nj, mi, mj);
    if (TWIST) {
        twisting_wada_torque(pk->kt, phi, nc, mi, mj);
        phi_a[k] = phi;
        slot_store3(ncp_a, st, k, nc);
    }
    if (PTR) {
        slot_store3(ni_a, st, k, ni);
        slot_store3(nj_a, st, k, nj);
    }
    for (int c = 0; c < 3; c++) {
        o[c][q] = fi[c];
        if (TORQUE) {
            o[3 + c][q] = mi[c];
            o[6 + c][q] = mj[c];
        }
    }
    A.contacts++;
    *acc = A;
}

/* P1-P3 for the slots k0 .. k0 + nq - 1 of a one-material scene; the
 * outputs into S->out. */
static inline __attribute__((always_inline)) void
sub_block_vec(struct dust_sim *s, double dt_book, size_t k0, size_t nq, sub_scratch *S, const int NORMAL,
              const int DAMP, const int SLIDE, const int ROLL, const int TWIST)
{
    const int PTR = SLIDE || ROLL;
    const int TORQUE = SLIDE || ROLL || TWIST;
    const pair_kernel *pk = &s->pk[0];
    const double sumr = pk->sumr, break_d = pk->break_d, d_coin = COINCIDENT_FRACTION * pk->sumr;
    const double ri = pk->ri, rj = pk->rj, R = pk->R, ks = pk->ks, kr = pk->kr, kt = pk->kt;
    const double s_crit2 = pk->s_crit * pk->s_crit, xi_crit2 = pk->xi_crit * pk->xi_crit, phit_crit = pk->phit_crit;
    const double inv_delta0 = pk->inv_delta0, fc = pk->fc, a0 = pk->a0, c_damp = pk->c_damp;
    const size_t st = s->stride;
    const double *x = s->x, *v = s->v, *w = s->w;
    const int32_t *si = s->slot_i + k0, *sj = s->slot_j + k0;
    const uint8_t *in_contact = s->in_contact + k0;
    double *sq = s->sq + k0, *phi_a = s->phi + k0, *fdp_a = s->fdp + k0;
    double *ni_a = s->ni + k0, *nj_a = s->nj + k0, *ncp_a = s->ncp + k0;

    /* P1: geometry and events */
    VEC_LOOP
    for (size_t q = 0; q < nq; q++) {
        size_t i = (size_t)si[q], j = (size_t)sj[q];
        double dx0 = x[3 * i] - x[3 * j], dx1 = x[3 * i + 1] - x[3 * j + 1], dx2 = x[3 * i + 2] - x[3 * j + 2];
        double d = sqrt(dx0 * dx0 + dx1 * dx1 + dx2 * dx2);
        double inv_d = 1.0 / d;
        S->d[q] = d;
        S->inv_d[q] = inv_d;
        S->nc[0][q] = dx0 * inv_d;
        S->nc[1][q] = dx1 * inv_d;
        S->nc[2][q] = dx2 * inv_d;
        S->ev[q] = (in_contact[q] == 0) | (d > break_d) | !(d > d_coin);
    }

    /* P2: the JKR root (jkr_solve_s, many slots at once) */
    if (NORMAL) {
        VEC_LOOP
        for (size_t q = 0; q < nq; q++) {
            double D = (sumr - S->d[q]) * inv_delta0, up;
            double s0 = jkr_start(D, sq[q], &up);
            int64_t live = (S->ev[q] == 0) & (D > JKR_D_MIN);
            S->D[q] = D;
            S->up[q] = up;
            S->sq[q] = live ? s0 : JKR_S_MIN;
            S->act[q] = live;
        }
        for (int it = 0; it < JKR_MAX_ITER; it++) {
            int64_t nact = 0;
            VEC_LOOP
            for (size_t q = 0; q < nq; q++) {
                int done;
                double sn = jkr_newton_step(S->D[q], S->up[q], S->sq[q], &done);
                int64_t a = S->act[q];
                S->sq[q] = a ? sn : S->sq[q];
                S->act[q] = a & (int64_t)!done;
                nact += S->act[q];
            }
            if (!nact)
                break;
        }
    }

    /* P3: pointers, twist, the inelastic check, forces; history of non-events */
    VEC_LOOP
    for (size_t q = 0; q < nq; q++) {
        size_t i = (size_t)si[q], j = (size_t)sj[q];
        double nc[3] = {S->nc[0][q], S->nc[1][q], S->nc[2][q]};
        int64_t ev = S->ev[q];
        double ni[3] = {0, 0, 0}, nj[3] = {0, 0, 0}, pi_[3] = {0, 0, 0}, pj_[3] = {0, 0, 0};
        /* particle data are copied by index (w[3 i + c], not through &w[3 i]):
         * the form the compiler turns into gathers */
        double wi[3] = {0, 0, 0}, wj[3] = {0, 0, 0};
        if (PTR || TWIST)
            for (int c = 0; c < 3; c++) {
                wi[c] = w[3 * i + c];
                wj[c] = w[3 * j + c];
            }
        if (PTR) {
            /* v3_rotate within the series' range; beyond it, an event */
            double thi[3] = {wi[0] * dt_book, wi[1] * dt_book, wi[2] * dt_book};
            double thj[3] = {wj[0] * dt_book, wj[1] * dt_book, wj[2] * dt_book};
            double ui = v3_dot(thi, thi), uj = v3_dot(thj, thj), Ai, Bi, Aj, Bj;
            v3_rotate_series(ui, &Ai, &Bi);
            v3_rotate_series(uj, &Aj, &Bj);
            ev |= !(ui < V3_ROTATE_SERIES_MAX) | !(uj < V3_ROTATE_SERIES_MAX);
            slot_load3(ni_a, st, q, pi_);
            slot_load3(nj_a, st, q, pj_);
            v3_rotate_with(thi, ui, Ai, Bi, pi_, ni);
            v3_rotate_with(thj, uj, Aj, Bj, pj_, nj);
            v3_renormalise_near_unit(ni);
            v3_renormalise_near_unit(nj);
        }
        double phi = 0.0, phi_old = 0.0;
        if (TWIST) {
            double ncp[3];
            slot_load3(ncp_a, st, q, ncp);
            phi_old = phi_a[q];
            phi = phi_old + twisting_wada_increment(dt_book, wi, wj, ncp, nc);
            ev |= !(fabs(phi) <= phit_crit);
        }
        double sv[3] = {0, 0, 0}, b_num = sumr;
        if (PTR) {
            double xi[3], s2, x2;
            inelastic_wada_measure(ni, nj, nc, ri, rj, sv, xi, &s2, &x2, &b_num);
            /* either limit, also of a mode whose spring is off (its guard:
             * inelastic_wada.h), makes the slot an event */
            ev |= (s2 > s_crit2) | (x2 > xi_crit2);
        }
        double fn = 0.0, a = 0.0, sqn = 0.0;
        if (NORMAL) {
            sqn = S->sq[q];
            fn = fc * jkr_force_over_fc(sqn);
            a = a0 * sqn * sqn;
        }
        if (DAMP) {
            double fd_prev = fdp_a[q];
            double rate = approach_rate(v, i, j, nc);
            double fd = (DAMP == DAMPING_VISCOUS) ? damping_viscous_force(c_damp, rate)
                                                  : damping_viscoelastic_force(c_damp, a, rate);
            fn += fd;
            S->dw[q] = 0.5 * (fd_prev + fd) * rate * dt_book;
            fdp_a[q] = ev ? fd_prev : fd;
        }
        double fi[3] = {fn * nc[0], fn * nc[1], fn * nc[2]};
        double mi[3] = {0, 0, 0}, mj[3] = {0, 0, 0};
        if (SLIDE)
            sliding_wada_force(ks, sv, b_num * S->inv_d[q], ni, nj, ri, rj, fi, mi, mj);
        if (ROLL)
            rolling_wada_torque(kr, R, ni, nj, mi, mj);
        if (TWIST) {
            twisting_wada_torque(kt, phi, nc, mi, mj);
            phi_a[q] = ev ? phi_old : phi;
            for (int c = 0; c < 3; c++)
                ncp_a[c * st + q] = ev ? ncp_a[c * st + q] : nc[c];
        }
        if (PTR)
            for (int c = 0; c < 3; c++) {
                ni_a[c * st + q] = ev ? pi_[c] : ni[c];
                nj_a[c * st + q] = ev ? pj_[c] : nj[c];
            }
        if (NORMAL)
            sq[q] = ev ? sq[q] : sqn;
        for (int c = 0; c < 3; c++) {
            S->out[c][q] = fi[c];
            if (TORQUE) {
                S->out[3 + c][q] = mi[c];
                S->out[6 + c][q] = mj[c];
            }
        }
        S->ev[q] = ev;
    }
}

/* The per-slot path of one combination of effects, as a function (it is
 * called for events only, or for every slot at the reference level); its
 * outputs go to column q of o. */
typedef void (*slot_fn)(struct dust_sim *s, double dt_book, size_t k, block_acc *acc, double (*o)[SUB], size_t q);

/* Adds column q of the outputs o to the sums of particle p: as i (the force
 * on i, the torque on i) or as j (minus the force, the torque on j). */
static inline __attribute__((always_inline)) void add_to(double *f, double *t, size_t p, double (*o)[SUB], size_t q,
                                                         const int AS_I, const int TORQUE)
{
    for (int c = 0; c < 3; c++) {
        if (AS_I)
            f[3 * p + c] += o[c][q];
        else
            f[3 * p + c] -= o[c][q];
        if (TORQUE)
            t[3 * p + c] += o[(AS_I ? 3 : 6) + c][q];
    }
}

/* The output stage of the slots k0 .. k0 + nq - 1, whose outputs are the
 * columns of o (modes CP_STORE, CP_ADD: engine/layout.h).  CP_STORE writes
 * them to the per-slot outputs sf, sti, stj for the gather.  CP_ADD adds
 * them, slot after slot, to the particles' sums f and t: for particle p the
 * additions come in slot order, the slots where p is j (rows i < p) first,
 * then p's own -- the order of the gather (gather_range), so both give the
 * same bits. */
static inline __attribute__((always_inline)) void outputs_stage(struct dust_sim *s, size_t k0, size_t nq,
                                                                 double (*o)[SUB], int out, const int TORQUE)
{
    const size_t st = s->stride;
    if (out & CP_STORE) {
        for (int c = 0; c < 3; c++) {
            double *sf = s->sf + c * st + k0;
            VEC_LOOP
            for (size_t q = 0; q < nq; q++)
                sf[q] = o[c][q];
            if (TORQUE) {
                double *sti = s->sti + c * st + k0, *stj = s->stj + c * st + k0;
                VEC_LOOP
                for (size_t q = 0; q < nq; q++) {
                    sti[q] = o[3 + c][q];
                    stj[q] = o[6 + c][q];
                }
            }
        }
    }
    const int32_t *si = s->slot_i + k0, *sj = s->slot_j + k0;
    if (out & CP_ADD)
        for (size_t q = 0; q < nq; q++) {
            add_to(s->f, s->t, (size_t)si[q], o, q, 1, TORQUE);
            add_to(s->f, s->t, (size_t)sj[q], o, q, 0, TORQUE);
        }
    if (out & CP_SPLIT) {
        /* a team's domain (sim.c, team_sweep_run): only the sums of its
         * interior particles, and the slot stored for the gather of a
         * boundary one */
        const uint8_t *bnd = s->bnd;
        for (size_t q = 0; q < nq; q++) {
            size_t i = (size_t)si[q], j = (size_t)sj[q];
            int bi = bnd[i], bj = bnd[j];
            if (!bi)
                add_to(s->f, s->t, i, o, q, 1, TORQUE);
            if (!bj)
                add_to(s->f, s->t, j, o, q, 0, TORQUE);
            if (bi | bj)
                for (int c = 0; c < 3; c++) {
                    s->sf[c * st + k0 + q] = o[c][q];
                    if (TORQUE) {
                        s->sti[c * st + k0 + q] = o[3 + c][q];
                        s->stj[c * st + k0 + q] = o[6 + c][q];
                    }
                }
        }
    }
}

/* Block b of the pass: slots b SIM_BLOCK .. (b + 1) SIM_BLOCK - 1 into acc,
 * their outputs by the modes out. */
static inline __attribute__((always_inline)) void
contact_block(struct dust_sim *s, double dt_book, block_acc *acc, size_t b, int out, slot_fn one, const int NORMAL,
              const int DAMP, const int SLIDE, const int ROLL, const int TWIST)
{
    const int TORQUE = SLIDE || ROLL || TWIST;
    block_acc A;
    memset(&A, 0, sizeof A);
    A.bad_slot = -1;
    const size_t m = s->n_slots;
    const size_t k0 = b * SIM_BLOCK, k1 = k0 + SIM_BLOCK < m ? k0 + SIM_BLOCK : m;
    const int per_slot = s->isa == KERNELS_REFERENCE || s->n_materials != 1;
    unsigned char raw[sizeof(sub_scratch) + 4096];
    sub_scratch *Sp = (sub_scratch *)(raw + ((SCRATCH_PAGE_OFFSET - (uintptr_t)raw) & 4095));
#define S (*Sp)
    for (size_t kb = k0; kb < k1; kb += SUB) {
        size_t nq = k1 - kb < SUB ? k1 - kb : SUB;
        if (per_slot) {
            for (size_t q = 0; q < nq; q++)
                one(s, dt_book, kb + q, &A, S.out, q);
        } else {
            sub_block_vec(s, dt_book, kb, nq, &S, NORMAL, DAMP, SLIDE, ROLL, TWIST);
            /* P4, in slot order: the bookings do not depend on the vector width */
            for (size_t q = 0; q < nq; q++) {
                if (S.ev[q]) {
                    one(s, dt_book, kb + q, &A, S.out, q);
                } else {
                    if (DAMP)
                        A.damp += S.dw[q];
                    A.contacts++;
                }
            }
        }
        outputs_stage(s, kb, nq, S.out, out, TORQUE);
    }
#undef S
    *acc = A;
}

/* ------------------------------------------------------- particle passes */

/* The gather of particles p0 .. p1 - 1 into f (and t): for each particle
 * the slots where it is j (in slot order), then its own (in slot order) --
 * slot order throughout, so that adding the outputs slot by slot (CP_ADD)
 * gives the same sums.  Its loops run over the three or so slots of one
 * particle: vectorising them only adds checks. */
#if defined(__GNUC__) && !defined(__clang__)
#define NO_VECTORISE __attribute__((noinline, optimize("no-tree-vectorize")))
#else
#define NO_VECTORISE __attribute__((noinline))
#endif
static inline __attribute__((always_inline)) void gather_range(struct dust_sim *s, size_t p0, size_t p1,
                                                               const int TORQUE)
{
    double *f = s->f, *t = s->t;
    const double *sf = s->sf, *sti = s->sti, *stj = s->stj;
    const int32_t *start = s->slot_start, *rev_start = s->rev_start, *rev_slot = s->rev_slot;
    const size_t st = s->stride;
    for (size_t p = p0; p < p1; p++) {
        double F[3] = {0, 0, 0}, M[3] = {0, 0, 0};
        for (int32_t r = rev_start[p]; r < rev_start[p + 1]; r++) {
            size_t k = (size_t)rev_slot[r];
            F[0] -= sf[k];
            F[1] -= sf[st + k];
            F[2] -= sf[2 * st + k];
            if (TORQUE) {
                M[0] += stj[k];
                M[1] += stj[st + k];
                M[2] += stj[2 * st + k];
            }
        }
        for (int32_t k = start[p]; k < start[p + 1]; k++) {
            F[0] += sf[k];
            F[1] += sf[st + k];
            F[2] += sf[2 * st + k];
            if (TORQUE) {
                M[0] += sti[k];
                M[1] += sti[st + k];
                M[2] += sti[2 * st + k];
            }
        }
        /* element by element: a memcpy of the three sums becomes a 16-byte
         * load of two 8-byte stores to the stack, which the store buffer
         * cannot forward (a stall per particle, a third of the gather) */
        f[3 * p] = F[0];
        f[3 * p + 1] = F[1];
        f[3 * p + 2] = F[2];
        if (TORQUE) {
            t[3 * p] = M[0];
            t[3 * p + 1] = M[1];
            t[3 * p + 2] = M[2];
        }
    }
}
static NO_VECTORISE void gather_range_force(struct dust_sim *s, size_t p0, size_t p1) { gather_range(s, p0, p1, 0); }
static NO_VECTORISE void gather_range_torque(struct dust_sim *s, size_t p0, size_t p1) { gather_range(s, p0, p1, 1); }

/* A particle pass over p0 .. p1 - 1 (the modes: engine/layout.h); returns
 * its flags (PART_BAD_KICK, PART_BAD_DRIFT, PART_MOVED).  The gather sums
 * each particle's slots in fixed order (those where it is j, then its own,
 * each in slot order); the kicks and the drift are a loop over the chunk's
 * particles that the compiler vectorises; it also flags a particle that moved
 * more than skin/2 since the neighbour build. */
static inline __attribute__((always_inline)) int particle_range(struct dust_sim *s, size_t p0, size_t p1,
                                                                const int MODE, const int TORQUE)
{
    const double dt = s->dt, hdt = 0.5 * s->dt;
    double *f = s->f, *t = s->t, *x = s->x, *v = s->v, *w = s->w;
    if (MODE & PASS_GATHER)
        (TORQUE ? gather_range_torque : gather_range_force)(s, p0, p1);
    const double half_skin2 = 0.25 * s->skin * s->skin;
    int64_t bad = 0, moved = 0;
    if (MODE & (PASS_CLOSE | PASS_OPEN)) {
        const uint8_t *mat = s->mat;
        const double *inv_mass = s->inv_mass, *inv_inertia = s->inv_inertia, *x_ref = s->x_ref;
        VEC_LOOP
        for (size_t p = p0; p < p1; p++) {
            const int mt = mat[p];
            const double a = hdt * inv_mass[mt], b = hdt * inv_inertia[mt];
            double F[3], V[3], M[3] = {0, 0, 0}, W[3] = {0, 0, 0};
            for (int c3 = 0; c3 < 3; c3++) {
                F[c3] = f[3 * p + c3];
                V[c3] = v[3 * p + c3];
                if (TORQUE) {
                    M[c3] = t[3 * p + c3];
                    W[c3] = w[3 * p + c3];
                }
                if (MODE & PASS_ZERO) { /* ready for the next step's CP_ADD */
                    f[3 * p + c3] = 0.0;
                    if (TORQUE)
                        t[3 * p + c3] = 0.0;
                }
            }
            if (MODE & PASS_CLOSE) {
                for (int c3 = 0; c3 < 3; c3++) {
                    V[c3] += a * F[c3];
                    bad |= !isfinite(V[c3]);
                }
                if (TORQUE)
                    for (int c3 = 0; c3 < 3; c3++) {
                        W[c3] += b * M[c3];
                        bad |= !isfinite(W[c3]);
                    }
            }
            if (MODE & PASS_OPEN) {
                double d2 = 0.0;
                for (int c3 = 0; c3 < 3; c3++) {
                    V[c3] += a * F[c3];
                    double xc = x[3 * p + c3] + dt * V[c3];
                    x[3 * p + c3] = xc;
                    double u = xc - x_ref[3 * p + c3];
                    d2 += u * u;
                }
                if (TORQUE)
                    for (int c3 = 0; c3 < 3; c3++)
                        W[c3] += b * M[c3];
                bad |= (int64_t)!isfinite(d2) << 1;
                moved += d2 > half_skin2;
            }
            for (int c3 = 0; c3 < 3; c3++) {
                v[3 * p + c3] = V[c3];
                if (TORQUE)
                    w[3 * p + c3] = W[c3];
            }
        }
    }
    return (int)bad | (moved > 0 ? PART_MOVED : 0);
}

#define PCHUNK(MODE, TQ)                                                                                         \
    static int pchunk_##MODE##TQ(struct dust_sim *s, size_t p0, size_t p1)                                      \
    {                                                                                                            \
        return particle_range(s, p0, p1, MODE, TQ);                                                              \
    }
#define PCHUNK_M(MODE) PCHUNK(MODE, 0) PCHUNK(MODE, 1)
PCHUNK_M(1)  /* PASS_GATHER */
PCHUNK_M(2)  /* PASS_CLOSE (the sums added by the contact pass) */
PCHUNK_M(3)  /* PASS_GATHER | PASS_CLOSE */
PCHUNK_M(4)  /* PASS_OPEN */
PCHUNK_M(7)  /* PASS_GATHER | PASS_CLOSE | PASS_OPEN */
PCHUNK_M(14) /* PASS_CLOSE | PASS_OPEN | PASS_ZERO */
PCHUNK_M(15) /* PASS_GATHER | PASS_CLOSE | PASS_OPEN | PASS_ZERO */

static int particle_range_any(struct dust_sim *s, size_t p0, size_t p1, int mode)
{
    int tq = (s->flags & EFFECT_TORQUE) != 0;
#define PCASE(MODE)                                                                                              \
    case MODE:                                                                                                   \
        return (tq ? pchunk_##MODE##1 : pchunk_##MODE##0)(s, p0, p1);
    switch (mode) {
        PCASE(1)
        PCASE(2)
        PCASE(3)
        PCASE(4)
        PCASE(7)
        PCASE(14)
        PCASE(15)
    default:
        return 0;
    }
#undef PCASE
}
const particle_range_fn KERNELS_PARTICLES(KERNELS_ISA) = particle_range_any;

/* One function per combination of effects: the pass runs a range of blocks
 * on the simulation's team (pool.h), each block's sums into its own
 * block_acc; sim.c runs all of them at once on a team, and on one thread
 * a range before each particle chunk (the one-sweep step). */
typedef struct kernel_pass {
    struct dust_sim *s;
    double dt_book;
    block_acc *acc;
    size_t b0; /* the first block of the range */
    int out;   /* CP_STORE, CP_ADD */
} kernel_pass;

#define PASS(N, D, S, R, T)                                                                                      \
    static __attribute__((noinline)) void slot_##N##D##S##R##T(struct dust_sim *s, double dt_book, size_t k,      \
                                                                block_acc *acc, double (*o)[SUB], size_t q)      \
    {                                                                                                            \
        slot_update(s, dt_book, k, acc, o, q, N, D, S, R, T);                                                    \
    }                                                                                                            \
    static __attribute__((noinline)) void block_in_##N##D##S##R##T(const kernel_pass *kp, size_t b)             \
    {                                                                                                            \
        contact_block(kp->s, kp->dt_book, &kp->acc[kp->b0 + b], kp->b0 + b, kp->out, slot_##N##D##S##R##T, N, D, \
                      S, R, T);                                                                                  \
    }                                                                                                            \
    static void block_##N##D##S##R##T(void *ctx, size_t b)                                                       \
    {                                                                                                            \
        FRAME_PAGE_ALIGN();                                                                                      \
        block_in_##N##D##S##R##T(ctx, b);                                                                        \
    }                                                                                                            \
    static void pass_##N##D##S##R##T(struct dust_sim *s, double dt_book, block_acc *acc, size_t b0, size_t b1,   \
                                     int out)                                                                    \
    {                                                                                                            \
        kernel_pass kp = {s, dt_book, acc, b0, out};                                                             \
        if (b1 > b0)                                                                                             \
            pool_for((out & CP_INLINE) ? NULL : s->team, b1 - b0, block_##N##D##S##R##T, &kp);                   \
    }
#define PASS_T(N, D, S, R) PASS(N, D, S, R, 0) PASS(N, D, S, R, 1)
#define PASS_R(N, D, S) PASS_T(N, D, S, 0) PASS_T(N, D, S, 1)
#define PASS_S(N, D) PASS_R(N, D, 0) PASS_R(N, D, 1)
#define PASS_D(N) PASS_S(N, 0) PASS_S(N, 1) PASS_S(N, 2)
#if defined(KERNELS_ALL)
PASS_D(0)
#endif
PASS_D(1)

#define ROW(N, D, S, R) {pass_##N##D##S##R##0, pass_##N##D##S##R##1}
#define ROWS_R(N, D, S) {ROW(N, D, S, 0), ROW(N, D, S, 1)}
#define ROWS_S(N, D) {ROWS_R(N, D, 0), ROWS_R(N, D, 1)}
#define ROWS_D(N) {ROWS_S(N, 0), ROWS_S(N, 1), ROWS_S(N, 2)}

/* This file is compiled once per instruction-set level (KERNELS_ISA,
 * core/CMakeLists.txt); the reference level runs the baseline's table.  The
 * scenes without a normal force (test and diagnostic set-ups) run the
 * baseline at every level (KERNELS_ALL: the baseline only), which halves the
 * build time of the wider levels; NULL entries fall back to it. */
#if defined(KERNELS_ALL)
const kernels_table KERNELS_TABLE(KERNELS_ISA) = {ROWS_D(0), ROWS_D(1)};
#else
const kernels_table KERNELS_TABLE(KERNELS_ISA) = {{{{{NULL}}}}, ROWS_D(1)};
#endif
