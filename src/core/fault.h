/* Filling a caller's gf_fault (include/granflow/core.h): every check of the
 * library says where a fault is through these two. */
#ifndef GF_CORE_FAULT_H
#define GF_CORE_FAULT_H

#include "granflow/core.h"

/* Fills *f (f may be NULL) and returns s, so a check reads
 * return gf__fault(f, GF_ERR_ARG, "nx", -1, -1, "an integer in 2 .. 16384", NULL); */
static inline gf_status gf__fault(gf_fault *f, gf_status s, const char *key, long index, long other,
                                  const char *accepted, const char *problem)
{
    if (f) {
        f->key = key;
        f->index = index;
        f->other = other;
        f->accepted = accepted;
        f->problem = problem;
    }
    return s;
}

/* Clears *f (f may be NULL): no fault. */
static inline void gf__fault_clear(gf_fault *f) { (void)gf__fault(f, GF_OK, NULL, -1, -1, NULL, NULL); }

#endif
