/*
 * lti_model.h -- the data interface between the generic LTI runtime and the
 * numbers that the exporter generates (model_data.c).
 *
 * The model is   dx/dt = A x + B u,   y = C x + D u   (continuous time).
 * Matrices are stored row-major.  The generated file holds numbers only.
 *
 * Value references (FMI 2 and FMI 3 alike):
 *   0                         time (independent variable)
 *   1 .. nu                   inputs u
 *   nu+1 .. nu+ny             outputs y
 *   nu+ny+1 .. nu+ny+nx       continuous states x
 *   .. + nx                   state derivatives der(x)
 *   .. + nx                   parameters x0 (start values of the states)
 */
#ifndef LTI_MODEL_H
#define LTI_MODEL_H

#include <stddef.h>

typedef struct {
    size_t nx, nu, ny;
    const double *A;      /* nx*nx */
    const double *B;      /* nx*nu */
    const double *C;      /* ny*nx */
    const double *D;      /* ny*nu */
    const double *x0;     /* nx    */
    unsigned char token[16]; /* GUID / instantiation token bytes */
} lti_model;

extern const lti_model LTI_MODEL;

#endif
