/*
 * testlib.h -- a minimal test harness: checks count, never abort, and the
 * program ends with the plain closing line "N passed, N failed" that CI reads.
 *
 *   TEST(name) { CHECK(cond); CHECK_CLOSE(a, b, rtol); CHECK_NEAR(a, b, atol); }
 *   int main(void) { RUN(name); return test_summary(); }
 */
#ifndef DUST_TESTLIB_H
#define DUST_TESTLIB_H
#include <math.h>
#include <stdio.h>

static int test_passed_, test_failed_, test_cur_failed_;
static const char *test_cur_name_;

#define TEST(name) static void name(void)

#define CHECK(cond)                                                                                  \
    do {                                                                                             \
        if (!(cond)) {                                                                               \
            fprintf(stderr, "%s:%d: %s: CHECK failed: %s\n", __FILE__, __LINE__, test_cur_name_, #cond); \
            test_cur_failed_ = 1;                                                                    \
        }                                                                                            \
    } while (0)

/* |a - b| <= rtol * |b|  (relative to the expected value b) */
#define CHECK_CLOSE(a, b, rtol)                                                                      \
    do {                                                                                             \
        double a_ = (a), b_ = (b), r_ = (rtol);                                                      \
        if (!(fabs(a_ - b_) <= r_ * fabs(b_))) {                                                     \
            fprintf(stderr, "%s:%d: %s: %s = %.17g, expected %.17g (rel err %.3g > %.3g)\n", __FILE__, \
                    __LINE__, test_cur_name_, #a, a_, b_, fabs(a_ - b_) / fabs(b_), r_);             \
            test_cur_failed_ = 1;                                                                    \
        }                                                                                            \
    } while (0)

#define CHECK_NEAR(a, b, atol)                                                                       \
    do {                                                                                             \
        double a_ = (a), b_ = (b), t_ = (atol);                                                      \
        if (!(fabs(a_ - b_) <= t_)) {                                                                \
            fprintf(stderr, "%s:%d: %s: %s = %.17g, expected %.17g (abs err %.3g > %.3g)\n", __FILE__, \
                    __LINE__, test_cur_name_, #a, a_, b_, fabs(a_ - b_), t_);                        \
            test_cur_failed_ = 1;                                                                    \
        }                                                                                            \
    } while (0)

#define RUN(name)                                                                                    \
    do {                                                                                             \
        test_cur_name_ = #name;                                                                      \
        test_cur_failed_ = 0;                                                                        \
        name();                                                                                      \
        if (test_cur_failed_) {                                                                      \
            test_failed_++;                                                                          \
            fprintf(stderr, "FAIL %s\n", #name);                                                     \
        } else {                                                                                     \
            test_passed_++;                                                                          \
            fprintf(stderr, "ok   %s\n", #name);                                                     \
        }                                                                                            \
    } while (0)

static inline int test_summary(void)
{
    printf("%d passed, %d failed\n", test_passed_, test_failed_);
    return test_failed_ ? 1 : 0;
}
#endif
