/* system.c -- allocation of a dust_system (a configuration ready to simulate). */
#include "dust.h"

#include <stdlib.h>
#include <string.h>

dust_status dust_system_alloc(dust_system *s, size_t n, size_t n_contacts)
{
    memset(s, 0, sizeof *s);
    s->n = n;
    s->n_contacts = n_contacts;
    s->x = calloc(3 * n + 1, sizeof(double));
    s->v = calloc(3 * n + 1, sizeof(double));
    s->w = calloc(3 * n + 1, sizeof(double));
    s->material = calloc(n + 1, 1);
    s->contacts = calloc(2 * n_contacts + 2, sizeof(int32_t));
    if (!s->x || !s->v || !s->w || !s->material || !s->contacts) {
        dust_system_free(s);
        return DUST_ENOMEM;
    }
    return DUST_OK;
}

void dust_system_free(dust_system *s)
{
    free(s->x);
    free(s->v);
    free(s->w);
    free(s->material);
    free(s->contacts);
    s->x = s->v = s->w = NULL;
    s->material = NULL;
    s->contacts = NULL;
    s->n = s->n_contacts = 0;
}
