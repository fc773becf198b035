/*
 * test_conservation.c -- run invariants of a CPE cluster
 * (docs/model.md §11, §12, §13.10).
 *
 * An 86-particle CPE cluster (R_agg = 6 r1, phi = 0.4, every initial contact
 * at JKR equilibrium) with random velocities and spins, 1e4 steps at
 * h = 0.02 (and the same time at h = 0.01).  E_tot of §12 is sampled every
 * 10 steps; "drift" is the change of its mean between the first and the last
 * tenth of the run, "deviation" the largest |E_tot(t) - E_tot(0)|.  Proves:
 *   - total momentum and angular momentum sum (m x x v + I omega) are
 *     conserved to round-off (1e-12 of sum m |v| and sum m |x||v| + I |omega|),
 *     with every damping option and with inelastic events;
 *   - velocities ~0.5 m/s and spins ~5e6 rad/s, no damping: no contact events
 *     happen, the drift stays below the provisional target 1e-4 E_kin(0) over
 *     1e4 steps at h = 0.02, and halving dt cuts the deviation about 4x
 *     (3-5x: second order);
 *   - with each damping option (viscous zeta = 0.1, viscoelastic
 *     T_vis = 1e-12 s) the balance still closes: damping removes most of the
 *     kinetic energy and E_tot deviates by less than 2e-3 E_kin(0) at
 *     h = 0.02 (the undamped velocity-Verlet oscillation alone is 6e-4);
 *   - with damping and no events halving dt still cuts the deviation about
 *     4x (at least 3x): damped_balance_second_order, its own ctest entry
 *     physics_damped_balance.  It fails at present (1.6x viscous, 1.4x
 *     viscoelastic): the §9 booking E_damp += F_damp rate_half dt lags the
 *     work of the force by half a step, see /work/core_bugs.md;
 *   - with contact events (two 26-particle CPE clusters meeting at 10 m/s:
 *     contacts created and deleted at the interface, thousands of sliding,
 *     rolling and twisting corrections) halving dt cuts the deviation about
 *     2x (first order; at least 1.9x), for each damping option.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cluster_util.h"
#include "testlib.h"

typedef struct cons_run {
    int ok;
    double ekin0, maxdev, drift, p_err, l_err, damp;
    dust_counters c;
} cons_run;

/* collide = 0: one 86-particle cluster; collide = 1: two 26-particle
 * clusters meeting at 10 m/s. */
static cons_run run_cluster(const char *damping, double coef, double h, int nsteps, double vscale, double wscale,
                            int collide)
{
    cons_run r;
    memset(&r, 0, sizeof r);
    dust_system sys;
    if (collide ? pu_two_clusters(&sys, 4.0, 5u, vscale, wscale, 10.0, 1e-7) : pu_cluster(&sys, 6.0, 3u, vscale, wscale))
        return r;
    dust_effects e = pu_effects(damping, coef);
    dust_sim *s = NULL;
    dust_status st = pu_sim_new(&s, &sys, &e, h, 1);
    dust_system_free(&sys);
    if (st != DUST_OK)
        return r;
    dust_energy e0, en;
    dust_sim_energy(s, &e0);
    pu_mom m0 = pu_momentum(s);
    r.ekin0 = e0.kin_trans + e0.kin_rot;
    int every = nsteps / 1000, nb = 0, ne = 0;
    double mb = 0.0, me = 0.0;
    for (int k = every; k <= nsteps; k += every) {
        if (pu_step(s, every)) {
            dust_sim_destroy(&s);
            return r;
        }
        dust_sim_energy(s, &en);
        double dev = en.total - e0.total;
        r.maxdev = fmax(r.maxdev, fabs(dev));
        if (k <= nsteps / 10) {
            mb += dev;
            nb++;
        }
        if (k > nsteps - nsteps / 10) {
            me += dev;
            ne++;
        }
        pu_mom m = pu_momentum(s);
        for (int c = 0; c < 3; c++) {
            r.p_err = fmax(r.p_err, fabs(m.P[c] - m0.P[c]) / m0.p_scale);
            r.l_err = fmax(r.l_err, fabs(m.L[c] - m0.L[c]) / m0.l_scale);
        }
    }
    r.drift = fabs(me / ne - mb / nb);
    r.maxdev /= r.ekin0;
    r.drift /= r.ekin0;
    r.damp = en.damping / r.ekin0;
    dust_sim_counters(s, &r.c);
    r.ok = 1;
    dust_sim_destroy(&s);
    return r;
}

static void print_run(const char *what, const char *damping, double h, const cons_run *r)
{
    printf("%-7s %-12s h = %-5g: E_kin(0) %.3e J, deviation %.2e, drift %.2e, E_damp %.3f (E_kin(0)), |dP| %.1e, "
           "|dL| %.1e; created %lld deleted %lld, corrections s/r/t %lld/%lld/%lld\n",
           what, damping, h, r->ekin0, r->maxdev, r->drift, r->damp, r->p_err, r->l_err, (long long)r->c.created,
           (long long)r->c.deleted, (long long)r->c.inel_sliding, (long long)r->c.inel_rolling,
           (long long)r->c.inel_twisting);
}

static int events(const cons_run *r)
{
    return (int)(r->c.created + r->c.deleted + r->c.inel_sliding + r->c.inel_rolling + r->c.inel_twisting > 0);
}

TEST(conservation_undamped)
{
    cons_run a = run_cluster("none", 0.0, 0.02, 10000, 0.5, 5e6, 0);
    cons_run b = run_cluster("none", 0.0, 0.01, 20000, 0.5, 5e6, 0);
    CHECK(a.ok && b.ok);
    print_run("quiet", "none", 0.02, &a);
    print_run("quiet", "none", 0.01, &b);
    printf("quiet   none: halving dt cuts the deviation %.2fx (expected about 4x)\n", a.maxdev / b.maxdev);
    CHECK(!events(&a) && !events(&b));
    CHECK(a.c.contacts > 100);
    CHECK(a.p_err < 1e-12 && a.l_err < 1e-12);
    CHECK(b.p_err < 1e-12 && b.l_err < 1e-12);
    CHECK(a.drift < 1e-4);
    CHECK(a.maxdev < 1e-3);
    CHECK(a.maxdev / b.maxdev > 3.0 && a.maxdev / b.maxdev < 5.0);
}

TEST(conservation_damped)
{
    const char *names[] = {"viscous", "viscoelastic"};
    const double coefs[] = {0.1, 1e-12};
    for (int i = 0; i < 2; i++) {
        cons_run a = run_cluster(names[i], coefs[i], 0.02, 10000, 0.5, 5e6, 0);
        CHECK(a.ok);
        print_run("quiet", names[i], 0.02, &a);
        CHECK(!events(&a));
        CHECK(a.p_err < 1e-12 && a.l_err < 1e-12);
        CHECK(a.damp > 0.5);
        CHECK(a.maxdev < 2e-3);
    }
}

/* §13.10: without contact events halving dt cuts the deviation about 4x; the
 * requirement holds "with each damping option". */
TEST(damped_balance_second_order)
{
    const char *names[] = {"viscous", "viscoelastic"};
    const double coefs[] = {0.1, 1e-12};
    for (int i = 0; i < 2; i++) {
        cons_run a = run_cluster(names[i], coefs[i], 0.02, 10000, 0.5, 5e6, 0);
        cons_run b = run_cluster(names[i], coefs[i], 0.01, 20000, 0.5, 5e6, 0);
        CHECK(a.ok && b.ok);
        print_run("quiet", names[i], 0.01, &b);
        printf("quiet   %s: halving dt cuts the deviation %.2fx (expected about 4x)\n", names[i], a.maxdev / b.maxdev);
        CHECK(!events(&a) && !events(&b));
        CHECK(a.maxdev / b.maxdev > 3.0);
    }
}

TEST(conservation_with_events)
{
    const char *names[] = {"none", "viscous", "viscoelastic"};
    const double coefs[] = {0.0, 0.1, 1e-12};
    for (int i = 0; i < 3; i++) {
        cons_run a = run_cluster(names[i], coefs[i], 0.02, 10000, 0.5, 5e6, 1);
        cons_run b = run_cluster(names[i], coefs[i], 0.01, 20000, 0.5, 5e6, 1);
        CHECK(a.ok && b.ok);
        print_run("events", names[i], 0.02, &a);
        print_run("events", names[i], 0.01, &b);
        printf("events  %s: halving dt cuts the deviation %.3fx (expected at least 2x)\n", names[i],
               a.maxdev / b.maxdev);
        CHECK(a.c.created > 0 && a.c.deleted > 0);
        CHECK(a.c.inel_sliding > 100 && a.c.inel_rolling > 100 && a.c.inel_twisting > 100);
        CHECK(a.p_err < 1e-12 && a.l_err < 1e-12);
        CHECK(b.p_err < 1e-12 && b.l_err < 1e-12);
        /* the event errors are first order (creation and breaking detected at
         * step boundaries, the saturated springs overshoot by one step), so
         * the ratio tends to 2; 5% is left for the second-order part */
        CHECK(a.maxdev / b.maxdev >= 1.9);
    }
}

/* Without arguments: every case but damped_balance_second_order, which runs
 * as its own ctest entry (argument "damped_balance") so that its known
 * failure (/work/core_bugs.md) does not hide the other cases. */
int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "damped_balance") == 0) {
        RUN(damped_balance_second_order);
        return test_summary();
    }
    RUN(conservation_undamped);
    RUN(conservation_damped);
    RUN(conservation_with_events);
    return test_summary();
}
