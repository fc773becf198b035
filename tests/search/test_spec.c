/*
 * test_spec.c -- bad search specs are refused by every entry point of
 * search/search.h with a message that starts with the field's name, and
 * change nothing; the defaults are those the header states.
 */
#include <math.h>
#include <string.h>

#include "search.h"
#include "testlib.h"

static dust_search_spec good(void)
{
    dust_search_spec sp;
    dust_search_spec_init(&sp);
    sp.lo = 0.4;
    sp.hi = 0.7;
    sp.budget = 40;
    sp.batch = 2;
    sp.precision = 0.02;
    return sp;
}

/* the spec is refused by check, plan, posterior, curve and pooled, naming field */
static void refused(const dust_search_spec *sp, const char *field)
{
    char msg[512];
    size_t n = strlen(field);
    memset(msg, 0, sizeof msg);
    CHECK(dust_search_check(sp, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    if (strncmp(msg, field, n) != 0 || msg[n] != ':')
        fprintf(stderr, "  expected '%s: ...', got '%s'\n", field, msg);
    CHECK(strncmp(msg, field, n) == 0 && msg[n] == ':');
    dust_search_plan_out o, o0;
    memset(&o, 0x33, sizeof o);
    o0 = o;
    CHECK(dust_search_plan(sp, NULL, 0, &o, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, field, n) == 0);
    CHECK(memcmp(&o, &o0, sizeof o) == 0);
    dust_search_summary s, s0;
    memset(&s, 0x44, sizeof s);
    s0 = s;
    CHECK(dust_search_posterior(sp, NULL, 0, &s, NULL, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, field, n) == 0);
    CHECK(memcmp(&s, &s0, sizeof s) == 0);
    double x = 0.5, m = -7;
    CHECK(dust_search_curve(sp, NULL, 0, &x, 1, 0.95, &m, NULL, NULL, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(m == -7);
    double g[2] = {1, 2}, a[3] = {0}, *mg[2] = {a, a};
    dust_search_pooled_out po;
    CHECK(dust_search_pooled(sp, 2, g, (const double *const *)mg, &po, msg, sizeof msg) == DUST_SEARCH_EINVAL);
    CHECK(strncmp(msg, field, n) == 0);
    /* a NULL message buffer is fine */
    CHECK(dust_search_check(sp, NULL, 0) == DUST_SEARCH_EINVAL);
}

TEST(defaults)
{
    dust_search_spec sp;
    dust_search_spec_init(&sp);
    CHECK(sp.target == 0.5 && sp.batch == 1 && sp.lapse == DUST_SEARCH_DEFAULT_LAPSE);
    CHECK(sp.p_falling == 0.5 && sp.n_xc == DUST_SEARCH_DEFAULT_NXC && sp.n_sigma == DUST_SEARCH_DEFAULT_NSIGMA);
    CHECK(sp.cost == NULL && sp.sigma_min == 0 && sp.sigma_max == 0);
    CHECK(dust_search_check(&sp, NULL, 0) == DUST_SEARCH_EINVAL); /* range, budget, precision unset */
    sp = good();
    char msg[256] = "untouched";
    CHECK(dust_search_check(&sp, msg, sizeof msg) == DUST_SEARCH_OK);
    CHECK(strcmp(msg, "untouched") == 0);
    CHECK_NEAR(dust_search_xc_at(&sp, 0), 0.4 + 0.3 / 201 / 2, 1e-15);
}

TEST(each_field)
{
    dust_search_spec sp;
#define BAD(field, stmt)                                                                                     \
    do {                                                                                                     \
        sp = good();                                                                                         \
        stmt;                                                                                                \
        refused(&sp, field);                                                                                 \
    } while (0)
    BAD("search.range", sp.lo = 0.7);
    BAD("search.range", sp.hi = 0.3);
    BAD("search.range", sp.lo = NAN);
    BAD("search.range", sp.hi = INFINITY);
    BAD("search.range", (sp.lo = -1e308, sp.hi = 1e308));
    BAD("search.target", sp.target = 0);
    BAD("search.target", sp.target = 1);
    BAD("search.target", sp.target = NAN);
    BAD("search.budget", sp.budget = 0);
    BAD("search.budget", sp.budget = DUST_SEARCH_MAX_BUDGET + 1);
    BAD("search.batch", sp.batch = 0);
    BAD("search.batch", sp.batch = 41); /* above budget */
    BAD("search.min_runs", sp.min_runs = DUST_SEARCH_MAX_BUDGET + 1);
    BAD("search.batch", (sp.budget = 100, sp.batch = DUST_SEARCH_MAX_BATCH + 1));
    BAD("search.precision", sp.precision = 0);
    BAD("search.precision", sp.precision = -0.01);
    BAD("search.precision", sp.precision = NAN);
    BAD("search.precision", sp.precision = INFINITY);
    BAD("search.lapse", sp.lapse = 0.5);
    BAD("search.lapse", sp.lapse = -0.01);
    BAD("search.lapse", sp.lapse = NAN);
    BAD("search.p_falling", sp.p_falling = 0);
    BAD("search.p_falling", sp.p_falling = 1);
    BAD("search.sigma_min", sp.sigma_min = -1);
    BAD("search.sigma_min", sp.sigma_min = NAN);
    BAD("search.sigma_max", sp.sigma_max = -1);
    BAD("search.sigma_max", (sp.sigma_min = 0.1, sp.sigma_max = 0.05));
    BAD("search.sigma_max", sp.sigma_min = 1.0); /* above the default maximum (range / 2) */
    BAD("search.n_xc", sp.n_xc = 2);
    BAD("search.n_xc", sp.n_xc = DUST_SEARCH_MAX_NXC + 1);
    BAD("search.n_sigma", sp.n_sigma = 0);
    BAD("search.n_sigma", sp.n_sigma = DUST_SEARCH_MAX_NSIGMA + 1);
#undef BAD
    /* the edges that are allowed */
    sp = good();
    sp.batch = DUST_SEARCH_MAX_BATCH;
    sp.lapse = 0;
    sp.target = 0.01; /* the lapse shrinks to the target */
    sp.n_xc = 3;
    sp.n_sigma = 1;
    CHECK(dust_search_check(&sp, NULL, 0) == DUST_SEARCH_OK);
    sp.lapse = 0.49;
    CHECK(dust_search_check(&sp, NULL, 0) == DUST_SEARCH_OK);
    dust_search_plan_out o;
    CHECK(dust_search_plan(&sp, NULL, 0, &o, NULL, 0) == DUST_SEARCH_OK);
    CHECK(o.n_new == DUST_SEARCH_MAX_BATCH);
    /* a short message buffer is cut, not overrun */
    sp = good();
    sp.budget = 0;
    char tiny[8];
    memset(tiny, 'x', sizeof tiny);
    CHECK(dust_search_check(&sp, tiny, 6) == DUST_SEARCH_EINVAL);
    CHECK(tiny[5] == '\0' && tiny[6] == 'x');
}

int main(void)
{
    RUN(defaults);
    RUN(each_field);
    return test_summary();
}
