/*
 * lti_core.c -- generic kernel for linear time-invariant FMUs.
 *
 * Co-simulation steps are exact for inputs that are polynomial of degree <= 1
 * over the step: with the augmented matrix
 *
 *        | A  B  0 |                 | Phi G0 G1 |
 *   M =  | 0  0  I | ,   expm(M h) = |  0   I hI |
 *        | 0  0  0 |                 |  0   0  I |
 *
 * x(t+h) = Phi x(t) + G0 u(t) + G1 du/dt(t).  The matrix exponential is the
 * scaling-and-squaring Pade algorithm of Higham (SIAM J. Matrix Anal. Appl.
 * 26(4), 2005), with an LU solve with partial pivoting.  No libm is needed.
 */
#include <string.h>
#include "lti_core.h"

int lti_isfinite(double v) { return (v - v) == 0.0; }

static double dabs(double v) { return v < 0.0 ? -v : v; }

/* ---- dense linear algebra on n x n row-major matrices ------------------ */

static void mat_mul(size_t n, const double *A, const double *B, double *C) {
    size_t i, j, k;
    for (i = 0; i < n * n; i++) C[i] = 0.0;
    for (i = 0; i < n; i++) {
        for (k = 0; k < n; k++) {
            const double a = A[i * n + k];
            if (a == 0.0) continue;
            for (j = 0; j < n; j++) C[i * n + j] += a * B[k * n + j];
        }
    }
}

static double norm1(size_t n, const double *A) {
    double best = 0.0;
    size_t i, j;
    for (j = 0; j < n; j++) {
        double s = 0.0;
        for (i = 0; i < n; i++) s += dabs(A[i * n + j]);
        if (!(s <= best)) best = s; /* also propagates NaN */
    }
    return best;
}

/* Solve P X = Q in place (Q <- X); P is overwritten by its LU factors. */
static int lu_solve(size_t n, double *P, double *Q, int *piv) {
    size_t i, j, k;
    for (k = 0; k < n; k++) {
        size_t p = k;
        double big = dabs(P[k * n + k]);
        for (i = k + 1; i < n; i++) {
            double v = dabs(P[i * n + k]);
            if (v > big) { big = v; p = i; }
        }
        if (big == 0.0 || !lti_isfinite(big)) return LTI_SINGULAR;
        piv[k] = (int)p;
        if (p != k) {
            for (j = 0; j < n; j++) {
                double t = P[k * n + j]; P[k * n + j] = P[p * n + j]; P[p * n + j] = t;
                t = Q[k * n + j]; Q[k * n + j] = Q[p * n + j]; Q[p * n + j] = t;
            }
        }
        for (i = k + 1; i < n; i++) {
            const double l = P[i * n + k] / P[k * n + k];
            P[i * n + k] = l;
            if (l == 0.0) continue;
            for (j = k + 1; j < n; j++) P[i * n + j] -= l * P[k * n + j];
            for (j = 0; j < n; j++) Q[i * n + j] -= l * Q[k * n + j];
        }
    }
    for (k = n; k-- > 0;) {
        for (j = 0; j < n; j++) {
            double s = Q[k * n + j];
            for (i = k + 1; i < n; i++) s -= P[k * n + i] * Q[i * n + j];
            Q[k * n + j] = s / P[k * n + k];
        }
    }
    return LTI_OK;
}

static const double PADE3[] = {120.0, 60.0, 12.0, 1.0};
static const double PADE5[] = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
static const double PADE7[] = {17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0,
                               1512.0, 56.0, 1.0};
static const double PADE9[] = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0,
                               30270240.0, 2162160.0, 110880.0, 3960.0, 90.0, 1.0};
static const double PADE13[] = {64764752532480000.0, 32382376266240000.0,
                                7771770303897600.0, 1187353796428800.0, 129060195264000.0,
                                10559470521600.0, 670442572800.0, 33522128640.0,
                                1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0};

/* E = expm(M); work holds 8 n*n doubles, piv n ints. */
int lti_expm(size_t n, const double *M, double *E, double *work, int *piv) {
    const size_t nn = n * n;
    double *As = work, *A2 = work + nn, *A4 = work + 2 * nn, *A6 = work + 3 * nn;
    double *A8 = work + 4 * nn, *U = work + 5 * nn, *V = work + 6 * nn, *T = work + 7 * nn;
    const double *pw[5];
    const double *b;
    double nrm;
    int m, s = 0, k;
    size_t i;

    if (n == 0) return LTI_OK;
    nrm = norm1(n, M);
    if (!lti_isfinite(nrm)) return LTI_NONFINITE;
    memcpy(As, M, nn * sizeof(double));
    if (nrm <= 1.495585217958292e-2) { m = 3; b = PADE3; }
    else if (nrm <= 2.539398330063230e-1) { m = 5; b = PADE5; }
    else if (nrm <= 9.504178996162932e-1) { m = 7; b = PADE7; }
    else if (nrm <= 2.097847961257068e0) { m = 9; b = PADE9; }
    else {
        double scale = 1.0;
        m = 13; b = PADE13;
        while (nrm > 5.371920351148152e0 && s < 1100) { nrm *= 0.5; scale *= 0.5; s++; }
        for (i = 0; i < nn; i++) As[i] *= scale;   /* exact: power of two */
    }
    mat_mul(n, As, As, A2);
    mat_mul(n, A2, A2, A4);
    mat_mul(n, A2, A4, A6);
    if (m == 13) {
        for (i = 0; i < nn; i++) T[i] = b[13] * A6[i] + b[11] * A4[i] + b[9] * A2[i];
        mat_mul(n, A6, T, U);
        for (i = 0; i < nn; i++) U[i] += b[7] * A6[i] + b[5] * A4[i] + b[3] * A2[i];
        for (i = 0; i < n; i++) U[i * n + i] += b[1];
        memcpy(T, U, nn * sizeof(double));
        mat_mul(n, As, T, U);
        for (i = 0; i < nn; i++) T[i] = b[12] * A6[i] + b[10] * A4[i] + b[8] * A2[i];
        mat_mul(n, A6, T, V);
        for (i = 0; i < nn; i++) V[i] += b[6] * A6[i] + b[4] * A4[i] + b[2] * A2[i];
        for (i = 0; i < n; i++) V[i * n + i] += b[0];
    } else {
        if (m == 9) mat_mul(n, A4, A4, A8);
        pw[0] = NULL; pw[1] = A2; pw[2] = A4; pw[3] = A6; pw[4] = A8;
        for (i = 0; i < nn; i++) { T[i] = 0.0; V[i] = 0.0; }
        for (i = 0; i < n; i++) { T[i * n + i] = b[1]; V[i * n + i] = b[0]; }
        for (k = 1; 2 * k <= m; k++) {
            const double *P = pw[k];
            const double bo = b[2 * k + 1], be = b[2 * k];
            for (i = 0; i < nn; i++) { T[i] += bo * P[i]; V[i] += be * P[i]; }
        }
        mat_mul(n, As, T, U);
    }
    for (i = 0; i < nn; i++) { T[i] = V[i] - U[i]; E[i] = V[i] + U[i]; }
    k = lu_solve(n, T, E, piv);
    if (k != LTI_OK) return k;
    for (k = 0; k < s; k++) {
        mat_mul(n, E, E, T);
        memcpy(E, T, nn * sizeof(double));
    }
    for (i = 0; i < nn; i++) if (!lti_isfinite(E[i])) return LTI_NONFINITE;
    return LTI_OK;
}

/* ---- instance --------------------------------------------------------- */

int lti_core_init(lti_core *c, const lti_model *m, lti_alloc_fn a, lti_free_fn f) {
    const size_t nx = m->nx, nu = m->nu, N = m->nx + 2 * m->nu;
    const size_t entry = nx * nx + 2 * nx * nu;
    size_t i;
    double *block;
    memset(c, 0, sizeof(*c));
    c->m = m; c->alloc = a; c->release = f; c->N = N;
    /* limit cache memory to about 8 MB, keep at least 4 entries */
    c->ncache = LTI_CACHE_SIZE;
    while (c->ncache > 4 && c->ncache * entry * sizeof(double) > (size_t)8 << 20) c->ncache /= 2;
    c->x = (double *)a(4 * nx + 2 * nu + 1, sizeof(double));
    c->work = (double *)a(10 * N * N + 1, sizeof(double));
    c->piv = (int *)a(N + 1, sizeof(int));
    c->cache_block = (double *)a(c->ncache * entry + 1, sizeof(double));
    if (!c->x || !c->work || !c->piv || !c->cache_block) { lti_core_free(c); return LTI_NOMEM; }
    c->x0 = c->x + nx; c->xnew = c->x0 + nx; c->aux = c->xnew + nx;
    c->u = c->aux + nx; c->udot = c->u + nu;
    block = c->cache_block;
    for (i = 0; i < c->ncache; i++) {
        c->cache[i].Phi = block; block += nx * nx;
        c->cache[i].G0 = block; block += nx * nu;
        c->cache[i].G1 = block; block += nx * nu;
    }
    lti_core_reset(c);
    return LTI_OK;
}

void lti_core_free(lti_core *c) {
    if (!c->release) return;
    if (c->x) c->release(c->x);
    if (c->work) c->release(c->work);
    if (c->piv) c->release(c->piv);
    if (c->cache_block) c->release(c->cache_block);
    c->x = c->work = c->cache_block = NULL; c->piv = NULL;
}

void lti_core_reset(lti_core *c) {
    const lti_model *m = c->m;
    size_t i;
    c->time = 0.0;
    for (i = 0; i < m->nx; i++) { c->x0[i] = m->x0[i]; c->x[i] = m->x0[i]; }
    for (i = 0; i < m->nu; i++) { c->u[i] = 0.0; c->udot[i] = 0.0; }
}

/* Fill cache entry e with the exact discretisation for step h. */
static int discretise(lti_core *c, double h, lti_cache_entry *e) {
    const lti_model *m = c->m;
    const size_t nx = m->nx, nu = m->nu, N = c->N, NN = N * N;
    double *M = c->work + 8 * NN, *E = c->work + 9 * NN;
    size_t i, j;
    int rc;
    for (i = 0; i < NN; i++) M[i] = 0.0;
    for (i = 0; i < nx; i++) {
        for (j = 0; j < nx; j++) M[i * N + j] = m->A[i * nx + j] * h;
        for (j = 0; j < nu; j++) M[i * N + nx + j] = m->B[i * nu + j] * h;
    }
    for (j = 0; j < nu; j++) M[(nx + j) * N + nx + nu + j] = h;
    rc = lti_expm(N, M, E, c->work, c->piv);
    if (rc != LTI_OK) return rc;
    for (i = 0; i < nx; i++) {
        for (j = 0; j < nx; j++) e->Phi[i * nx + j] = E[i * N + j];
        for (j = 0; j < nu; j++) {
            e->G0[i * nu + j] = E[i * N + nx + j];
            e->G1[i * nu + j] = E[i * N + nx + nu + j];
        }
    }
    return LTI_OK;
}

static lti_cache_entry *lookup(lti_core *c, double h, int *rc) {
    size_t i, victim = 0;
    lti_cache_entry *e;
    *rc = LTI_OK;
    for (i = 0; i < c->ncache; i++) {
        e = &c->cache[i];
        if (e->used && e->h == h) { e->used = ++c->clock; c->hits++; return e; }
    }
    for (i = 1; i < c->ncache; i++)
        if (c->cache[i].used < c->cache[victim].used) victim = i;
    e = &c->cache[victim];
    e->used = 0;
    c->misses++;
    *rc = discretise(c, h, e);
    if (*rc != LTI_OK) return NULL;
    e->h = h;
    e->used = ++c->clock;
    return e;
}

int lti_core_step(lti_core *c, double h) {
    const lti_model *m = c->m;
    const size_t nx = m->nx, nu = m->nu;
    size_t i, j;
    int rc, slope = 0;
    lti_cache_entry *e;
    if (!(h > 0.0) || !lti_isfinite(h)) return LTI_NONFINITE;
    if (nx == 0) { c->time += h; return LTI_OK; }
    e = lookup(c, h, &rc);
    if (!e) return rc;
    for (j = 0; j < nu; j++) if (c->udot[j] != 0.0) { slope = 1; break; }
    for (i = 0; i < nx; i++) {
        const double *p = e->Phi + i * nx, *g = e->G0 + i * nu, *g1 = e->G1 + i * nu;
        double s = 0.0;
        for (j = 0; j < nx; j++) s += p[j] * c->x[j];
        for (j = 0; j < nu; j++) s += g[j] * c->u[j];
        if (slope) for (j = 0; j < nu; j++) s += g1[j] * c->udot[j];
        c->xnew[i] = s;
    }
    for (i = 0; i < nx; i++) if (!lti_isfinite(c->xnew[i])) return LTI_NONFINITE;
    memcpy(c->x, c->xnew, nx * sizeof(double));
    c->time += h;
    return LTI_OK;
}

void lti_core_outputs(const lti_core *c, double *y) {
    const lti_model *m = c->m;
    size_t i, j;
    for (i = 0; i < m->ny; i++) {
        double s = 0.0;
        for (j = 0; j < m->nx; j++) s += m->C[i * m->nx + j] * c->x[j];
        for (j = 0; j < m->nu; j++) s += m->D[i * m->nu + j] * c->u[j];
        y[i] = s;
    }
}

void lti_core_derivatives(const lti_core *c, double *dx) {
    const lti_model *m = c->m;
    size_t i, j;
    for (i = 0; i < m->nx; i++) {
        double s = 0.0;
        for (j = 0; j < m->nx; j++) s += m->A[i * m->nx + j] * c->x[j];
        for (j = 0; j < m->nu; j++) s += m->B[i * m->nu + j] * c->u[j];
        dx[i] = s;
    }
}

/* ---- value references ------------------------------------------------- */

int lti_vr_kind(const lti_model *m, unsigned int vr, size_t *index) {
    size_t v = vr;
    if (v == 0) { *index = 0; return LTI_VR_TIME; }
    v -= 1;
    if (v < m->nu) { *index = v; return LTI_VR_INPUT; }
    v -= m->nu;
    if (v < m->ny) { *index = v; return LTI_VR_OUTPUT; }
    v -= m->ny;
    if (v < m->nx) { *index = v; return LTI_VR_STATE; }
    v -= m->nx;
    if (v < m->nx) { *index = v; return LTI_VR_DERIVATIVE; }
    v -= m->nx;
    if (v < m->nx) { *index = v; return LTI_VR_START; }
    return LTI_VR_INVALID;
}

int lti_core_get(const lti_core *c, unsigned int vr, double *value) {
    const lti_model *m = c->m;
    size_t k, j;
    double s = 0.0;
    switch (lti_vr_kind(m, vr, &k)) {
    case LTI_VR_TIME: *value = c->time; return LTI_OK;
    case LTI_VR_INPUT: *value = c->u[k]; return LTI_OK;
    case LTI_VR_OUTPUT:
        for (j = 0; j < m->nx; j++) s += m->C[k * m->nx + j] * c->x[j];
        for (j = 0; j < m->nu; j++) s += m->D[k * m->nu + j] * c->u[j];
        *value = s; return LTI_OK;
    case LTI_VR_STATE: *value = c->x[k]; return LTI_OK;
    case LTI_VR_DERIVATIVE:
        for (j = 0; j < m->nx; j++) s += m->A[k * m->nx + j] * c->x[j];
        for (j = 0; j < m->nu; j++) s += m->B[k * m->nu + j] * c->u[j];
        *value = s; return LTI_OK;
    case LTI_VR_START: *value = c->x0[k]; return LTI_OK;
    default: return LTI_VR_INVALID;
    }
}

/* d(unknown)/d(known) of the linear model; knowns are inputs, states or the
   state start values (which act as the states during initialisation). */
int lti_core_partial(const lti_core *c, unsigned int unknown, unsigned int known, double *value) {
    const lti_model *m = c->m;
    size_t r, k;
    int ku = lti_vr_kind(m, unknown, &r), kk = lti_vr_kind(m, known, &k);
    if (kk == LTI_VR_START) kk = LTI_VR_STATE;
    if (kk != LTI_VR_STATE && kk != LTI_VR_INPUT) return LTI_VR_INVALID;
    switch (ku) {
    case LTI_VR_OUTPUT:
        *value = kk == LTI_VR_STATE ? m->C[r * m->nx + k] : m->D[r * m->nu + k]; return LTI_OK;
    case LTI_VR_DERIVATIVE:
        *value = kk == LTI_VR_STATE ? m->A[r * m->nx + k] : m->B[r * m->nu + k]; return LTI_OK;
    case LTI_VR_STATE:
        *value = (kk == LTI_VR_STATE && k == r) ? 1.0 : 0.0; return LTI_OK;
    default: return LTI_VR_INVALID;
    }
}

/* ---- FMU state snapshots ---------------------------------------------- */

#define SNAP_MAGIC 0x4c544953u /* "LTIS" */
#define SNAP_VERSION 1u

lti_snapshot *lti_snapshot_new(const lti_core *c) {
    const size_t nx = c->m->nx, nu = c->m->nu;
    lti_snapshot *s = (lti_snapshot *)c->alloc(1, sizeof(lti_snapshot));
    if (!s) return NULL;
    s->data = (double *)c->alloc(2 * nx + 2 * nu + 1, sizeof(double));
    if (!s->data) { c->release(s); return NULL; }
    s->magic = SNAP_MAGIC; s->nx = nx; s->nu = nu;
    return s;
}

void lti_snapshot_free(const lti_core *c, lti_snapshot *s) {
    if (!s) return;
    if (s->data) c->release(s->data);
    s->magic = 0;
    c->release(s);
}

int lti_snapshot_valid(const lti_core *c, const lti_snapshot *s) {
    return s && s->magic == SNAP_MAGIC && s->nx == c->m->nx && s->nu == c->m->nu && s->data;
}

void lti_snapshot_store(const lti_core *c, lti_snapshot *s, int mode) {
    const size_t nx = c->m->nx, nu = c->m->nu;
    s->time = c->time; s->mode = mode;
    memcpy(s->data, c->x, nx * sizeof(double));
    memcpy(s->data + nx, c->x0, nx * sizeof(double));
    memcpy(s->data + 2 * nx, c->u, nu * sizeof(double));
    memcpy(s->data + 2 * nx + nu, c->udot, nu * sizeof(double));
}

void lti_snapshot_restore(lti_core *c, const lti_snapshot *s) {
    const size_t nx = c->m->nx, nu = c->m->nu;
    c->time = s->time;
    memcpy(c->x, s->data, nx * sizeof(double));
    memcpy(c->x0, s->data + nx, nx * sizeof(double));
    memcpy(c->u, s->data + 2 * nx, nu * sizeof(double));
    memcpy(c->udot, s->data + 2 * nx + nu, nu * sizeof(double));
}

/* layout: u32 magic, u32 version, u64 nx, u64 nu, i64 mode, f64 time, data */
size_t lti_snapshot_size(const lti_core *c) {
    return 4 + 4 + 8 + 8 + 8 + 8 + (2 * c->m->nx + 2 * c->m->nu) * sizeof(double);
}

void lti_snapshot_serialize(const lti_core *c, const lti_snapshot *s, unsigned char *buf) {
    unsigned int magic = SNAP_MAGIC, version = SNAP_VERSION;
    unsigned long long nx = s->nx, nu = s->nu;
    long long mode = s->mode;
    memcpy(buf, &magic, 4); memcpy(buf + 4, &version, 4);
    memcpy(buf + 8, &nx, 8); memcpy(buf + 16, &nu, 8);
    memcpy(buf + 24, &mode, 8); memcpy(buf + 32, &s->time, 8);
    memcpy(buf + 40, s->data, (2 * c->m->nx + 2 * c->m->nu) * sizeof(double));
}

int lti_snapshot_deserialize(const lti_core *c, const unsigned char *buf, size_t size, lti_snapshot *s) {
    unsigned int magic, version;
    unsigned long long nx, nu;
    long long mode;
    size_t i, nd = 2 * c->m->nx + 2 * c->m->nu;
    if (size != lti_snapshot_size(c)) return LTI_BADSTATE;
    memcpy(&magic, buf, 4); memcpy(&version, buf + 4, 4);
    memcpy(&nx, buf + 8, 8); memcpy(&nu, buf + 16, 8);
    memcpy(&mode, buf + 24, 8);
    if (magic != SNAP_MAGIC || version != SNAP_VERSION || nx != c->m->nx || nu != c->m->nu)
        return LTI_BADSTATE;
    if (mode < 0 || mode > 1000) return LTI_BADSTATE;
    memcpy(&s->time, buf + 32, 8);
    memcpy(s->data, buf + 40, nd * sizeof(double));
    if (!lti_isfinite(s->time)) return LTI_BADSTATE;
    for (i = 0; i < nd; i++) if (!lti_isfinite(s->data[i])) return LTI_BADSTATE;
    s->mode = (int)mode;
    return LTI_OK;
}

void lti_format_token(const unsigned char *t, char *out) {
    static const char hex[] = "0123456789abcdef";
    size_t i, j = 0;
    out[j++] = '{';
    for (i = 0; i < 16; i++) {
        if (i == 4 || i == 6 || i == 8 || i == 10) out[j++] = '-';
        out[j++] = hex[t[i] >> 4];
        out[j++] = hex[t[i] & 15];
    }
    out[j++] = '}';
    out[j] = '\0';
}
