/*
 * lti_core.c -- generic kernel for linear time-invariant FMUs.
 *
 * Co-simulation steps use the block-diagonal realisation A = V T W of the
 * model file and the modal state z = W x.  Over a step of size h, for inputs
 * u + (t - t0) du/dt,
 *     z(t0+h) = e^{T h} z + Psi1 Bz u + Psi2 Bz du/dt,
 *     Psi1 = int_0^h e^{T s} ds,   Psi2 = int_0^h e^{T s} (h - s) ds,
 * evaluated block by block in closed form:
 *   real block lambda:     e^{x}, h phi1(x), h^2 phi2(x),  x = lambda h,
 *   complex pair:          the same with the complex x = (sigma - i omega) h,
 *   phi1(x) = (e^x - 1)/x, phi2(x) = (e^x - 1 - x)/x^2 (Taylor series for |x| < 1,
 *   so there is no cancellation for small steps).
 * Eigenvalues are double-double numbers and x is formed with error-free
 * products; the phase omega h is reduced modulo 2 pi in double-double, so the
 * step is exact even when omega h is 1e10 rad.  Dense blocks (defective or
 * ill-conditioned eigenvalues) use the augmented-matrix exponential
 *        | T  Bz 0 |                 | Phi G0 G1 |
 *   M =  | 0  0  I | ,   expm(M h) = |  0   I hI |
 *        | 0  0  0 |                 |  0   0  I |
 * by scaling and squaring with Pade approximants, the scaling chosen from the
 * exact norms of powers of M (Al-Mohy and Higham, SIAM J. Matrix Anal. Appl.
 * 31(3), 2009), which avoids the over-scaling of very non-normal matrices.
 * Build with -ffp-contract=off so results do not depend on FMA contraction.
 */
#include <math.h>
#include <string.h>
#include "lti_core.h"

int lti_isfinite(double v) { return (v - v) == 0.0; }

static double dabs(double v) { return v < 0.0 ? -v : v; }

/* ---- error-free transformations ------------------------------------------ */

typedef struct { double hi, lo; } dd;

static dd two_sum(double a, double b) {
    dd r;
    double bb;
    r.hi = a + b;
    bb = r.hi - a;
    r.lo = (a - (r.hi - bb)) + (b - bb);
    return r;
}

static void split(double a, double *hi, double *lo) {
    const double t = 134217729.0 * a;   /* 2^27 + 1 (Dekker) */
    *hi = t - (t - a);
    *lo = a - *hi;
}

static dd two_prod(double a, double b) {
    dd r;
    double ah, al, bh, bl;
    r.hi = a * b;
    if (!lti_isfinite(r.hi) || dabs(a) > 1e150 || dabs(b) > 1e150) { r.lo = 0.0; return r; }
    split(a, &ah, &al);
    split(b, &bh, &bl);
    r.lo = ((ah * bh - r.hi) + ah * bl + al * bh) + al * bl;
    return r;
}

/* (hi + lo) * h as a double-double */
static dd dd_mul(double hi, double lo, double h) {
    dd p = two_prod(hi, h);
    return two_sum(p.hi, p.lo + lo * h);
}

/* r = x - k 2 pi with |r| <= pi (k integral), for |x| < 2^45 */
static dd reduce_2pi(dd x) {
    static const double P1 = 6.283185307179586, P2 = 2.4492935982947064e-16, P3 = -5.989539619436679e-33;
    const double k = floor(x.hi / P1 + 0.5);
    dd a = two_prod(k, P1), b = two_prod(k, P2), r;
    r = two_sum(x.hi - a.hi, ((x.lo - a.lo) - b.hi) - (b.lo + k * P3));
    return r;
}

/* ---- phi functions --------------------------------------------------------- */

/* q = n / d for complex numbers (Smith's algorithm: no overflow of |d|^2 for huge steps) */
static void cdiv(double nr, double ni, double dr, double di, double *qr, double *qi) {
    if (dabs(dr) >= dabs(di)) {
        const double r = di / dr, d = dr + di * r;
        *qr = (nr + ni * r) / d;
        *qi = (ni - nr * r) / d;
    } else {
        const double r = dr / di, d = di + dr * r;
        *qr = (nr * r + ni) / d;
        *qi = (ni * r - nr) / d;
    }
}

/* phi1 = (e^x - 1)/x, phi2 = (e^x - 1 - x)/x^2 for complex x = (xr + i xi); e^x in (er, ei).
   xr, xi carry their low parts for e^x; the Taylor branch needs only the high parts. */
static void phi_complex(dd xr, dd xi, double *er, double *ei, double *p1r, double *p1i,
                        double *p2r, double *p2i) {
    const double a = xr.hi, b = xi.hi, r2 = a * a + b * b;
    double ea, cb, sb, mr, mi, s2;
    dd br;
    if ((xi.hi == 0.0 && xi.lo == 0.0) || a < -800.0) { cb = 1.0; sb = 0.0; s2 = 0.0; }  /* e^a = 0: no phase */
    else {
        br = reduce_2pi(xi);
        cb = cos(br.hi); sb = sin(br.hi);
        /* first-order correction for the low part of the phase */
        { const double c0 = cb; cb -= sb * br.lo; sb += c0 * br.lo; }
        s2 = sin(0.5 * br.hi) + 0.5 * br.lo * cos(0.5 * br.hi);
        s2 = 2.0 * s2 * s2;             /* 1 - cos b, without cancellation */
    }
    ea = exp(a) * (1.0 + xr.lo);
    *er = ea * cb; *ei = ea * sb;
    if (r2 < 1.0) {
        /* Taylor: phi1 = sum x^k/(k+1)!, phi2 = sum x^k/(k+2)!, Horner from k = 20 */
        double q1r = 0.0, q1i = 0.0, q2r = 0.0, q2i = 0.0, t;
        int k;
        for (k = 20; k >= 0; k--) {
            t = q1r * a - q1i * b; q1i = q1r * b + q1i * a; q1r = t;
            t = q2r * a - q2i * b; q2i = q2r * b + q2i * a; q2r = t;
            q1r += 1.0; q2r += 1.0;
            if (k > 0) { q1r /= (double)(k + 1); q1i /= (double)(k + 1); }
            q2r /= (double)(k + 2); q2i /= (double)(k + 2);
        }
        /* the loop's last division for phi1 (by 1!) is the identity */
        *p1r = q1r; *p1i = q1i; *p2r = q2r; *p2i = q2i;
        return;
    }
    /* e^x - 1 = expm1(a) cos b - (1 - cos b) + i e^a sin b */
    mr = (expm1(a) + exp(a) * xr.lo) * cb - s2;
    mi = ea * sb;
    /* phi1 = m / x, phi2 = (phi1 - 1) / x */
    cdiv(mr, mi, a, b, p1r, p1i);
    cdiv(*p1r - 1.0, *p1i, a, b, p2r, p2i);
}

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

static void scale(size_t nn, double *A, double f) {
    size_t i;
    for (i = 0; i < nn; i++) A[i] *= f;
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
static const double THETA[5] = {1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                                2.097847961257068e0, 5.371920351148152e0};

/* ||A^k|| <= theta^k, i.e. ||A^k||^(1/k) <= theta, without pow() */
static int below(double normk, int k, double theta) {
    double t = 1.0;
    int i;
    for (i = 0; i < k; i++) t *= theta;
    return normk <= t;
}

/* E = expm(M); work holds 12 n*n doubles, piv n ints. */
int lti_expm(size_t n, const double *M, double *E, double *work, int *piv) {
    const size_t nn = n * n;
    double *As = work, *A2 = work + nn, *A4 = work + 2 * nn, *A6 = work + 3 * nn;
    double *A8 = work + 4 * nn, *U = work + 5 * nn, *V = work + 6 * nn, *T = work + 7 * nn;
    double *A10 = work + 8 * nn;
    const double *pw[5];
    const double *b;
    double nrm, n4, n6, n8, n10, f;
    int m, s = 0, s0 = 0, k;
    size_t i;

    if (n == 0) return LTI_OK;
    nrm = norm1(n, M);
    if (!lti_isfinite(nrm)) return LTI_NONFINITE;
    memcpy(As, M, nn * sizeof(double));
    /* pre-scale so that the powers below cannot overflow (exact: powers of two) */
    f = 1.0;
    while (nrm > 1024.0 && s0 < 1100) { nrm *= 0.5; f *= 0.5; s0++; }
    if (s0 > 0) scale(nn, As, f);
    mat_mul(n, As, As, A2);
    mat_mul(n, A2, A2, A4);
    mat_mul(n, A2, A4, A6);
    mat_mul(n, A4, A4, A8);
    n4 = norm1(n, A4); n6 = norm1(n, A6); n8 = norm1(n, A8);
    if (s0 == 0 && below(n4, 4, THETA[0]) && below(n6, 6, THETA[0])) { m = 3; b = PADE3; }
    else if (s0 == 0 && below(n4, 4, THETA[1]) && below(n6, 6, THETA[1])) { m = 5; b = PADE5; }
    else if (s0 == 0 && below(n6, 6, THETA[2]) && below(n8, 8, THETA[2])) { m = 7; b = PADE7; }
    else if (s0 == 0 && below(n6, 6, THETA[3]) && below(n8, 8, THETA[3])) { m = 9; b = PADE9; }
    else {
        m = 13; b = PADE13;
        mat_mul(n, A4, A6, A10);
        n10 = norm1(n, A10);
        /* smallest s with min(max(d6, d8), max(d8, d10)) <= theta13 2^s */
        while (s < 1100 && !((below(n6, 6, THETA[4]) || below(n10, 10, THETA[4])) && below(n8, 8, THETA[4]))) {
            n6 /= 64.0; n8 /= 256.0; n10 /= 1024.0; s++;
        }
        if (s > 0) {
            f = 1.0;
            for (k = 0; k < s; k++) f *= 0.5;
            scale(nn, As, f); scale(nn, A2, f * f); scale(nn, A4, f * f * f * f);
            scale(nn, A6, f * f * f * f * f * f);
        }
        s += s0;
    }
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

static size_t packed_size(const lti_model *m) {
    size_t i, n = 0;
    for (i = 0; i < m->nblocks; i++) {
        const lti_block *b = &m->blocks[i];
        n += b->kind == LTI_KIND_REAL ? 1 : b->kind == LTI_KIND_PAIR ? 2 : b->size * b->size;
    }
    return n;
}

int lti_core_init(lti_core *c, const lti_model *m, lti_alloc_fn a, lti_free_fn f) {
    const size_t nx = m->nx, nu = m->nu, N = m->maxdense + 2 * m->nu;
    size_t i, entry;
    double *block;
    memset(c, 0, sizeof(*c));
    c->m = m; c->alloc = a; c->release = f;
    c->nphi = packed_size(m);
    entry = (c->nphi > nx * nx ? c->nphi : nx * nx) + 2 * nx * nu;
    /* limit cache memory to about 8 MB, keep at least 2 entries */
    c->ncache = LTI_CACHE_SIZE;
    while (c->ncache > 2 && c->ncache * entry * sizeof(double) > (size_t)8 << 20) c->ncache /= 2;
    c->x = (double *)a(5 * nx + 2 * nu + m->ny + 1, sizeof(double));
    c->work = (double *)a((m->maxdense ? 14 * N * N : 0) + 4 * nx * nx + 2 * nx * nu + 1, sizeof(double));
    c->piv = (int *)a(N + 1, sizeof(int));
    c->cache_block = (double *)a(c->ncache * entry + 1, sizeof(double));
    if (!c->x || !c->work || !c->piv || !c->cache_block) { lti_core_free(c); return LTI_NOMEM; }
    c->z = c->x + nx; c->x0 = c->z + nx; c->tmp = c->x0 + nx;
    c->u = c->tmp + 2 * nx + m->ny; c->udot = c->u + nu;
    block = c->cache_block;
    for (i = 0; i < c->ncache; i++) {
        c->cache[i].Phi = block; block += c->nphi > nx * nx ? c->nphi : nx * nx;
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
    c->xvalid = 1; c->zvalid = 0;
}

void lti_core_rebind(lti_core *c) {
    size_t i;
    c->nphi = packed_size(c->m);
    for (i = 0; i < c->ncache; i++) c->cache[i].used = 0;
    c->last = 0;
    c->xvalid = 1; c->zvalid = 0;
}

void lti_core_set_states(lti_core *c, const double *x) {
    memcpy(c->x, x, c->m->nx * sizeof(double));
    c->xvalid = 1; c->zvalid = 0;
}

void lti_core_set_start(lti_core *c, size_t k, double v) {
    (void)lti_core_states(c);
    c->x0[k] = v; c->x[k] = v;
    c->xvalid = 1; c->zvalid = 0;
}

static void mat_vec(size_t r, size_t k, const double *M, const double *v, double *out) {
    size_t i, j;
    for (i = 0; i < r; i++) {
        double s = 0.0;
        for (j = 0; j < k; j++) s += M[i * k + j] * v[j];
        out[i] = s;
    }
}

const double *lti_core_states(lti_core *c) {
    if (!c->xvalid) { mat_vec(c->m->nx, c->m->nx, c->m->V, c->z, c->x); c->xvalid = 1; }
    return c->x;
}

/* Transition and input matrices of a dense block for step h (augmented expm). */
static int dense_block(lti_core *c, const lti_block *bl, double h, lti_cache_entry *e, double *phi) {
    const lti_model *m = c->m;
    const size_t k = bl->size, nu = m->nu, N = k + 2 * nu, NN = N * N;
    double *M = c->work + 12 * NN, *E = c->work + 13 * NN;
    size_t i, j;
    int rc;
    for (i = 0; i < NN; i++) M[i] = 0.0;
    for (i = 0; i < k; i++) {
        for (j = 0; j < k; j++) M[i * N + j] = bl->p[i * k + j] * h;
        for (j = 0; j < nu; j++) M[i * N + k + j] = m->Bz[(bl->offset + i) * nu + j] * h;
    }
    for (j = 0; j < nu; j++) M[(k + j) * N + k + nu + j] = h;
    rc = lti_expm(N, M, E, c->work, c->piv);
    if (rc != LTI_OK) return rc;
    for (i = 0; i < k; i++) {
        for (j = 0; j < k; j++) phi[i * k + j] = E[i * N + j];
        for (j = 0; j < nu; j++) {
            e->G0[j * m->nx + bl->offset + i] = E[i * N + k + j];
            e->G1[j * m->nx + bl->offset + i] = E[i * N + k + nu + j];
        }
    }
    return LTI_OK;
}

/* Small steps (||S^-1 A S h||_1 <= 0.1): Taylor sums in the balanced coordinates S^-1 x, where the
   terms decrease at once, so the position rows of the input matrices (of order h^2) keep their
   relative accuracy; in modal coordinates they would be a sum of terms of order h that cancels.
   Phi = I + M Psi1, G0 = Psi1 Bs h, G1 = h Psi2 Bs h with M = As h, Psi_j = sum M^k/(k+j)!,
   mapped back to x by the exact power-of-two scaling. */
static int taylor(lti_core *c, double h, lti_cache_entry *e) {
    const lti_model *m = c->m;
    const size_t n = m->nx, nu = m->nu, N0 = m->maxdense ? 14 * (m->maxdense + 2 * nu) * (m->maxdense + 2 * nu) : 0;
    double *M = c->work + N0, *P1 = M + n * n, *P2 = P1 + n * n, *T = P2 + n * n, *Bs = T + n * n;
    size_t i, j, k;
    int r, K;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) M[i * n + j] = m->A[i * n + j] * (m->S[j] / m->S[i]) * h;
        for (j = 0; j < nu; j++) Bs[i * nu + j] = m->B[i * nu + j] / m->S[i] * h;
    }
    for (i = 0; i < n * n; i++) { P1[i] = 0.0; P2[i] = 0.0; }
    for (i = 0; i < n; i++) { P1[i * n + i] = 1.0; P2[i * n + i] = 1.0; }
    {   /* terms: the smallest K with theta^K / K! <= 1e-18, theta = ||M||_1 <= 0.1 */
        double theta = m->norm_s * h, t = 1.0;
        for (K = 1; K < 16; K++) { t *= theta / (double)K; if (t <= 1e-18) break; }
    }
    for (r = K; r >= 1; r--) {   /* Horner: Psi = I + M Psi / (r + j) */
        mat_mul(n, M, P1, T);
        for (i = 0; i < n * n; i++) P1[i] = T[i] / (double)(r + 1);
        mat_mul(n, M, P2, T);
        for (i = 0; i < n * n; i++) P2[i] = T[i] / (double)(r + 2);
        for (i = 0; i < n; i++) { P1[i * n + i] += 1.0; P2[i * n + i] += 1.0; }
    }
    for (i = 0; i < n * n; i++) P2[i] *= 0.5;
    mat_mul(n, M, P1, T);
    for (i = 0; i < n; i++) T[i * n + i] += 1.0;          /* Phi_s */
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) e->Phi[i * n + j] = T[i * n + j] * (m->S[i] / m->S[j]);
    for (i = 0; i < n; i++)
        for (k = 0; k < nu; k++) {
            double s1 = 0.0, s2 = 0.0;
            for (j = 0; j < n; j++) { s1 += P1[i * n + j] * Bs[j * nu + k]; s2 += P2[i * n + j] * Bs[j * nu + k]; }
            e->G0[k * n + i] = m->S[i] * s1;
            e->G1[k * n + i] = m->S[i] * (h * s2);
        }
    for (j = 0; j < n * n; j++) if (!lti_isfinite(e->Phi[j])) return LTI_NONFINITE;
    for (j = 0; j < n * nu; j++) if (!lti_isfinite(e->G0[j]) || !lti_isfinite(e->G1[j])) return LTI_NONFINITE;
    e->in_x = 1;
    return LTI_OK;
}

/* Fill cache entry e with the exact discretisation for step h. */
static int discretise(lti_core *c, double h, lti_cache_entry *e) {
    const lti_model *m = c->m;
    const size_t nu = m->nu;
    double *phi = e->Phi;
    size_t bi, j;
    if (h <= m->taylor_h) return taylor(c, h, e);
    e->in_x = 0;
    for (bi = 0; bi < m->nblocks; bi++) {
        const lti_block *bl = &m->blocks[bi];
        const double *bz = m->Bz + bl->offset * nu;
        const size_t nx = m->nx;
        /* G0, G1 are stored input by input (nu x nx): the step then runs over independent states */
        double *g0 = e->G0 + bl->offset, *g1 = e->G1 + bl->offset;
        double er, ei, p1r, p1i, p2r, p2i;
        if (bl->kind == LTI_KIND_DENSE) {
            int rc = dense_block(c, bl, h, e, phi);
            if (rc != LTI_OK) return rc;
            phi += bl->size * bl->size;
            continue;
        }
        if (bl->kind == LTI_KIND_REAL) {
            dd x = dd_mul(bl->p[0], bl->p[1], h), zero = {0.0, 0.0};
            phi_complex(x, zero, &er, &ei, &p1r, &p1i, &p2r, &p2i);
            phi[0] = er;
            for (j = 0; j < nu; j++) { g0[j * nx] = h * p1r * bz[j]; g1[j * nx] = h * (h * p2r) * bz[j]; }
            phi += 1;
        } else {
            /* z_a + i z_b evolves with mu = sigma - i omega */
            dd xr = dd_mul(bl->p[0], bl->p[1], h), xi = dd_mul(-bl->p[2], -bl->p[3], h);
            /* beyond 2^45 rad the phase is not resolved; it does not matter once e^{sigma h} = 0 */
            if (dabs(xi.hi) > 3.5e13 && xr.hi >= -800.0) return LTI_PRECISION;
            phi_complex(xr, xi, &er, &ei, &p1r, &p1i, &p2r, &p2i);
            phi[0] = er; phi[1] = ei;
            for (j = 0; j < nu; j++) {
                const double a = bz[j], b = bz[nu + j];
                g0[j * nx] = h * (p1r * a - p1i * b); g0[j * nx + 1] = h * (p1i * a + p1r * b);
                g1[j * nx] = h * (h * (p2r * a - p2i * b)); g1[j * nx + 1] = h * (h * (p2i * a + p2r * b));
            }
            phi += 2;
        }
    }
    for (j = 0; j < c->nphi; j++) if (!lti_isfinite(e->Phi[j])) return LTI_NONFINITE;
    for (j = 0; j < m->nx * nu; j++) if (!lti_isfinite(e->G0[j]) || !lti_isfinite(e->G1[j])) return LTI_NONFINITE;
    return LTI_OK;
}

static lti_cache_entry *lookup(lti_core *c, double h, int *rc) {
    size_t i, victim = 0;
    lti_cache_entry *e = &c->cache[c->last];
    *rc = LTI_OK;
    if (e->used && e->h == h) return e;   /* the common case: the same step again */
    for (i = 0; i < c->ncache; i++) {
        e = &c->cache[i];
        if (e->used && e->h == h) { e->used = ++c->clock; c->last = i; return e; }
    }
    for (i = 1; i < c->ncache; i++)
        if (c->cache[i].used < c->cache[victim].used) victim = i;
    e = &c->cache[victim];
    e->used = 0;
    *rc = discretise(c, h, e);
    if (*rc != LTI_OK) return NULL;
    e->h = h;
    e->used = ++c->clock;
    c->last = victim;
    return e;
}

/* x <- Phi x + G0 u + G1 du/dt for a small step (entry computed by taylor()) */
static int step_in_x(lti_core *c, const lti_cache_entry *e, double h) {
    const size_t nx = c->m->nx, nu = c->m->nu;
    double *xn = c->tmp;
    const double *x = lti_core_states(c);
    size_t i, j;
    mat_vec(nx, nx, e->Phi, x, xn);
    for (j = 0; j < nu; j++) {
        const double uj = c->u[j], vj = c->udot[j];
        if (uj != 0.0) for (i = 0; i < nx; i++) xn[i] += e->G0[j * nx + i] * uj;
        if (vj != 0.0) for (i = 0; i < nx; i++) xn[i] += e->G1[j * nx + i] * vj;
    }
    for (i = 0; i < nx; i++) if (!lti_isfinite(xn[i])) return LTI_NONFINITE;
    memcpy(c->x, xn, nx * sizeof(double));
    c->xvalid = 1; c->zvalid = 0;
    c->time += h;
    return LTI_OK;
}

int lti_core_step(lti_core *c, double h) {
    const lti_model *m = c->m;
    const size_t nx = m->nx, nu = m->nu;
    double *zn = c->tmp;
    const double *phi;
    size_t i, j, bi;
    int rc;
    lti_cache_entry *e;
    if (!(h > 0.0) || !lti_isfinite(h)) return LTI_NONFINITE;
    if (nx == 0) { c->time += h; return LTI_OK; }
    e = lookup(c, h, &rc);
    if (!e) return rc;
    if (e->in_x) return step_in_x(c, e, h);
    if (!c->zvalid) { mat_vec(nx, nx, m->W, c->x, c->z); c->zvalid = 1; }
    phi = e->Phi;
    for (bi = 0; bi < m->nblocks; bi++) {
        const lti_block *bl = &m->blocks[bi];
        const double *z = c->z + bl->offset;
        double *o = zn + bl->offset;
        if (bl->kind == LTI_KIND_REAL) { o[0] = phi[0] * z[0]; phi += 1; }
        else if (bl->kind == LTI_KIND_PAIR) {
            o[0] = phi[0] * z[0] - phi[1] * z[1];
            o[1] = phi[1] * z[0] + phi[0] * z[1];
            phi += 2;
        } else {
            mat_vec(bl->size, bl->size, phi, z, o);
            phi += bl->size * bl->size;
        }
    }
    for (j = 0; j < nu; j++) {
        const double uj = c->u[j], vj = c->udot[j];
        const double *g = e->G0 + j * nx, *g1 = e->G1 + j * nx;
        if (uj != 0.0) for (i = 0; i < nx; i++) zn[i] += g[i] * uj;
        if (vj != 0.0) for (i = 0; i < nx; i++) zn[i] += g1[i] * vj;
    }
    for (i = 0; i < nx; i++) if (!lti_isfinite(zn[i])) return LTI_NONFINITE;
    memcpy(c->z, zn, nx * sizeof(double));
    c->xvalid = 0;
    c->time += h;
    return LTI_OK;
}

void lti_core_outputs(lti_core *c, double *y) {
    const lti_model *m = c->m;
    size_t i;
    double *d = c->tmp + m->nx;
    if (c->xvalid) mat_vec(m->ny, m->nx, m->C, c->x, y);
    else mat_vec(m->ny, m->nx, m->Cz, c->z, y);
    mat_vec(m->ny, m->nu, m->D, c->u, d);
    for (i = 0; i < m->ny; i++) y[i] += d[i];
}

void lti_core_derivatives(lti_core *c, double *dx) {
    const lti_model *m = c->m;
    const double *x = lti_core_states(c);
    double *d = c->tmp;
    size_t i;
    mat_vec(m->nx, m->nx, m->A, x, dx);
    mat_vec(m->nx, m->nu, m->B, c->u, d);
    for (i = 0; i < m->nx; i++) dx[i] += d[i];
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

static double row_dot(const double *row, const double *v, size_t n) {
    double s = 0.0;
    size_t j;
    for (j = 0; j < n; j++) s += row[j] * v[j];
    return s;
}

int lti_core_get(lti_core *c, unsigned int vr, double *value) {
    const lti_model *m = c->m;
    size_t k;
    switch (lti_vr_kind(m, vr, &k)) {
    case LTI_VR_TIME: *value = c->time; return LTI_OK;
    case LTI_VR_INPUT: *value = c->u[k]; return LTI_OK;
    case LTI_VR_OUTPUT:
        *value = (c->xvalid ? row_dot(m->C + k * m->nx, c->x, m->nx) : row_dot(m->Cz + k * m->nx, c->z, m->nx))
                 + row_dot(m->D + k * m->nu, c->u, m->nu);
        return LTI_OK;
    case LTI_VR_STATE: *value = lti_core_states(c)[k]; return LTI_OK;
    case LTI_VR_DERIVATIVE:
        *value = row_dot(m->A + k * m->nx, lti_core_states(c), m->nx) + row_dot(m->B + k * m->nu, c->u, m->nu);
        return LTI_OK;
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
