/*
 * lti_instance.c -- shared instance layer of the FMI 2 and FMI 3 wrappers.
 * No global mutable state: every instance owns its model data and buffers.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "lti_instance.h"

#define MAGIC_LIVE 0x4c5449696e737421ull   /* "LTIinst!" */
#define MAGIC_DEAD 0x646561646465616full
#define SNAP_MAGIC 0x4c5449736e617021ull
#define SER_VERSION 2ull

#define LIVE (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_EVENT | ST_CONT | ST_STEP_FAILED | ST_TERMINATED)
#define BOTH (LTI_ME | LTI_CS)

typedef struct { int mask, types; } fn_rule;

/* allowed states and instance types per function (FMI 2.0.4 / FMI 3.0 state machines) */
static const fn_rule RULES[FN_COUNT] = {
    /* SetDebugLogging */          {LIVE | ST_ERROR, BOTH},
    /* SetupExperiment */          {ST_INSTANTIATED, BOTH},
    /* EnterInitializationMode */  {ST_INSTANTIATED, BOTH},
    /* ExitInitializationMode */   {ST_INIT, BOTH},
    /* Terminate */                {ST_STEP | ST_EVENT | ST_CONT | ST_STEP_FAILED, BOTH},
    /* Reset */                    {LIVE | ST_ERROR, BOTH},
    /* GetReal */                  {ST_INIT | ST_STEP | ST_EVENT | ST_CONT | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR, BOTH},
    /* SetReal */                  {ST_INSTANTIATED | ST_INIT | ST_STEP | ST_EVENT | ST_CONT, BOTH},
    /* GetOther */                 {ST_INIT | ST_STEP | ST_EVENT | ST_CONT | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR, BOTH},
    /* SetOther */                 {ST_INSTANTIATED | ST_INIT | ST_STEP | ST_EVENT | ST_CONT, BOTH},
    /* GetFMUState */              {LIVE, BOTH},
    /* SetFMUState */              {LIVE | ST_ERROR, BOTH},   /* FMI 2.0 2.1.3 / FMI 3.0 2.2.4: after an Error, restart from a stored state */
    /* FreeFMUState */             {LIVE | ST_ERROR, BOTH},
    /* SerializedFMUStateSize */   {LIVE, BOTH},
    /* SerializeFMUState */        {LIVE, BOTH},
    /* DeserializeFMUState */      {LIVE, BOTH},
    /* GetDirectionalDerivative */ {ST_INIT | ST_STEP | ST_EVENT | ST_CONT | ST_STEP_FAILED | ST_TERMINATED, BOTH},
    /* EnterEventMode */           {ST_EVENT | ST_CONT, LTI_ME},
    /* NewDiscreteStates */        {ST_EVENT, LTI_ME},
    /* EnterContinuousTimeMode */  {ST_EVENT, LTI_ME},
    /* CompletedIntegratorStep */  {ST_CONT, LTI_ME},
    /* SetTime */                  {ST_EVENT | ST_CONT, LTI_ME},
    /* SetContinuousStates */      {ST_CONT, LTI_ME},
    /* GetDerivatives */           {ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED, LTI_ME},
    /* GetEventIndicators */       {ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED, LTI_ME},
    /* GetContinuousStates */      {ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED, LTI_ME},
    /* GetNominals */              {ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED, LTI_ME},
    /* SetInputDerivatives */      {ST_INSTANTIATED | ST_INIT | ST_STEP, LTI_CS},
    /* GetOutputDerivatives */     {ST_STEP | ST_STEP_FAILED | ST_TERMINATED, LTI_CS},
    /* DoStep */                   {ST_STEP, LTI_CS},
    /* CancelStep */               {0, LTI_CS},
    /* GetStatus */                {ST_STEP | ST_STEP_FAILED | ST_TERMINATED, LTI_CS},
    /* EnterStepMode */            {ST_EVENT | ST_STEP, LTI_CS},
    /* GetNumbers */               {LIVE | ST_ERROR, BOTH},
    /* Unsupported */              {LIVE, BOTH},
};

static const char *CATEGORIES[] = {"logStatusWarning", "logStatusError", "logCalls"};
#define NCATEGORIES 3

void lti_log(const lti_instance *in, lti_status s, const char *category, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    if (!in || !in->log) return;
    if (s == LTI_S_OK && !(in->logging_on && in->log_calls)) return;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    in->log(in, s, category, msg);
}

lti_status lti_error(lti_instance *in, const char *fmt, ...) {
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (in && in->log) in->log(in, LTI_S_ERROR, "logStatusError", msg);
    return LTI_S_ERROR;
}

static const char *state_name(int s) {
    switch (s) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT: return "initialization mode";
    case ST_STEP: return "step mode";
    case ST_EVENT: return "event mode";
    case ST_CONT: return "continuous-time mode";
    case ST_STEP_FAILED: return "step discarded";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    default: return "fatal";
    }
}

int lti_begin(lti_instance *in, lti_fn fn, const char *name) {
    const fn_rule *r;
    if (!in || in->magic != MAGIC_LIVE || (unsigned)fn >= FN_COUNT) return 0;
    r = &RULES[fn];
    if (!(r->types & in->type)) {
        lti_error(in, "%s: only for %s instances", name, r->types == LTI_CS ? "co-simulation" : "model-exchange");
        lti_end(in, LTI_S_ERROR);
        return 0;
    }
    if (!(in->state & r->mask)) {
        lti_error(in, "%s: not allowed in the state '%s'", name, state_name(in->state));
        if (in->state != ST_FATAL) lti_end(in, LTI_S_ERROR);
        return 0;
    }
    if (in->logging_on && in->log_calls) lti_log(in, LTI_S_OK, "logCalls", "%s", name);
    return 1;
}

lti_status lti_end(lti_instance *in, lti_status s) {
    if (s == LTI_S_ERROR && in->state != ST_FATAL) in->state = ST_ERROR;
    else if (s == LTI_S_FATAL) in->state = ST_FATAL;
    return s;
}

/* ---- instantiation ---------------------------------------------------------- */

static void format_token(const unsigned char *t, char *out) {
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

static int hexval(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

char *lti_uri_to_path(const char *uri, lti_alloc_fn a) {
    const char *p;
    char *out;
    size_t i = 0;
    if (!uri || strncmp(uri, "file:", 5) != 0) return NULL;
    p = uri + 5;
    if (strncmp(p, "//", 2) == 0) {            /* file://host/path: skip the (local) host */
        p += 2;
        while (*p && *p != '/') p++;
    }
    /* file:///C:/dir -> C:/dir on Windows */
    if (p[0] == '/' && p[1] && p[2] == ':' && ((p[1] >= 'A' && p[1] <= 'Z') || (p[1] >= 'a' && p[1] <= 'z'))) p++;
    out = (char *)a(strlen(p) + 1, 1);
    if (!out) return NULL;
    while (*p) {
        if (p[0] == '%' && hexval(p[1]) >= 0 && hexval(p[2]) >= 0) {
            out[i++] = (char)(hexval(p[1]) * 16 + hexval(p[2]));
            p += 3;
        } else out[i++] = *p++;
    }
    out[i] = '\0';
    return out;
}

static char *resource_path(const char *dir, const char *file, lti_alloc_fn a) {
    size_t n = strlen(dir), k = strlen(file);
    char *out = (char *)a(n + k + 2, 1);
    if (!out) return NULL;
    memcpy(out, dir, n);
    if (n == 0 || (dir[n - 1] != '/' && dir[n - 1] != '\\')) out[n++] = '/';
    memcpy(out + n, file, k + 1);
    return out;
}

/* ---- parametric models ------------------------------------------------------- */

static void free_param(lti_instance *in, lti_free_fn f) {
    if (!in->parametric) return;
    ltip_free(&in->tape, f);
    lti_model_free(&in->trial, f);
    if (in->p) f(in->p);
    in->p = in->pvalid = in->omega = in->omega_trial = NULL;
    in->parametric = 0;
}

/* the trial model (built for values) becomes the model; x and time are kept, the step cache flushed */
static void install(lti_instance *in, const double *values) {
    lti_model m;
    double *o;
    (void)lti_core_states(&in->core);   /* x from z with the old realisation */
    m = in->model; in->model = in->trial; in->trial = m;
    o = in->omega; in->omega = in->omega_trial; in->omega_trial = o;
    memcpy(in->pvalid, values, in->tape.np * sizeof(double));
    lti_core_rebind(&in->core);
}

/* the scalars that differ from the model's values, "name = value, ..." */
static void changed_list(const lti_instance *in, char *out, size_t size) {
    size_t i, len = 0;
    out[0] = '\0';
    for (i = 0; i < in->tape.np && len + 1 < size; i++) {
        if (in->p[i] == in->pvalid[i] && !(in->p[i] != in->p[i])) continue;
        snprintf(out + len, size - len, "%s%s = %.17g", len ? ", " : "", in->tape.names[i], in->p[i]);
        len = strlen(out);
    }
}

/* build the model for the current values if they changed; on failure the values revert */
static lti_status apply_params(lti_instance *in, const char *fn) {
    char why[256], list[256];
    if (!in->parametric || !in->dirty) return LTI_S_OK;
    if (!ltip_build(&in->tape, in->p, &in->trial, in->omega_trial, why, sizeof why)) {
        changed_list(in, list, sizeof list);
        memcpy(in->p, in->pvalid, in->tape.np * sizeof(double));
        in->dirty = 0;
        return lti_error(in, "%s: the model cannot be built with %s: %s; the parameters and the model keep their "
                         "last valid values", fn, list[0] ? list : "the current parameters", why);
    }
    install(in, in->p);
    in->dirty = 0;
    return LTI_S_OK;
}

/* getters in initialization mode see the values set there */
static lti_status fresh(lti_instance *in, const char *fn) {
    return (in->parametric && in->dirty && in->state == ST_INIT) ? apply_params(in, fn) : LTI_S_OK;
}

/* NULL if loaded or absent (*fatal = 0 then), else why not (msg or written into buf) */
static const char *load_param(lti_instance *in, const char *resources, lti_alloc_fn a, lti_free_fn f, int *fatal,
                              char *buf, size_t nbuf) {
    char why[256];
    const char *msg = "";
    char *path = resource_path(resources, "lti_param.bin", a);
    lti_model fm;
    size_t np, n;
    int rc;
    *fatal = 1;
    if (!path) return "out of memory";
    rc = ltip_load(&in->tape, path, &in->model, a, f, &msg);
    f(path);
    if (rc < 0) { *fatal = 0; return NULL; }   /* not a parametric FMU */
    if (rc == 0) return msg;
    in->parametric = 1;
    np = in->tape.np; n = in->tape.n;
    in->p = (double *)a(2 * np + 2 * n + 1, sizeof(double));
    if (!in->p) return "out of memory";
    in->pvalid = in->p + np; in->omega = in->pvalid + np; in->omega_trial = in->omega + n;
    memcpy(in->p, in->tape.start, np * sizeof(double));
    memcpy(in->pvalid, in->tape.start, np * sizeof(double));
    fm = in->model;
    if (!ltip_model_alloc(&in->tape, &fm, &in->model, a) || !ltip_model_alloc(&in->tape, &fm, &in->trial, a)) {
        lti_model_free(&in->model, f);
        in->model = fm;
        return "out of memory";
    }
    lti_model_free(&fm, f);
    if (!ltip_build(&in->tape, in->p, &in->model, in->omega, why, sizeof why)) {
        snprintf(buf, nbuf, "the start values of the parameters give no valid model: %s", why);
        return buf;
    }
    *fatal = 0;
    return NULL;
}

lti_instance *lti_instantiate(const lti_instantiate_args *a) {
    lti_instance tmp, *in;
    char token[40], *path;
    const char *msg = "";
    size_t len;
    memset(&tmp, 0, sizeof tmp);
    tmp.log = a->log; tmp.raw_logger = a->raw_logger; tmp.env = a->env;
    tmp.name = (char *)(a->name ? a->name : "?");
    if (!a->alloc || !a->release) { lti_error(&tmp, "%s: allocateMemory or freeMemory is NULL", a->fn); return NULL; }
    if (!a->name || !a->name[0]) { lti_error(&tmp, "%s: missing instance name", a->fn); return NULL; }
    if (!a->resources) { lti_error(&tmp, "%s: no resource location given (the model data lives there)", a->fn); return NULL; }
    in = (lti_instance *)a->alloc(1, sizeof(lti_instance));
    if (!in) { lti_error(&tmp, "%s: out of memory", a->fn); return NULL; }
    memset(in, 0, sizeof *in);
    in->alloc = a->alloc; in->release = a->release;
    in->log = a->log; in->raw_logger = a->raw_logger; in->env = a->env;
    len = strlen(a->name);
    in->name = (char *)a->alloc(len + 1, 1);
    path = resource_path(a->resources, "lti_model.bin", a->alloc);
    if (!in->name || !path) {
        lti_error(&tmp, "%s: out of memory", a->fn);
        goto fail;
    }
    memcpy(in->name, a->name, len + 1);
    if (!lti_model_load(&in->model, path, a->alloc, a->release, &msg)) {
        lti_error(&tmp, "%s: %s (%s)", a->fn, msg, path);
        goto fail;
    }
    a->release(path); path = NULL;
    format_token(in->model.token, token);
    if (!a->token || strcmp(a->token, token) != 0) {
        lti_error(&tmp, "%s: the GUID / instantiation token does not match the model data (expected %s)", a->fn, token);
        goto fail;
    }
    {
        int fatal = 0;
        char buf[320];
        const char *why = load_param(in, a->resources, a->alloc, a->release, &fatal, buf, sizeof buf);
        if (fatal && why) {
            lti_error(&tmp, "%s: %s (%s)", a->fn, why, "resources/lti_param.bin");
            goto fail;
        }
    }
    if (lti_core_init(&in->core, &in->model, a->alloc, a->release) != LTI_OK) {
        lti_error(&tmp, "%s: out of memory", a->fn);
        goto fail;
    }
    in->type = a->type;
    in->fmi = a->fmi == 3 ? 3 : 2;
    in->state = ST_INSTANTIATED;
    in->logging_on = a->logging_on ? 1 : 0;
    in->log_calls = 1;
    in->magic = MAGIC_LIVE;
    return in;
fail:
    if (path) a->release(path);
    free_param(in, a->release);
    lti_model_free(&in->model, a->release);
    if (in->name) a->release(in->name);
    a->release(in);
    return NULL;
}

void lti_free_instance(lti_instance *in) {
    lti_free_fn release;
    if (!in || in->magic != MAGIC_LIVE) return;   /* NULL, or freed already: nothing to do */
    in->magic = MAGIC_DEAD;
    release = in->release;
    lti_core_free(&in->core);
    free_param(in, release);
    lti_model_free(&in->model, release);
    release(in->name);
    release(in);
}

/* ---- common functions -------------------------------------------------------- */

lti_status lti_set_debug_logging(lti_instance *in, int on, size_t n, const char *const cats[]) {
    size_t i, k;
    int calls = 0;
    if (n > 0 && !cats) return lti_error(in, "SetDebugLogging: categories is NULL");
    for (i = 0; i < n; i++) {
        int found = 0;
        if (!cats[i]) return lti_error(in, "SetDebugLogging: category %u is NULL", (unsigned)i);
        for (k = 0; k < NCATEGORIES; k++) if (strcmp(cats[i], CATEGORIES[k]) == 0) found = 1;
        if (!found) return lti_error(in, "SetDebugLogging: unknown log category");
        if (strcmp(cats[i], "logCalls") == 0) calls = 1;
    }
    in->logging_on = on ? 1 : 0;
    in->log_calls = n == 0 ? 1 : calls;
    return LTI_S_OK;
}

lti_status lti_setup_experiment(lti_instance *in, double start, int stop_defined, double stop) {
    if (!lti_isfinite(start)) return lti_error(in, "startTime is not finite");
    if (stop_defined && !(stop >= start)) return lti_error(in, "stopTime < startTime");
    in->core.time = start;
    in->last_successful_time = start;
    return LTI_S_OK;
}

lti_status lti_enter_init(lti_instance *in) { in->state = ST_INIT; return LTI_S_OK; }

lti_status lti_exit_init(lti_instance *in) {
    /* parameters set before or during initialization take effect at the latest here */
    if (apply_params(in, "ExitInitializationMode") != LTI_S_OK) return LTI_S_ERROR;
    in->state = in->type == LTI_CS ? ST_STEP : ST_EVENT;
    return LTI_S_OK;
}

lti_status lti_terminate(lti_instance *in) { in->state = ST_TERMINATED; return LTI_S_OK; }

lti_status lti_reset(lti_instance *in) {
    if (in->parametric) {   /* parameters back to their starts */
        memcpy(in->p, in->tape.start, in->tape.np * sizeof(double));
        in->dirty = memcmp(in->pvalid, in->tape.start, in->tape.np * sizeof(double)) != 0;
        if (apply_params(in, "Reset") != LTI_S_OK) return LTI_S_ERROR;   /* the starts were built once: cannot fail */
    }
    lti_core_reset(&in->core);
    in->state = ST_INSTANTIATED;
    in->last_successful_time = 0.0;
    return LTI_S_OK;
}

/* ---- variables ---------------------------------------------------------------- */

#define LTI_VR_PARAM 16
#define LTI_VR_OMEGA 17

/* kind of a value reference, the first index and the number of values it takes */
static int vr_info(const lti_instance *in, unsigned int vr, size_t *first, size_t *count) {
    const lti_model *m = &in->model;
    const size_t base = 1 + m->nu + m->ny + 3 * m->nx;
    int kind = lti_vr_kind(m, vr, first);
    size_t v = vr;
    *count = 1;
    if (kind != LTI_VR_INVALID || !in->parametric || v < base) return kind;
    v -= base;
    if (in->fmi == 2) {
        if (v < in->tape.np) { *first = v; return LTI_VR_PARAM; }
        v -= in->tape.np;
        if (v < in->tape.n) { *first = v; return LTI_VR_OMEGA; }
        return LTI_VR_INVALID;
    }
    if (v < in->tape.nvar) { *first = in->tape.var_offset[v]; *count = in->tape.var_count[v]; return LTI_VR_PARAM; }
    if (v == in->tape.nvar) { *first = 0; *count = in->tape.n; return LTI_VR_OMEGA; }
    return LTI_VR_INVALID;
}

/* every value reference known and the number of values matching */
static lti_status check_counts(lti_instance *in, const unsigned int vr[], size_t n, size_t nvalues, const char *fn) {
    size_t i, first, count, total = 0;
    for (i = 0; i < n; i++) {
        if (vr_info(in, vr[i], &first, &count) == LTI_VR_INVALID)
            return lti_error(in, "%s: unknown value reference %u", fn, vr[i]);
        total += count;
    }
    if (total != nvalues)
        return lti_error(in, "%s: nValues (%u) does not match the value references (%u values)", fn,
                         (unsigned)nvalues, (unsigned)total);
    return LTI_S_OK;
}

lti_status lti_get_real(lti_instance *in, const unsigned int vr[], size_t n, double v[], size_t nvalues) {
    size_t i, first, count, pos = 0;
    if (n == 0 && nvalues == 0) return LTI_S_OK;
    if (!vr || !v) return lti_error(in, "GetReal: NULL array");
    if (check_counts(in, vr, n, nvalues, "GetReal") != LTI_S_OK) return LTI_S_ERROR;
    if (fresh(in, "GetReal") != LTI_S_OK) return LTI_S_ERROR;
    for (i = 0; i < n; i++) {
        const int kind = vr_info(in, vr[i], &first, &count);
        if (kind == LTI_VR_PARAM) memcpy(v + pos, in->p + first, count * sizeof(double));
        else if (kind == LTI_VR_OMEGA) memcpy(v + pos, in->omega + first, count * sizeof(double));
        else if (lti_core_get(&in->core, vr[i], &v[pos]) != LTI_OK)
            return lti_error(in, "GetReal: unknown value reference %u", vr[i]);
        pos += count;
    }
    return LTI_S_OK;
}

static lti_status check_parameter(lti_instance *in, unsigned int vr, size_t first, size_t count, const double *v) {
    size_t k;
    if (!(in->state & (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_EVENT)))
        return lti_error(in, "SetReal: the tunable parameter %u can be set in event mode, not in continuous-time "
                         "mode", vr);
    for (k = 0; k < count; k++) {
        const char *bad = ltip_rule_violation(&in->tape, first + k, v[k]);
        if (bad) return lti_error(in, "SetReal: parameter %s = %.17g %s; nothing was set", in->tape.names[first + k],
                                  v[k], bad);
    }
    return LTI_S_OK;
}

lti_status lti_set_real(lti_instance *in, const unsigned int vr[], size_t n, const double v[], size_t nvalues) {
    size_t i, k, first, count, pos;
    if (n == 0 && nvalues == 0) return LTI_S_OK;
    if (!vr || !v) return lti_error(in, "SetReal: NULL array");
    if (check_counts(in, vr, n, nvalues, "SetReal") != LTI_S_OK) return LTI_S_ERROR;
    for (i = 0, pos = 0; i < n; pos += count, i++) {   /* validate everything before changing anything */
        const int kind = vr_info(in, vr[i], &first, &count);
        if (kind == LTI_VR_PARAM) {
            if (check_parameter(in, vr[i], first, count, v + pos) != LTI_S_OK) return LTI_S_ERROR;
            continue;
        }
        if (kind == LTI_VR_OMEGA) return lti_error(in, "SetReal: %u is a calculated parameter (omega), it cannot be set", vr[i]);
        if (!lti_isfinite(v[pos])) return lti_error(in, "SetReal: the value for %u is not finite", vr[i]);
        if (kind == LTI_VR_START && !(in->state & (ST_INSTANTIATED | ST_INIT)))
            return lti_error(in, "SetReal: the start value %u can only be set before initialization ends", vr[i]);
        if (kind != LTI_VR_INPUT && kind != LTI_VR_START)
            return lti_error(in, "SetReal: variable %u cannot be set", vr[i]);
    }
    for (i = 0, pos = 0; i < n; pos += count, i++) {
        const int kind = vr_info(in, vr[i], &first, &count);
        if (kind == LTI_VR_INPUT) in->core.u[first] = v[pos];
        else if (kind == LTI_VR_START) lti_core_set_start(&in->core, first, v[pos]);
        else {
            for (k = 0; k < count; k++) {
                if (in->p[first + k] != v[pos + k]) { in->p[first + k] = v[pos + k]; in->dirty = 1; }
            }
        }
    }
    /* tunable: between communication steps and in event mode the new model is built now */
    if (in->dirty && (in->state & (ST_STEP | ST_EVENT))) return apply_params(in, "SetReal");
    return LTI_S_OK;
}

lti_status lti_no_variables(lti_instance *in, const unsigned int vr[], size_t n, const char *what) {
    if (n == 0) return LTI_S_OK;
    if (!vr) return lti_error(in, "NULL array of value references");
    return lti_error(in, "unknown value reference %u (the model has %s variables only)", vr[0], what);
}

/* ---- FMU state ------------------------------------------------------------------ */

typedef struct {
    unsigned long long reserved[2];
    unsigned long long magic;
    unsigned char token[16];
    size_t nx, nu;
    size_t np;
    int type, state, xvalid, zvalid, dirty;
    double time, last_successful_time;
    double *data;   /* x, z, x0, u, udot, parameter values p and pvalid */
} lti_snapshot;

static size_t n_params(const lti_instance *in) { return in->parametric ? in->tape.np : 0; }
static size_t snap_count(const lti_instance *in) { return 3 * in->model.nx + 2 * in->model.nu + 2 * n_params(in); }

static int state_allowed(int type, int state) {
    const int me = ST_INSTANTIATED | ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED;
    const int cs = ST_INSTANTIATED | ST_INIT | ST_STEP | ST_STEP_FAILED | ST_TERMINATED;
    return (state & (type == LTI_ME ? me : cs)) && (state & (state - 1)) == 0;
}

static int snapshot_owned(const lti_instance *in, const lti_snapshot *s) {
    return s && s->magic == SNAP_MAGIC && s->data && s->nx == in->model.nx && s->nu == in->model.nu
           && s->np == n_params(in) && memcmp(s->token, in->model.token, 16) == 0 && s->type == in->type;
}

static int snapshot_valid(const lti_instance *in, const lti_snapshot *s) {
    return snapshot_owned(in, s) && state_allowed(s->type, s->state) && (s->xvalid || s->zvalid);
}

static lti_snapshot *snapshot_new(lti_instance *in) {
    lti_snapshot *s = (lti_snapshot *)in->alloc(1, sizeof(lti_snapshot));
    if (!s) return NULL;
    memset(s, 0, sizeof *s);
    s->data = (double *)in->alloc(snap_count(in) + 1, sizeof(double));
    if (!s->data) { in->release(s); return NULL; }
    s->magic = SNAP_MAGIC;
    memcpy(s->token, in->model.token, 16);
    s->nx = in->model.nx; s->nu = in->model.nu; s->np = n_params(in); s->type = in->type;
    return s;
}

static void snapshot_free(lti_instance *in, lti_snapshot *s) {
    s->magic = 0;
    in->release(s->data);
    in->release(s);
}

lti_status lti_get_state(lti_instance *in, void **state) {
    lti_snapshot *s;
    const size_t nx = in->model.nx, nu = in->model.nu;
    const lti_core *c = &in->core;
    if (!state) return lti_error(in, "GetFMUState: NULL pointer");
    s = (lti_snapshot *)*state;
    if (s && !snapshot_owned(in, s))
        return lti_error(in, "GetFMUState: the given FMU state is not a state of this model");
    if (!s && !(s = snapshot_new(in))) return lti_error(in, "GetFMUState: out of memory");
    s->state = in->state; s->xvalid = c->xvalid; s->zvalid = c->zvalid;
    s->time = c->time; s->last_successful_time = in->last_successful_time;
    memcpy(s->data, c->x, nx * sizeof(double));
    memcpy(s->data + nx, c->z, nx * sizeof(double));
    memcpy(s->data + 2 * nx, c->x0, nx * sizeof(double));
    memcpy(s->data + 3 * nx, c->u, nu * sizeof(double));
    memcpy(s->data + 3 * nx + nu, c->udot, nu * sizeof(double));
    if (s->np) {
        memcpy(s->data + 3 * nx + 2 * nu, in->p, s->np * sizeof(double));
        memcpy(s->data + 3 * nx + 2 * nu + s->np, in->pvalid, s->np * sizeof(double));
    }
    s->dirty = in->dirty;
    *state = s;
    return LTI_S_OK;
}

lti_status lti_set_state(lti_instance *in, void *state) {
    const lti_snapshot *s = (const lti_snapshot *)state;
    const size_t nx = in->model.nx, nu = in->model.nu;
    lti_core *c = &in->core;
    if (!snapshot_valid(in, s)) return lti_error(in, "SetFMUState: invalid FMU state");
    if (s->np) {   /* the model of the snapshot: rebuilt from its values if they differ (the build is deterministic) */
        const double *pv = s->data + 3 * nx + 2 * nu + s->np;
        if (memcmp(pv, in->pvalid, s->np * sizeof(double)) != 0) {
            char why[256];
            if (!ltip_build(&in->tape, pv, &in->trial, in->omega_trial, why, sizeof why))
                return lti_error(in, "SetFMUState: the model of the FMU state cannot be built: %s", why);
            install(in, pv);
        }
        memcpy(in->p, s->data + 3 * nx + 2 * nu, s->np * sizeof(double));
        in->dirty = s->dirty;
    }
    in->state = s->state; c->xvalid = s->xvalid; c->zvalid = s->zvalid;
    c->time = s->time; in->last_successful_time = s->last_successful_time;
    memcpy(c->x, s->data, nx * sizeof(double));
    memcpy(c->z, s->data + nx, nx * sizeof(double));
    memcpy(c->x0, s->data + 2 * nx, nx * sizeof(double));
    memcpy(c->u, s->data + 3 * nx, nu * sizeof(double));
    memcpy(c->udot, s->data + 3 * nx + nu, nu * sizeof(double));
    return LTI_S_OK;
}

lti_status lti_free_state(lti_instance *in, void **state) {
    lti_snapshot *s;
    if (!state || !*state) return LTI_S_OK;
    s = (lti_snapshot *)*state;
    if (!snapshot_owned(in, s)) return lti_error(in, "FreeFMUState: invalid FMU state");
    snapshot_free(in, s);
    *state = NULL;
    return LTI_S_OK;
}

/* serialized layout (little-endian, 8-byte fields):
   "LTISTATE", version, total size, nx, nu, 16 token bytes, type, state, flags (x valid, z valid,
   parameters pending), time, last successful time, np, x, z, x0, u, udot, p, pvalid, FNV-1a checksum */
#define SER_HEAD 104

static size_t ser_size(const lti_instance *in) { return SER_HEAD + 8 * snap_count(in) + 8; }

static unsigned long long fnv1a(const unsigned char *p, size_t n) {
    unsigned long long h = 1469598103934665603ull;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ull; }
    return h;
}

static void put_u64(unsigned char *p, unsigned long long v) {
    int i;
    for (i = 0; i < 8; i++) { p[i] = (unsigned char)(v & 0xffu); v >>= 8; }
}

static unsigned long long get_u64(const unsigned char *p) {
    unsigned long long v = 0;
    int i;
    for (i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static void put_f64(unsigned char *p, double d) {
    unsigned long long v;
    memcpy(&v, &d, 8);
    put_u64(p, v);
}

static double get_f64(const unsigned char *p) {
    unsigned long long v = get_u64(p);
    double d;
    memcpy(&d, &v, 8);
    return d;
}

lti_status lti_state_size(lti_instance *in, void *state, size_t *size) {
    if (!size) return lti_error(in, "SerializedFMUStateSize: NULL pointer");
    if (!snapshot_valid(in, (lti_snapshot *)state)) return lti_error(in, "SerializedFMUStateSize: invalid FMU state");
    *size = ser_size(in);
    return LTI_S_OK;
}

lti_status lti_serialize(lti_instance *in, void *state, unsigned char *buf, size_t size) {
    const lti_snapshot *s = (const lti_snapshot *)state;
    const size_t total = ser_size(in), nd = snap_count(in);
    size_t i;
    if (!buf) return lti_error(in, "SerializeFMUState: NULL buffer");
    if (!snapshot_valid(in, s)) return lti_error(in, "SerializeFMUState: invalid FMU state");
    if (size < total) return lti_error(in, "SerializeFMUState: buffer too small (%u < %u bytes)", (unsigned)size, (unsigned)total);
    memcpy(buf, "LTISTATE", 8);
    put_u64(buf + 8, SER_VERSION);
    put_u64(buf + 16, total);
    put_u64(buf + 24, s->nx);
    put_u64(buf + 32, s->nu);
    memcpy(buf + 40, s->token, 16);
    put_u64(buf + 56, (unsigned long long)s->type);
    put_u64(buf + 64, (unsigned long long)s->state);
    put_u64(buf + 72, (unsigned long long)(s->xvalid | (s->zvalid << 1) | (s->dirty << 2)));
    put_f64(buf + 80, s->time);
    put_f64(buf + 88, s->last_successful_time);
    put_u64(buf + 96, s->np);
    for (i = 0; i < nd; i++) put_f64(buf + SER_HEAD + 8 * i, s->data[i]);
    put_u64(buf + total - 8, fnv1a(buf, total - 8));
    return LTI_S_OK;
}

/* why the bytes are not a state of this model, or NULL if they are */
static const char *ser_check(const lti_instance *in, const unsigned char *buf, size_t size) {
    const size_t total = ser_size(in), nd = snap_count(in), np = n_params(in);
    const size_t po = 3 * in->model.nx + 2 * in->model.nu;
    unsigned long long state, flags;
    size_t i;
    if (size != total) return "wrong size";
    if (memcmp(buf, "LTISTATE", 8) != 0) return "bad magic";
    if (get_u64(buf + 8) != SER_VERSION) return "unsupported version";
    if (fnv1a(buf, total - 8) != get_u64(buf + total - 8)) return "checksum mismatch";
    if (get_u64(buf + 16) != total || get_u64(buf + 24) != in->model.nx || get_u64(buf + 32) != in->model.nu
        || get_u64(buf + 96) != np)
        return "sizes of another model";
    if (memcmp(buf + 40, in->model.token, 16) != 0) return "token of another model";
    if (get_u64(buf + 56) != (unsigned long long)in->type) return "state of another interface type";
    state = get_u64(buf + 64);
    if (state > ST_TERMINATED || !state_allowed(in->type, (int)state)) return "invalid mode";
    flags = get_u64(buf + 72);
    if ((flags & 3u) == 0 || flags > (np ? 7u : 3u)) return "invalid flags";
    if (!lti_isfinite(get_f64(buf + 80)) || !lti_isfinite(get_f64(buf + 88))) return "time not finite";
    for (i = 0; i < nd; i++) if (!lti_isfinite(get_f64(buf + SER_HEAD + 8 * i))) return "non-finite value";
    for (i = 0; i < 2 * np; i++)
        if (ltip_rule_violation(&in->tape, i % np, get_f64(buf + SER_HEAD + 8 * (po + i)))) return "invalid parameter value";
    return NULL;
}

lti_status lti_deserialize(lti_instance *in, const unsigned char *buf, size_t size, void **state) {
    lti_snapshot *s;
    const char *why;
    size_t i, nd = snap_count(in);
    unsigned long long flags;
    if (!buf || !state) return lti_error(in, "DeserializeFMUState: NULL pointer");
    why = ser_check(in, buf, size);
    if (why) return lti_error(in, "DeserializeFMUState: the bytes are not a state of this model (%s)", why);
    if (*state && !snapshot_owned(in, (lti_snapshot *)*state))
        return lti_error(in, "DeserializeFMUState: the given FMU state is invalid");
    s = *state ? (lti_snapshot *)*state : snapshot_new(in);
    if (!s) return lti_error(in, "DeserializeFMUState: out of memory");
    s->state = (int)get_u64(buf + 64);
    flags = get_u64(buf + 72);
    s->xvalid = (int)(flags & 1u); s->zvalid = (int)((flags >> 1) & 1u); s->dirty = (int)((flags >> 2) & 1u);
    s->time = get_f64(buf + 80);
    s->last_successful_time = get_f64(buf + 88);
    for (i = 0; i < nd; i++) s->data[i] = get_f64(buf + SER_HEAD + 8 * i);
    *state = s;
    return LTI_S_OK;
}

/* ---- derivatives, model exchange ------------------------------------------------- */

lti_status lti_directional(lti_instance *in, const unsigned int unk[], size_t nu, const unsigned int kn[],
                           size_t nk, const double seed[], double out[]) {
    size_t i, j;
    if (nu == 0) return LTI_S_OK;
    if (!unk || !out || (nk > 0 && (!kn || !seed))) return lti_error(in, "GetDirectionalDerivative: NULL array");
    if (fresh(in, "GetDirectionalDerivative") != LTI_S_OK) return LTI_S_ERROR;
    for (i = 0; i < nu; i++) {
        double s = 0.0, p;
        for (j = 0; j < nk; j++) {
            if (lti_core_partial(&in->core, unk[i], kn[j], &p) != LTI_OK)
                return lti_error(in, "GetDirectionalDerivative: invalid pair of value references (%u, %u)",
                                 unk[i], kn[j]);
            s += p * seed[j];
        }
        out[i] = s;
    }
    return LTI_S_OK;
}

lti_status lti_set_mode(lti_instance *in, int state) { in->state = state; return LTI_S_OK; }

lti_status lti_set_time(lti_instance *in, double t) {
    if (!lti_isfinite(t)) return lti_error(in, "SetTime: time is not finite");
    in->core.time = t;
    return LTI_S_OK;
}

static lti_status check_nx(lti_instance *in, const void *p, size_t n, const char *fn) {
    if (n != in->model.nx) return lti_error(in, "%s: nx = %u, expected %u", fn, (unsigned)n, (unsigned)in->model.nx);
    if (n > 0 && !p) return lti_error(in, "%s: NULL array", fn);
    return LTI_S_OK;
}

lti_status lti_set_states(lti_instance *in, const double x[], size_t n) {
    size_t i;
    if (check_nx(in, x, n, "SetContinuousStates") != LTI_S_OK) return LTI_S_ERROR;
    for (i = 0; i < n; i++) if (!lti_isfinite(x[i])) return lti_error(in, "SetContinuousStates: state %u is not finite", (unsigned)i);
    if (n > 0) lti_core_set_states(&in->core, x);
    return LTI_S_OK;
}

lti_status lti_get_states(lti_instance *in, double x[], size_t n) {
    if (check_nx(in, x, n, "GetContinuousStates") != LTI_S_OK) return LTI_S_ERROR;
    if (n > 0) memcpy(x, lti_core_states(&in->core), n * sizeof(double));
    return LTI_S_OK;
}

lti_status lti_get_derivatives(lti_instance *in, double dx[], size_t n) {
    if (check_nx(in, dx, n, "GetDerivatives") != LTI_S_OK) return LTI_S_ERROR;
    if (fresh(in, "GetDerivatives") != LTI_S_OK) return LTI_S_ERROR;
    if (n > 0) lti_core_derivatives(&in->core, dx);
    return LTI_S_OK;
}

lti_status lti_get_nominals(lti_instance *in, double x[], size_t n) {
    size_t i;
    if (check_nx(in, x, n, "GetNominalsOfContinuousStates") != LTI_S_OK) return LTI_S_ERROR;
    for (i = 0; i < n; i++) x[i] = 1.0;
    return LTI_S_OK;
}

lti_status lti_event_indicators(lti_instance *in, size_t n) {
    return n == 0 ? LTI_S_OK : lti_error(in, "GetEventIndicators: the model has no event indicators");
}

/* ---- co-simulation ------------------------------------------------------------------ */

lti_status lti_set_input_derivatives(lti_instance *in, const unsigned int vr[], size_t n, const int order[],
                                     const double v[]) {
    size_t i, k;
    int ignored = 0;
    if (n == 0) return LTI_S_OK;
    if (!vr || !order || !v) return lti_error(in, "SetRealInputDerivatives: NULL array");
    for (i = 0; i < n; i++) {
        if (lti_vr_kind(&in->model, vr[i], &k) != LTI_VR_INPUT)
            return lti_error(in, "SetRealInputDerivatives: %u is not an input", vr[i]);
        if (order[i] < 1) return lti_error(in, "SetRealInputDerivatives: order must be >= 1");
        if (!lti_isfinite(v[i])) return lti_error(in, "SetRealInputDerivatives: value is not finite");
    }
    for (i = 0; i < n; i++) {
        lti_vr_kind(&in->model, vr[i], &k);
        if (order[i] == 1) in->core.udot[k] = v[i];
        else ignored = 1;
    }
    if (ignored) {
        lti_log(in, LTI_S_WARNING, "logStatusWarning", "SetRealInputDerivatives: derivatives of order > 1 are ignored");
        return LTI_S_WARNING;
    }
    return LTI_S_OK;
}

lti_status lti_do_step(lti_instance *in, double t, double h, double *last_time) {
    int rc;
    size_t j;
    const double t_before = in->core.time;
    if (last_time) *last_time = t;
    if (!lti_isfinite(t)) return lti_error(in, "DoStep: the communication point is not finite");
    if (!(h > 0.0) || !lti_isfinite(h)) return lti_error(in, "DoStep: the communication step size must be finite and > 0");
    in->core.time = t;
    rc = lti_core_step(&in->core, h);
    if (rc == LTI_NONFINITE || rc == LTI_SINGULAR || rc == LTI_PRECISION) {
        in->core.time = t_before;
        in->state = ST_STEP_FAILED;
        lti_log(in, LTI_S_WARNING, "logStatusWarning", rc == LTI_PRECISION
                ? "DoStep: a step of %g s turns an undamped mode by more than 2^45 rad, beyond what double "
                  "precision resolves; step discarded, state unchanged"
                : "DoStep: the state after a step of %g s would not be finite; step discarded, state unchanged", h);
        return LTI_S_DISCARD;
    }
    if (rc != LTI_OK) return lti_error(in, "DoStep: out of memory");
    in->core.time = t + h;
    in->last_successful_time = in->core.time;
    if (last_time) *last_time = in->core.time;
    for (j = 0; j < in->model.nu; j++) in->core.udot[j] = 0.0;   /* derivatives hold for one step */
    return LTI_S_OK;
}
