/*
 * lti_param.c -- read and validate resources/lti_param.bin, interpret its
 * instruction tape (the operations of the CasADi SX Function, in its order),
 * and build the modal model from the tape's outputs (see lti_param.h).
 * Every size is checked against the file length before anything is
 * allocated, every constant and start value must be finite, every op code and
 * register index valid, and the checksum must match.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "lti_param.h"

#define MAX_DIM 100000u
#define MAX_TAPE 50000000u
#define MAX_TEXT 4096u
#define HEAD 104u

static double dabs(double v) { return v < 0.0 ? -v : v; }

static double bits_to_f64(unsigned long long v) {
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

/* arity of an op (0: CONST/INPUT, 1 unary, 2 binary); -1 unknown */
static int arity(unsigned long long op) {
    switch (op) {
    case LTIP_CONST: case LTIP_INPUT: return 0;
    case LTIP_OUTPUT: case LTIP_ASSIGN: case LTIP_NEG: case LTIP_SQ: case LTIP_SQRT: case LTIP_FABS:
    case LTIP_INV: case LTIP_TWICE: case LTIP_EXP: case LTIP_LOG: case LTIP_SIN: case LTIP_COS:
    case LTIP_TAN: case LTIP_ATAN: case LTIP_SIGN: case LTIP_NOT: return 1;
    case LTIP_ADD: case LTIP_SUB: case LTIP_MUL: case LTIP_DIV: case LTIP_POW: case LTIP_CONSTPOW:
    case LTIP_FMIN: case LTIP_FMAX: case LTIP_ATAN2: case LTIP_COPYSIGN: case LTIP_LT: case LTIP_LE:
    case LTIP_EQ: case LTIP_NE: case LTIP_AND: case LTIP_OR: case LTIP_IF_ELSE_ZERO: case LTIP_HYPOT: return 2;
    default: return -1;
    }
}

static size_t pad8(size_t n) { return (n + 7u) & ~(size_t)7u; }

/* walk the strings: total bytes of text (with terminators) or 0 on a malformed section */
static size_t scan_strings(const unsigned char *p, size_t avail, size_t count, size_t *used) {
    size_t i, off = 0, text = 0, k;
    for (i = 0; i < count; i++) {
        unsigned long long len;
        if (avail - off < 8) return 0;
        len = lti_rd_u64(p + off);
        if (len > MAX_TEXT || pad8((size_t)len) > avail - off - 8) return 0;
        for (k = 0; k < (size_t)len; k++) {
            const unsigned char ch = p[off + 8 + k];
            if (ch < 0x20 || ch == 0x7f) return 0;   /* printable text only (UTF-8 bytes >= 0x80 allowed) */
        }
        for (k = (size_t)len; k < pad8((size_t)len); k++) if (p[off + 8 + k] != 0) return 0;
        off += 8 + pad8((size_t)len);
        text += (size_t)len + 1;
    }
    *used = off;
    return text + 1;
}

static const char *check_code(const ltip_tape *t) {
    size_t i;
    for (i = 0; i < t->ninstr; i++) {
        const ltip_instr *c = &t->code[i];
        const int k = arity(c->op);
        if (k < 0) return "parameter file holds an unknown op code";
        if (c->op == LTIP_CONST) {
            if (c->dst >= t->sz_w || !lti_finite_number(bits_to_f64(c->a))) return "parameter file holds an invalid constant";
        } else if (c->op == LTIP_INPUT) {
            if (c->dst >= t->sz_w || c->a >= t->np) return "parameter file holds an invalid input index";
        } else if (c->op == LTIP_OUTPUT) {
            if (c->dst >= t->nout || c->a >= t->sz_w) return "parameter file holds an invalid output slot";
        } else if (c->dst >= t->sz_w || c->a >= t->sz_w || (k == 2 && c->b >= t->sz_w)) {
            return "parameter file holds a register index beyond sz_w";
        }
    }
    return NULL;
}

static size_t work_size(const ltip_tape *t) {
    const size_t n = t->n, nx = 2 * n;
    return 8 * n * n + 2 * n * t->r + 2 * n * (t->nu + t->ny) + 3 * nx * nx + 8 * n + 16;
}

const char *ltip_rule_violation(const ltip_tape *t, size_t k, double v) {
    if (!lti_finite_number(v)) return "must be finite";
    if (t->rule[k] == LTIP_RULE_POSITIVE && !(v > 0.0)) return "must be > 0";
    if (t->rule[k] == LTIP_RULE_NONNEGATIVE && !(v >= 0.0)) return "must be >= 0";
    return NULL;
}

static const char *parse(ltip_tape *t, const unsigned char *buf, size_t size, const lti_model *fm,
                         lti_alloc_fn a) {
    unsigned long long v[9];
    size_t i, off, body, text_bytes, used, used2, text2;
    char *tp;
    if (size < HEAD + 8 || memcmp(buf, "LTIPARAM", 8) != 0) return "not a parameter file (bad magic)";
    if (lti_rd_u64(buf + 8) != LTIP_FORMAT_VERSION) return "unsupported parameter file version";
    if (lti_crc32(buf, size - 8) != lti_rd_u64(buf + size - 8)) return "parameter file checksum mismatch";
    for (i = 0; i < 9; i++) v[i] = lti_rd_u64(buf + 16 + 8 * i);
    for (i = 0; i < 7; i++) if (v[i] > MAX_DIM) return "parameter file dimensions too large";
    if (v[7] > MAX_TAPE || v[8] > MAX_TAPE) return "parameter file tape too large";
    t->n = (size_t)v[0]; t->nu = (size_t)v[1]; t->ny = (size_t)v[2]; t->r = (size_t)v[3];
    t->nc = (size_t)v[4]; t->np = (size_t)v[5]; t->nvar = (size_t)v[6]; t->sz_w = (size_t)v[7];
    t->ninstr = (size_t)v[8];
    memcpy(t->token, buf + 88, 16);
    if (t->n == 0 || 2 * t->n != fm->nx || t->nu != fm->nu || t->ny != fm->ny || memcmp(t->token, fm->token, 16) != 0)
        return "parameter file does not belong to this model";
    if (t->nvar == 0 || t->nvar > t->np) return "parameter file has no parameters";
    t->nout = t->n * t->n + t->n * t->r + t->n * t->nu + 3 * t->ny * t->n + 3 + t->nc;
    body = 8 * (2 * t->np + 2 * t->nvar) + 32 * t->ninstr;
    if (size - 8 - HEAD < body) return "parameter file truncated";
    off = HEAD + body;
    text_bytes = scan_strings(buf + off, size - 8 - off, t->np, &used);
    if (!text_bytes) return "parameter file holds malformed names";
    text2 = scan_strings(buf + off + used, size - 8 - off - used, t->nc, &used2);
    if (!text2) return "parameter file holds malformed check labels";
    if (off + used + used2 + 8 != size) return "parameter file size does not match its dimensions";
    t->rule = (unsigned char *)a(t->np + 1, 1);
    t->start = (double *)a(t->np + 1, sizeof(double));
    t->var_offset = (size_t *)a(2 * t->nvar + 1, sizeof(size_t));
    t->code = (ltip_instr *)a(t->ninstr + 1, sizeof(ltip_instr));
    t->names = (char **)a(t->np + t->nc + 1, sizeof(char *));
    t->text = (char *)a(text_bytes + text2 + 1, 1);
    t->w = (double *)a(t->sz_w + 1, sizeof(double));
    t->out = (double *)a(t->nout + 1, sizeof(double));
    t->work = (double *)a(work_size(t), sizeof(double));
    if (!t->rule || !t->start || !t->var_offset || !t->code || !t->names || !t->text || !t->w || !t->out || !t->work)
        return "out of memory";
    t->var_count = t->var_offset + t->nvar;
    t->labels = t->names + t->np;
    off = HEAD;
    for (i = 0; i < t->np; i++, off += 8) {
        const unsigned long long r = lti_rd_u64(buf + off);
        if (r > LTIP_RULE_NONNEGATIVE) return "parameter file holds an invalid rule";
        t->rule[i] = (unsigned char)r;
    }
    for (i = 0; i < t->np; i++, off += 8) {
        t->start[i] = bits_to_f64(lti_rd_u64(buf + off));
        if (ltip_rule_violation(t, i, t->start[i])) return "parameter file holds an invalid start value";
    }
    {
        size_t expect = 0;
        for (i = 0; i < t->nvar; i++) {
            const unsigned long long o = lti_rd_u64(buf + off + 8 * i), c = lti_rd_u64(buf + off + 8 * (t->nvar + i));
            if (o != expect || c == 0 || c > t->np - expect) return "parameter file holds inconsistent parameter sizes";
            t->var_offset[i] = (size_t)o; t->var_count[i] = (size_t)c;
            expect += (size_t)c;
        }
        if (expect != t->np) return "parameter file holds inconsistent parameter sizes";
        off += 16 * t->nvar;
    }
    for (i = 0; i < t->ninstr; i++, off += 32) {
        t->code[i].op = lti_rd_u64(buf + off); t->code[i].dst = lti_rd_u64(buf + off + 8);
        t->code[i].a = lti_rd_u64(buf + off + 16); t->code[i].b = lti_rd_u64(buf + off + 24);
    }
    {
        const char *why = check_code(t);
        if (why) return why;
    }
    tp = t->text;
    for (i = 0; i < t->np + t->nc; i++) {
        const size_t len = (size_t)lti_rd_u64(buf + off);
        memcpy(tp, buf + off + 8, len);
        tp[len] = '\0';
        t->names[i] = tp;
        tp += len + 1;
        off += 8 + pad8(len);
    }
    return NULL;
}

int ltip_load(ltip_tape *t, const char *path, const lti_model *fm, lti_alloc_fn a, lti_free_fn f, const char **msg) {
    size_t size = 0;
    int missing = 0;
    unsigned char *buf;
    const char *why;
    memset(t, 0, sizeof *t);
    buf = lti_read_file(path, 1, &size, a, f, msg, &missing);
    if (!buf) return missing ? -1 : 0;
    why = parse(t, buf, size, fm, a);
    f(buf);
    if (why) { *msg = why; ltip_free(t, f); return 0; }
    return 1;
}

void ltip_free(ltip_tape *t, lti_free_fn f) {
    void *p[10];
    size_t i;
    p[0] = t->rule; p[1] = t->start; p[2] = t->var_offset; p[3] = t->code; p[4] = t->names;
    p[5] = t->text; p[6] = t->w; p[7] = t->out; p[8] = t->work; p[9] = NULL;
    for (i = 0; i < 9; i++) if (p[i]) f(p[i]);
    memset(t, 0, sizeof *t);
}

/* the same operation as CasADi's casadi_math for each op, in double */
void ltip_eval(ltip_tape *t, const double *p) {
    double *w = t->w;
    size_t i;
    for (i = 0; i < t->sz_w; i++) w[i] = 0.0;
    for (i = 0; i < t->nout; i++) t->out[i] = 0.0;
    for (i = 0; i < t->ninstr; i++) {
        const ltip_instr *c = &t->code[i];
        const size_t d = (size_t)c->dst;
        double x, y;
        if (c->op == LTIP_CONST) { w[d] = bits_to_f64(c->a); continue; }
        if (c->op == LTIP_INPUT) { w[d] = p[c->a]; continue; }
        if (c->op == LTIP_OUTPUT) { t->out[d] = w[c->a]; continue; }
        x = w[c->a];
        y = arity(c->op) == 2 ? w[c->b] : 0.0;
        switch (c->op) {
        case LTIP_ASSIGN: w[d] = x; break;
        case LTIP_ADD: w[d] = x + y; break;
        case LTIP_SUB: w[d] = x - y; break;
        case LTIP_MUL: w[d] = x * y; break;
        case LTIP_DIV: w[d] = x / y; break;
        case LTIP_NEG: w[d] = -x; break;
        case LTIP_SQ: w[d] = x * x; break;
        case LTIP_SQRT: w[d] = sqrt(x); break;
        case LTIP_POW: case LTIP_CONSTPOW: w[d] = pow(x, y); break;
        case LTIP_FABS: w[d] = fabs(x); break;
        case LTIP_INV: w[d] = 1.0 / x; break;
        case LTIP_TWICE: w[d] = 2.0 * x; break;
        case LTIP_FMIN: w[d] = fmin(x, y); break;
        case LTIP_FMAX: w[d] = fmax(x, y); break;
        case LTIP_EXP: w[d] = exp(x); break;
        case LTIP_LOG: w[d] = log(x); break;
        case LTIP_SIN: w[d] = sin(x); break;
        case LTIP_COS: w[d] = cos(x); break;
        case LTIP_TAN: w[d] = tan(x); break;
        case LTIP_ATAN: w[d] = atan(x); break;
        case LTIP_ATAN2: w[d] = atan2(x, y); break;
        case LTIP_SIGN: w[d] = x < 0.0 ? -1.0 : x > 0.0 ? 1.0 : x; break;
        case LTIP_COPYSIGN: w[d] = copysign(x, y); break;
        case LTIP_LT: w[d] = x < y ? 1.0 : 0.0; break;
        case LTIP_LE: w[d] = x <= y ? 1.0 : 0.0; break;
        case LTIP_EQ: w[d] = x == y ? 1.0 : 0.0; break;
        case LTIP_NE: w[d] = x != y ? 1.0 : 0.0; break;
        case LTIP_NOT: w[d] = !(x != 0.0) ? 1.0 : 0.0; break;
        case LTIP_AND: w[d] = (x != 0.0 && y != 0.0) ? 1.0 : 0.0; break;
        case LTIP_OR: w[d] = (x != 0.0 || y != 0.0) ? 1.0 : 0.0; break;
        case LTIP_IF_ELSE_ZERO: w[d] = x != 0.0 ? y : 0.0; break;
        case LTIP_HYPOT: w[d] = hypot(x, y); break;
        default: break;   /* refused at load */
        }
    }
}

int ltip_model_alloc(const ltip_tape *t, const lti_model *fm, lti_model *m, lti_alloc_fn a) {
    const size_t n = t->n, nx = 2 * n, nu = t->nu, ny = t->ny;
    const size_t nnum = 3 * nx * nx + 2 * nx * nu + 2 * ny * nx + ny * nu + 2 * nx + 4 * n;
    double *d;
    size_t i;
    memset(m, 0, sizeof *m);
    m->store = (double *)a(nnum + 1, sizeof(double));
    m->blocks = (lti_block *)a(n + 1, sizeof(lti_block));
    if (!m->store || !m->blocks) return 0;
    m->nx = nx; m->nu = nu; m->ny = ny; m->nblocks = n;
    m->maxdense = 2;   /* fixed, so that the core's buffers fit every build */
    memcpy(m->token, fm->token, 16);
    d = m->store;
    m->A = d; d += nx * nx;
    m->B = d; d += nx * nu;
    m->C = d; d += ny * nx;
    m->D = d; d += ny * nu;
    memcpy(d, fm->x0, nx * sizeof(double));
    m->x0 = d; d += nx;
    m->V = d; d += nx * nx;
    m->W = d; d += nx * nx;
    m->Bz = d; d += nx * nu;
    m->Cz = d; d += ny * nx;
    m->S = d; d += nx;
    for (i = 0; i < n; i++) {
        m->blocks[i].kind = LTI_KIND_PAIR;
        m->blocks[i].size = 2;
        m->blocks[i].offset = 2 * i;
        m->blocks[i].p = d + 4 * i;
    }
    return 1;
}

/* ---- the build -------------------------------------------------------------------------- */

/* lower Cholesky factor of the (lower triangle of the) n x n matrix M; 0 if not positive definite */
static int cholesky(size_t n, const double *M, double *L) {
    size_t i, j, k;
    for (i = 0; i < n * n; i++) L[i] = 0.0;
    for (j = 0; j < n; j++) {
        double s = M[j * n + j];
        for (k = 0; k < j; k++) s -= L[j * n + k] * L[j * n + k];
        if (!(s > 0.0) || !lti_finite_number(s)) return 0;
        L[j * n + j] = sqrt(s);
        for (i = j + 1; i < n; i++) {
            double t = M[i * n + j];
            for (k = 0; k < j; k++) t -= L[i * n + k] * L[j * n + k];
            L[i * n + j] = t / L[j * n + j];
        }
    }
    return 1;
}

/* One-sided (Hestenes) Jacobi on the n columns of Y (each of length r, column-major):
   Y J has orthogonal columns; s = their norms (the singular values), J (column-major) accumulates. */
static void hestenes(size_t n, size_t r, double *Y, double *J, double *s) {
    size_t p, q, i;
    int sweep, rotated = 1;
    for (i = 0; i < n * n; i++) J[i] = 0.0;
    for (i = 0; i < n; i++) J[i * n + i] = 1.0;
    for (sweep = 0; sweep < 80 && rotated; sweep++) {
        rotated = 0;
        for (p = 0; p + 1 < n; p++) {
            for (q = p + 1; q < n; q++) {
                double al = 0.0, be = 0.0, ga = 0.0, zeta, t, c, sn;
                double *yp = Y + p * r, *yq = Y + q * r, *jp = J + p * n, *jq = J + q * n;
                for (i = 0; i < r; i++) { al += yp[i] * yp[i]; be += yq[i] * yq[i]; ga += yp[i] * yq[i]; }
                if (ga == 0.0 || dabs(ga) <= 2.220446049250313e-16 * sqrt(al) * sqrt(be)) continue;
                rotated = 1;
                zeta = (be - al) / (2.0 * ga);
                t = dabs(zeta) > 1e150 ? 0.5 / zeta : copysign(1.0, zeta) / (dabs(zeta) + sqrt(1.0 + zeta * zeta));
                c = 1.0 / sqrt(1.0 + t * t);
                sn = c * t;
                for (i = 0; i < r; i++) {
                    const double a = yp[i], b = yq[i];
                    yp[i] = c * a - sn * b; yq[i] = sn * a + c * b;
                }
                for (i = 0; i < n; i++) {
                    const double a = jp[i], b = jq[i];
                    jp[i] = c * a - sn * b; jq[i] = sn * a + c * b;
                }
            }
        }
    }
    for (p = 0; p < n; p++) {
        double a = 0.0;
        for (i = 0; i < r; i++) a += Y[p * r + i] * Y[p * r + i];
        s[p] = sqrt(a);
    }
}

/* power-of-two diagonal balancing S of the nx x nx matrix A (Parlett-Reinsch, 1-norms): S^-1 A S */
static void balance(size_t nx, const double *A, double *As, double *S) {
    size_t i, j;
    int iter, changed = 1;
    memcpy(As, A, nx * nx * sizeof(double));
    for (i = 0; i < nx; i++) S[i] = 1.0;
    for (iter = 0; iter < 100 && changed; iter++) {
        changed = 0;
        for (i = 0; i < nx; i++) {
            double c = 0.0, rr = 0.0, f = 1.0, c0, r0;
            for (j = 0; j < nx; j++) if (j != i) { c += dabs(As[j * nx + i]); rr += dabs(As[i * nx + j]); }
            if (c == 0.0 || rr == 0.0) continue;
            c0 = c; r0 = rr;
            while (c < rr / 2.0 && f < 1e150) { c *= 2.0; rr /= 2.0; f *= 2.0; }
            while (c >= rr * 2.0 && f > 1e-150) { c /= 2.0; rr *= 2.0; f /= 2.0; }
            if (c + rr < 0.95 * (c0 + r0)) {
                changed = 1;
                S[i] *= f;
                for (j = 0; j < nx; j++) { As[j * nx + i] *= f; As[i * nx + j] /= f; }
            }
        }
    }
}

static void say(char *why, size_t nwhy, const char *text) {
    if (nwhy) snprintf(why, nwhy, "%s", text);
}

static const char *output_name(const ltip_tape *t, size_t slot) {
    static const char *const NAMES[] = {"the mass matrix M", "the stiffness factor F", "the load matrix G",
                                        "the output matrix Cq", "the output matrix Cv", "the output matrix Ca",
                                        "the damping ratio zeta", "the damping alpha", "the damping beta", "a check"};
    const size_t n = t->n, sizes[10] = {n * n, n * t->r, n * t->nu, t->ny * n, t->ny * n, t->ny * n, 1, 1, 1, t->nc};
    size_t i, end = 0;
    for (i = 0; i < 10; i++) { end += sizes[i]; if (slot < end) return NAMES[i]; }
    return NAMES[9];
}

/* the tape's outputs: checks and dimensions */
static int check_outputs(const ltip_tape *t, char *why, size_t nwhy) {
    const double *o = t->out;
    size_t i, k = t->nout - t->nc;
    for (i = 0; i < t->nc; i++) {   /* a failed check first: its label says what is wrong */
        if (!(o[k + i] > 0.0)) {
            if (nwhy) snprintf(why, nwhy, "%s (check value %.17g)", t->labels[i], o[k + i]);
            return 0;
        }
    }
    for (i = 0; i < k; i++) {
        if (!lti_finite_number(o[i])) {
            if (nwhy) snprintf(why, nwhy, "%s has a non-finite entry", output_name(t, i));
            return 0;
        }
    }
    return 1;
}

int ltip_build(ltip_tape *t, const double *p, lti_model *m, double *omega, char *why, size_t nwhy) {
    const size_t n = t->n, r = t->r, nu = t->nu, ny = t->ny, nx = 2 * n;
    const double *M, *F, *G, *Cq, *Cv, *Ca;
    double zeta, alpha, beta, *w = t->work;
    double *L = w, *Y = L + n * n, *J = Y + n * r + 1, *Phi = J + n * n, *s = Phi + n * n, *c = s + n;
    double *MK = c + n, *MC = MK + n * n, *MG = MC + n * n, *PG = MG + n * nu, *As = PG + n * nu;
    double *PM = As + nx * nx, *PT = PM + n * n;
    size_t i, j, k, *order = NULL;
    size_t ord[64];
    ltip_eval(t, p);
    if (!check_outputs(t, why, nwhy)) return 0;
    M = t->out; F = M + n * n; G = F + n * r; Cq = G + n * nu; Cv = Cq + ny * n; Ca = Cv + ny * n;
    zeta = Ca[ny * n]; alpha = Ca[ny * n + 1]; beta = Ca[ny * n + 2];
    if (!cholesky(n, M, L)) { say(why, nwhy, "mass matrix not positive definite"); return 0; }
    /* Y = (L^-1 F)^T stored column-major: column i of Y is row i of X = L^-1 F */
    for (k = 0; k < r; k++) {
        for (i = 0; i < n; i++) {
            double v = F[i * r + k];
            for (j = 0; j < i; j++) v -= L[i * n + j] * Y[j * r + k];
            Y[i * r + k] = v / L[i * n + i];
        }
    }
    hestenes(n, r, Y, J, s);
    /* descending order of the singular values (selection: n is small) */
    order = n <= 64 ? ord : (size_t *)(void *)(PT + n * n);
    for (i = 0; i < n; i++) order[i] = i;
    for (i = 0; i < n; i++) {
        size_t best = i;
        for (j = i + 1; j < n; j++) if (s[order[j]] > s[order[best]]) best = j;
        k = order[i]; order[i] = order[best]; order[best] = k;
    }
    for (i = 0; i < n; i++) {
        const double v = s[order[i]];
        if (!lti_finite_number(v)) { say(why, nwhy, "the eigenpulsations are not finite"); return 0; }
        omega[i] = v;
    }
    if (!(omega[n - 1] > 1e-8 * omega[0])) {
        if (nwhy) snprintf(why, nwhy, "the platform is a mechanism (omega_min / omega_max = %.3g <= 1e-8)",
                           omega[0] > 0.0 ? omega[n - 1] / omega[0] : 0.0);
        return 0;
    }
    /* Phi = L^-T J (columns in descending order): back substitution L^T phi = j */
    for (k = 0; k < n; k++) {
        const double *jk = J + order[k] * n;
        for (i = n; i-- > 0;) {
            double v = jk[i];
            for (j = i + 1; j < n; j++) v -= L[j * n + i] * Phi[j * n + k];
            Phi[i * n + k] = v / L[i * n + i];
        }
        c[k] = 2.0 * zeta * omega[k] + alpha + beta * omega[k] * omega[k];
    }
    /* PM = Phi^T M (n x n), PG = Phi^T G */
    for (k = 0; k < n; k++) {
        for (j = 0; j < n; j++) {
            double v = 0.0;
            for (i = 0; i < n; i++) v += Phi[i * n + k] * M[i * n + j];
            PM[k * n + j] = v;
        }
        for (j = 0; j < nu; j++) {
            double v = 0.0;
            for (i = 0; i < n; i++) v += Phi[i * n + k] * G[i * nu + j];
            PG[k * nu + j] = v;
        }
    }
    /* M^-1 K = Phi Omega^2 Phi^T M, M^-1 Cd = Phi diag(c) Phi^T M, M^-1 G = Phi Phi^T G */
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            double vk = 0.0, vc = 0.0;
            for (k = 0; k < n; k++) {
                vk += Phi[i * n + k] * (omega[k] * omega[k]) * PM[k * n + j];
                vc += Phi[i * n + k] * c[k] * PM[k * n + j];
            }
            MK[i * n + j] = vk; MC[i * n + j] = vc;
        }
        for (j = 0; j < nu; j++) {
            double v = 0.0;
            for (k = 0; k < n; k++) v += Phi[i * n + k] * PG[k * nu + j];
            MG[i * nu + j] = v;
        }
    }
    {   /* A, B, C, D */
        double *A = (double *)m->A, *B = (double *)m->B, *C = (double *)m->C, *D = (double *)m->D;
        for (i = 0; i < nx * nx; i++) A[i] = 0.0;
        for (i = 0; i < n; i++) {
            A[i * nx + n + i] = 1.0;
            for (j = 0; j < n; j++) { A[(n + i) * nx + j] = -MK[i * n + j]; A[(n + i) * nx + n + j] = -MC[i * n + j]; }
        }
        for (i = 0; i < n; i++)
            for (j = 0; j < nu; j++) { B[i * nu + j] = 0.0; B[(n + i) * nu + j] = MG[i * nu + j]; }
        for (i = 0; i < ny; i++) {
            for (j = 0; j < n; j++) {
                double vk = 0.0, vc = 0.0;
                for (k = 0; k < n; k++) { vk += Ca[i * n + k] * MK[k * n + j]; vc += Ca[i * n + k] * MC[k * n + j]; }
                C[i * nx + j] = Cq[i * n + j] - vk;
                C[i * nx + n + j] = Cv[i * n + j] - vc;
            }
            for (j = 0; j < nu; j++) {
                double v = 0.0;
                for (k = 0; k < n; k++) v += Ca[i * n + k] * MG[k * nu + j];
                D[i * nu + j] = v;
            }
        }
    }
    {   /* blocks, V, W, Bz, Cz */
        double *V = (double *)m->V, *W = (double *)m->W, *Bz = (double *)m->Bz, *Cz = (double *)m->Cz;
        for (i = 0; i < nx * nx; i++) { V[i] = 0.0; W[i] = 0.0; }
        for (k = 0; k < n; k++) {
            lti_block *b = &m->blocks[k];
            double *bp = (double *)b->p;
            const double wk = omega[k], sg = -0.5 * c[k], disc = wk * wk - 0.25 * c[k] * c[k];
            const size_t a = 2 * k, bb = 2 * k + 1;
            if (disc > 1e-6 * wk * wk) {   /* a pair sigma +- i omega_d, well separated */
                const double wd = sqrt(disc);
                b->kind = LTI_KIND_PAIR;
                bp[0] = sg; bp[1] = 0.0; bp[2] = wd; bp[3] = 0.0;
                for (i = 0; i < n; i++) {
                    V[i * nx + a] = Phi[i * n + k] / wk;
                    V[(n + i) * nx + a] = sg * Phi[i * n + k] / wk;
                    V[(n + i) * nx + bb] = wd * Phi[i * n + k] / wk;
                }
                for (j = 0; j < n; j++) {
                    W[a * nx + j] = wk * PM[k * n + j];
                    W[bb * nx + j] = -sg * (wk / wd) * PM[k * n + j];
                    W[bb * nx + n + j] = (wk / wd) * PM[k * n + j];
                }
                for (j = 0; j < nu; j++) { Bz[a * nu + j] = 0.0; Bz[bb * nu + j] = (wk / wd) * PG[k * nu + j]; }
            } else {                        /* (nearly) critically damped or overdamped: dense 2 x 2 */
                b->kind = LTI_KIND_DENSE;
                bp[0] = 0.0; bp[1] = wk; bp[2] = -wk; bp[3] = -c[k];
                for (i = 0; i < n; i++) {
                    V[i * nx + a] = Phi[i * n + k] / wk;
                    V[(n + i) * nx + bb] = Phi[i * n + k];
                }
                for (j = 0; j < n; j++) { W[a * nx + j] = wk * PM[k * n + j]; W[bb * nx + n + j] = PM[k * n + j]; }
                for (j = 0; j < nu; j++) { Bz[a * nu + j] = 0.0; Bz[bb * nu + j] = PG[k * nu + j]; }
            }
        }
        for (i = 0; i < ny; i++)
            for (j = 0; j < nx; j++) {
                double v = 0.0;
                for (k = 0; k < nx; k++) v += m->C[i * nx + k] * V[k * nx + j];
                Cz[i * nx + j] = v;
            }
    }
    balance(nx, m->A, As, (double *)m->S);
    lti_model_scales(m);
    for (i = 0; i < nx * nx; i++) if (!lti_finite_number(m->A[i]) || !lti_finite_number(m->V[i]) || !lti_finite_number(m->W[i])) {
        say(why, nwhy, "the model build gives a non-finite number");
        return 0;
    }
    return 1;
}
