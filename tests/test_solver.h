/* A particle solver in a buffer of its own, for the Check suites: the size
 * query, the allocation and the init, each asserted. */
#ifndef GF_TEST_SOLVER_H
#define GF_TEST_SOLVER_H
#include <check.h>
#include <stdlib.h>
#include "granflow/granflow.h"

typedef struct solver { gf_dem *d; void *buf; } solver;

static inline solver make(const gf_scene *s)
{
    solver v;
    size_t n = gf_dem_bytes(s);
    ck_assert_uint_gt(n, 0);
    v.buf = malloc(n);
    ck_assert_ptr_nonnull(v.buf);
    ck_assert_int_eq(gf_dem_init(&v.d, s, v.buf, n), GF_OK);
    return v;
}
#endif
