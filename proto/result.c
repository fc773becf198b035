/*
 * result.c -- encode a dust_result as result.json (format: result.h).
 *
 * Layout: one builder per section (effects, aggregates, energy, counters),
 * then proto_result_to_cjson assembling them in the documented key order,
 * and the printer.  Every number goes through json.h (exact, never NaN/Inf:
 * a non-finite value, such as f_gro of a pair scene, is written as null).
 * Builders return false when out of memory; the caller then deletes the
 * whole tree.
 */
#include "result.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "scene.h"

/* The effects that ran, by name, with the coefficient of the damping model
 * in use (docs/model.md §9).  Only the active model's coefficient is written. */
static cJSON *effects_json(const dust_effects *e)
{
    cJSON *o = cJSON_CreateObject();
    if (o == NULL)
        return NULL;
    for (int k = 0; k < DUST_KIND_COUNT; k++) {
        if (cJSON_AddStringToObject(o, dust_effect_kind_name((dust_effect_kind)k), e->name[k]) == NULL)
            goto fail;
    }
    cJSON *coef = proto_json_add(o, "coefficients", cJSON_CreateObject());
    if (coef == NULL)
        goto fail;
    const char *damping = e->name[DUST_KIND_DAMPING];
    if (strcmp(damping, "viscous") == 0 && proto_json_add_number(coef, "ratio", e->damping_ratio) == NULL)
        goto fail;
    if (strcmp(damping, "viscoelastic") == 0 && proto_json_add_number(coef, "t_vis", e->t_vis) == NULL)
        goto fail;
    return o;
fail:
    cJSON_Delete(o);
    return NULL;
}

/* A material by name (a preset or "custom") with its six constants. */
static cJSON *material_json(const char *name, const dust_material *m)
{
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && cJSON_AddStringToObject(o, "name", name) &&
              proto_json_add_number(o, "radius", m->radius) && proto_json_add_number(o, "density", m->density) &&
              proto_json_add_number(o, "youngs_modulus", m->youngs_modulus) &&
              proto_json_add_number(o, "poisson_ratio", m->poisson_ratio) &&
              proto_json_add_number(o, "surface_energy", m->surface_energy) &&
              proto_json_add_number(o, "critical_rolling_displacement", m->critical_rolling_displacement);
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
}

/* One aggregate of a collision: how it was made (method, material) and
 * what was measured (the report, dust.h dust_aggregate_report); the
 * method's own numbers only for that method. */
static cJSON *aggregate_json(const dust_scene *sc, int which, const dust_aggregate_report *c)
{
    const dust_aggregate_params *p = dust_scene_aggregate(sc, which);
    const char *method = p->method[0] ? p->method : "cpe";
    const char *mname = p->material_set ? p->material_name : sc->material_name;
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && cJSON_AddStringToObject(o, "role", which == 0 ? "target" : "projectile") &&
              cJSON_AddStringToObject(o, "method", method) &&
              proto_json_add(o, "material", material_json(mname, dust_scene_aggregate_material(sc, which))) &&
              proto_json_add_uint(o, "n", c->n) && proto_json_add_uint(o, "contacts", c->contacts) &&
              proto_json_add_number(o, "coordination", c->coordination) &&
              proto_json_add_number(o, "radius_of_gyration", c->radius_of_gyration) &&
              proto_json_add_number(o, "characteristic_radius", c->characteristic_radius) &&
              proto_json_add_number(o, "filling_factor", c->filling_factor) &&
              proto_json_add(o, "histogram", proto_json_size_array(c->histogram, 13)) &&
              proto_json_add_uint(o, "components", c->components) &&
              proto_json_add_number(o, "profile_radius", c->profile_radius) &&
              proto_json_add(o, "profile", proto_json_size_array(c->profile, 5)) &&
              proto_json_add(o, "profile_filling_factor", proto_json_number_array(c->profile_filling, 5));
    if (ok && strcmp(method, "cpe") == 0) {
        ok = proto_json_add_uint(o, "sites", c->sites) &&
             proto_json_add_number(o, "coordination_interior", c->coordination_interior) &&
             proto_json_add_uint(o, "removal_skips", c->removal_skips);
        if (ok && isfinite(p->coordination_number) && p->coordination_number > 0.0)
            ok = proto_json_add_number(o, "coordination_target", p->coordination_number) &&
                 proto_json_add_number(o, "extraction_bias", c->extraction_bias);
    } else if (ok && (strcmp(method, "bpca") == 0 || strcmp(method, "bcca") == 0)) {
        ok = proto_json_add_uint(o, "misses", c->misses);
    } else if (ok && strcmp(method, "compressed") == 0) {
        size_t nr = c->compress_rows <= DUST_COMPRESS_ROWS ? c->compress_rows : DUST_COMPRESS_ROWS;
        cJSON *t = NULL;
        ok = proto_json_add_uint(o, "misses", c->misses) &&
             proto_json_add_number(o, "source_filling_factor", c->source_filling_factor) &&
             proto_json_add_uint(o, "compress_passes", c->compress_passes) &&
             proto_json_add_uint(o, "compress_steps", c->compress_steps) &&
             (t = proto_json_add(o, "compression", cJSON_CreateObject())) != NULL &&
             proto_json_add(t, "phi_wall", proto_json_number_array(c->compress_phi, nr)) &&
             proto_json_add(t, "phi_rc", proto_json_number_array(c->compress_phi_rc, nr)) &&
             proto_json_add(t, "pressure", proto_json_number_array(c->compress_pressure, nr));
    } else if (ok && strcmp(method, "file") == 0) {
        char hash[24];
        snprintf(hash, sizeof hash, "%016llx", (unsigned long long)c->source_hash);
        ok = cJSON_AddStringToObject(o, p->job[0] ? "job" : "path", p->job[0] ? p->job : p->path) &&
             cJSON_AddStringToObject(o, "select", p->select == DUST_SELECT_LARGEST ? "largest" : "all") &&
             proto_json_add_uint(o, "source_particles", c->source_particles) &&
             cJSON_AddStringToObject(o, "source_hash", hash);
    }
    if (ok && (p->relax || strcmp(method, "compressed") == 0))
        ok = proto_json_add_uint(o, "relax_steps", c->relax_steps) &&
             proto_json_add_number(o, "relax_kinetic", c->relax_kinetic);
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
}

/* The terms of an energy book (docs/model.md §12) by their result.json keys,
 * in the order they are written; the encoder and the decoder both walk it. */
static const struct energy_term {
    const char *key;
    size_t off;
} energy_terms[] = {
    {"kinetic_translational", offsetof(dust_energy, kin_trans)},
    {"kinetic_rotational", offsetof(dust_energy, kin_rot)},
    {"u_normal", offsetof(dust_energy, u_normal)},
    {"u_sliding", offsetof(dust_energy, u_sliding)},
    {"u_rolling", offsetof(dust_energy, u_rolling)},
    {"u_twisting", offsetof(dust_energy, u_twisting)},
    {"formed", offsetof(dust_energy, formed)},
    {"broken", offsetof(dust_energy, broken)},
    {"inelastic_sliding", offsetof(dust_energy, inel_sliding)},
    {"inelastic_rolling", offsetof(dust_energy, inel_rolling)},
    {"inelastic_twisting", offsetof(dust_energy, inel_twisting)},
    {"damping", offsetof(dust_energy, damping)},
    {"total", offsetof(dust_energy, total)},
};

#define N_ENERGY_TERMS (sizeof energy_terms / sizeof energy_terms[0])

static double energy_term(const dust_energy *e, size_t k)
{
    double v;
    memcpy(&v, (const char *)e + energy_terms[k].off, sizeof v);
    return v;
}

cJSON *proto_energy_to_cjson(const dust_energy *e)
{
    cJSON *o = cJSON_CreateObject();
    for (size_t k = 0; o != NULL && k < N_ENERGY_TERMS; k++)
        if (proto_json_add_number(o, energy_terms[k].key, energy_term(e, k)) == NULL) {
            cJSON_Delete(o);
            o = NULL;
        }
    return o;
}

bool proto_energy_from_cjson(const cJSON *o, dust_energy *out, char *err, size_t errlen)
{
    dust_energy e;
    memset(&e, 0, sizeof e);
    if (!cJSON_IsObject(o)) {
        snprintf(err, errlen, "must be an object of energy terms, got %s", proto_json_type_name(o));
        return false;
    }
    for (const cJSON *m = o->child; m != NULL; m = m->next) {
        size_t k = 0;
        while (k < N_ENERGY_TERMS && (m->string == NULL || strcmp(m->string, energy_terms[k].key) != 0))
            k++;
        char q[48];
        if (k == N_ENERGY_TERMS) {
            snprintf(err, errlen, "unknown energy term '%s'", proto_json_quote(q, sizeof q, m->string ? m->string : ""));
            return false;
        }
    }
    for (size_t k = 0; k < N_ENERGY_TERMS; k++) {
        const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, energy_terms[k].key);
        if (v == NULL) {
            snprintf(err, errlen, "%s is required", energy_terms[k].key);
            return false;
        }
        if (!cJSON_IsNumber(v) || !isfinite(v->valuedouble)) {
            snprintf(err, errlen, "%s must be a finite number in J, got %s", energy_terms[k].key,
                     proto_json_type_name(v));
            return false;
        }
        memcpy((char *)&e + energy_terms[k].off, &v->valuedouble, sizeof(double));
    }
    *out = e;
    return true;
}

double proto_energy_scale(const dust_energy *a, const dust_energy *b)
{
    double scale = 0.0;
    for (size_t k = 0; k < N_ENERGY_TERMS; k++) {
        if (strcmp(energy_terms[k].key, "total") == 0)
            continue;
        double x = fabs(energy_term(a, k)), y = fabs(energy_term(b, k));
        scale = x > scale ? x : scale;
        scale = y > scale ? y : scale;
    }
    return scale;
}

static cJSON *counters_json(const dust_counters *c)
{
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && proto_json_add_int(o, "contacts", c->contacts) &&
              proto_json_add_int(o, "created", c->created) && proto_json_add_int(o, "deleted", c->deleted) &&
              proto_json_add_int(o, "inelastic_sliding", c->inel_sliding) &&
              proto_json_add_int(o, "inelastic_rolling", c->inel_rolling) &&
              proto_json_add_int(o, "inelastic_twisting", c->inel_twisting) &&
              proto_json_add_int(o, "neighbour_builds", c->nlist_builds);
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
}

static cJSON *largest_json(const dust_result *r)
{
    cJSON *arr = cJSON_CreateArray();
    if (arr == NULL)
        return NULL;
    for (int k = 0; k < 3; k++) {
        const dust_fragment_summary *f = &r->largest[k];
        if (f->size == 0)
            continue;
        cJSON *o = proto_json_append(arr, cJSON_CreateObject());
        if (o == NULL || !proto_json_add_uint(o, "size", f->size) ||
            !proto_json_add(o, "com_velocity", proto_json_number_array(f->com_velocity, 3))) {
            cJSON_Delete(arr);
            return NULL;
        }
    }
    return arr;
}

/* The first decided check (dust_decision), or null when never decided. */
static cJSON *decision_json(const dust_decision *d)
{
    if (!d->reached)
        return cJSON_CreateNull();
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && proto_json_add_int(o, "step", d->step) && proto_json_add_number(o, "time", d->time) &&
              proto_json_add_uint(o, "n_largest", d->n_largest) &&
              proto_json_add_uint(o, "n_fragments", d->n_fragments) && proto_json_add_number(o, "f_gro", d->f_gro) &&
              cJSON_AddStringToObject(o, "outcome", dust_outcome_name(d->outcome));
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
}

cJSON *proto_result_to_cjson(const dust_result *r, const dust_scene *resolved, double wall_seconds)
{
    cJSON *o = cJSON_CreateObject();
    if (o == NULL)
        return NULL;
    bool collision = resolved->kind == DUST_SETUP_COLLISION;
    bool ok = cJSON_AddStringToObject(o, "version", DUST_VERSION) &&
              cJSON_AddStringToObject(o, "units", "SI (m, kg, s, J, rad); scene.time_step in units of t_c") &&
              proto_json_add_uint(o, "n_total", r->n_total) && proto_json_add_uint(o, "n_target", r->n_target) &&
              proto_json_add_uint(o, "n_projectile", r->n_projectile) &&
              proto_json_add_uint(o, "n_largest", r->n_largest) && proto_json_add_number(o, "f_gro", r->f_gro) &&
              cJSON_AddStringToObject(o, "outcome", dust_outcome_name(r->outcome)) &&
              proto_json_add_uint(o, "n_fragments", r->n_fragments) &&
              proto_json_add(o, "fragments",
                             proto_json_size_array(r->fragments, r->fragments != NULL ? r->n_fragments : 0)) &&
              proto_json_add_uint(o, "n_monomers", r->n_monomers) && proto_json_add(o, "largest", largest_json(r)) &&
              proto_json_add_int(o, "steps", r->steps) && proto_json_add_number(o, "time", r->time) &&
              proto_json_add_number(o, "dt", r->dt) && proto_json_add_number(o, "t_c", r->t_c) &&
              proto_json_add_number(o, "wall_seconds", wall_seconds) &&
              cJSON_AddStringToObject(o, "stopped_because", dust_stop_reason_name(r->stopped_because)) &&
              proto_json_add(o, "decision", decision_json(&r->decision)) &&
              cJSON_AddStringToObject(o, "engine", dust_engine_name(r->engine) ? dust_engine_name(r->engine) : "?") &&
              proto_json_add_number(o, "coordination_initial", r->coordination_initial);
    if (ok) { /* the particles' materials, by species index (a preset's name when they are its constants) */
        cJSON *mats = proto_json_add(o, "materials", cJSON_CreateArray());
        ok = mats != NULL;
        for (int k = 0; ok && k < r->n_materials && k < DUST_MAX_MATERIALS; k++) {
            const char *name = "custom";
            for (int i = 0; dust_material_preset_at(i) != NULL; i++)
                if (dust_material_is_preset(&r->materials[k], dust_material_preset_at(i)))
                    name = dust_material_preset_at(i)->name;
            ok = proto_json_append(mats, material_json(name, &r->materials[k])) != NULL;
        }
    }
    if (ok && collision) {
        cJSON *agg = proto_json_add(o, "aggregates", cJSON_CreateArray());
        ok = agg != NULL && proto_json_append(agg, aggregate_json(resolved, 0, &r->aggregates[0])) &&
             proto_json_append(agg, aggregate_json(resolved, 1, &r->aggregates[1]));
    }
    if (ok) {
        cJSON *en = proto_json_add(o, "energy", cJSON_CreateObject());
        ok = en != NULL && proto_json_add(en, "initial", proto_energy_to_cjson(&r->energy_initial)) &&
             proto_json_add(en, "final", proto_energy_to_cjson(&r->energy_final)) &&
             proto_json_add_number(en, "drift", r->energy_final.total - r->energy_initial.total);
    }
    ok = ok && proto_json_add(o, "counters", counters_json(&r->counters));
    if (ok && resolved->kind == DUST_SETUP_PAIR) {
        ok = proto_json_add_number(o, "relative_velocity_after", r->relative_velocity_after) &&
             proto_json_add_number(o, "restitution", r->restitution) &&
             cJSON_AddBoolToObject(o, "stuck", r->stuck);
    }
    ok = ok && proto_json_add(o, "effects", effects_json(&resolved->effects)) &&
         proto_json_add(o, "scene", proto_scene_to_json(resolved));
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
}

char *proto_result_to_json(const dust_result *r, const dust_scene *resolved, double wall_seconds)
{
    cJSON *o = proto_result_to_cjson(r, resolved, wall_seconds);
    if (o == NULL)
        return NULL;
    char *out = proto_json_file_text(o); /* every number is raw already: the text cJSON_Print gives */
    cJSON_Delete(o);
    return out;
}
