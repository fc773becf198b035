/*
 * progress.c -- step-rate EMA, ETA and the progress line (progress.h).
 *
 * Layout: clock, rate windows, ETA, formatting helpers.
 */
#define _POSIX_C_SOURCE 200809L

#include "progress.h"

#include "dustcli.h"
#include "json.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

double progress_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double progress_unix_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void progress_rate_init(progress_rate *r, double now, int64_t step)
{
    r->t0 = now;
    r->step0 = step;
    r->ema = NAN;
}

void progress_rate_sample(progress_rate *r, double now, int64_t step)
{
    double dt = now - r->t0;
    if (dt < PROGRESS_WINDOW_S)
        return;
    double rate = (double)(step - r->step0) / dt;
    r->ema = isnan(r->ema) ? rate : PROGRESS_EMA_ALPHA * rate + (1.0 - PROGRESS_EMA_ALPHA) * r->ema;
    r->t0 = now;
    r->step0 = step;
}

double progress_eta(const progress_rate *r, const dust_progress *p)
{
    if (!(r->ema > 0.0) || p->max_steps <= 0)
        return NAN;
    int64_t left = p->max_steps - p->step;
    return left > 0 ? (double)left / r->ema : 0.0;
}

int64_t progress_decidable_step(const dust_progress *p)
{
    return p->when_decided ? p->decidable_step : -1;
}

double progress_eta_decidable(const progress_rate *r, const dust_progress *p)
{
    int64_t at = progress_decidable_step(p);
    if (!(r->ema > 0.0) || at < 0 || p->step >= at)
        return NAN;
    return (double)(at - p->step) / r->ema;
}

char *progress_duration(char *buf, size_t cap, double s)
{
    return proto_format_duration(buf, cap, s);
}

char *progress_line(char *buf, size_t cap, const dust_progress *p, const progress_rate *r)
{
    char step[32], rate[32], eta[160], contacts[32], nlar[32], pct[32] = "";
    cli_thousands(step, sizeof step, p->step);
    if (isnan(r->ema))
        snprintf(rate, sizeof rate, "-- steps/s");
    else {
        cli_thousands(rate, sizeof rate, (int64_t)llround(r->ema));
        strncat(rate, " steps/s", sizeof rate - strlen(rate) - 1);
    }
    proto_format_eta(eta, sizeof eta, p->step, progress_decidable_step(p), p->decidable_time,
                     progress_eta_decidable(r, p), progress_eta(r, p));
    cli_thousands(contacts, sizeof contacts, p->contacts);
    cli_thousands(nlar, sizeof nlar, (int64_t)p->n_largest);
    if (p->max_time > 0 && isfinite(p->max_time))
        snprintf(pct, sizeof pct, " (%.1f%%)", 100.0 * p->time / p->max_time);
    snprintf(buf, cap, "step %s  t %.4g s%s  %s  %s  contacts %s  N_lar %s", step, p->time, pct, rate, eta,
             contacts, nlar);
    return buf;
}
