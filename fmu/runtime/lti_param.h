/*
 * lti_param.h -- parametric models: the instruction tape of a CasADi SX
 * Function  p -> (M, F, G, Cq, Cv, Ca, zeta, alpha, beta, checks), read from
 * resources/lti_param.bin, its interpreter, and the model build in C:
 *   M = L L^T (Cholesky), X = L^-1 F, one-sided Jacobi SVD of X^T:
 *   omega_k (descending) and mass-normalised modes Phi = L^-T J,
 *   modal damping c_k = 2 zeta omega_k + alpha + beta omega_k^2,
 *   x = [q; q'],  A = [[0, I], [-M^-1 K, -M^-1 Cd]],  B = [0; M^-1 G],
 *   C = [Cq - Ca M^-1 K, Cv - Ca M^-1 Cd],  D = Ca M^-1 G,
 * and the block realisation A = V T W of lti_model.h, one 2x2 block per mode:
 *   pair  sigma +- i omega_d (sigma = -c/2, omega_d = sqrt(omega^2 - c^2/4)):
 *         z_a = w phi^T M q,  z_b = (w / omega_d) phi^T M (q' - sigma q)
 *   dense (nearly critically damped or overdamped): [[0, w], [-w, -c]] with
 *         z_a = w phi^T M q,  z_b = phi^T M q'.
 *
 * File layout (little-endian, 8-byte fields):
 *   "LTIPARAM", u64 format version, u64 n, nu, ny, r, nc, np (scalars),
 *   nvar (parameters), sz_w (registers), ninstr, 16 token bytes (= lti_model.bin's),
 *   u64 rule[np] (0 finite, 1 positive, 2 nonnegative), f64 start[np],
 *   u64 var_offset[nvar], u64 var_count[nvar],
 *   ninstr instructions of 4 u64: op, dst, a, b (CONST: a holds the f64 bits;
 *     INPUT: dst register, a scalar index; OUTPUT: dst output slot, a register),
 *   strings (u64 length, bytes, zero padding to 8): np scalar names, nc check labels,
 *   u64 CRC-32 (zlib's) of all preceding bytes.
 * Output slots (row-major, dense): M n*n, F n*r, G n*nu, Cq, Cv, Ca ny*n each,
 * zeta, alpha, beta, checks nc.
 */
#ifndef LTI_PARAM_H
#define LTI_PARAM_H

#include <stddef.h>
#include "lti_model.h"

#define LTIP_FORMAT_VERSION 1u
#define LTIP_RULE_FINITE 0u
#define LTIP_RULE_POSITIVE 1u
#define LTIP_RULE_NONNEGATIVE 2u

/* op codes of the tape (the file's own numbering, not CasADi's) */
enum {
    LTIP_CONST = 1, LTIP_INPUT, LTIP_OUTPUT, LTIP_ASSIGN, LTIP_ADD, LTIP_SUB, LTIP_MUL, LTIP_DIV, LTIP_NEG,
    LTIP_SQ, LTIP_SQRT, LTIP_POW, LTIP_CONSTPOW, LTIP_FABS, LTIP_INV, LTIP_TWICE, LTIP_FMIN, LTIP_FMAX,
    LTIP_EXP, LTIP_LOG, LTIP_SIN, LTIP_COS, LTIP_TAN, LTIP_ATAN, LTIP_ATAN2, LTIP_SIGN, LTIP_COPYSIGN,
    LTIP_LT, LTIP_LE, LTIP_EQ, LTIP_NE, LTIP_NOT, LTIP_AND, LTIP_OR, LTIP_IF_ELSE_ZERO, LTIP_HYPOT,
    LTIP_OP_END
};

typedef struct { unsigned long long op, dst, a, b; } ltip_instr;

typedef struct {
    size_t n, nu, ny, r, nc, np, nvar, sz_w, ninstr, nout;
    unsigned char token[16];
    unsigned char *rule;       /* np */
    double *start;             /* np */
    size_t *var_offset, *var_count;
    ltip_instr *code;
    char **names;              /* np scalar names (FMI 2 style, e.g. body.inertia[1,2]) */
    char **labels;             /* nc check labels */
    char *text;                /* the strings, one allocation */
    double *w, *out;           /* registers (sz_w), outputs (nout) */
    double *work;              /* build scratch */
} ltip_tape;

/* Load and validate the tape; returns 1, 0 on failure (*msg says why), -1 if the file does not exist. */
int  ltip_load(ltip_tape *t, const char *path, const lti_model *file_model, lti_alloc_fn a, lti_free_fn f,
               const char **msg);
void ltip_free(ltip_tape *t, lti_free_fn f);
/* Evaluate the tape at p; the outputs are in t->out. */
void ltip_eval(ltip_tape *t, const double *p);
/* Check one scalar against its rule: NULL if fine, else "must be > 0" etc. */
const char *ltip_rule_violation(const ltip_tape *t, size_t k, double v);
/* A model with the parametric layout (nblocks = n blocks of size 2) holding x0 and token of file_model. */
int  ltip_model_alloc(const ltip_tape *t, const lti_model *file_model, lti_model *m, lti_alloc_fn a);
/* Build the model for p into m (allocated by ltip_model_alloc) and omega (n, descending).
   Returns 1, or 0 with the reason written to why. */
int  ltip_build(ltip_tape *t, const double *p, lti_model *m, double *omega, char *why, size_t nwhy);

#endif
