#include "granflow/core.h"
#include "floatw.h"

const char *gf_status_str(gf_status s)
{
    switch (s) {
    case GF_OK: return "GF_OK";
    case GF_ERR_ARG: return "GF_ERR_ARG";
    case GF_ERR_CAPACITY: return "GF_ERR_CAPACITY";
    case GF_ERR_NANINF: return "GF_ERR_NANINF";
    case GF_ERR_UNSTABLE: return "GF_ERR_UNSTABLE";
    case GF_ERR_BUDGET: return "GF_ERR_BUDGET";
    case GF_ERR_NOCONV: return "GF_ERR_NOCONV";
    case GF_ERR_OVERLAP: return "GF_ERR_OVERLAP";
    case GF_ERR_FORMAT: return "GF_ERR_FORMAT";
    case GF_ERR_RANGE: return "GF_ERR_RANGE";
    }
    return "GF_ERR_UNKNOWN";
}

const char *gf_status_describe(gf_status s)
{
    switch (s) {
    case GF_OK: return "success";
    case GF_ERR_ARG: return "an argument or configuration value is out of range";
    case GF_ERR_CAPACITY: return "a buffer or fixed capacity is too small";
    case GF_ERR_NANINF: return "a non-finite value appeared; the previous state is kept";
    case GF_ERR_UNSTABLE: return "the time step exceeds a stability limit";
    case GF_ERR_BUDGET: return "the work budget was exhausted";
    case GF_ERR_NOCONV: return "the iteration did not converge";
    case GF_ERR_OVERLAP: return "particles overlap";
    case GF_ERR_FORMAT: return "a memory block or table is malformed";
    case GF_ERR_RANGE: return "the query lies outside what the table covers";
    }
    return "unknown status";
}

const char *gf_simd_level(void) { return GF_SIMD_NAME; }

const char *gf_version(void) { return "0.1.0"; }
