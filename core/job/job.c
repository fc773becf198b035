/*
 * job.c -- one whole run: set-up, time stepping with the stopping rule, and
 * the result record (docs/model.md §15, §16; result fields in dust.h).
 *
 * Life of a job:
 *   new      copy and resolve the scene (dust_scene_resolve), build the
 *            system (dust_collision_build or dust_pair_build), create the
 *            simulation with {effects, time_step, threads, skin = default},
 *            record the initial energy and coordination number.
 *   advance  steps in chunks that end exactly at the check steps.  The check
 *            steps are the multiples of K = max(1, round(check_interval/dt)),
 *            fixed at creation, so the trajectory and every decision are
 *            independent of how a caller slices its calls.  At each check
 *            (and at the last step) the fragments are computed and the rule
 *            applied (outcome.c): an increase of the cumulative
 *            created/deleted counters since the previous check dates a
 *            contact event at this check; a rise of the largest fragment's
 *            origin separation by more than stretch_tolerance since its low
 *            dates a stretch event; inelastic work beyond dissipation_rate
 *            E_kin(0) (interval / T_R) in the interval since the previous
 *            check dates a dissipation event.  The first check at which
 *            the outcome is decided is recorded (step, time, N_lar,
 *            fragments, class) and the rule is not evaluated again.  The
 *            run ends there (if stop.when_decided) or after max_steps =
 *            ceil(max_time/dt).  The rule only reads the state, so the
 *            trajectory, and with it the recorded decision, is the same
 *            either way.  Since the rule needs t >= min_time, the first
 *            check step at or after min_time is the earliest decision
 *            (dust_progress.decidable_step, for progress reports).
 *   result   the state now: fragments, N_lar, f_gro, class, energies,
 *            counters; for pair scenes also the relative velocity along the
 *            line of centres, (v_j - v_i) . unit(x_j - x_i) (> 0 receding),
 *            whether the two are stuck (one fragment) and the restitution
 *            coefficient (v_after / v_initial; 0 when stuck).
 * A failure of the integrator is sticky: the job keeps returning it.
 * Units SI (s, m, m/s, J).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "job/outcome.h"

struct dust_job {
    dust_scene scene; /* resolved */
    dust_sim *sim;
    size_t n_target, n_projectile;
    dust_aggregate_report aggregates[2]; /* set-up reports of target and projectile */
    int n_materials;                     /* the system's material table (for the result) */
    dust_material materials[DUST_MAX_MATERIALS];
    double coordination_initial;
    dust_energy energy_initial;
    int64_t max_steps;
    int64_t check_every; /* K steps between checks */
    int64_t next_check;  /* step number of the next check */
    int64_t seen_events; /* the contact events' signature at the last check (job_events) */
    double t_last_event; /* s; -inf before the first contact event */
    double t_last_stretch, stretch_low;   /* s, m (outcome.c: events) */
    double t_last_dissipation, inel_prev; /* s, J */
    size_t n_largest, n_fragments; /* as of the last check */
    bool finished;
    dust_stop_reason reason;
    dust_decision decision; /* the first decided check */
    dust_status failure; /* DUST_OK unless the integrator failed */
};

const char *dust_outcome_name(dust_outcome o)
{
    switch (o) {
    case DUST_OUTCOME_STICKING:
        return "sticking";
    case DUST_OUTCOME_BOUNCING:
        return "bouncing";
    case DUST_OUTCOME_FRAGMENTATION:
        return "fragmentation";
    }
    return "unknown";
}

const char *dust_stop_reason_name(dust_stop_reason r)
{
    switch (r) {
    case DUST_STOP_NONE:
        return "running";
    case DUST_STOP_DECIDED:
        return "decided";
    case DUST_STOP_MAX_TIME:
        return "max_time";
    }
    return "unknown";
}

/* The contact events' signature (dust_stop.events): a value that changes
 * at every event.  ALL: created + deleted, the cumulative counters.
 * OUTCOME: FNV-1a over the contacts between a target grain (index <
 * n_target) and a projectile grain, in canonical order, then the number of
 * fragments and the size of the largest (f, of the same state); the top
 * bit cleared so that it never equals a counter sum's sign.  A pass over
 * the contacts per check: O(contacts), like the fragments. */
static dust_status job_events(const dust_job *j, const dust_fragments *f, int64_t *sig)
{
    if (j->scene.stop.events != DUST_EVENTS_OUTCOME) {
        dust_counters c;
        dust_sim_counters(j->sim, &c);
        *sig = c.created + c.deleted;
        return DUST_OK;
    }
    size_t n = dust_sim_contacts(j->sim, NULL, 0);
    int32_t *pairs = n ? malloc(2 * n * sizeof *pairs) : NULL;
    if (n && !pairs)
        return DUST_ENOMEM;
    n = dust_sim_contacts(j->sim, pairs, n);
    uint64_t h = DUST_FNV1A_BASIS;
    const int32_t nt = (int32_t)j->n_target;
    uint64_t between = 0;
    for (size_t k = 0; k < n; k++) {
        if ((pairs[2 * k] < nt) == (pairs[2 * k + 1] < nt))
            continue;
        h = dust_fnv1a(h, &pairs[2 * k], 2 * sizeof *pairs);
        between++;
    }
    free(pairs);
    uint64_t tail[3] = {between, (uint64_t)f->n_fragments, (uint64_t)(f->n_fragments ? f->sizes[0] : 0)};
    h = dust_fnv1a(h, tail, sizeof tail);
    *sig = (int64_t)(h >> 1);
    return DUST_OK;
}

/* Inelastic work so far (J): what the sliding, rolling and twisting
 * corrections dissipated. */
static double job_inelastic(const dust_sim *s)
{
    dust_energy e;
    dust_sim_booked(s, &e);
    return e.inel_sliding + e.inel_rolling + e.inel_twisting;
}

static double job_f_gro(const dust_job *j, size_t n_largest)
{
    return j->n_projectile ? ((double)n_largest - (double)j->n_target) / (double)j->n_projectile : 0.0;
}

/* One outcome check at the current step: dates the events of outcome.c,
 * applies the rule, records the first decision, sets finished/reason. */
static dust_status job_check(dust_job *j, bool last_step, char *err, size_t errlen)
{
    const double t = dust_sim_time(j->sim);
    const dust_stop *stop = &j->scene.stop;
    dust_fragments f;
    dust_status st = dust_sim_fragments(j->sim, &f);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "outcome check: cannot compute fragments (%s)", dust_strerror(st));
        return st;
    }
    int64_t ev;
    if ((st = job_events(j, &f, &ev)) != DUST_OK) {
        dust_fragments_free(&f);
        if (err)
            snprintf(err, errlen, "outcome check: %s", dust_strerror(st));
        return st;
    }
    bool contact_event = ev != j->seen_events;
    if (contact_event) {
        j->seen_events = ev;
        j->t_last_event = t;
    }
    j->n_fragments = f.n_fragments;
    j->n_largest = f.n_fragments ? f.sizes[0] : 0;

    /* stretch of the largest fragment: a rise of the origin separation
     * since its low; the low restarts at every event */
    double d = dust_fragment_origin_separation(j->sim, &f, j->n_target);
    if (isnan(d) || contact_event || isnan(j->stretch_low)) {
        j->stretch_low = d;
    } else if (d - j->stretch_low > stop->stretch_tolerance) {
        j->t_last_stretch = t;
        j->stretch_low = d;
    } else if (d < j->stretch_low) {
        j->stretch_low = d;
    }
    /* dissipation in the interval since the previous check (a multiple of K
     * steps back; the last check, at max_steps, may come sooner) */
    double inel = job_inelastic(j->sim);
    int64_t step = dust_sim_steps(j->sim);
    double interval = (double)(step - (step - 1) / j->check_every * j->check_every) * dust_sim_dt(j->sim);
    double e_kin0 = j->energy_initial.kin_trans + j->energy_initial.kin_rot;
    double t_r = dust_scene_crossing_time(&j->scene);
    if (inel - j->inel_prev > stop->dissipation_rate * e_kin0 * interval / t_r)
        j->t_last_dissipation = t;
    j->inel_prev = inel;

    double t_quiet = fmax(j->t_last_event, fmax(j->t_last_stretch, j->t_last_dissipation));
    bool decided = false;
    if (!j->decision.reached)
        st = dust_outcome_decided(j->sim, &f, stop, t_quiet, &decided);
    dust_fragments_free(&f);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "outcome check: %s", dust_strerror(st));
        return st;
    }
    if (decided) {
        dust_decision *dc = &j->decision;
        dc->reached = true;
        dc->step = step;
        dc->time = t;
        dc->n_largest = j->n_largest;
        dc->n_fragments = j->n_fragments;
        dc->f_gro = job_f_gro(j, j->n_largest);
        dc->outcome = dust_outcome_classify(j->n_largest, j->n_target, j->n_projectile);
    }
    if (decided && stop->when_decided) {
        j->finished = true;
        j->reason = DUST_STOP_DECIDED;
    } else if (last_step) {
        j->finished = true;
        j->reason = DUST_STOP_MAX_TIME;
    }
    return DUST_OK;
}

dust_status dust_job_new(dust_job **out, const dust_scene *sc, int threads, char *err, size_t errlen)
{
    return dust_job_new_loaded(out, sc, NULL, threads, err, errlen);
}

dust_status dust_job_new_loaded(dust_job **out, const dust_scene *sc, const dust_particle_set *const loaded[2],
                                int threads, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!out || !sc) {
        if (err)
            snprintf(err, errlen, "dust_job_new: NULL argument");
        return DUST_EINVAL;
    }
    *out = NULL;
    dust_job *j = calloc(1, sizeof *j);
    if (!j) {
        if (err)
            snprintf(err, errlen, "dust_job_new: out of memory");
        return DUST_ENOMEM;
    }
    j->scene = *sc;
    dust_status st = dust_scene_resolve_loaded(&j->scene, loaded, err, errlen);
    if (st != DUST_OK) {
        free(j);
        return st;
    }
    dust_system sys;
    memset(&sys, 0, sizeof sys);
    if (j->scene.kind == DUST_SETUP_COLLISION)
        st = dust_collision_build_loaded(&j->scene, loaded, &sys, &j->aggregates[0], &j->aggregates[1], err,
                                         errlen);
    else
        st = dust_pair_build(&j->scene, &sys, err, errlen);
    if (st != DUST_OK) {
        free(j);
        return st;
    }
    j->n_target = sys.n_target;
    j->n_projectile = sys.n_projectile;
    j->n_materials = sys.n_materials;
    memcpy(j->materials, sys.materials, sizeof j->materials);
    j->coordination_initial = dust_coordination(sys.n, sys.n_contacts);

    dust_sim_params sp;
    memset(&sp, 0, sizeof sp);
    sp.effects = j->scene.effects;
    sp.time_step = j->scene.time_step;
    sp.threads = threads;
    sp.skin = 0.0;
    sp.creation = j->scene.creation;
    sp.engine = j->scene.engine;
    st = dust_sim_new(&j->sim, &sys, &sp, err, errlen);
    dust_system_free(&sys);
    if (st != DUST_OK) {
        free(j);
        return st;
    }
    dust_sim_energy(j->sim, &j->energy_initial);

    const double dt = dust_sim_dt(j->sim);
    const dust_stop *stop = &j->scene.stop;
    j->max_steps = (int64_t)ceil(stop->max_time / dt);
    if (j->max_steps < 1)
        j->max_steps = 1;
    double k = floor(stop->check_interval / dt + 0.5);
    if (!(k >= 1.0))
        k = 1.0;
    if (k > (double)j->max_steps)
        k = (double)j->max_steps;
    j->check_every = (int64_t)k;
    j->next_check = j->check_every;
    j->t_last_event = -INFINITY;
    j->t_last_stretch = -INFINITY;
    j->stretch_low = NAN;
    j->t_last_dissipation = -INFINITY;
    j->inel_prev = job_inelastic(j->sim);
    j->reason = DUST_STOP_NONE;
    memset(&j->decision, 0, sizeof j->decision);
    j->failure = DUST_OK;

    dust_fragments f;
    st = dust_sim_fragments(j->sim, &f);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "dust_job_new: cannot compute fragments (%s)", dust_strerror(st));
        dust_sim_destroy(&j->sim);
        free(j);
        return st;
    }
    j->n_fragments = f.n_fragments;
    j->n_largest = f.n_fragments ? f.sizes[0] : 0;
    st = job_events(j, &f, &j->seen_events);
    dust_fragments_free(&f);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "dust_job_new: %s", dust_strerror(st));
        dust_sim_destroy(&j->sim);
        free(j);
        return st;
    }
    *out = j;
    return DUST_OK;
}

void dust_job_destroy(dust_job **jp)
{
    if (!jp || !*jp)
        return;
    dust_sim_destroy(&(*jp)->sim);
    free(*jp);
    *jp = NULL;
}

dust_status dust_job_advance(dust_job *j, int64_t max_steps, bool *finished, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!j) {
        if (err)
            snprintf(err, errlen, "dust_job_advance: NULL job");
        return DUST_EINVAL;
    }
    if (j->failure != DUST_OK) {
        if (finished)
            *finished = true;
        if (err)
            snprintf(err, errlen, "the job failed earlier: %s", dust_strerror(j->failure));
        return j->failure;
    }
    /* max_steps < 0: no limit (run to the end). */
    int64_t budget = max_steps < 0 ? INT64_MAX : max_steps;
    while (!j->finished && budget > 0) {
        int64_t now = dust_sim_steps(j->sim);
        int64_t stop_at = j->next_check < j->max_steps ? j->next_check : j->max_steps;
        int64_t n = stop_at - now;
        if (n > budget)
            n = budget;
        if (n > 0) {
            dust_status st = dust_sim_step(j->sim, n, err, errlen);
            if (st != DUST_OK) {
                j->failure = st;
                j->finished = true;
                if (finished)
                    *finished = true;
                return st;
            }
            budget -= n;
            now += n;
        }
        if (now == stop_at) {
            dust_status st = job_check(j, now >= j->max_steps, err, errlen);
            if (st != DUST_OK) {
                j->failure = st;
                j->finished = true;
                if (finished)
                    *finished = true;
                return st;
            }
            if (now >= j->next_check)
                j->next_check += j->check_every;
        }
    }
    if (finished)
        *finished = j->finished;
    return DUST_OK;
}

dust_status dust_job_export(const dust_job *j, dust_job_state *out)
{
    memset(out, 0, sizeof *out);
    if (j->failure != DUST_OK)
        return j->failure;
    out->scene = j->scene;
    out->n_target = j->n_target;
    out->n_projectile = j->n_projectile;
    memcpy(out->aggregates, j->aggregates, sizeof out->aggregates);
    out->coordination_initial = j->coordination_initial;
    out->energy_initial = j->energy_initial;
    out->max_steps = j->max_steps;
    out->check_every = j->check_every;
    out->next_check = j->next_check;
    out->seen_events = j->seen_events;
    out->t_last_event = j->t_last_event;
    out->t_last_stretch = j->t_last_stretch;
    out->stretch_low = j->stretch_low;
    out->t_last_dissipation = j->t_last_dissipation;
    out->inelastic_prev = j->inel_prev;
    out->n_largest = j->n_largest;
    out->n_fragments = j->n_fragments;
    out->finished = j->finished;
    out->reason = j->reason;
    out->decision = j->decision;
    return dust_sim_export(j->sim, &out->sim);
}

void dust_job_state_free(dust_job_state *st)
{
    if (st)
        dust_state_free(&st->sim);
}

/* The stopping rule's state of an imported job: event times never in
 * the future, a finite non-negative separation low (or NaN), finite
 * inelastic work, and a decision (if any) at a check already passed. */
static bool job_state_rule_ok(const dust_job_state *st)
{
    const double t = st->sim.time;
    const dust_decision *dc = &st->decision;
    bool ok = !(st->t_last_event > t) && !(st->t_last_stretch > t) && !(st->t_last_dissipation > t) &&
              !isnan(st->t_last_event) && !isnan(st->t_last_stretch) && !isnan(st->t_last_dissipation) &&
              (isnan(st->stretch_low) || (isfinite(st->stretch_low) && st->stretch_low >= 0.0)) &&
              isfinite(st->inelastic_prev);
    if (ok && dc->reached)
        ok = dc->step >= 0 && dc->step <= st->sim.step && !(dc->time > t) && isfinite(dc->time) &&
             dc->n_largest <= st->sim.n && dc->n_fragments <= st->sim.n && (int)dc->outcome >= 0 &&
             (int)dc->outcome <= DUST_OUTCOME_FRAGMENTATION;
    return ok;
}

dust_status dust_job_import(dust_job **out, const dust_job_state *st, int threads, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    *out = NULL;
    dust_scene sc = st->scene;
    dust_status rc = dust_scene_resolve(&sc, err, errlen);
    if (rc != DUST_OK)
        return rc;
    bool same_effects = sc.effects.damping_ratio == st->sim.effects.damping_ratio &&
                        sc.effects.t_vis == st->sim.effects.t_vis;
    for (int k = 0; k < DUST_KIND_COUNT; k++)
        same_effects = same_effects && strncmp(sc.effects.name[k], st->sim.effects.name[k], DUST_EFFECT_NAME_MAX) == 0;
    if (!same_effects || sc.time_step != st->sim.time_step || sc.creation != st->sim.creation) {
        if (err)
            snprintf(err, errlen, "job state: the simulation's effects, step or creation scheme differ from the scene");
        return DUST_EINVAL;
    }
    if (st->check_every < 1 || st->max_steps < 1 || st->next_check < st->check_every ||
        st->n_target + st->n_projectile != st->sim.n || (int)st->reason < DUST_STOP_NONE ||
        (int)st->reason > DUST_STOP_MAX_TIME || st->sim.step > st->max_steps || !job_state_rule_ok(st)) {
        if (err)
            snprintf(err, errlen, "job state: inconsistent stopping-rule state");
        return DUST_EINVAL;
    }
    dust_job *j = calloc(1, sizeof *j);
    if (!j)
        return DUST_ENOMEM;
    rc = dust_sim_import(&j->sim, &st->sim, threads, err, errlen);
    if (rc == DUST_OK && sc.engine != DUST_ENGINE_CPU)
        rc = dust_sim_set_engine(j->sim, sc.engine, err, errlen);
    if (rc != DUST_OK) {
        dust_sim_destroy(&j->sim);
        free(j);
        return rc;
    }
    j->scene = sc;
    j->n_target = st->n_target;
    j->n_projectile = st->n_projectile;
    memcpy(j->aggregates, st->aggregates, sizeof j->aggregates);
    j->n_materials = st->sim.n_materials;
    memcpy(j->materials, st->sim.materials, sizeof j->materials);
    j->coordination_initial = st->coordination_initial;
    j->energy_initial = st->energy_initial;
    j->max_steps = st->max_steps;
    j->check_every = st->check_every;
    j->next_check = st->next_check;
    j->seen_events = st->seen_events;
    j->t_last_event = st->t_last_event;
    j->t_last_stretch = st->t_last_stretch;
    j->stretch_low = st->stretch_low;
    j->t_last_dissipation = st->t_last_dissipation;
    j->inel_prev = st->inelastic_prev;
    j->n_largest = st->n_largest;
    j->n_fragments = st->n_fragments;
    j->finished = st->finished;
    j->reason = st->reason;
    j->decision = st->decision;
    j->failure = DUST_OK;
    *out = j;
    return DUST_OK;
}

dust_status dust_job_set_engine(dust_job *j, dust_engine e, char *err, size_t errlen)
{
    return dust_sim_set_engine(j->sim, e, err, errlen);
}

const dust_scene *dust_job_scene(const dust_job *j)
{
    return &j->scene;
}

const dust_sim *dust_job_sim(const dust_job *j)
{
    return j->sim;
}

size_t dust_job_n_target(const dust_job *j)
{
    return j->n_target;
}

/* The first check step n (a multiple of check_every, or max_steps) whose
 * time n dt -- computed as the engine computes it, (double)n * dt -- is at
 * least stop.min_time, the rule's condition (a) (outcome.c); -1 when even
 * max_steps falls short.  (double)n * dt does not decrease with n, so the
 * first n is found from ceil(min_time/dt) by stepping over round-off. */
static int64_t job_decidable_step(const dust_job *j)
{
    const double dt = dust_sim_dt(j->sim), t_min = j->scene.stop.min_time;
    const int64_t k = j->check_every, last = j->max_steps;
    if (!((double)last * dt >= t_min))
        return -1; /* also a NaN min_time */
    if ((double)k * dt >= t_min)
        return k;
    double q = ceil(t_min / dt);
    int64_t n = q < (double)last ? (int64_t)q : last;
    while (n > k && (double)(n - 1) * dt >= t_min)
        n--;
    while ((double)n * dt < t_min)
        n++;
    int64_t m = n % k == 0 ? n : (n / k + 1) * k;
    return m < last ? m : last;
}

void dust_job_progress(const dust_job *j, dust_progress *p)
{
    dust_counters c;
    dust_sim_counters(j->sim, &c);
    p->step = dust_sim_steps(j->sim);
    p->max_steps = j->max_steps;
    p->time = dust_sim_time(j->sim);
    p->max_time = j->scene.stop.max_time;
    p->contacts = c.contacts;
    p->n_largest = j->n_largest;
    p->n_fragments = j->n_fragments;
    p->finished = j->finished;
    p->when_decided = j->scene.stop.when_decided;
    p->decided = j->decision.reached;
    p->decidable_step = job_decidable_step(j);
    p->decidable_time = p->decidable_step >= 0 ? (double)p->decidable_step * dust_sim_dt(j->sim) : NAN;
}

void dust_result_free(dust_result *r)
{
    if (!r)
        return;
    free(r->fragments);
    r->fragments = NULL;
    r->n_fragments = 0;
}

dust_status dust_job_result(const dust_job *j, dust_result *r, char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!j || !r) {
        if (err)
            snprintf(err, errlen, "dust_job_result: NULL argument");
        return DUST_EINVAL;
    }
    memset(r, 0, sizeof *r);
    const dust_sim *s = j->sim;
    dust_fragments f;
    dust_status st = dust_sim_fragments(s, &f);
    if (st != DUST_OK) {
        if (err)
            snprintf(err, errlen, "dust_job_result: cannot compute fragments (%s)", dust_strerror(st));
        return st;
    }
    r->n_total = dust_sim_n(s);
    r->engine = dust_sim_engine(s);
    r->n_target = j->n_target;
    r->n_projectile = j->n_projectile;
    r->n_largest = f.n_fragments ? f.sizes[0] : 0;
    r->f_gro = job_f_gro(j, r->n_largest);
    r->outcome = dust_outcome_classify(r->n_largest, r->n_target, r->n_projectile);
    r->n_fragments = f.n_fragments;
    r->fragments = malloc((f.n_fragments ? f.n_fragments : 1) * sizeof *r->fragments);
    if (!r->fragments) {
        dust_fragments_free(&f);
        memset(r, 0, sizeof *r);
        if (err)
            snprintf(err, errlen, "dust_job_result: out of memory");
        return DUST_ENOMEM;
    }
    for (size_t c = 0; c < f.n_fragments; c++) {
        r->fragments[c] = f.sizes[c];
        if (f.sizes[c] == 1)
            r->n_monomers++;
    }
    size_t nl = f.n_fragments < 3 ? f.n_fragments : 3;
    double mass[3], cx[9], cv[9];
    dust_fragment_moments(s, &f, nl, mass, cx, cv);
    for (size_t c = 0; c < nl; c++) {
        r->largest[c].size = f.sizes[c];
        for (int d = 0; d < 3; d++)
            r->largest[c].com_velocity[d] = cv[3 * c + d];
    }
    r->steps = dust_sim_steps(s);
    r->time = dust_sim_time(s);
    r->dt = dust_sim_dt(s);
    r->t_c = dust_sim_t_c(s);
    r->stopped_because = j->reason;
    r->decision = j->decision;
    r->coordination_initial = j->coordination_initial;
    r->aggregates[0] = j->aggregates[0];
    r->aggregates[1] = j->aggregates[1];
    r->n_materials = j->n_materials;
    memcpy(r->materials, j->materials, sizeof r->materials);
    r->energy_initial = j->energy_initial;
    dust_sim_energy(s, &r->energy_final);
    dust_sim_counters(s, &r->counters);

    if (j->scene.kind == DUST_SETUP_PAIR && r->n_total == 2) {
        const double *x = dust_sim_positions(s), *v = dust_sim_velocities(s);
        double e[3], dv[3], d2 = 0.0;
        for (int d = 0; d < 3; d++) {
            e[d] = x[3 + d] - x[d];
            dv[d] = v[3 + d] - v[d];
            d2 += e[d] * e[d];
        }
        double dist = sqrt(d2);
        double vr = 0.0;
        for (int d = 0; d < 3; d++)
            vr += dv[d] * e[d] / dist;
        r->relative_velocity_after = vr;
        r->stuck = f.n_fragments == 1;
        r->restitution = r->stuck ? 0.0 : vr / j->scene.pair.relative_velocity;
    }
    dust_fragments_free(&f);
    return DUST_OK;
}
