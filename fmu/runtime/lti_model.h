/*
 * lti_model.h -- the model data of a linear time-invariant FMU, read at
 * instantiation from resources/lti_model.bin (written by the exporter).
 *
 * The model is   dx/dt = A x + B u,   y = C x + D u   (continuous time),
 * with a block-diagonal realisation A = V T W (W = V^-1) used for exact steps:
 *   kind 1  real eigenvalue         params: lambda_hi, lambda_lo
 *   kind 2  pair sigma +- i omega   params: sigma_hi, sigma_lo, omega_hi, omega_lo
 *           (block [[sigma, omega], [-omega, sigma]])
 *   kind 3  dense block of size k   params: k*k entries, row-major
 * Matrices are row-major.  File layout (little-endian, every field 8 bytes):
 *   "LTIMODEL", u64 format version, u64 nx, nu, ny, nblocks, 16 token bytes,
 *   u64 kind[nblocks], u64 size[nblocks],
 *   f64 A, B, C, D, x0, V, W, Bz = W B, Cz = C V, S (balancing scale), params,
 *   u64 CRC-32 (zlib's) of all preceding bytes.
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

#define LTI_FORMAT_VERSION 2u
#define LTI_KIND_REAL 1u
#define LTI_KIND_PAIR 2u
#define LTI_KIND_DENSE 3u

typedef void *(*lti_alloc_fn)(size_t nobj, size_t size);
typedef void (*lti_free_fn)(void *obj);

typedef struct {
    size_t kind, size, offset;   /* offset: first state index of the block */
    const double *p;             /* parameters (see above) */
} lti_block;

typedef struct {
    size_t nx, nu, ny, nblocks, maxdense;
    unsigned char token[16];
    lti_block *blocks;
    const double *A, *B, *C, *D, *x0, *V, *W, *Bz, *Cz, *S;
    double norm_s;               /* ||S^-1 A S||_1 */
    double taylor_h;             /* steps up to this use Taylor sums in x: ||S^-1 A S|| h <= 0.1 and
                                    h |lambda|_min < 1e-3 */
    double *store;               /* one allocation holding every array */
} lti_model;

/* Load and validate the model file; on failure *msg says why (static string). */
int  lti_model_load(lti_model *m, const char *path, lti_alloc_fn a, lti_free_fn f, const char **msg);
void lti_model_free(lti_model *m, lti_free_fn f);
/* norm_s and taylor_h from A, S and the blocks (after a load or a parametric build) */
void lti_model_scales(lti_model *m);

/* shared by the model and parameter file readers */
unsigned long long lti_crc32(const unsigned char *p, size_t n);
unsigned long long lti_rd_u64(const unsigned char *p);
int lti_finite_number(double v);
/* the whole file; which = 0 model file, 1 parameter file (for messages); *missing = 1 if it cannot be opened */
unsigned char *lti_read_file(const char *path, int which, size_t *size, lti_alloc_fn a, lti_free_fn f,
                             const char **msg, int *missing);

#endif
