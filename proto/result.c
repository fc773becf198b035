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

#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "scene.h"

/* The effects that ran, by name, with the coefficient of the damping model
 * in use (physics.md §9).  Only the active model's coefficient is written. */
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

static cJSON *cpe_json(const dust_cpe_report *c)
{
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && proto_json_add_uint(o, "n", c->n) && proto_json_add_uint(o, "sites", c->sites) &&
              proto_json_add_uint(o, "contacts", c->contacts) &&
              proto_json_add_number(o, "coordination", c->coordination) &&
              proto_json_add_number(o, "coordination_interior", c->coordination_interior) &&
              proto_json_add(o, "histogram", proto_json_size_array(c->histogram, 13)) &&
              proto_json_add_uint(o, "components", c->components) &&
              proto_json_add_uint(o, "removal_skips", c->removal_skips);
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
}

static cJSON *energy_json(const dust_energy *e)
{
    cJSON *o = cJSON_CreateObject();
    bool ok = o != NULL && proto_json_add_number(o, "kinetic_translational", e->kin_trans) &&
              proto_json_add_number(o, "kinetic_rotational", e->kin_rot) &&
              proto_json_add_number(o, "u_normal", e->u_normal) &&
              proto_json_add_number(o, "u_sliding", e->u_sliding) &&
              proto_json_add_number(o, "u_rolling", e->u_rolling) &&
              proto_json_add_number(o, "u_twisting", e->u_twisting) &&
              proto_json_add_number(o, "formed", e->formed) && proto_json_add_number(o, "broken", e->broken) &&
              proto_json_add_number(o, "inelastic_sliding", e->inel_sliding) &&
              proto_json_add_number(o, "inelastic_rolling", e->inel_rolling) &&
              proto_json_add_number(o, "inelastic_twisting", e->inel_twisting) &&
              proto_json_add_number(o, "damping", e->damping) && proto_json_add_number(o, "total", e->total);
    if (!ok) {
        cJSON_Delete(o);
        return NULL;
    }
    return o;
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
              cJSON_AddStringToObject(o, "engine", dust_engine_name(r->engine) ? dust_engine_name(r->engine) : "?") &&
              proto_json_add_number(o, "coordination_initial", r->coordination_initial);
    if (ok && collision) {
        cJSON *agg = proto_json_add(o, "aggregates", cJSON_CreateArray());
        ok = agg != NULL && proto_json_append(agg, cpe_json(&r->cpe[0])) &&
             proto_json_append(agg, cpe_json(&r->cpe[1]));
    }
    if (ok) {
        cJSON *en = proto_json_add(o, "energy", cJSON_CreateObject());
        ok = en != NULL && proto_json_add(en, "initial", energy_json(&r->energy_initial)) &&
             proto_json_add(en, "final", energy_json(&r->energy_final)) &&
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
    char *text = cJSON_Print(o);
    cJSON_Delete(o);
    if (text == NULL)
        return NULL;
    /* Copy into plain malloc memory (cJSON may use other hooks) with a
     * final newline, as text files should end. */
    size_t n = strlen(text);
    char *out = malloc(n + 2);
    if (out != NULL) {
        memcpy(out, text, n);
        out[n] = '\n';
        out[n + 1] = '\0';
    }
    cJSON_free(text);
    return out;
}
