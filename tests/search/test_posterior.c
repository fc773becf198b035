/*
 * test_posterior.c -- the posterior of search/search.h against a brute-force
 * computation written here from the model's definition (search.h): direct
 * summation over a small grid, its own Phi and Phi^-1, its own quantiles.
 * Also the curve band and the pooled fit.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "search.h"
#include "testlib.h"

/* ---- the reference: nothing from the library but the spec ---- */

static double ref_phi(double u) { return 0.5 * (1.0 + erf(u / sqrt(2.0))); }

static double ref_phi_inv(double p)
{
    double u = 0;
    for (int it = 0; it < 100; it++) { /* Newton: Phi(u) = p */
        double f = ref_phi(u) - p, d = exp(-0.5 * u * u) / sqrt(2 * 3.14159265358979323846);
        double step = f / d;
        if (step > 2)
            step = 2;
        if (step < -2)
            step = -2;
        u -= step;
    }
    return u;
}

typedef struct ref {
    size_t nx, ns;
    double *w;     /* [s][j][i] normalised */
    double *marg;  /* nx */
    double *xc, *sig;
    double h, lapse, zt;
} ref;

static double ref_p1(const ref *r, int s, size_t j, size_t i, double x)
{
    double sg = s == 0 ? 1.0 : -1.0;
    return r->lapse / 2 + (1 - r->lapse) * ref_phi(r->zt + sg * (r->xc[i] - x) / r->sig[j]);
}

static void ref_build(ref *r, const dust_search_spec *sp, const dust_search_slot *sl, size_t n)
{
    r->nx = sp->n_xc;
    r->ns = sp->n_sigma;
    r->h = (sp->hi - sp->lo) / (double)r->nx;
    r->lapse = fmin(sp->lapse, fmin(sp->target, 1 - sp->target));
    r->zt = ref_phi_inv((sp->target - r->lapse / 2) / (1 - r->lapse));
    r->xc = malloc(r->nx * sizeof(double));
    r->sig = malloc(r->ns * sizeof(double));
    r->w = malloc(2 * r->ns * r->nx * sizeof(double));
    r->marg = calloc(r->nx, sizeof(double));
    double smin = sp->sigma_min > 0 ? sp->sigma_min : (sp->hi - sp->lo) / 100;
    double smax = sp->sigma_max > 0 ? sp->sigma_max : (sp->hi - sp->lo) / 2;
    for (size_t i = 0; i < r->nx; i++)
        r->xc[i] = sp->lo + (i + 0.5) * r->h;
    for (size_t j = 0; j < r->ns; j++)
        r->sig[j] = r->ns == 1 ? smin : smin * pow(smax / smin, (double)j / (double)(r->ns - 1));
    double tot = 0;
    for (int s = 0; s < 2; s++)
        for (size_t j = 0; j < r->ns; j++)
            for (size_t i = 0; i < r->nx; i++) {
                double v = s == 0 ? sp->p_falling : 1 - sp->p_falling; /* uniform in x_c and ln sigma */
                for (size_t k = 0; k < n; k++) {
                    if (sl[k].state == DUST_SEARCH_SUCCESS)
                        v *= ref_p1(r, s, j, i, sl[k].x);
                    else if (sl[k].state == DUST_SEARCH_FAILURE)
                        v *= 1 - ref_p1(r, s, j, i, sl[k].x);
                }
                r->w[((size_t)s * r->ns + j) * r->nx + i] = v;
                tot += v;
            }
    for (size_t c = 0; c < 2 * r->ns * r->nx; c++) {
        r->w[c] /= tot;
        r->marg[c % r->nx] += r->w[c];
    }
}

static void ref_free(ref *r)
{
    free(r->w), free(r->marg), free(r->xc), free(r->sig);
}

/* quantile of the density constant on each cell */
static double ref_quantile(const ref *r, double lo, double q)
{
    double cum = 0;
    for (size_t i = 0; i < r->nx; i++) {
        if (cum + r->marg[i] >= q && r->marg[i] > 0)
            return lo + r->h * (i + (q - cum) / r->marg[i]);
        cum += r->marg[i];
    }
    return lo + r->h * r->nx;
}

static dust_search_spec small_spec(void)
{
    dust_search_spec sp;
    dust_search_spec_init(&sp);
    sp.lo = 0.4;
    sp.hi = 0.7;
    sp.budget = 20;
    sp.batch = 2;
    sp.precision = 0.02;
    sp.n_xc = 9;
    sp.n_sigma = 4;
    return sp;
}

static void compare(const dust_search_spec *sp, const dust_search_slot *sl, size_t n)
{
    ref r;
    ref_build(&r, sp, sl, n);
    dust_search_summary s;
    double *marg = malloc(sp->n_xc * sizeof(double));
    char msg[256];
    CHECK(dust_search_posterior(sp, sl, n, &s, marg, msg, sizeof msg) == DUST_SEARCH_OK);
    double mean = 0, var = 0, smean = 0, pf = 0;
    for (size_t i = 0; i < r.nx; i++) {
        CHECK_NEAR(marg[i], r.marg[i], 1e-12);
        mean += r.marg[i] * r.xc[i];
    }
    for (size_t i = 0; i < r.nx; i++)
        var += r.marg[i] * (r.xc[i] - mean) * (r.xc[i] - mean);
    var += r.h * r.h / 12; /* constant density within a cell */
    for (int sg = 0; sg < 2; sg++)
        for (size_t j = 0; j < r.ns; j++)
            for (size_t i = 0; i < r.nx; i++) {
                double v = r.w[((size_t)sg * r.ns + j) * r.nx + i];
                smean += v * r.sig[j];
                if (sg == 0)
                    pf += v;
            }
    CHECK_NEAR(s.mean, mean, 1e-12);
    CHECK_NEAR(s.sd, sqrt(var), 1e-12);
    CHECK_NEAR(s.median, ref_quantile(&r, sp->lo, 0.5), 1e-10);
    CHECK_NEAR(s.ci95[0], ref_quantile(&r, sp->lo, 0.025), 1e-10);
    CHECK_NEAR(s.ci95[1], ref_quantile(&r, sp->lo, 0.975), 1e-10);
    CHECK_NEAR(s.ci68[0], ref_quantile(&r, sp->lo, 0.15865525393145705), 1e-10);
    CHECK_NEAR(s.ci68[1], ref_quantile(&r, sp->lo, 0.84134474606854293), 1e-10);
    CHECK_NEAR(s.sigma_mean, smean, 1e-12);
    CHECK_NEAR(s.p_falling, pf, 1e-12);

    /* the band of P(success | x): mean and quantiles by sorting every cell */
    double xs[3] = {0.41, sp->lo + 4.5 * r.h, 0.66};
    double cm[3], clo[3], chi[3];
    CHECK(dust_search_curve(sp, sl, n, xs, 3, 0.9, cm, clo, chi, msg, sizeof msg) == DUST_SEARCH_OK);
    size_t nc = 2 * r.ns * r.nx;
    double *pv = malloc(nc * sizeof(double)), *wv = malloc(nc * sizeof(double));
    for (int q = 0; q < 3; q++) {
        double m = 0;
        size_t c = 0;
        for (int sg = 0; sg < 2; sg++)
            for (size_t j = 0; j < r.ns; j++)
                for (size_t i = 0; i < r.nx; i++, c++) {
                    pv[c] = ref_p1(&r, sg, j, i, xs[q]);
                    wv[c] = r.w[c];
                    m += wv[c] * pv[c];
                }
        CHECK_NEAR(cm[q], m, 1e-12);
        /* weighted 5 % and 95 % points: the smallest p whose lower mass reaches them */
        double qa = 0.05, qb = 0.95, a = -1, b = -1;
        for (size_t u = 0; u < nc; u++) {
            double below = 0;
            for (size_t v = 0; v < nc; v++)
                if (pv[v] <= pv[u])
                    below += wv[v];
            if (below >= qa - 1e-12 && (a < 0 || pv[u] < a))
                a = pv[u];
            if (below >= qb - 1e-12 && (b < 0 || pv[u] < b))
                b = pv[u];
        }
        CHECK_NEAR(clo[q], a, 1e-9);
        CHECK_NEAR(chi[q], b, 1e-9);
    }
    free(pv), free(wv);
    free(marg);
    ref_free(&r);
}

TEST(posterior_prior_only)
{
    dust_search_spec sp = small_spec();
    compare(&sp, NULL, 0);
    dust_search_summary s;
    CHECK(dust_search_posterior(&sp, NULL, 0, &s, NULL, NULL, 0) == DUST_SEARCH_OK);
    CHECK_NEAR(s.mean, 0.55, 1e-12);
    CHECK_NEAR(s.sd, 0.3 / sqrt(12.0), 1e-12); /* uniform on the range */
    CHECK_NEAR(s.p_falling, 0.5, 1e-12);
}

TEST(posterior_against_brute_force)
{
    dust_search_spec sp = small_spec();
    /* on-grid (table) and off-grid (direct) points, every state */
    double h = 0.3 / 9;
    dust_search_slot sl[] = {
        {0.4 + 2.5 * h, DUST_SEARCH_SUCCESS}, {0.4 + 6.5 * h, DUST_SEARCH_FAILURE}, {0.523, DUST_SEARCH_SUCCESS},
        {0.61, DUST_SEARCH_FAILURE},         {0.58, DUST_SEARCH_VOID},             {0.5, DUST_SEARCH_PENDING},
        {0.0, DUST_SEARCH_UNCHOSEN},         {0.555, DUST_SEARCH_SUCCESS},         {0.7, DUST_SEARCH_FAILURE},
        {0.4, DUST_SEARCH_SUCCESS},
    };
    compare(&sp, sl, sizeof sl / sizeof sl[0]);
    /* a rising dataset, another target, lapse, prior and sigma range */
    sp.target = 0.3;
    sp.lapse = 0.1;
    sp.p_falling = 0.2;
    sp.sigma_min = 0.01;
    sp.sigma_max = 0.2;
    sp.n_sigma = 5;
    dust_search_slot up[] = {
        {0.45, DUST_SEARCH_FAILURE}, {0.5, DUST_SEARCH_FAILURE}, {0.62, DUST_SEARCH_SUCCESS},
        {0.66, DUST_SEARCH_SUCCESS}, {0.56, DUST_SEARCH_SUCCESS}, {0.54, DUST_SEARCH_FAILURE},
    };
    compare(&sp, up, sizeof up / sizeof up[0]);
    dust_search_summary s;
    CHECK(dust_search_posterior(&sp, up, 6, &s, NULL, NULL, 0) == DUST_SEARCH_OK);
    CHECK(s.p_falling < 0.01); /* success above: rising */
    CHECK(s.n_success == 3 && s.n_failure == 3);
    /* lapse 0 and a target the lapse must shrink for */
    sp.lapse = 0;
    compare(&sp, up, 6);
    sp.lapse = 0.3;
    sp.target = 0.05;
    compare(&sp, up, 6);
    /* one sigma */
    sp = small_spec();
    sp.n_sigma = 1;
    compare(&sp, sl, sizeof sl / sizeof sl[0]);
}

TEST(posterior_order_free_and_void_free)
{
    dust_search_spec sp = small_spec();
    sp.n_xc = 61;
    dust_search_slot a[] = {{0.45, DUST_SEARCH_SUCCESS}, {0.5, DUST_SEARCH_SUCCESS}, {0.62, DUST_SEARCH_FAILURE},
                            {0.58, DUST_SEARCH_VOID},    {0.55, DUST_SEARCH_FAILURE}};
    dust_search_slot b[] = {{0.55, DUST_SEARCH_FAILURE}, {0.62, DUST_SEARCH_FAILURE}, {0.45, DUST_SEARCH_SUCCESS},
                            {0.5, DUST_SEARCH_SUCCESS}};
    dust_search_summary sa, sb;
    CHECK(dust_search_posterior(&sp, a, 5, &sa, NULL, NULL, 0) == DUST_SEARCH_OK);
    CHECK(dust_search_posterior(&sp, b, 4, &sb, NULL, NULL, 0) == DUST_SEARCH_OK);
    CHECK_NEAR(sa.mean, sb.mean, 1e-13);
    CHECK_NEAR(sa.sd, sb.sd, 1e-13);
    CHECK_NEAR(sa.ci95[0], sb.ci95[0], 1e-12);
    CHECK(sa.p_falling > 0.9);
    CHECK(sa.mean > 0.5 && sa.mean < 0.55);
}

/* the pooled fit finds a known slope from groups whose thresholds lie on a line */
TEST(pooled_recovers_slope)
{
    dust_search_spec sp = small_spec();
    sp.n_xc = 301;
    const double g[4] = {8, 10, 12, 14}, a = 0.55, b = -0.08, gref = pow(8.0 * 10 * 12 * 14, 0.25);
    double *m[4];
    for (int k = 0; k < 4; k++) {
        m[k] = calloc(sp.n_xc, sizeof(double));
        double c = a + b * log(g[k] / gref), s = 0.004, t = 0;
        for (unsigned i = 0; i < sp.n_xc; i++) {
            double x = dust_search_xc_at(&sp, i);
            m[k][i] = exp(-0.5 * (x - c) * (x - c) / (s * s));
            t += m[k][i];
        }
        for (unsigned i = 0; i < sp.n_xc; i++)
            m[k][i] /= t;
    }
    dust_search_pooled_out o;
    char msg[256];
    CHECK(dust_search_pooled(&sp, 4, g, (const double *const *)m, &o, msg, sizeof msg) == DUST_SEARCH_OK);
    CHECK_NEAR(o.g_ref, gref, 1e-9);
    CHECK_NEAR(o.b_mean, b, 0.01);
    CHECK_NEAR(o.a_mean, a, 0.003);
    CHECK(o.b_ci95[0] < b && b < o.b_ci95[1]);
    CHECK(o.b_ci68[0] > o.b_ci95[0] && o.b_ci68[1] < o.b_ci95[1]);
    CHECK(o.p_b_negative > 0.99);
    CHECK(o.b_sd > 0 && o.b_sd < 0.03);
    /* refused: one group, two equal keys, a key <= 0 */
    CHECK(dust_search_pooled(&sp, 1, g, (const double *const *)m, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, "search.pooled", 13) == 0);
    const double same[2] = {10, 10}, neg[2] = {-1, 10};
    CHECK(dust_search_pooled(&sp, 2, same, (const double *const *)m, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(dust_search_pooled(&sp, 2, neg, (const double *const *)m, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    for (int k = 0; k < 4; k++)
        free(m[k]);
}

int main(void)
{
    RUN(posterior_prior_only);
    RUN(posterior_against_brute_force);
    RUN(posterior_order_free_and_void_free);
    RUN(pooled_recovers_slope);
    return test_summary();
}
