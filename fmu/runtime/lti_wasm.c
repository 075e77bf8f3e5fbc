/*
 * lti_wasm.c -- the parametric runtime as a WebAssembly module (the live HTML report).
 *
 * One translation unit: it includes lti_model.c and lti_param.c themselves, so the module runs the
 * FMU's own tape loader, interpreter and model build (Cholesky of M, Jacobi SVD of L^-1 F, modal
 * damping, block realisation); nothing of the model is written a second time.  The tape comes from
 * memory instead of a file (the parser is the loader's own, `parse`); the file reader of
 * lti_model.c is never called, so the linker drops it and the module imports no file system.
 *
 * Exports (every pointer is into the module's memory; sizes in doubles):
 *   vm_alloc(bytes) -> pointer                scratch for the caller (tape bytes, pulsations)
 *   vm_free(pointer)                          gives it back
 *   vm_load(tape, len) -> 1 | 0               read lti_param.bin; 0: vm_error() says why
 *   vm_n, vm_nu, vm_ny, vm_np                 dimensions (modes, inputs, outputs, parameter scalars)
 *   vm_params() -> double[np]                 the parameter vector p (starts after vm_load)
 *   vm_name(k) -> char*                       scalar k's name (e.g. body.inertia[1,2])
 *   vm_rebuild() -> 1 | 0 | -1                build from vm_params(); 0: a check, the Cholesky factor or
 *                                             a mechanism failed (vm_error()); -1: scalar vm_bad() breaks
 *                                             its rule (vm_error() = "must be > 0" etc.).  On failure the
 *                                             last good model is kept.
 *   vm_bad() -> k                             the offending scalar of the last -1
 *   vm_omega() -> double[n]                   undamped eigenpulsations, 1/s, ascending
 *   vm_shapes() -> double[n*n]                mass-normalised modes in q, mode by mode (mode k at k*n),
 *                                             the largest-magnitude entry of each positive
 *   vm_mass() -> double[n*n]                  the mass matrix M of the last build attempt (row-major, SI)
 *   vm_damping() -> double[n]                 modal damping c_k = 2 zeta w_k + alpha + beta w_k^2, 1/s
 *   vm_frf(w, count) -> double[count*ny*nu*2] H(i w) = C (i w I - A)^-1 B + D of the current build at
 *                                             the pulsations w[count] (1/s): for each w, row-major
 *                                             ny x nu, (re, im) pairs; by modal superposition,
 *                                             y = (Cq + i w Cv - w^2 Ca) Phi diag(1/(w_k^2 - w^2 + i w c_k))
 *                                             Phi^T G u + D0 u.  NULL when out of memory.
 *   vm_error() -> char*                       the last failure's text
 */
#include <stdlib.h>
#include "lti_model.c"
#include "lti_param.c"

#define VM_EXPORT(name) __attribute__((export_name(#name)))

static ltip_tape vm_tape;
static lti_model vm_file, vm_model;
static double *vm_p, *vm_p_good, *vm_w_desc, *vm_w, *vm_phi, *vm_c, *vm_pg, *vm_cq, *vm_cv, *vm_ca, *vm_d0;
static double *vm_out;
static size_t vm_out_size, vm_bad_index;
static int vm_loaded;
static char vm_why[512];

static void *vm_calloc(size_t nobj, size_t size) { return calloc(nobj ? nobj : 1, size ? size : 1); }

VM_EXPORT(vm_alloc) void *vm_alloc(size_t bytes) { return malloc(bytes ? bytes : 1); }
VM_EXPORT(vm_free) void vm_free(void *p) { free(p); }
VM_EXPORT(vm_error) const char *vm_error(void) { return vm_why; }
VM_EXPORT(vm_n) size_t vm_n(void) { return vm_tape.n; }
VM_EXPORT(vm_nu) size_t vm_nu(void) { return vm_tape.nu; }
VM_EXPORT(vm_ny) size_t vm_ny(void) { return vm_tape.ny; }
VM_EXPORT(vm_np) size_t vm_np(void) { return vm_tape.np; }
VM_EXPORT(vm_params) double *vm_params(void) { return vm_p; }
VM_EXPORT(vm_omega) double *vm_omega(void) { return vm_w; }
VM_EXPORT(vm_shapes) double *vm_shapes(void) { return vm_phi; }
VM_EXPORT(vm_damping) double *vm_damping(void) { return vm_c; }
VM_EXPORT(vm_mass) const double *vm_mass(void) { return vm_tape.out; }
VM_EXPORT(vm_bad) size_t vm_bad(void) { return vm_bad_index; }
VM_EXPORT(vm_name) const char *vm_name(size_t k) { return k < vm_tape.np ? vm_tape.names[k] : ""; }

static double *vm_doubles(size_t n) { return (double *)vm_calloc(n + 1, sizeof(double)); }

/* the file model the loader checks the tape against: its own dimensions and token, x0 = 0 */
static int vm_file_model(const unsigned char *buf, size_t len) {
    static const double zero[1] = {0.0};
    double *x0;
    size_t n;
    if (len < HEAD + 8) return 0;
    n = (size_t)lti_rd_u64(buf + 16);
    if (n > MAX_DIM) return 0;
    memset(&vm_file, 0, sizeof vm_file);
    x0 = vm_doubles(2 * n);
    if (!x0) return 0;
    vm_file.nx = 2 * n;
    vm_file.nu = (size_t)lti_rd_u64(buf + 24);
    vm_file.ny = (size_t)lti_rd_u64(buf + 32);
    memcpy(vm_file.token, buf + 88, 16);
    vm_file.x0 = n ? x0 : zero;
    vm_file.store = x0;
    return 1;
}

VM_EXPORT(vm_load) int vm_load(const unsigned char *buf, size_t len) {
    const ltip_tape *t = &vm_tape;
    const char *why;
    size_t n, k;
    if (vm_loaded) { snprintf(vm_why, sizeof vm_why, "a tape is already loaded"); return 0; }
    memset(&vm_tape, 0, sizeof vm_tape);
    if (!vm_file_model(buf, len)) { snprintf(vm_why, sizeof vm_why, "not a parameter file"); return 0; }
    why = parse(&vm_tape, buf, len, &vm_file, vm_calloc);
    if (why) { snprintf(vm_why, sizeof vm_why, "%s", why); return 0; }
    if (!ltip_model_alloc(&vm_tape, &vm_file, &vm_model, vm_calloc)) { snprintf(vm_why, sizeof vm_why, "out of memory"); return 0; }
    n = t->n;
    vm_p = vm_doubles(t->np); vm_p_good = vm_doubles(t->np); vm_w_desc = vm_doubles(n); vm_w = vm_doubles(n);
    vm_phi = vm_doubles(n * n); vm_c = vm_doubles(n); vm_pg = vm_doubles(n * t->nu);
    vm_cq = vm_doubles(t->ny * n); vm_cv = vm_doubles(t->ny * n); vm_ca = vm_doubles(t->ny * n);
    vm_d0 = vm_doubles(t->ny * t->nu);
    if (!vm_p || !vm_p_good || !vm_w_desc || !vm_w || !vm_phi || !vm_c || !vm_pg || !vm_cq || !vm_cv || !vm_ca || !vm_d0) {
        snprintf(vm_why, sizeof vm_why, "out of memory");
        return 0;
    }
    for (k = 0; k < t->np; k++) vm_p[k] = vm_p_good[k] = t->start[k];
    vm_loaded = 1;
    vm_why[0] = '\0';
    return 1;
}

/* what the FRF needs from a build: ascending modes with the deterministic sign, Phi^T G, C* Phi, D0 */
static void vm_modal(void) {
    const ltip_tape *t = &vm_tape;
    const size_t n = t->n, nx = 2 * n, nu = t->nu, ny = t->ny, r = t->r;
    const double *M = t->out, *G = M + n * n + n * r, *Cq = G + n * nu, *Cv = Cq + ny * n, *Ca = Cv + ny * n;
    const double zeta = Ca[ny * n], alpha = Ca[ny * n + 1], beta = Ca[ny * n + 2];
    const double *D0 = t->has_d0 ? t->out + checks_slot(t) + t->nc : NULL;
    size_t i, j, k;
    for (k = 0; k < n; k++) {                 /* mode k ascending = column n-1-k of the descending build */
        const size_t d = n - 1 - k;
        const double w = vm_w_desc[d];
        double *phi = vm_phi + k * n, big = 0.0, sign = 1.0;
        vm_w[k] = w;
        vm_c[k] = 2.0 * zeta * w + alpha + beta * w * w;
        for (i = 0; i < n; i++) {             /* V's column 2d holds phi / w (lti_param.h) */
            phi[i] = vm_model.V[i * nx + 2 * d] * w;
            if (dabs(phi[i]) > big) { big = dabs(phi[i]); sign = phi[i] < 0.0 ? -1.0 : 1.0; }
        }
        for (i = 0; i < n; i++) phi[i] *= sign;
    }
    for (k = 0; k < n; k++) {
        const double *phi = vm_phi + k * n;
        for (j = 0; j < nu; j++) {
            double v = 0.0;
            for (i = 0; i < n; i++) v += phi[i] * G[i * nu + j];
            vm_pg[k * nu + j] = v;
        }
        for (j = 0; j < ny; j++) {
            double q = 0.0, v = 0.0, a = 0.0;
            for (i = 0; i < n; i++) { q += Cq[j * n + i] * phi[i]; v += Cv[j * n + i] * phi[i]; a += Ca[j * n + i] * phi[i]; }
            vm_cq[j * n + k] = q; vm_cv[j * n + k] = v; vm_ca[j * n + k] = a;
        }
    }
    for (i = 0; i < ny * nu; i++) vm_d0[i] = D0 ? D0[i] : 0.0;
}

VM_EXPORT(vm_rebuild) int vm_rebuild(void) {
    ltip_tape *t = &vm_tape;
    size_t k;
    if (!vm_loaded) { snprintf(vm_why, sizeof vm_why, "no tape loaded"); return 0; }
    for (k = 0; k < t->np; k++) {
        const char *bad = ltip_rule_violation(t, k, vm_p[k]);
        if (bad) {
            vm_bad_index = k;
            snprintf(vm_why, sizeof vm_why, "%s", bad);
            memcpy(vm_p, vm_p_good, t->np * sizeof(double));
            return -1;
        }
    }
    if (!ltip_build(t, vm_p, &vm_model, vm_w_desc, vm_why, sizeof vm_why)) {
        memcpy(vm_p, vm_p_good, t->np * sizeof(double));
        if (!ltip_build(t, vm_p, &vm_model, vm_w_desc, NULL, 0)) return 0;   /* restore the last good build */
        vm_modal();
        return 0;
    }
    memcpy(vm_p_good, vm_p, t->np * sizeof(double));
    vm_modal();
    vm_why[0] = '\0';
    return 1;
}

VM_EXPORT(vm_frf) double *vm_frf(const double *w, size_t count) {
    const ltip_tape *t = &vm_tape;
    const size_t n = t->n, nu = t->nu, ny = t->ny, per = 2 * ny * nu;
    size_t s, i, j, k;
    if (count * per > vm_out_size) {
        free(vm_out);
        vm_out = vm_doubles(count * per);
        vm_out_size = vm_out ? count * per : 0;
        if (!vm_out) return NULL;
    }
    for (s = 0; s < count; s++) {
        const double om = w[s], om2 = om * om;
        double *h = vm_out + s * per;
        for (i = 0; i < ny; i++)
            for (j = 0; j < nu; j++) { h[2 * (i * nu + j)] = vm_d0[i * nu + j]; h[2 * (i * nu + j) + 1] = 0.0; }
        for (k = 0; k < n; k++) {
            /* 1 / (w_k^2 - w^2 + i w c_k) */
            const double dr = vm_w[k] * vm_w[k] - om2, di = om * vm_c[k], dd = dr * dr + di * di;
            const double gr = dr / dd, gi = -di / dd;
            for (i = 0; i < ny; i++) {
                /* (Cq + i w Cv - w^2 Ca) phi_k, times the modal receptance */
                const double cr = vm_cq[i * n + k] - om2 * vm_ca[i * n + k], ci = om * vm_cv[i * n + k];
                const double ar = cr * gr - ci * gi, ai = cr * gi + ci * gr;
                for (j = 0; j < nu; j++) {
                    const double g = vm_pg[k * nu + j];
                    h[2 * (i * nu + j)] += ar * g;
                    h[2 * (i * nu + j) + 1] += ai * g;
                }
            }
        }
    }
    return vm_out;
}
