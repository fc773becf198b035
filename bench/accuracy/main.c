/*
 * bench_accuracy -- what accuracy costs: the engine's errors against analytic
 * values and against a small-step reference, for each time step h = dt/t_c
 * and both contact-creation schemes (dust.h: dust_creation), with the CPU
 * cost per simulated microsecond.  bench/accuracy.sh drives it and
 * docs/accuracy.md shows the result.
 *
 *   bench_accuracy list  [--quick]
 *       the tasks, one per line, most expensive first (for xargs -P)
 *   bench_accuracy task  --raw DIR [--quick] WORDS...
 *       runs one task and writes its raw rows to DIR/<words joined by _>.csv
 *       (written to a temporary name and renamed, so a file that exists is
 *       complete and an interrupted table can be resumed)
 *   bench_accuracy table --raw DIR --out DIR [--quick] [--command TEXT] [--machine TEXT] [--revision TEXT]
 *       reads every .csv file of DIR, writes OUT/accuracy.csv and OUT/accuracy.md
 *
 * Tasks (docs/model.md section numbers; S = boundary | substep, H = h):
 *   pair S H D        head-on ice pair (§13.3), damping D = none or viscous
 *                     with zeta = 0.05.  The sticking threshold by bisection
 *                     at each touching phase p (initial gap v dt (10 + p),
 *                     touch at the fraction p of a step) against 5.9545 m/s
 *                     (none) or 8.968 m/s (viscous 0.05, §9 table).  For D =
 *                     none also the restitution coefficient at 6.5, 8 and
 *                     10 m/s against e = sqrt(1 - (5.9545/v)^2), every phase.
 *   cluster S H K     the energy balance E_tot of §12 without damping over
 *                     200 t_c of simulated time, sampled every t_c: K =
 *                     single, the 86-particle CPE cluster of
 *                     tests/physics/test_conservation.c (velocities ~0.5 m/s,
 *                     spins ~5e6 rad/s, no contact events); K = events, two
 *                     26-particle clusters meeting at 10 m/s (contacts are
 *                     created and deleted).  Row: max |E_tot(t) - E_tot(0)| /
 *                     E_kin(0).
 *   agg S H R V SEED  a collision of two CPE aggregates R_agg/r1 = R at V m/s
 *                     through the job API (set-up §15, stopping rule §16),
 *                     one thread: N_lar, f_gro, outcome class, energy drift,
 *                     simulated time and CPU seconds.
 *   drift S H R V SEED  the same collision (phi = 0.4) stepped one step at a
 *                     time with the §12 balance evaluated after every step:
 *                     the change of E_tot split by the kind of step -- steps
 *                     in which a contact was created or deleted, steps with
 *                     inelastic corrections but no contact event, and the
 *                     others -- to say where the collision's drift comes
 *                     from.  Runs to the stopping rule's decision
 *                     (R_agg/r1 = 10 at 5, 20, 100 m/s; h = 0.025, 0.05, 0.1).
 *   regime S H R PHI V SEED  the study's regime (issue 12): a head-on
 *                     collision of CPE aggregates with filling factor PHI
 *                     (sticking, bouncing or near the boundary), the default
 *                     stopping rule, h in {0.0125, 0.025, 0.05, 0.1}; row as
 *                     agg plus PHI.  Each run is compared with the same case
 *                     at the case's smallest step with `substep` creation
 *                     (0.0125; 0.025 for the R_agg/r1 = 30 cases, regime_runs).
 *   sens S H R PHI V SEED K  a regime case whose class differed between
 *                     steps, run again with the velocity V (1 + K 1e-4),
 *                     K = 1..n: a change of the size of the default step's
 *                     own error on the two-particle sticking threshold
 *                     (0.012 %).  If the class changes under it at the
 *                     reference step too, the case sits on the sticking/
 *                     bouncing boundary within the step's error, and one
 *                     run's class there cannot tell steps apart; the
 *                     section compares the sticking fraction of the n + 1
 *                     runs (K = 0 is the regime run) between steps.
 *
 * Cost is CPU time of the process (CLOCK_PROCESS_CPUTIME_ID) of
 * single-threaded runs, not wall time: the machines are shared with other
 * jobs.  The cost per simulated microsecond of a (scheme, h) is the total CPU
 * time of its aggregate runs over their total simulated time; every
 * (scheme, h) runs the same set of collisions, so the ratios are fair.
 *
 * The table compares each aggregate run with the run of the same scheme,
 * size, velocity and seed at the smallest step (0.005), and states the
 * floor of that comparison: the two schemes at the smallest step compared
 * with each other (collisions of many particles are chaotic, so any change
 * of the trajectory changes individual outcomes).  It then applies the
 * rule of the default step (issue 5): the largest h at which, for this h
 * and every smaller one, the worst-phase threshold error stays under 1 %
 * (undamped and damped) and the outcome classes agree with the reference in
 * at least 95 % of the aggregate runs.
 *
 * Files (bench/accuracy/): main.c the verbs; plan.c the plan and `list`;
 * runs.c the experiments and `task`; raw.c reading the raw rows; stats.c
 * the statistics; table.c `table`, the markdown; accuracy.h what they
 * share.
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "accuracy.h"

/* ---------------------------------------------------------------- main */

static void usage(void)
{
    fprintf(stderr, "usage: bench_accuracy list [--quick]\n"
                    "       bench_accuracy task --raw DIR [--quick] pair|cluster|agg|drift|regime|sens WORDS...\n"
                    "       bench_accuracy table --raw DIR --out DIR [--quick] [--command TEXT] "
                    "[--machine TEXT] [--revision TEXT]\n");
}

int main(int argc, char **argv)
{
    bench_args a = bench_parse(argc, argv, "bash bench/accuracy.sh");
    plan pl = plan_make(a.quick);
    pl.no_regime = a.no_regime;
    if (!strcmp(a.verb, "list") && a.nw == 0)
        return cmd_list(&pl) ? 1 : 0;
    if (!strcmp(a.verb, "task") && a.raw)
        return cmd_task(&pl, a.raw, a.nw, a.words) ? 1 : 0;
    if (!strcmp(a.verb, "table") && a.raw && a.outdir && a.nw == 0)
        return cmd_table(&pl, a.raw, a.outdir, a.command, a.machine, a.revision) ? 1 : 0;
    usage();
    return 2;
}
