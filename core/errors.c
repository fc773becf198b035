/* errors.c -- names of the status codes of dust.h. */
#include "dust.h"

const char *dust_strerror(dust_status st)
{
    switch (st) {
    case DUST_OK: return "ok";
    case DUST_EINVAL: return "invalid input";
    case DUST_ENOMEM: return "out of memory";
    case DUST_ENONFINITE: return "non-finite value in the state";
    case DUST_ECOINCIDENT: return "coincident particle centres";
    case DUST_ESTABILITY: return "time step beyond the stability limit";
    case DUST_EOVERLAP: return "initial particles overlap too much";
    case DUST_EINTERNAL: return "internal error";
    case DUST_EUNSUPPORTED: return "not supported by this build or machine";
    }
    return "unknown error";
}
