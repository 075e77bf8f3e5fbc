/*
 * lti_model.c -- read and validate resources/lti_model.bin.  Every size is
 * checked against the file length before anything is allocated, every number
 * must be finite, and the checksum must match: a damaged file is refused.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "lti_model.h"

#define MAX_DIM 100000u
#define MAX_FILE ((size_t)1 << 31)

/* CRC-32 (IEEE, as zlib), bitwise: the file is read once per instantiation */
unsigned long long lti_crc32(const unsigned char *p, size_t n) {
    unsigned long crc = 0xffffffffUL;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        crc ^= p[i];
        for (k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xedb88320UL & (0UL - (crc & 1UL)));
    }
    return (unsigned long long)(crc ^ 0xffffffffUL) & 0xffffffffULL;
}

unsigned long long lti_rd_u64(const unsigned char *p) {
    unsigned long long v = 0;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static double rd_f64(const unsigned char *p) {
    unsigned long long v = lti_rd_u64(p);
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

int lti_finite_number(double v) { return (v - v) == 0.0; }

unsigned char *lti_read_file(const char *path, int which, size_t *size, lti_alloc_fn a, lti_free_fn f,
                             const char **msg, int *missing) {
    static const char *const NO_OPEN[2] = {"cannot open resources/lti_model.bin", "cannot open resources/lti_param.bin"};
    static const char *const NO_READ[2] = {"cannot read resources/lti_model.bin", "cannot read resources/lti_param.bin"};
    FILE *fp = fopen(path, "rb");
    unsigned char *buf;
    long len;
    which = which ? 1 : 0;
    if (missing) *missing = 0;
    if (!fp) { *msg = NO_OPEN[which]; if (missing) *missing = 1; return NULL; }
    if (fseek(fp, 0, SEEK_END) != 0 || (len = ftell(fp)) < 0 || (size_t)len > MAX_FILE
        || fseek(fp, 0, SEEK_SET) != 0) {
        fclose(fp); *msg = NO_READ[which]; return NULL;
    }
    buf = (unsigned char *)a((size_t)len + 1, 1);
    if (!buf) { fclose(fp); *msg = "out of memory"; return NULL; }
    if (fread(buf, 1, (size_t)len, fp) != (size_t)len) {
        fclose(fp); f(buf); *msg = NO_READ[which]; return NULL;
    }
    fclose(fp);
    *size = (size_t)len;
    return buf;
}

/* Number of parameters of the blocks, or 0 with *msg set if they are inconsistent. */
static size_t count_params(const unsigned char *kinds, const unsigned char *sizes, size_t nb, size_t nx,
                           size_t *maxdense, const char **msg) {
    size_t i, total = 0, states = 0;
    *maxdense = 0;
    for (i = 0; i < nb; i++) {
        unsigned long long k = lti_rd_u64(kinds + 8 * i), s = lti_rd_u64(sizes + 8 * i);
        if (k == LTI_KIND_REAL && s == 1) total += 2;
        else if (k == LTI_KIND_PAIR && s == 2) total += 4;
        else if (k == LTI_KIND_DENSE && s >= 1 && s <= nx) {
            total += (size_t)(s * s);
            if (s > *maxdense) *maxdense = (size_t)s;
        } else { *msg = "invalid block kind or size"; return 0; }
        states += (size_t)s;
        if (states > nx) break;
    }
    if (states != nx) { *msg = "block sizes do not add up to the number of states"; return 0; }
    return total;
}

int lti_model_load(lti_model *m, const char *path, lti_alloc_fn a, lti_free_fn f, const char **msg) {
    size_t size = 0, nx, nu, ny, nb, head, nnum, np, i, off;
    unsigned long long v[5];
    unsigned char *buf;
    double *d;
    memset(m, 0, sizeof *m);
    buf = lti_read_file(path, 0, &size, a, f, msg, NULL);
    if (!buf) return 0;
    if (size < 64 + 8 || memcmp(buf, "LTIMODEL", 8) != 0) { *msg = "not a model file (bad magic)"; goto fail; }
    for (i = 0; i < 5; i++) v[i] = lti_rd_u64(buf + 8 + 8 * i);
    if (v[0] != LTI_FORMAT_VERSION) { *msg = "unsupported model file version"; goto fail; }
    if (v[1] > MAX_DIM || v[2] > MAX_DIM || v[3] > MAX_DIM || v[4] > MAX_DIM) { *msg = "model too large"; goto fail; }
    nx = (size_t)v[1]; nu = (size_t)v[2]; ny = (size_t)v[3]; nb = (size_t)v[4];
    head = 48 + 16 + 16 * nb;
    if (nb > nx || size < head + 8) { *msg = "model file truncated"; goto fail; }
    if (lti_crc32(buf, size - 8) != lti_rd_u64(buf + size - 8)) { *msg = "model file checksum mismatch"; goto fail; }
    np = count_params(buf + 64, buf + 64 + 8 * nb, nb, nx, &m->maxdense, msg);
    if (np == 0 && nx > 0) goto fail;
    nnum = 3 * nx * nx + 2 * nx * nu + 2 * ny * nx + ny * nu + 2 * nx + np;
    if (size != head + 8 * nnum + 8) { *msg = "model file size does not match its dimensions"; goto fail; }
    m->store = (double *)a(nnum + 1, sizeof(double));
    m->blocks = (lti_block *)a(nb + 1, sizeof(lti_block));
    if (!m->store || !m->blocks) { *msg = "out of memory"; goto fail; }
    d = m->store;
    for (i = 0; i < nnum; i++) {
        d[i] = rd_f64(buf + head + 8 * i);
        if (!lti_finite_number(d[i])) { *msg = "model file holds a non-finite number"; goto fail; }
    }
    m->nx = nx; m->nu = nu; m->ny = ny; m->nblocks = nb;
    memcpy(m->token, buf + 48, 16);
    m->A = d; d += nx * nx;
    m->B = d; d += nx * nu;
    m->C = d; d += ny * nx;
    m->D = d; d += ny * nu;
    m->x0 = d; d += nx;
    m->V = d; d += nx * nx;
    m->W = d; d += nx * nx;
    m->Bz = d; d += nx * nu;
    m->Cz = d; d += ny * nx;
    m->S = d; d += nx;
    for (i = 0, off = 0; i < nb; i++) {
        lti_block *b = &m->blocks[i];
        b->kind = (size_t)lti_rd_u64(buf + 64 + 8 * i);
        b->size = (size_t)lti_rd_u64(buf + 64 + 8 * (nb + i));
        b->offset = off;
        b->p = d;
        off += b->size;
        d += b->kind == LTI_KIND_REAL ? 2 : b->kind == LTI_KIND_PAIR ? 4 : b->size * b->size;
    }
    for (i = 0; i < nx; i++)
        if (!(m->S[i] > 0.0)) { *msg = "model file holds a non-positive balancing scale"; goto fail; }
    lti_model_scales(m);
    f(buf);
    return 1;
fail:
    f(buf);
    lti_model_free(m, f);
    return 0;
}

/* norm_s = ||S^-1 A S||_1 and the Taylor threshold taylor_h of a model whose A, S and blocks are set
   (shared by the file load and the parametric build) */
void lti_model_scales(lti_model *m) {
    const size_t nx = m->nx, nb = m->nblocks;
    size_t i;
    {   /* 1-norm of the balanced matrix: Taylor sums are used for steps h with ||S^-1 A S|| h <= 0.1 */
        double best = 0.0;
        size_t r, k;
        for (k = 0; k < nx; k++) {
            double s = 0.0;
            for (r = 0; r < nx; r++) s += (m->A[r * nx + k] < 0 ? -m->A[r * nx + k] : m->A[r * nx + k]) * m->S[k] / m->S[r];
            if (s > best) best = s;
        }
        m->norm_s = best;
        m->taylor_h = best > 0.0 ? 0.1 / best : 1e300;
    }
    {   /* ... and only while the modal sum would cancel: h |lambda|_min < 1e-3 (the slowest mode) */
        double lmin = 0.0;
        for (i = 0; i < nb; i++) {
            const lti_block *b = &m->blocks[i];
            double l;
            if (b->kind == LTI_KIND_DENSE) continue;
            l = b->kind == LTI_KIND_REAL ? (b->p[0] < 0 ? -b->p[0] : b->p[0]) : sqrt(b->p[0] * b->p[0] + b->p[2] * b->p[2]);
            if (l > 0.0 && (lmin == 0.0 || l < lmin)) lmin = l;
        }
        if (lmin > 0.0 && 1e-3 / lmin < m->taylor_h) m->taylor_h = 1e-3 / lmin;
    }
}

void lti_model_free(lti_model *m, lti_free_fn f) {
    if (m->store) f(m->store);
    if (m->blocks) f(m->blocks);
    m->store = NULL;
    m->blocks = NULL;
}
