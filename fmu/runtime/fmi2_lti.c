/*
 * fmi2_lti.c -- FMI 2.0 Model Exchange and Co-Simulation interface of the
 * generic LTI runtime.  No global mutable state: every instance owns its data.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "fmi2Functions.h"
#include "lti_core.h"

typedef enum {
    S_INSTANTIATED = 1, S_INIT = 2, S_STEP = 4, S_EVENT = 8, S_CONT = 16,
    S_TERMINATED = 32, S_ERROR = 64
} fmi2State;

#define S_ANY (S_INSTANTIATED | S_INIT | S_STEP | S_EVENT | S_CONT | S_TERMINATED | S_ERROR)
#define S_RUNNING (S_STEP | S_EVENT | S_CONT)

typedef struct {
    lti_core core;
    fmi2Type type;
    int state;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on, log_calls;
    double last_successful_time;
} Instance;

static const char *CATEGORIES[] = {"logStatusWarning", "logStatusError", "logCalls"};
#define NCATEGORIES 3

static void log_msg(const Instance *in, fmi2Status status, const char *category, const char *fmt, ...) {
    char raw[512], esc[1100];
    size_t i, j = 0;
    va_list ap;
    if (!in || !in->cb.logger) return;
    if (status == fmi2OK && !(in->logging_on && in->log_calls)) return;
    va_start(ap, fmt);
    vsnprintf(raw, sizeof raw, fmt, ap);
    va_end(ap);
    for (i = 0; raw[i] && j < sizeof esc - 3; i++) { /* the logger is printf-like */
        if (raw[i] == '%') esc[j++] = '%';
        esc[j++] = raw[i];
    }
    esc[j] = '\0';
    in->cb.logger(in->cb.componentEnvironment, in->name ? in->name : "?", status, category, esc);
}

#define ERR(in, ...) (log_msg((in), fmi2Error, "logStatusError", __VA_ARGS__), fmi2Error)

/* Check instance pointer and allowed state; log the offending call. */
static int check(const Instance *in, const char *fn, int mask) {
    if (!in) return 0;
    if (!(in->state & mask)) {
        log_msg(in, fmi2Error, "logStatusError", "%s: not allowed in the current state (%d)", fn, in->state);
        return 0;
    }
    log_msg(in, fmi2OK, "logCalls", "%s", fn);
    return 1;
}

static int check_type(const Instance *in, const char *fn, fmi2Type t) {
    if (in->type != t) {
        log_msg(in, fmi2Error, "logStatusError", "%s: only for %s instances", fn,
                t == fmi2CoSimulation ? "co-simulation" : "model-exchange");
        return 0;
    }
    return 1;
}

/* ---- common functions -------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    Instance *in = (Instance *)c;
    size_t i, k;
    int calls = 0;
    if (!check(in, "fmi2SetDebugLogging", S_ANY)) return fmi2Error;
    if (nCategories > 0 && !categories) return ERR(in, "fmi2SetDebugLogging: categories is NULL");
    for (i = 0; i < nCategories; i++) {
        int found = 0;
        if (!categories[i]) return ERR(in, "fmi2SetDebugLogging: category %u is NULL", (unsigned)i);
        for (k = 0; k < NCATEGORIES; k++) if (strcmp(categories[i], CATEGORIES[k]) == 0) found = 1;
        if (!found) return ERR(in, "fmi2SetDebugLogging: unknown log category");
        if (strcmp(categories[i], "logCalls") == 0) calls = 1;
    }
    in->logging_on = loggingOn ? 1 : 0;
    in->log_calls = nCategories == 0 ? 1 : calls;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance tmp, *in;
    char token[40];
    size_t len;
    (void)fmuResourceLocation; (void)visible;
    if (!functions) return NULL;
    memset(&tmp, 0, sizeof tmp);
    tmp.cb = *functions;
    tmp.name = (char *)(instanceName ? instanceName : "?");
    if (!functions->allocateMemory || !functions->freeMemory) {
        log_msg(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: allocateMemory or freeMemory is NULL");
        return NULL;
    }
    if (!instanceName || !instanceName[0]) {
        log_msg(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        log_msg(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        return NULL;
    }
    lti_format_token(LTI_MODEL.token, token);
    if (!fmuGUID || strcmp(fmuGUID, token) != 0) {
        log_msg(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: GUID does not match this binary (expected %s)", token);
        return NULL;
    }
    in = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (!in) {
        log_msg(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        return NULL;
    }
    in->cb = *functions;
    len = strlen(instanceName);
    in->name = (char *)functions->allocateMemory(len + 1, 1);
    if (!in->name || lti_core_init(&in->core, &LTI_MODEL, functions->allocateMemory, functions->freeMemory) != LTI_OK) {
        log_msg(&tmp, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        if (in->name) functions->freeMemory(in->name);
        functions->freeMemory(in);
        return NULL;
    }
    memcpy(in->name, instanceName, len + 1);
    in->type = fmuType;
    in->state = S_INSTANTIATED;
    in->logging_on = loggingOn ? 1 : 0;
    in->log_calls = 1;
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = (Instance *)c;
    fmi2CallbackFreeMemory release;
    if (!in) return;
    release = in->cb.freeMemory;
    lti_core_free(&in->core);
    if (in->name) release(in->name);
    release(in);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *in = (Instance *)c;
    (void)toleranceDefined; (void)tolerance;
    if (!check(in, "fmi2SetupExperiment", S_INSTANTIATED)) return fmi2Error;
    if (!lti_isfinite(startTime)) return ERR(in, "fmi2SetupExperiment: startTime is not finite");
    if (stopTimeDefined && !(stopTime >= startTime))
        return ERR(in, "fmi2SetupExperiment: stopTime < startTime");
    in->core.time = startTime;
    in->last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2EnterInitializationMode", S_INSTANTIATED)) return fmi2Error;
    in->state = S_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2ExitInitializationMode", S_INIT)) return fmi2Error;
    in->state = in->type == fmi2CoSimulation ? S_STEP : S_EVENT;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2Terminate", S_INIT | S_RUNNING | S_ERROR)) return fmi2Error;
    in->state = S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2Reset", S_ANY)) return fmi2Error;
    lti_core_reset(&in->core);
    in->state = S_INSTANTIATED;
    in->last_successful_time = 0.0;
    return fmi2OK;
}

/* ---- variable access ---------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *in = (Instance *)c;
    size_t i;
    if (!check(in, "fmi2GetReal", S_INIT | S_RUNNING | S_TERMINATED | S_ERROR)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return ERR(in, "fmi2GetReal: NULL array");
    for (i = 0; i < nvr; i++)
        if (lti_core_get(&in->core, vr[i], &value[i]) != LTI_OK)
            return ERR(in, "fmi2GetReal: unknown value reference %u", (unsigned)vr[i]);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *in = (Instance *)c;
    const lti_model *m;
    size_t i, k;
    if (!check(in, "fmi2SetReal", S_INSTANTIATED | S_INIT | S_RUNNING)) return fmi2Error;
    if (nvr == 0) return fmi2OK;
    if (!vr || !value) return ERR(in, "fmi2SetReal: NULL array");
    m = in->core.m;
    for (i = 0; i < nvr; i++) {  /* validate everything before changing anything */
        int kind = lti_vr_kind(m, vr[i], &k);
        if (kind == LTI_VR_INVALID) return ERR(in, "fmi2SetReal: unknown value reference %u", (unsigned)vr[i]);
        if (!lti_isfinite(value[i])) return ERR(in, "fmi2SetReal: value for %u is not finite", (unsigned)vr[i]);
        if (kind == LTI_VR_START && !(in->state & (S_INSTANTIATED | S_INIT)))
            return ERR(in, "fmi2SetReal: start value %u can only be set before initialization ends", (unsigned)vr[i]);
        if (kind != LTI_VR_INPUT && kind != LTI_VR_START)
            return ERR(in, "fmi2SetReal: variable %u cannot be set", (unsigned)vr[i]);
    }
    for (i = 0; i < nvr; i++) {
        int kind = lti_vr_kind(m, vr[i], &k);
        if (kind == LTI_VR_INPUT) in->core.u[k] = value[i];
        else { in->core.x0[k] = value[i]; in->core.x[k] = value[i]; }
    }
    return fmi2OK;
}

#define NO_VARIABLES(NAME, T, CONSTNESS)                                                  \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CONSTNESS T value[]) { \
        Instance *in = (Instance *)c;                                                      \
        (void)value;                                                                       \
        if (!check(in, #NAME, S_ANY)) return fmi2Error;                                    \
        if (nvr == 0) return fmi2OK;                                                       \
        if (!vr) return ERR(in, #NAME ": NULL array");                                     \
        return ERR(in, #NAME ": unknown value reference %u (the model has Real variables only)", (unsigned)vr[0]); \
    }
#define NOCONST
NO_VARIABLES(fmi2GetInteger, fmi2Integer, NOCONST)
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean, NOCONST)
NO_VARIABLES(fmi2GetString, fmi2String, NOCONST)
NO_VARIABLES(fmi2SetInteger, fmi2Integer, const)
NO_VARIABLES(fmi2SetBoolean, fmi2Boolean, const)
NO_VARIABLES(fmi2SetString, fmi2String, const)

/* ---- FMU state ---------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *in = (Instance *)c;
    lti_snapshot *s;
    if (!check(in, "fmi2GetFMUstate", S_ANY)) return fmi2Error;
    if (!FMUstate) return ERR(in, "fmi2GetFMUstate: NULL pointer");
    s = (lti_snapshot *)*FMUstate;
    if (s && !lti_snapshot_valid(&in->core, s)) return ERR(in, "fmi2GetFMUstate: invalid FMU state");
    if (!s) {
        s = lti_snapshot_new(&in->core);
        if (!s) return ERR(in, "fmi2GetFMUstate: out of memory");
    }
    lti_snapshot_store(&in->core, s, in->state);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    Instance *in = (Instance *)c;
    lti_snapshot *s = (lti_snapshot *)FMUstate;
    if (!check(in, "fmi2SetFMUstate", S_ANY)) return fmi2Error;
    if (!lti_snapshot_valid(&in->core, s)) return ERR(in, "fmi2SetFMUstate: invalid FMU state");
    lti_snapshot_restore(&in->core, s);
    in->state = s->mode;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2FreeFMUstate", S_ANY)) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    if (!lti_snapshot_valid(&in->core, (lti_snapshot *)*FMUstate)) return ERR(in, "fmi2FreeFMUstate: invalid FMU state");
    lti_snapshot_free(&in->core, (lti_snapshot *)*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2SerializedFMUstateSize", S_ANY)) return fmi2Error;
    if (!size) return ERR(in, "fmi2SerializedFMUstateSize: NULL pointer");
    if (!lti_snapshot_valid(&in->core, (lti_snapshot *)FMUstate)) return ERR(in, "fmi2SerializedFMUstateSize: invalid FMU state");
    *size = lti_snapshot_size(&in->core);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *in = (Instance *)c;
    if (!check(in, "fmi2SerializeFMUstate", S_ANY)) return fmi2Error;
    if (!serializedState) return ERR(in, "fmi2SerializeFMUstate: NULL buffer");
    if (!lti_snapshot_valid(&in->core, (lti_snapshot *)FMUstate)) return ERR(in, "fmi2SerializeFMUstate: invalid FMU state");
    if (size < lti_snapshot_size(&in->core)) return ERR(in, "fmi2SerializeFMUstate: buffer too small");
    lti_snapshot_serialize(&in->core, (lti_snapshot *)FMUstate, (unsigned char *)serializedState);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    Instance *in = (Instance *)c;
    lti_snapshot *s;
    if (!check(in, "fmi2DeSerializeFMUstate", S_ANY)) return fmi2Error;
    if (!serializedState || !FMUstate) return ERR(in, "fmi2DeSerializeFMUstate: NULL pointer");
    s = lti_snapshot_new(&in->core);
    if (!s) return ERR(in, "fmi2DeSerializeFMUstate: out of memory");
    if (lti_snapshot_deserialize(&in->core, (const unsigned char *)serializedState, size, s) != LTI_OK
        || (s->mode & ~S_ANY) || s->mode == 0) {
        lti_snapshot_free(&in->core, s);
        return ERR(in, "fmi2DeSerializeFMUstate: the bytes are not a state of this model");
    }
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    Instance *in = (Instance *)c;
    size_t i, j;
    if (!check(in, "fmi2GetDirectionalDerivative", S_INIT | S_RUNNING | S_TERMINATED)) return fmi2Error;
    if (nUnknown == 0) return fmi2OK;
    if (!vUnknown_ref || !dvUnknown || (nKnown > 0 && (!vKnown_ref || !dvKnown)))
        return ERR(in, "fmi2GetDirectionalDerivative: NULL array");
    for (i = 0; i < nUnknown; i++) {
        double s = 0.0, p;
        for (j = 0; j < nKnown; j++) {
            if (lti_core_partial(&in->core, vUnknown_ref[i], vKnown_ref[j], &p) != LTI_OK)
                return ERR(in, "fmi2GetDirectionalDerivative: invalid pair of value references (%u, %u)",
                           (unsigned)vUnknown_ref[i], (unsigned)vKnown_ref[j]);
            s += p * dvKnown[j];
        }
        dvUnknown[i] = s;
    }
    return fmi2OK;
}

/* ---- model exchange ------------------------------------------------------ */

#define ME(in, fn, mask) if (!check(in, fn, mask) || !check_type(in, fn, fmi2ModelExchange)) return fmi2Error

fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Instance *in = (Instance *)c;
    ME(in, "fmi2EnterEventMode", S_EVENT | S_CONT);
    in->state = S_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Instance *in = (Instance *)c;
    ME(in, "fmi2NewDiscreteStates", S_EVENT);
    if (!info) return ERR(in, "fmi2NewDiscreteStates: NULL pointer");
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Instance *in = (Instance *)c;
    ME(in, "fmi2EnterContinuousTimeMode", S_EVENT);
    in->state = S_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    Instance *in = (Instance *)c;
    (void)noSetFMUStatePriorToCurrentPoint;
    ME(in, "fmi2CompletedIntegratorStep", S_CONT);
    if (!enterEventMode || !terminateSimulation) return ERR(in, "fmi2CompletedIntegratorStep: NULL pointer");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    Instance *in = (Instance *)c;
    ME(in, "fmi2SetTime", S_INSTANTIATED | S_INIT | S_EVENT | S_CONT);
    if (!lti_isfinite(time)) return ERR(in, "fmi2SetTime: time is not finite");
    in->core.time = time;
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Instance *in = (Instance *)c;
    size_t i;
    ME(in, "fmi2SetContinuousStates", S_EVENT | S_CONT);
    if (nx != in->core.m->nx) return ERR(in, "fmi2SetContinuousStates: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !x) return ERR(in, "fmi2SetContinuousStates: NULL array");
    for (i = 0; i < nx; i++) if (!lti_isfinite(x[i])) return ERR(in, "fmi2SetContinuousStates: state %u is not finite", (unsigned)i);
    if (nx > 0) memcpy(in->core.x, x, nx * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    Instance *in = (Instance *)c;
    ME(in, "fmi2GetDerivatives", S_INIT | S_EVENT | S_CONT | S_TERMINATED | S_ERROR);
    if (nx != in->core.m->nx) return ERR(in, "fmi2GetDerivatives: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !derivatives) return ERR(in, "fmi2GetDerivatives: NULL array");
    lti_core_derivatives(&in->core, derivatives);
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    Instance *in = (Instance *)c;
    (void)eventIndicators;
    ME(in, "fmi2GetEventIndicators", S_INIT | S_EVENT | S_CONT | S_TERMINATED | S_ERROR);
    if (ni != 0) return ERR(in, "fmi2GetEventIndicators: the model has no event indicators");
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Instance *in = (Instance *)c;
    ME(in, "fmi2GetContinuousStates", S_INIT | S_EVENT | S_CONT | S_TERMINATED | S_ERROR);
    if (nx != in->core.m->nx) return ERR(in, "fmi2GetContinuousStates: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !x) return ERR(in, "fmi2GetContinuousStates: NULL array");
    if (nx > 0) memcpy(x, in->core.x, nx * sizeof(double));
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    Instance *in = (Instance *)c;
    size_t i;
    ME(in, "fmi2GetNominalsOfContinuousStates", S_ANY);
    if (nx != in->core.m->nx) return ERR(in, "fmi2GetNominalsOfContinuousStates: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !x_nominal) return ERR(in, "fmi2GetNominalsOfContinuousStates: NULL array");
    for (i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}

/* ---- co-simulation -------------------------------------------------------- */

#define CS(in, fn, mask) if (!check(in, fn, mask) || !check_type(in, fn, fmi2CoSimulation)) return fmi2Error

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    Instance *in = (Instance *)c;
    size_t i, k;
    int ignored = 0;
    CS(in, "fmi2SetRealInputDerivatives", S_INSTANTIATED | S_INIT | S_STEP);
    if (nvr == 0) return fmi2OK;
    if (!vr || !order || !value) return ERR(in, "fmi2SetRealInputDerivatives: NULL array");
    for (i = 0; i < nvr; i++) {
        if (lti_vr_kind(in->core.m, vr[i], &k) != LTI_VR_INPUT)
            return ERR(in, "fmi2SetRealInputDerivatives: %u is not an input", (unsigned)vr[i]);
        if (order[i] < 1) return ERR(in, "fmi2SetRealInputDerivatives: order must be >= 1");
        if (!lti_isfinite(value[i])) return ERR(in, "fmi2SetRealInputDerivatives: value is not finite");
    }
    for (i = 0; i < nvr; i++) {
        lti_vr_kind(in->core.m, vr[i], &k);
        if (order[i] == 1) in->core.udot[k] = value[i];
        else ignored = 1;
    }
    if (ignored) {
        log_msg(in, fmi2Warning, "logStatusWarning", "fmi2SetRealInputDerivatives: derivatives of order > 1 are ignored");
        return fmi2Warning;
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    Instance *in = (Instance *)c;
    (void)order; (void)value; (void)vr;
    CS(in, "fmi2GetRealOutputDerivatives", S_ANY);
    if (nvr == 0) return fmi2OK;
    return ERR(in, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    Instance *in = (Instance *)c;
    int rc;
    size_t j;
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    CS(in, "fmi2DoStep", S_STEP);
    if (!lti_isfinite(currentCommunicationPoint)) return ERR(in, "fmi2DoStep: communication point is not finite");
    if (!(communicationStepSize > 0.0) || !lti_isfinite(communicationStepSize))
        return ERR(in, "fmi2DoStep: communication step size must be finite and > 0");
    in->core.time = currentCommunicationPoint;
    rc = lti_core_step(&in->core, communicationStepSize);
    if (rc == LTI_NONFINITE || rc == LTI_SINGULAR) {
        log_msg(in, fmi2Warning, "logStatusWarning", "fmi2DoStep: the step of size %g would overflow; discarded", communicationStepSize);
        return fmi2Discard;
    }
    if (rc != LTI_OK) return ERR(in, "fmi2DoStep: out of memory");
    in->core.time = currentCommunicationPoint + communicationStepSize;
    in->last_successful_time = in->core.time;
    for (j = 0; j < in->core.m->nu; j++) in->core.udot[j] = 0.0; /* derivatives hold for one step */
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    Instance *in = (Instance *)c;
    CS(in, "fmi2CancelStep", S_ANY);
    return ERR(in, "fmi2CancelStep: steps are never asynchronous");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    Instance *in = (Instance *)c;
    CS(in, "fmi2GetStatus", S_ANY);
    if (!value) return ERR(in, "fmi2GetStatus: NULL pointer");
    if (s == fmi2DoStepStatus) { *value = fmi2OK; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *in = (Instance *)c;
    CS(in, "fmi2GetRealStatus", S_ANY);
    if (!value) return ERR(in, "fmi2GetRealStatus: NULL pointer");
    if (s == fmi2LastSuccessfulTime) { *value = in->last_successful_time; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    Instance *in = (Instance *)c;
    (void)s;
    CS(in, "fmi2GetIntegerStatus", S_ANY);
    if (!value) return ERR(in, "fmi2GetIntegerStatus: NULL pointer");
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *in = (Instance *)c;
    CS(in, "fmi2GetBooleanStatus", S_ANY);
    if (!value) return ERR(in, "fmi2GetBooleanStatus: NULL pointer");
    if (s == fmi2Terminated) { *value = fmi2False; return fmi2OK; }
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    Instance *in = (Instance *)c;
    (void)s;
    CS(in, "fmi2GetStringStatus", S_ANY);
    if (!value) return ERR(in, "fmi2GetStringStatus: NULL pointer");
    return fmi2Discard;
}
