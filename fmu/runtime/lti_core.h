/*
 * lti_core.h -- FMI-independent LTI kernel: exact discretisation (matrix
 * exponential, ZOH and first-order hold), step-size cache, value references,
 * FMU state snapshots.  Written once; every exported model only adds data.
 */
#ifndef LTI_CORE_H
#define LTI_CORE_H

#include <stddef.h>
#include "lti_model.h"

#define LTI_CACHE_SIZE 32

typedef void *(*lti_alloc_fn)(size_t nobj, size_t size);
typedef void (*lti_free_fn)(void *obj);

typedef struct {
    double h;                 /* step size (exact double key) */
    unsigned long long used;  /* LRU stamp, 0 = empty */
    double *Phi;              /* nx*nx */
    double *G0;               /* nx*nu : ZOH input matrix */
    double *G1;               /* nx*nu : input-derivative matrix (FOH) */
} lti_cache_entry;

typedef struct {
    const lti_model *m;
    lti_alloc_fn alloc;
    lti_free_fn release;
    double time;
    double *x, *x0, *xnew, *aux, *u, *udot;
    size_t N;                /* augmented size nx + 2 nu */
    double *work;            /* 10 N*N scratch: expm, M, E */
    int *piv;                /* N */
    double *cache_block;
    size_t ncache;
    lti_cache_entry cache[LTI_CACHE_SIZE];
    unsigned long long clock;
    unsigned long long hits, misses;
} lti_core;

typedef struct {
    unsigned int magic;
    size_t nx, nu;
    double time;
    int mode;                /* wrapper-defined */
    double *data;            /* x, x0, u, udot */
} lti_snapshot;

/* status codes of the core */
#define LTI_OK 0
#define LTI_NONFINITE 1
#define LTI_NOMEM 2
#define LTI_SINGULAR 3
#define LTI_BADSTATE 4

/* value reference kinds */
#define LTI_VR_TIME 10
#define LTI_VR_INPUT 11
#define LTI_VR_OUTPUT 12
#define LTI_VR_STATE 13
#define LTI_VR_DERIVATIVE 14
#define LTI_VR_START 15
#define LTI_VR_INVALID -1

int  lti_isfinite(double v);
/* The 16 token bytes as "{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}" (out: 39 chars). */
void lti_format_token(const unsigned char *t, char *out);
int  lti_expm(size_t n, const double *M, double *E, double *work, int *piv);
int  lti_core_init(lti_core *c, const lti_model *m, lti_alloc_fn a, lti_free_fn f);
void lti_core_free(lti_core *c);
void lti_core_reset(lti_core *c);
int  lti_core_step(lti_core *c, double h);
void lti_core_outputs(const lti_core *c, double *y);
void lti_core_derivatives(const lti_core *c, double *dx);
int  lti_vr_kind(const lti_model *m, unsigned int vr, size_t *index);
int  lti_core_get(const lti_core *c, unsigned int vr, double *value);
int  lti_core_partial(const lti_core *c, unsigned int unknown, unsigned int known, double *value);

lti_snapshot *lti_snapshot_new(const lti_core *c);
void   lti_snapshot_free(const lti_core *c, lti_snapshot *s);
int    lti_snapshot_valid(const lti_core *c, const lti_snapshot *s);
void   lti_snapshot_store(const lti_core *c, lti_snapshot *s, int mode);
void   lti_snapshot_restore(lti_core *c, const lti_snapshot *s);
size_t lti_snapshot_size(const lti_core *c);
void   lti_snapshot_serialize(const lti_core *c, const lti_snapshot *s, unsigned char *buf);
int    lti_snapshot_deserialize(const lti_core *c, const unsigned char *buf, size_t size, lti_snapshot *s);

#endif
