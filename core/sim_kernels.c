/*
 * sim_kernels.c -- the contact pass: steps 3-6 of the time step
 * (docs/model.md §11) for every neighbour slot, specialised at compile time
 * for each combination of effects.
 *
 * For a slot (i, j), with positions already drifted to step n+1 and the
 * particles' velocities and spins at the half step:
 *   3. pointers: rotate n_i, n_j by this step's rotation of their particle
 *      (Rodrigues, computed once per particle), renormalise; twist angle
 *      phi_t += dt (omega_i - omega_j) . unit(n_c,old + n_c,new)  (§4, §7)
 *   4. lifecycle: an existing contact with d > r_i + r_j + delta_c is deleted,
 *      booking E_break += U_N(-delta_c) + U_s + U_r + U_t; a free pair with
 *      d < r_i + r_j becomes a contact (pointers along the line of centres,
 *      phi_t = 0), booking E_form += -U_N(delta)  (§3, §12)
 *   5. inelastic: twist clip and the exact sliding/rolling correction,
 *      booking the exact potential drop  (§8)
 *   6. forces: JKR F_N, damping (rate from the half-step velocities), sliding
 *      force, all torques; store n_c (§3, §5-7, §9)
 *
 * Damping work.  docs/model.md §9 books E_damp += F_damp rate dt with the force
 * of the new step.  That force acts over the closing half kick of this step
 * and the opening one of the next, so the §9 rule lags by half a step and
 * the balance closes only to first order in dt.  We book the trapezoid
 *     E_damp += (F_damp(n) + F_damp(n+1))/2 * rate(n+1/2) * dt,
 * the same quadrature velocity Verlet applies to the conservative forces
 * (the work over the drift rate(n+1/2) dt under the mean of the forces at
 * both ends), which makes the damped balance second order like the
 * undamped one.  F_damp(n) is kept per contact (0 for a new contact; at
 * deletion the half of F_damp(n) that acted in this step is booked).  The
 * limit dt -> 0 is the §9 integral.
 *
 * contact_pass() is written once with the effect choices as parameters and
 * forced inline into one function per combination, so the compiler removes
 * every branch on an effect that is off: a scene that turns rolling off runs
 * code with no rolling in it.  Bookings go into the
 * partial sums of fixed blocks of SIM_BLOCK slots (sim_internal.h).
 *
 * Work of the inelastic corrections.  docs/model.md §8 books the exact drop
 * W_before - W_after.  That drop includes the elastic energy of the step's
 * overshoot, (1/2) k |s_u - s_c|^2 in steady sliding, which the particles
 * never paid: velocity Verlet moves them with the (clipped) force at both
 * ends of the step, doing the trapezoid work (1/2) k (s_n + s_c).(s_u - s_n)
 * on the spring.  Booking the exact drop therefore makes the balance drift
 * by O(dt) wherever a mode is saturated (16 % of E_kin(0) in a collision at
 * h = 0.05).  We book the trapezoid-consistent work instead,
 *     E_inel += (W_before - W_after) - (1/2) k (x_u - x_c).(x_u - x_n)
 * for x = s (sliding), xi (rolling, full vector) and phi_t (twisting), with
 * u = this step before the correction, c = after it, n = the previous step
 * (corrected).  In steady sliding it is exactly F_crit u dt; when nothing is
 * clipped it is zero; the dt -> 0 limit is the §8 drop.  For sliding, x_n
 * is recovered from the stored pointers and the previous normal, itself
 * recovered from the positions before the drift (x - dt v_half): no
 * storage, and only on the rare steps that clip.
 *
 * Sub-step creation (dust_creation SUBSTEP, a per-event branch, not per
 * contact): a contact detected with overlap delta at approach rate u > 0
 * touched a fraction f = min(1, delta/(u dt)) of the step earlier.  Velocity
 * Verlet gives the new force the impulse F_N dt centred on the detection
 * time; the true impulse from the touch on is F_N (f + 1/2) dt, so the first
 * force gets F_N (f - 1/2) extra (applied in this closing and the next
 * opening half kick).  Its work, F_x u dt, is booked into E_form so the
 * balance stays as closed as without the correction.  This removes the
 * first-order, phase-dependent error of the sticking threshold (docs/model.md
 * §10 table: +2.3 % at h = 0.05 for a touch right after a step boundary).
 *
 * dt_book is dt in a normal step and 0 in the force evaluation at set-up
 * (no twist increment, no damping work booked for a step that did not
 * happen).
 */
#include <math.h>
#include <string.h>

#include "effects/damping_viscoelastic.h"
#include "effects/damping_viscous.h"
#include "effects/inelastic_wada.h"
#include "effects/normal_jkr.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "effects/twisting_wada.h"
#include "sim_internal.h"
#include "vec3.h"

/* Centres closer than this fraction of r_i + r_j are treated as coincident:
 * the contact normal would be meaningless.  Physical overlaps stay far below
 * (0.14 r1 = 0.07 (r_i + r_j) at 100 m/s head-on for ice). */
#define COINCIDENT_FRACTION 1e-3

/* ddelta/dt = -(v_i - v_j).n_c, m/s (positive when approaching). */
static inline double approach_rate(const double *v, size_t i, size_t j, const double nc[3])
{
    return -((v[3 * i] - v[3 * j]) * nc[0] + (v[3 * i + 1] - v[3 * j + 1]) * nc[1] +
             (v[3 * i + 2] - v[3 * j + 2]) * nc[2]);
}

static inline __attribute__((always_inline)) void
contact_pass(struct dust_sim *s, double dt_book, block_acc *acc, const int NORMAL, const int DAMP, const int SLIDE,
             const int ROLL, const int TWIST)
{
    const int PTR = SLIDE || ROLL;
    const int TORQUE = SLIDE || ROLL || TWIST;
    const size_t m = s->n_slots;
    const size_t nblocks = (m + SIM_BLOCK - 1) / SIM_BLOCK;
    const int nm = s->n_materials;
    const double *x = s->x, *v = s->v, *w = s->w, *rot = s->rot;
    const uint8_t *mat = s->mat;
    const int32_t *si = s->slot_i, *sj = s->slot_j;
    uint8_t *in_contact = s->in_contact;
    double *sq = s->sq, *ni_a = s->ni, *nj_a = s->nj, *phi_a = s->phi, *ncp_a = s->ncp, *fdp_a = s->fdp;
    double *sf = s->sf, *sti = s->sti, *stj = s->stj;
    const pair_kernel *pkt = s->pk;

#pragma omp parallel for schedule(static) num_threads(s->threads) if (s->parallel)
    for (size_t b = 0; b < nblocks; b++) {
        block_acc A;
        memset(&A, 0, sizeof A);
        A.bad_slot = -1;
        size_t k0 = b * SIM_BLOCK, k1 = k0 + SIM_BLOCK < m ? k0 + SIM_BLOCK : m;
        for (size_t k = k0; k < k1; k++) {
            const size_t i = (size_t)si[k], j = (size_t)sj[k];
            const pair_kernel *pk = &pkt[mat[i] * nm + mat[j]];
            double dx[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
            double d2 = v3_norm2(dx);
            int state = in_contact[k];
            if (!state && !(d2 < pk->touch2)) {
                sf[3 * k] = sf[3 * k + 1] = sf[3 * k + 2] = 0.0;
                if (TORQUE) {
                    memset(&sti[3 * k], 0, 3 * sizeof(double));
                    memset(&stj[3 * k], 0, 3 * sizeof(double));
                }
                continue;
            }
            double d = sqrt(d2);
            if (!(d > COINCIDENT_FRACTION * pk->sumr)) {
                if (A.bad_slot < 0)
                    A.bad_slot = (int64_t)k;
                sf[3 * k] = sf[3 * k + 1] = sf[3 * k + 2] = 0.0;
                if (TORQUE) {
                    memset(&sti[3 * k], 0, 3 * sizeof(double));
                    memset(&stj[3 * k], 0, 3 * sizeof(double));
                }
                continue;
            }
            double inv_d = 1.0 / d;
            double nc[3] = {dx[0] * inv_d, dx[1] * inv_d, dx[2] * inv_d};
            double delta = pk->sumr - d;
            double ni[3] = {0, 0, 0}, nj[3] = {0, 0, 0}, phi = 0.0;
            double sv[3] = {0, 0, 0}, b_num = pk->sumr; /* sliding displacement, b d (unstrained values) */
            double sqrt_q = 1.0;
            double fd_prev = 0.0; /* damping force of the previous step (0 for a new contact) */
            double sub = 0.0;     /* sub-step creation: (fraction of the step in contact) - 1/2 */

            if (state) {
                /* 3. pointers and twist */
                if (PTR) {
                    m3_apply(&rot[9 * i], &ni_a[3 * k], ni);
                    m3_apply(&rot[9 * j], &nj_a[3 * k], nj);
                    v3_renormalise_near_unit(ni); /* rotations keep |n| = 1 to round-off */
                    v3_renormalise_near_unit(nj);
                }
                if (TWIST)
                    phi = phi_a[k] + twisting_wada_increment(dt_book, &w[3 * i], &w[3 * j], &ncp_a[3 * k], nc);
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
                    in_contact[k] = 0;
                    sf[3 * k] = sf[3 * k + 1] = sf[3 * k + 2] = 0.0;
                    if (TORQUE) {
                        memset(&sti[3 * k], 0, 3 * sizeof(double));
                        memset(&stj[3 * k], 0, 3 * sizeof(double));
                    }
                    continue;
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
                    int mask = inelastic_wada_update(ni, nj, nc, pk->ri, pk->rj, pk->s_crit, pk->xi_crit, s_pre, sv,
                                                     &b_num);
                    if (mask) {
                        /* the work of the step's trapezoid (see the header): exact drop
                         * minus the overshoot term, split by potential; ni_a, nj_a still
                         * hold the previous step's (corrected) pointers */
                        const double *pi_ = &ni_a[3 * k], *pj_ = &nj_a[3 * k];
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
                in_contact[k] = 1;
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
                memcpy(&ncp_a[3 * k], nc, sizeof nc);
            }
            if (PTR) {
                memcpy(&ni_a[3 * k], ni, sizeof ni);
                memcpy(&nj_a[3 * k], nj, sizeof nj);
            }
            memcpy(&sf[3 * k], fi, sizeof fi);
            if (TORQUE) {
                memcpy(&sti[3 * k], mi, sizeof mi);
                memcpy(&stj[3 * k], mj, sizeof mj);
            }
            A.contacts++;
        }
        acc[b] = A;
    }
}

/* One function per combination of effects. */
#define PASS(N, D, S, R, T)                                                                                      \
    static void pass_##N##D##S##R##T(struct dust_sim *s, double dt_book, block_acc *acc)                         \
    {                                                                                                            \
        contact_pass(s, dt_book, acc, N, D, S, R, T);                                                            \
    }
#define PASS_T(N, D, S, R) PASS(N, D, S, R, 0) PASS(N, D, S, R, 1)
#define PASS_R(N, D, S) PASS_T(N, D, S, 0) PASS_T(N, D, S, 1)
#define PASS_S(N, D) PASS_R(N, D, 0) PASS_R(N, D, 1)
#define PASS_D(N) PASS_S(N, 0) PASS_S(N, 1) PASS_S(N, 2)
PASS_D(0)
PASS_D(1)

#define ROW(N, D, S, R) {pass_##N##D##S##R##0, pass_##N##D##S##R##1}
#define ROWS_R(N, D, S) {ROW(N, D, S, 0), ROW(N, D, S, 1)}
#define ROWS_S(N, D) {ROWS_R(N, D, 0), ROWS_R(N, D, 1)}
#define ROWS_D(N) {ROWS_S(N, 0), ROWS_S(N, 1), ROWS_S(N, 2)}
static const contact_pass_fn table[NORMAL_COUNT][DAMPING_COUNT][TANGENTIAL_COUNT][TANGENTIAL_COUNT]
                                  [TANGENTIAL_COUNT] = {ROWS_D(0), ROWS_D(1)};

contact_pass_fn kernels_select(int normal, int damping, int sliding, int rolling, int twisting)
{
    return table[normal][damping][sliding][rolling][twisting];
}
