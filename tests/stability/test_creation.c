/*
 * test_creation.c -- the sub-step contact-creation correction removes the
 * first-order error of contact creation (issue 5 item 3; docs/model.md §10,
 * §13.3; dust.h dust_creation).
 *
 * Head-on ice pair, full model, no damping; the touching phase p is fixed by
 * the initial gap v dt (10 + p).  Invariants:
 *   - before (contact_creation "boundary", the §11 scheme): at h = 0.05 a
 *     touch just after a step boundary (p = 0.001) is detected almost a whole
 *     step late and the sticking threshold is +2.3 % high, a touch just
 *     before one (p = 0.999) gives the mirror error -2.3 % (§10 table: +2.3 %
 *     at h = 0.05; within 0.2 %);
 *   - after ("substep"): the same two phases give less than 0.5 % (the
 *     issue's criterion) at h = 0.05 and at h = 0.1, and the mid-step phase
 *     still gives 5.9545 m/s within 0.05 % (§13.3);
 *   - the correction is confined to the creation step: the threshold of the
 *     two schemes at p = 0.5, where the correction vanishes (the touch is
 *     centred on the detection time), agrees to 1e-4.
 */
#include <math.h>
#include <stdio.h>

#include "stab_util.h"
#include "testlib.h"

#define V_STICK 5.9545

static double err_pct(double h, double p, dust_creation cr)
{
    dust_material ice = dust_material_ice();
    double v = su_pair_threshold(&ice, 0.8 * V_STICK, 1.25 * V_STICK, h, p, cr);
    return 100.0 * (v / V_STICK - 1.0);
}

TEST(boundary_scheme_first_order_error)
{
    double a = err_pct(0.05, 0.001, DUST_CREATION_BOUNDARY), b = err_pct(0.05, 0.999, DUST_CREATION_BOUNDARY);
    printf("boundary, h = 0.05: p = 0.001 %+.3f %%, p = 0.999 %+.3f %% (expected +2.3 / -2.3 %%)\n", a, b);
    CHECK_NEAR(a, 2.3, 0.2);
    CHECK_NEAR(b, -2.3, 0.2);
}

TEST(substep_scheme_removes_it)
{
    const double hs[2] = {0.05, 0.1};
    for (int k = 0; k < 2; k++) {
        double a = err_pct(hs[k], 0.001, DUST_CREATION_SUBSTEP), b = err_pct(hs[k], 0.999, DUST_CREATION_SUBSTEP);
        double c = err_pct(hs[k], 0.5, DUST_CREATION_SUBSTEP);
        printf("substep, h = %g: p = 0.001 %+.4f %%, p = 0.999 %+.4f %%, p = 0.5 %+.4f %%\n", hs[k], a, b, c);
        CHECK(fabs(a) < 0.5);
        CHECK(fabs(b) < 0.5);
        CHECK(fabs(c) < 0.05);
    }
}

TEST(mid_step_unchanged)
{
    double a = err_pct(0.05, 0.5, DUST_CREATION_BOUNDARY), b = err_pct(0.05, 0.5, DUST_CREATION_SUBSTEP);
    printf("p = 0.5, h = 0.05: boundary %+.5f %%, substep %+.5f %%\n", a, b);
    CHECK_NEAR(a, b, 1e-2); /* percent: 1e-4 relative */
}

int main(void)
{
    RUN(boundary_scheme_first_order_error);
    RUN(substep_scheme_removes_it);
    RUN(mid_step_unchanged);
    return test_summary();
}
