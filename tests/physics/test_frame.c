/*
 * test_frame.c -- frame invariance (docs/model.md §5-§8, §13.11).
 *
 * The rotation Q is 0.7 rad about (1, 2, 2)/3; the translation is a few radii.
 * Proves:
 *   - kernels: for random strained contacts (pointers, normal, twist angle,
 *     overlap), the sliding force and torques, the rolling and twisting
 *     torques, the JKR force, the exact correction and the twist increment
 *     computed from rotated inputs equal the rotated outputs to 1e-12;
 *   - engine: a small cluster (CPE, 11 particles, every contact at
 *     equilibrium) with random velocities and spins, and a copy with rotated
 *     and translated positions, velocities and spins (the initial pointers are
 *     along the bonds, so they rotate too): after a few steps, when the
 *     pointers are strained, every contact force and torque of the copy is
 *     the rotated one to 1e-12 F_c (F_c r1); after 100 steps the two
 *     trajectories still agree up to the growth of round-off differences
 *     (1e-8).  The initial positions are displaced by up to 0.2 delta_0 so
 *     that forces of ~0.2 F_c act from the first step.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "effects/inelastic_wada.h"
#include "effects/normal_jkr.h"
#include "effects/rolling_wada.h"
#include "effects/sliding_wada.h"
#include "effects/twisting_wada.h"
#include "pair_util.h"
#include "testlib.h"

static double Qm[9];

static void make_rotation(void)
{
    const double k[3] = {1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0};
    for (int c = 0; c < 3; c++) {
        double e[3] = {0, 0, 0}, r[3];
        e[c] = 1.0;
        pu_rotate(k, 0.7, e, r);
        for (int row = 0; row < 3; row++)
            Qm[3 * row + c] = r[row];
    }
}

static void rot(const double a[3], double out[3])
{
    double x = Qm[0] * a[0] + Qm[1] * a[1] + Qm[2] * a[2];
    double y = Qm[3] * a[0] + Qm[4] * a[1] + Qm[5] * a[2];
    double z = Qm[6] * a[0] + Qm[7] * a[1] + Qm[8] * a[2];
    out[0] = x;
    out[1] = y;
    out[2] = z;
}

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/* |b - Q a| / scale */
static double rot_err(const double a[3], const double b[3], double scale)
{
    double qa[3];
    rot(a, qa);
    double d[3] = {b[0] - qa[0], b[1] - qa[1], b[2] - qa[2]};
    return norm3(d) / scale;
}

typedef struct contact_out {
    double fi[3], mi[3], mj[3];
    double ni[3], nj[3];
} contact_out;

static void contact_forces(const dust_pair_constants *pc, const double ni_in[3], const double nj_in[3],
                           const double nc[3], double d, double phi, contact_out *o)
{
    memset(o, 0, sizeof *o);
    double ni[3], nj[3];
    memcpy(ni, ni_in, sizeof ni);
    memcpy(nj, nj_in, sizeof nj);
    inelastic_wada_correct(ni, nj, nc, pc->ri, pc->rj, pc->s_crit, pc->xi_crit);
    twisting_wada_clip(pc->kt, pc->phit_crit, &phi);
    double fn = pc->fc * jkr_force_over_fc(jkr_solve_s((pc->ri + pc->rj - d) / pc->delta0, 1.0));
    for (int c = 0; c < 3; c++)
        o->fi[c] = fn * nc[c];
    double sv[3], b;
    sliding_wada_displacement(ni, nj, nc, pc->ri, pc->rj, d, sv, &b);
    sliding_wada_force(pc->ks, sv, b, ni, nj, pc->ri, pc->rj, o->fi, o->mi, o->mj);
    rolling_wada_torque(pc->kr, pc->R, ni, nj, o->mi, o->mj);
    twisting_wada_torque(pc->kt, phi, nc, o->mi, o->mj);
    memcpy(o->ni, ni, sizeof ni);
    memcpy(o->nj, nj, sizeof nj);
}

TEST(kernels_rotate)
{
    make_rotation();
    dust_pair_constants pc = pu_ice_pc();
    uint64_t rng = 7u;
    double worst = 0.0, worst_inc = 0.0;
    for (int t = 0; t < 5000; t++) {
        double nc[3], ax[3], m[3], ni[3], nj[3];
        pu_rand_unit(&rng, nc);
        for (int c = 0; c < 3; c++)
            m[c] = -nc[c];
        /* up to 0.03 rad: both below and beyond the sliding/rolling limits */
        pu_rand_unit(&rng, ax);
        pu_rotate(ax, 0.03 * pu_rand(&rng), m, ni);
        pu_rand_unit(&rng, ax);
        pu_rotate(ax, 0.03 * pu_rand(&rng), nc, nj);
        double d = 2.0 * pc.ri - pc.delta0 * (2.0 * pu_rand(&rng) - 0.5);
        double phi = 0.03 * pu_rand_sym(&rng);
        contact_out a, b;
        contact_forces(&pc, ni, nj, nc, d, phi, &a);
        double qni[3], qnj[3], qnc[3];
        rot(ni, qni);
        rot(nj, qnj);
        rot(nc, qnc);
        contact_forces(&pc, qni, qnj, qnc, d, phi, &b);
        double fs = norm3(a.fi), ms = fmax(norm3(a.mi), norm3(a.mj));
        double e = fmax(rot_err(a.fi, b.fi, fs), fmax(rot_err(a.mi, b.mi, ms), rot_err(a.mj, b.mj, ms)));
        e = fmax(e, fmax(rot_err(a.ni, b.ni, 1.0), rot_err(a.nj, b.nj, 1.0)));
        if (e > worst)
            worst = e;
        double wi[3], wj[3], n2[3], qwi[3], qwj[3], qn2[3];
        pu_rand_unit(&rng, wi);
        pu_rand_unit(&rng, wj);
        pu_rotate(ax, 0.01, nc, n2);
        rot(wi, qwi);
        rot(wj, qwj);
        rot(n2, qn2);
        double i1 = twisting_wada_increment(1e-3, wi, wj, nc, n2), i2 = twisting_wada_increment(1e-3, qwi, qwj, qnc, qn2);
        if (fabs(i1 - i2) / 2e-3 > worst_inc)
            worst_inc = fabs(i1 - i2) / 2e-3;
    }
    printf("kernels: worst rotated-frame difference %.2e (forces, torques, corrected pointers), twist increment "
           "%.2e\n",
           worst, worst_inc);
    CHECK(worst < 1e-12);
    CHECK(worst_inc < 1e-12);
}

/* A small CPE cluster with random velocities and spins. */
static int build_cluster(dust_system *sys)
{
    dust_aggregate_params p = {.radius_over_r1 = 3.0, .filling_factor = 0.4, .spacing = DUST_SPACING_EQUILIBRIUM};
    dust_material ice = dust_material_ice();
    dust_rng r;
    dust_rng_seed(&r, 11u, 0u);
    dust_aggregate_report rep;
    char err[256] = "";
    dust_status st = dust_cpe_build(&p, &ice, &r, sys, &rep, err, sizeof err);
    if (st != DUST_OK) {
        fprintf(stderr, "dust_cpe_build: %s\n", err);
        return -1;
    }
    /* displacements of up to 0.2 delta_0 per axis, so that the contacts carry
     * normal forces (~0.2 F_c) from the start */
    dust_pair_constants pc = pu_ice_pc();
    uint64_t rng = 99u;
    for (size_t i = 0; i < sys->n; i++)
        for (int c = 0; c < 3; c++) {
            sys->x[3 * i + c] += 0.2 * pc.delta0 * pu_rand_sym(&rng);
            sys->v[3 * i + c] = 1.0 * pu_rand_sym(&rng);
            sys->w[3 * i + c] = 2e7 * pu_rand_sym(&rng);
        }
    return 0;
}

TEST(engine_rotated_copy)
{
    make_rotation();
    dust_pair_constants pc = pu_ice_pc();
    dust_system a, b;
    if (build_cluster(&a) || build_cluster(&b)) {
        CHECK(0);
        return;
    }
    const double T[3] = {3e-7, -2e-7, 5e-7};
    for (size_t i = 0; i < a.n; i++) {
        rot(&a.x[3 * i], &b.x[3 * i]);
        for (int c = 0; c < 3; c++)
            b.x[3 * i + c] += T[c];
        rot(&a.v[3 * i], &b.v[3 * i]);
        rot(&a.w[3 * i], &b.w[3 * i]);
    }
    dust_effects e = pu_effects("none", 0.0);
    dust_sim *sa = NULL, *sb = NULL;
    CHECK(pu_sim_new(&sa, &a, &e, 0.05, 1) == DUST_OK);
    CHECK(pu_sim_new(&sb, &b, &e, 0.05, 1) == DUST_OK);
    size_t n = a.n, nc0 = a.n_contacts;
    dust_system_free(&a);
    dust_system_free(&b);
    if (!sa || !sb)
        return;
    const int checkpoints[] = {0, 1, 5, 10, 100};
    int done = 0;
    for (int cp = 0; cp < 5; cp++) {
        CHECK(pu_step(sa, checkpoints[cp] - done) == 0);
        CHECK(pu_step(sb, checkpoints[cp] - done) == 0);
        done = checkpoints[cp];
        dust_counters ca, cb;
        dust_sim_counters(sa, &ca);
        dust_sim_counters(sb, &cb);
        CHECK(ca.contacts == cb.contacts);
        /* Scales: F_c and F_c r1.  Positions of ~1e-6 m carry ~2e-22 m of
         * round-off; with springs of ~80 N/m that is ~2e-20 N = 4e-13 F_c,
         * the floor of any comparison of two trajectories. */
        double fscale = pc.fc, mscale = pc.fc * pc.ri, fmaxc = 0.0, strain = 0.0;
        for (size_t k = 0; k < (size_t)ca.contacts; k++) {
            dust_contact_info ia;
            dust_sim_contact_info(sa, k, &ia);
            fmaxc = fmax(fmaxc, norm3(ia.force_i));
            double u[3] = {ia.ni[0] + ia.nj[0], ia.ni[1] + ia.nj[1], ia.ni[2] + ia.nj[2]};
            strain = fmax(strain, norm3(u));
        }
        double ef = 0.0, em = 0.0, ep = 0.0, ex = 0.0;
        for (size_t k = 0; k < (size_t)ca.contacts; k++) {
            dust_contact_info ia, ib;
            dust_sim_contact_info(sa, k, &ia);
            dust_sim_contact_info(sb, k, &ib);
            CHECK(ia.i == ib.i && ia.j == ib.j);
            ef = fmax(ef, rot_err(ia.force_i, ib.force_i, fscale));
            em = fmax(em, fmax(rot_err(ia.torque_i, ib.torque_i, mscale), rot_err(ia.torque_j, ib.torque_j, mscale)));
            ep = fmax(ep, fmax(rot_err(ia.ni, ib.ni, 1.0), rot_err(ia.nj, ib.nj, 1.0)));
        }
        const double *xa = dust_sim_positions(sa), *xb = dust_sim_positions(sb);
        for (size_t i = 0; i < n; i++) {
            double q[3];
            rot(&xa[3 * i], q);
            for (int c = 0; c < 3; c++)
                ex = fmax(ex, fabs(xb[3 * i + c] - T[c] - q[c]) / 1e-7);
        }
        printf("after %3d steps (%lld contacts, largest force %.3f F_c, pointer strain |n_i + n_j| up to %.2e): "
               "force %.2e F_c, torque %.2e F_c r1, pointers %.2e, positions %.2e r1\n",
               done, (long long)ca.contacts, fmaxc / pc.fc, strain, ef, em, ep, ex);
        double tol = done <= 10 ? 1e-12 : 1e-8;
        CHECK(fmaxc > 0.05 * pc.fc);
        CHECK(ef < tol);
        CHECK(em < tol);
        CHECK(ep < tol);
        if (done >= 5)
            CHECK(strain > 1e-3); /* the pointers are strained */
    }
    CHECK(nc0 > 10);
    dust_sim_destroy(&sa);
    dust_sim_destroy(&sb);
}

int main(void)
{
    RUN(kernels_rotate);
    RUN(engine_rotated_copy);
    return test_summary();
}
