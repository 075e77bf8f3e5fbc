/*
 * lti_core.h -- FMI-independent LTI kernel: exact block-wise discretisation
 * (zero- and first-order hold), step-size cache, value references, outputs.
 */
#ifndef LTI_CORE_H
#define LTI_CORE_H

#include <stddef.h>
#include "lti_model.h"

#define LTI_CACHE_SIZE 16

typedef struct {
    double h;                 /* step size (exact double key) */
    unsigned long long used;  /* LRU stamp, 0 = empty */
    int in_x;                 /* 1: a small step, Phi (nx*nx), G0, G1 act on x, not on z */
    double *Phi;              /* packed block transitions (1, 2 or k*k numbers per block), or nx*nx */
    double *G0;               /* nu*nx : ZOH input matrix (modal coordinates), input by input */
    double *G1;               /* nu*nx : input-derivative matrix (first-order hold) */
} lti_cache_entry;

typedef struct {
    const lti_model *m;
    lti_alloc_fn alloc;
    lti_free_fn release;
    double time;
    double *x, *z, *x0, *u, *udot, *tmp;
    int xvalid, zvalid;       /* x = V z is computed lazily after co-simulation steps */
    size_t nphi;              /* packed transition length */
    double *work;             /* dense-block expm scratch */
    int *piv;
    double *cache_block;
    size_t ncache, last;
    lti_cache_entry cache[LTI_CACHE_SIZE];
    unsigned long long clock;
} lti_core;

/* status codes of the core */
#define LTI_OK 0
#define LTI_NONFINITE 1
#define LTI_NOMEM 2
#define LTI_SINGULAR 3
#define LTI_PRECISION 4

/* value reference kinds */
#define LTI_VR_TIME 10
#define LTI_VR_INPUT 11
#define LTI_VR_OUTPUT 12
#define LTI_VR_STATE 13
#define LTI_VR_DERIVATIVE 14
#define LTI_VR_START 15
#define LTI_VR_INVALID -1

int  lti_isfinite(double v);
int  lti_expm(size_t n, const double *M, double *E, double *work, int *piv);
int  lti_core_init(lti_core *c, const lti_model *m, lti_alloc_fn a, lti_free_fn f);
void lti_core_free(lti_core *c);
void lti_core_reset(lti_core *c);
/* the model's numbers changed (same layout): flush the step cache; x must be valid */
void lti_core_rebind(lti_core *c);
void lti_core_set_states(lti_core *c, const double *x);   /* x changed by the importer */
void lti_core_set_start(lti_core *c, size_t k, double v);
const double *lti_core_states(lti_core *c);               /* x, computed from z if needed */
int  lti_core_step(lti_core *c, double h);
void lti_core_outputs(lti_core *c, double *y);
void lti_core_derivatives(lti_core *c, double *dx);
int  lti_vr_kind(const lti_model *m, unsigned int vr, size_t *index);
int  lti_core_get(lti_core *c, unsigned int vr, double *value);
int  lti_core_partial(const lti_core *c, unsigned int unknown, unsigned int known, double *value);

#endif
