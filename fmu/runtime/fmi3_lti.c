/*
 * fmi3_lti.c -- FMI 3.0 Model Exchange and Co-Simulation interface of the
 * generic LTI runtime.  No global mutable state: every instance owns its data.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "lti_core.h"

typedef enum {
    S_INSTANTIATED = 1, S_INIT = 2, S_STEP = 4, S_EVENT = 8, S_CONT = 16,
    S_TERMINATED = 32, S_ERROR = 64
} fmi3State;

#define S_ANY (S_INSTANTIATED | S_INIT | S_STEP | S_EVENT | S_CONT | S_TERMINATED | S_ERROR)
#define S_RUNNING (S_STEP | S_EVENT | S_CONT)
#define T_ME 1
#define T_CS 2

typedef struct {
    lti_core core;
    int type;
    int state;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logger;
    int logging_on, log_calls;
} Instance;

static const char *CATEGORIES[] = {"logStatusWarning", "logStatusError", "logCalls"};
#define NCATEGORIES 3

static void *alloc(size_t n, size_t size) { return calloc(n, size); }
static void release(void *p) { free(p); }

static void log_msg(const Instance *in, fmi3Status status, const char *category, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if (!in || !in->logger) return;
    if (status == fmi3OK && !(in->logging_on && in->log_calls)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    in->logger(in->env, status, category, buf);
}

#define ERR(in, ...) (log_msg((in), fmi3Error, "logStatusError", __VA_ARGS__), fmi3Error)

static int check(const Instance *in, const char *fn, int mask) {
    if (!in) return 0;
    if (!(in->state & mask)) {
        log_msg(in, fmi3Error, "logStatusError", "%s: not allowed in the current state (%d)", fn, in->state);
        return 0;
    }
    log_msg(in, fmi3OK, "logCalls", "%s", fn);
    return 1;
}

static int check_type(const Instance *in, const char *fn, int t) {
    if (in->type != t) {
        log_msg(in, fmi3Error, "logStatusError", "%s: only for %s instances", fn,
                t == T_CS ? "co-simulation" : "model-exchange");
        return 0;
    }
    return 1;
}

/* ---- common functions -------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    Instance *in = (Instance *)instance;
    size_t i, k;
    int calls = 0;
    if (!check(in, "fmi3SetDebugLogging", S_ANY)) return fmi3Error;
    if (nCategories > 0 && !categories) return ERR(in, "fmi3SetDebugLogging: categories is NULL");
    for (i = 0; i < nCategories; i++) {
        int found = 0;
        if (!categories[i]) return ERR(in, "fmi3SetDebugLogging: category %u is NULL", (unsigned)i);
        for (k = 0; k < NCATEGORIES; k++) if (strcmp(categories[i], CATEGORIES[k]) == 0) found = 1;
        if (!found) return ERR(in, "fmi3SetDebugLogging: unknown log category");
        if (strcmp(categories[i], "logCalls") == 0) calls = 1;
    }
    in->logging_on = loggingOn ? 1 : 0;
    in->log_calls = nCategories == 0 ? 1 : calls;
    return fmi3OK;
}

static Instance *instantiate(fmi3String instanceName, fmi3String token_in, fmi3Boolean loggingOn,
                             fmi3InstanceEnvironment env, fmi3LogMessageCallback logger, int type) {
    Instance tmp, *in;
    char token[40];
    size_t len;
    memset(&tmp, 0, sizeof tmp);
    tmp.env = env; tmp.logger = logger;
    if (!instanceName || !instanceName[0]) {
        log_msg(&tmp, fmi3Error, "logStatusError", "fmi3Instantiate: missing instance name");
        return NULL;
    }
    lti_format_token(LTI_MODEL.token, token);
    if (!token_in || strcmp(token_in, token) != 0) {
        log_msg(&tmp, fmi3Error, "logStatusError", "fmi3Instantiate: instantiationToken does not match this binary (expected %s)", token);
        return NULL;
    }
    in = (Instance *)calloc(1, sizeof(Instance));
    len = strlen(instanceName);
    if (!in || !(in->name = (char *)malloc(len + 1))
        || lti_core_init(&in->core, &LTI_MODEL, alloc, release) != LTI_OK) {
        log_msg(&tmp, fmi3Error, "logStatusError", "fmi3Instantiate: out of memory");
        if (in) { free(in->name); free(in); }
        return NULL;
    }
    memcpy(in->name, instanceName, len + 1);
    in->env = env; in->logger = logger;
    in->type = type;
    in->state = S_INSTANTIATED;
    in->logging_on = loggingOn ? 1 : 0;
    in->log_calls = 1;
    return in;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)resourcePath; (void)visible;
    return instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, T_ME);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance *in;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    in = instantiate(instanceName, instantiationToken, loggingOn, instanceEnvironment, logMessage, T_CS);
    if (in && eventModeUsed)
        log_msg(in, fmi3Warning, "logStatusWarning", "fmi3InstantiateCoSimulation: hasEventMode is false; event mode is not used");
    if (in && nRequiredIntermediateVariables > 0)
        log_msg(in, fmi3Warning, "logStatusWarning", "fmi3InstantiateCoSimulation: no intermediate variables are provided");
    return in;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "scheduled execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    if (!in) return;
    lti_core_free(&in->core);
    free(in->name);
    free(in);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *in = (Instance *)instance;
    (void)toleranceDefined; (void)tolerance;
    if (!check(in, "fmi3EnterInitializationMode", S_INSTANTIATED)) return fmi3Error;
    if (!lti_isfinite(startTime)) return ERR(in, "fmi3EnterInitializationMode: startTime is not finite");
    if (stopTimeDefined && !(stopTime >= startTime)) return ERR(in, "fmi3EnterInitializationMode: stopTime < startTime");
    in->core.time = startTime;
    in->state = S_INIT;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3ExitInitializationMode", S_INIT)) return fmi3Error;
    in->state = in->type == T_CS ? S_STEP : S_EVENT;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3EnterEventMode", S_EVENT | S_CONT) || !check_type(in, "fmi3EnterEventMode", T_ME)) return fmi3Error;
    in->state = S_EVENT;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3Terminate", S_INIT | S_RUNNING | S_ERROR)) return fmi3Error;
    in->state = S_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3Reset", S_ANY)) return fmi3Error;
    lti_core_reset(&in->core);
    in->state = S_INSTANTIATED;
    return fmi3OK;
}

/* ---- variable access ---------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    Instance *in = (Instance *)instance;
    size_t i;
    if (!check(in, "fmi3GetFloat64", S_INIT | S_RUNNING | S_TERMINATED | S_ERROR)) return fmi3Error;
    if (nValues != nvr) return ERR(in, "fmi3GetFloat64: nValues (%u) != nValueReferences (%u)", (unsigned)nValues, (unsigned)nvr);
    if (nvr == 0) return fmi3OK;
    if (!vr || !values) return ERR(in, "fmi3GetFloat64: NULL array");
    for (i = 0; i < nvr; i++)
        if (lti_core_get(&in->core, vr[i], &values[i]) != LTI_OK)
            return ERR(in, "fmi3GetFloat64: unknown value reference %u", (unsigned)vr[i]);
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    Instance *in = (Instance *)instance;
    const lti_model *m;
    size_t i, k;
    if (!check(in, "fmi3SetFloat64", S_INSTANTIATED | S_INIT | S_RUNNING)) return fmi3Error;
    if (nValues != nvr) return ERR(in, "fmi3SetFloat64: nValues (%u) != nValueReferences (%u)", (unsigned)nValues, (unsigned)nvr);
    if (nvr == 0) return fmi3OK;
    if (!vr || !values) return ERR(in, "fmi3SetFloat64: NULL array");
    m = in->core.m;
    for (i = 0; i < nvr; i++) {
        int kind = lti_vr_kind(m, vr[i], &k);
        if (kind == LTI_VR_INVALID) return ERR(in, "fmi3SetFloat64: unknown value reference %u", (unsigned)vr[i]);
        if (!lti_isfinite(values[i])) return ERR(in, "fmi3SetFloat64: value for %u is not finite", (unsigned)vr[i]);
        if (kind == LTI_VR_START && !(in->state & (S_INSTANTIATED | S_INIT)))
            return ERR(in, "fmi3SetFloat64: start value %u can only be set before initialization ends", (unsigned)vr[i]);
        if (kind != LTI_VR_INPUT && kind != LTI_VR_START)
            return ERR(in, "fmi3SetFloat64: variable %u cannot be set", (unsigned)vr[i]);
    }
    for (i = 0; i < nvr; i++) {
        int kind = lti_vr_kind(m, vr[i], &k);
        if (kind == LTI_VR_INPUT) in->core.u[k] = values[i];
        else { in->core.x0[k] = values[i]; in->core.x[k] = values[i]; }
    }
    return fmi3OK;
}

#define NO_VARIABLES(NAME, T, CONSTNESS)                                                           \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,               \
                    CONSTNESS T values[], size_t nValues) {                                         \
        Instance *in = (Instance *)instance;                                                        \
        (void)values; (void)nValues;                                                                \
        if (!check(in, #NAME, S_ANY)) return fmi3Error;                                             \
        if (nvr == 0) return fmi3OK;                                                                \
        if (!vr) return ERR(in, #NAME ": NULL array");                                              \
        return ERR(in, #NAME ": unknown value reference %u (the model has Float64 variables only)", (unsigned)vr[0]); \
    }
#define NOCONST
NO_VARIABLES(fmi3GetFloat32, fmi3Float32, NOCONST)
NO_VARIABLES(fmi3GetInt8, fmi3Int8, NOCONST)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, NOCONST)
NO_VARIABLES(fmi3GetInt16, fmi3Int16, NOCONST)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, NOCONST)
NO_VARIABLES(fmi3GetInt32, fmi3Int32, NOCONST)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, NOCONST)
NO_VARIABLES(fmi3GetInt64, fmi3Int64, NOCONST)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, NOCONST)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean, NOCONST)
NO_VARIABLES(fmi3GetString, fmi3String, NOCONST)
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES(fmi3SetInt32, fmi3Int32, const)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES(fmi3SetBoolean, fmi3Boolean, const)
NO_VARIABLES(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    Instance *in = (Instance *)instance;
    (void)valueSizes; (void)values; (void)nValues; (void)vr;
    if (!check(in, "fmi3GetBinary", S_ANY)) return fmi3Error;
    return nvr == 0 ? fmi3OK : ERR(in, "fmi3GetBinary: the model has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    Instance *in = (Instance *)instance;
    (void)valueSizes; (void)values; (void)nValues; (void)vr;
    if (!check(in, "fmi3SetBinary", S_ANY)) return fmi3Error;
    return nvr == 0 ? fmi3OK : ERR(in, "fmi3SetBinary: the model has no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    Instance *in = (Instance *)instance;
    (void)values; (void)vr;
    if (!check(in, "fmi3GetClock", S_ANY)) return fmi3Error;
    return nvr == 0 ? fmi3OK : ERR(in, "fmi3GetClock: the model has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    Instance *in = (Instance *)instance;
    (void)values; (void)vr;
    if (!check(in, "fmi3SetClock", S_ANY)) return fmi3Error;
    return nvr == 0 ? fmi3OK : ERR(in, "fmi3SetClock: the model has no clocks");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    Instance *in = (Instance *)instance;
    (void)valueReference; (void)nDependencies;
    if (!check(in, "fmi3GetNumberOfVariableDependencies", S_ANY)) return fmi3Error;
    return ERR(in, "fmi3GetNumberOfVariableDependencies: not provided (see ModelStructure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    Instance *in = (Instance *)instance;
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    if (!check(in, "fmi3GetVariableDependencies", S_ANY)) return fmi3Error;
    return ERR(in, "fmi3GetVariableDependencies: not provided (see ModelStructure)");
}

/* ---- FMU state ---------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *in = (Instance *)instance;
    lti_snapshot *s;
    if (!check(in, "fmi3GetFMUState", S_ANY)) return fmi3Error;
    if (!FMUState) return ERR(in, "fmi3GetFMUState: NULL pointer");
    s = (lti_snapshot *)*FMUState;
    if (s && !lti_snapshot_valid(&in->core, s)) return ERR(in, "fmi3GetFMUState: invalid FMU state");
    if (!s) {
        s = lti_snapshot_new(&in->core);
        if (!s) return ERR(in, "fmi3GetFMUState: out of memory");
    }
    lti_snapshot_store(&in->core, s, in->state);
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    Instance *in = (Instance *)instance;
    lti_snapshot *s = (lti_snapshot *)FMUState;
    if (!check(in, "fmi3SetFMUState", S_ANY)) return fmi3Error;
    if (!lti_snapshot_valid(&in->core, s)) return ERR(in, "fmi3SetFMUState: invalid FMU state");
    lti_snapshot_restore(&in->core, s);
    in->state = s->mode;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3FreeFMUState", S_ANY)) return fmi3Error;
    if (!FMUState || !*FMUState) return fmi3OK;
    if (!lti_snapshot_valid(&in->core, (lti_snapshot *)*FMUState)) return ERR(in, "fmi3FreeFMUState: invalid FMU state");
    lti_snapshot_free(&in->core, (lti_snapshot *)*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3SerializedFMUStateSize", S_ANY)) return fmi3Error;
    if (!size) return ERR(in, "fmi3SerializedFMUStateSize: NULL pointer");
    if (!lti_snapshot_valid(&in->core, (lti_snapshot *)FMUState)) return ERR(in, "fmi3SerializedFMUStateSize: invalid FMU state");
    *size = lti_snapshot_size(&in->core);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3SerializeFMUState", S_ANY)) return fmi3Error;
    if (!serializedState) return ERR(in, "fmi3SerializeFMUState: NULL buffer");
    if (!lti_snapshot_valid(&in->core, (lti_snapshot *)FMUState)) return ERR(in, "fmi3SerializeFMUState: invalid FMU state");
    if (size < lti_snapshot_size(&in->core)) return ERR(in, "fmi3SerializeFMUState: buffer too small");
    lti_snapshot_serialize(&in->core, (lti_snapshot *)FMUState, (unsigned char *)serializedState);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    Instance *in = (Instance *)instance;
    lti_snapshot *s;
    if (!check(in, "fmi3DeserializeFMUState", S_ANY)) return fmi3Error;
    if (!serializedState || !FMUState) return ERR(in, "fmi3DeserializeFMUState: NULL pointer");
    s = lti_snapshot_new(&in->core);
    if (!s) return ERR(in, "fmi3DeserializeFMUState: out of memory");
    if (lti_snapshot_deserialize(&in->core, (const unsigned char *)serializedState, size, s) != LTI_OK
        || (s->mode & ~S_ANY) || s->mode == 0) {
        lti_snapshot_free(&in->core, s);
        return ERR(in, "fmi3DeserializeFMUState: the bytes are not a state of this model");
    }
    *FMUState = s;
    return fmi3OK;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    Instance *in = (Instance *)instance;
    size_t i, j;
    if (!check(in, "fmi3GetDirectionalDerivative", S_INIT | S_RUNNING | S_TERMINATED)) return fmi3Error;
    if (nSeed != nKnowns || nSensitivity != nUnknowns) return ERR(in, "fmi3GetDirectionalDerivative: array sizes do not match");
    if (nUnknowns == 0) return fmi3OK;
    if (!unknowns || !sensitivity || (nKnowns > 0 && (!knowns || !seed)))
        return ERR(in, "fmi3GetDirectionalDerivative: NULL array");
    for (i = 0; i < nUnknowns; i++) {
        double s = 0.0, p;
        for (j = 0; j < nKnowns; j++) {
            if (lti_core_partial(&in->core, unknowns[i], knowns[j], &p) != LTI_OK)
                return ERR(in, "fmi3GetDirectionalDerivative: invalid pair of value references (%u, %u)",
                           (unsigned)unknowns[i], (unsigned)knowns[j]);
            s += p * seed[j];
        }
        sensitivity[i] = s;
    }
    return fmi3OK;
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    Instance *in = (Instance *)instance;
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity; (void)nSensitivity;
    if (!check(in, "fmi3GetAdjointDerivative", S_ANY)) return fmi3Error;
    return ERR(in, "fmi3GetAdjointDerivative: not provided");
}

/* ---- configuration, clocks: not provided ------------------------------- */

#define UNSUPPORTED(NAME, ARGS, UNUSED)                                          \
    fmi3Status NAME ARGS {                                                       \
        Instance *in = (Instance *)instance;                                     \
        UNUSED;                                                                  \
        if (!check(in, #NAME, S_ANY)) return fmi3Error;                          \
        return ERR(in, #NAME ": not supported by this FMU");                     \
    }

UNSUPPORTED(fmi3EnterConfigurationMode, (fmi3Instance instance), (void)0)
UNSUPPORTED(fmi3ExitConfigurationMode, (fmi3Instance instance), (void)0)
UNSUPPORTED(fmi3GetIntervalDecimal, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, fmi3Float64 i_[], fmi3IntervalQualifier q[]), ((void)v, (void)n, (void)i_, (void)q))
UNSUPPORTED(fmi3GetIntervalFraction, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[], fmi3IntervalQualifier q[]), ((void)v, (void)n, (void)c, (void)r, (void)q))
UNSUPPORTED(fmi3GetShiftDecimal, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, fmi3Float64 s[]), ((void)v, (void)n, (void)s))
UNSUPPORTED(fmi3GetShiftFraction, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, fmi3UInt64 c[], fmi3UInt64 r[]), ((void)v, (void)n, (void)c, (void)r))
UNSUPPORTED(fmi3SetIntervalDecimal, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, const fmi3Float64 i_[]), ((void)v, (void)n, (void)i_))
UNSUPPORTED(fmi3SetIntervalFraction, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, const fmi3UInt64 c[], const fmi3UInt64 r[]), ((void)v, (void)n, (void)c, (void)r))
UNSUPPORTED(fmi3SetShiftDecimal, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, const fmi3Float64 s[]), ((void)v, (void)n, (void)s))
UNSUPPORTED(fmi3SetShiftFraction, (fmi3Instance instance, const fmi3ValueReference v[], size_t n, const fmi3UInt64 c[], const fmi3UInt64 r[]), ((void)v, (void)n, (void)c, (void)r))
UNSUPPORTED(fmi3ActivateModelPartition, (fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime), ((void)clockReference, (void)activationTime))

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3EvaluateDiscreteStates", S_ANY)) return fmi3Error;
    return fmi3OK; /* no discrete states */
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3UpdateDiscreteStates", S_EVENT)) return fmi3Error;
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged
        || !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
        return ERR(in, "fmi3UpdateDiscreteStates: NULL pointer");
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

/* ---- model exchange ------------------------------------------------------ */

#define ME(in, fn, mask) if (!check(in, fn, mask) || !check_type(in, fn, T_ME)) return fmi3Error

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    ME(in, "fmi3EnterContinuousTimeMode", S_EVENT);
    in->state = S_CONT;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    Instance *in = (Instance *)instance;
    (void)noSetFMUStatePriorToCurrentPoint;
    ME(in, "fmi3CompletedIntegratorStep", S_CONT);
    if (!enterEventMode || !terminateSimulation) return ERR(in, "fmi3CompletedIntegratorStep: NULL pointer");
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    Instance *in = (Instance *)instance;
    ME(in, "fmi3SetTime", S_EVENT | S_CONT);
    if (!lti_isfinite(time)) return ERR(in, "fmi3SetTime: time is not finite");
    in->core.time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx) {
    Instance *in = (Instance *)instance;
    size_t i;
    ME(in, "fmi3SetContinuousStates", S_CONT);
    if (nx != in->core.m->nx) return ERR(in, "fmi3SetContinuousStates: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !x) return ERR(in, "fmi3SetContinuousStates: NULL array");
    for (i = 0; i < nx; i++) if (!lti_isfinite(x[i])) return ERR(in, "fmi3SetContinuousStates: state %u is not finite", (unsigned)i);
    if (nx > 0) memcpy(in->core.x, x, nx * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nx) {
    Instance *in = (Instance *)instance;
    ME(in, "fmi3GetContinuousStateDerivatives", S_INIT | S_EVENT | S_CONT | S_TERMINATED | S_ERROR);
    if (nx != in->core.m->nx) return ERR(in, "fmi3GetContinuousStateDerivatives: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !derivatives) return ERR(in, "fmi3GetContinuousStateDerivatives: NULL array");
    lti_core_derivatives(&in->core, derivatives);
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t n) {
    Instance *in = (Instance *)instance;
    (void)eventIndicators;
    ME(in, "fmi3GetEventIndicators", S_INIT | S_EVENT | S_CONT | S_TERMINATED | S_ERROR);
    if (n != 0) return ERR(in, "fmi3GetEventIndicators: the model has no event indicators");
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx) {
    Instance *in = (Instance *)instance;
    ME(in, "fmi3GetContinuousStates", S_INIT | S_EVENT | S_CONT | S_TERMINATED | S_ERROR);
    if (nx != in->core.m->nx) return ERR(in, "fmi3GetContinuousStates: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !x) return ERR(in, "fmi3GetContinuousStates: NULL array");
    if (nx > 0) memcpy(x, in->core.x, nx * sizeof(double));
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx) {
    Instance *in = (Instance *)instance;
    size_t i;
    ME(in, "fmi3GetNominalsOfContinuousStates", S_ANY);
    if (nx != in->core.m->nx) return ERR(in, "fmi3GetNominalsOfContinuousStates: nx = %u, expected %u", (unsigned)nx, (unsigned)in->core.m->nx);
    if (nx > 0 && !nominals) return ERR(in, "fmi3GetNominalsOfContinuousStates: NULL array");
    for (i = 0; i < nx; i++) nominals[i] = 1.0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3GetNumberOfEventIndicators", S_ANY)) return fmi3Error;
    if (!n) return ERR(in, "fmi3GetNumberOfEventIndicators: NULL pointer");
    *n = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    Instance *in = (Instance *)instance;
    if (!check(in, "fmi3GetNumberOfContinuousStates", S_ANY)) return fmi3Error;
    if (!n) return ERR(in, "fmi3GetNumberOfContinuousStates: NULL pointer");
    *n = in->core.m->nx;
    return fmi3OK;
}

/* ---- co-simulation -------------------------------------------------------- */

#define CS(in, fn, mask) if (!check(in, fn, mask) || !check_type(in, fn, T_CS)) return fmi3Error

fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    Instance *in = (Instance *)instance;
    CS(in, "fmi3EnterStepMode", S_EVENT | S_STEP);
    in->state = S_STEP;
    return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    Instance *in = (Instance *)instance;
    (void)vr; (void)orders; (void)values; (void)nValues;
    CS(in, "fmi3GetOutputDerivatives", S_ANY);
    if (nvr == 0) return fmi3OK;
    return ERR(in, "fmi3GetOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *in = (Instance *)instance;
    int rc;
    (void)noSetFMUStatePriorToCurrentPoint;
    CS(in, "fmi3DoStep", S_STEP);
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return ERR(in, "fmi3DoStep: NULL pointer");
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = currentCommunicationPoint;
    if (!lti_isfinite(currentCommunicationPoint)) return ERR(in, "fmi3DoStep: communication point is not finite");
    if (!(communicationStepSize > 0.0) || !lti_isfinite(communicationStepSize))
        return ERR(in, "fmi3DoStep: communication step size must be finite and > 0");
    in->core.time = currentCommunicationPoint;
    rc = lti_core_step(&in->core, communicationStepSize);
    if (rc == LTI_NONFINITE || rc == LTI_SINGULAR) {
        log_msg(in, fmi3Warning, "logStatusWarning", "fmi3DoStep: the step of size %g would overflow; discarded", communicationStepSize);
        return fmi3Discard;
    }
    if (rc != LTI_OK) return ERR(in, "fmi3DoStep: out of memory");
    in->core.time = currentCommunicationPoint + communicationStepSize;
    *lastSuccessfulTime = in->core.time;
    return fmi3OK;
}
