/*
 * fmi3_lti.c -- FMI 3.0 Model Exchange and Co-Simulation: a thin wrapper over
 * the shared instance layer (lti_instance.c).
 */
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#include "lti_instance.h"

#define CALLN(FN, NAME, EXPR) do {                                          \
        lti_instance *in = (lti_instance *)instance;                        \
        if (!lti_begin(in, FN, NAME)) return fmi3Error;                     \
        return (fmi3Status)lti_end(in, (EXPR));                             \
    } while (0)
#define CALL(F, EXPR) CALLN(FN_##F, "fmi3" #F, EXPR)

static void *alloc(size_t n, size_t size) { return calloc(n, size); }
static void release(void *p) { free(p); }

static void log_fmi3(const lti_instance *in, lti_status s, const char *category, const char *message) {
    const fmi3LogMessageCallback logger = (fmi3LogMessageCallback)in->raw_logger;
    if (logger) logger(in->env, (fmi3Status)s, category, message);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    CALL(SetDebugLogging, lti_set_debug_logging(in, loggingOn, nCategories, categories));
}

static lti_instance *instantiate(fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean loggingOn,
                                 fmi3InstanceEnvironment env, fmi3LogMessageCallback logger, int type,
                                 const char *fn) {
    lti_instantiate_args a;
    memset(&a, 0, sizeof a);
    a.name = name; a.type = type; a.token = token; a.resources = resourcePath;
    a.alloc = alloc; a.release = release;
    a.log = log_fmi3; a.raw_logger = (lti_any_fn)logger; a.env = env;
    a.logging_on = loggingOn; a.fn = fn; a.fmi = 3;
    return lti_instantiate(&a);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)visible;
    return instantiate(instanceName, instantiationToken, resourcePath, loggingOn, instanceEnvironment, logMessage,
                       LTI_ME, "fmi3InstantiateModelExchange");
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    lti_instance *in;
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables; (void)intermediateUpdate;
    in = instantiate(instanceName, instantiationToken, resourcePath, loggingOn, instanceEnvironment, logMessage,
                     LTI_CS, "fmi3InstantiateCoSimulation");
    if (in && eventModeUsed)
        lti_log(in, LTI_S_WARNING, "logStatusWarning", "fmi3InstantiateCoSimulation: hasEventMode is false; event mode is not used");
    if (in && nRequiredIntermediateVariables > 0)
        lti_log(in, LTI_S_WARNING, "logStatusWarning", "fmi3InstantiateCoSimulation: no intermediate variables are provided");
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

void fmi3FreeInstance(fmi3Instance instance) { lti_free_instance((lti_instance *)instance); }

static lti_status enter_init(lti_instance *in, fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    const lti_status s = lti_setup_experiment(in, startTime, stopTimeDefined, stopTime);
    return s == LTI_S_OK ? lti_enter_init(in) : s;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance;
    CALL(EnterInitializationMode, enter_init(in, startTime, stopTimeDefined, stopTime));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { CALL(ExitInitializationMode, lti_exit_init(in)); }
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { CALL(EnterEventMode, lti_set_mode(in, ST_EVENT)); }
fmi3Status fmi3Terminate(fmi3Instance instance) { CALL(Terminate, lti_terminate(in)); }
fmi3Status fmi3Reset(fmi3Instance instance) { CALL(Reset, lti_reset(in)); }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues) {
    CALLN(FN_GetReal, "fmi3GetFloat64", lti_get_real(in, vr, nvr, values, nValues));
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    CALLN(FN_SetReal, "fmi3SetFloat64", lti_set_real(in, vr, nvr, values, nValues));
}

#define NO_VARIABLES(NAME, T, CONSTNESS, FN)                                                        \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,               \
                    CONSTNESS T values[], size_t nValues) {                                         \
        (void)values; (void)nValues;                                                                \
        CALLN(FN, #NAME, lti_no_variables(in, vr, nvr, "Float64"));                                 \
    }
#define NOCONST
NO_VARIABLES(fmi3GetFloat32, fmi3Float32, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetInt8, fmi3Int8, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetInt16, fmi3Int16, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetInt32, fmi3Int32, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetInt64, fmi3Int64, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3GetString, fmi3String, NOCONST, FN_GetOther)
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const, FN_SetOther)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const, FN_SetOther)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const, FN_SetOther)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const, FN_SetOther)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const, FN_SetOther)
NO_VARIABLES(fmi3SetInt32, fmi3Int32, const, FN_SetOther)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const, FN_SetOther)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const, FN_SetOther)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const, FN_SetOther)
NO_VARIABLES(fmi3SetBoolean, fmi3Boolean, const, FN_SetOther)
NO_VARIABLES(fmi3SetString, fmi3String, const, FN_SetOther)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    CALLN(FN_GetOther, "fmi3GetBinary", lti_no_variables(in, vr, nvr, "Float64"));
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueSizes; (void)values; (void)nValues;
    CALLN(FN_SetOther, "fmi3SetBinary", lti_no_variables(in, vr, nvr, "Float64"));
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)values;
    CALLN(FN_GetOther, "fmi3GetClock", lti_no_variables(in, vr, nvr, "Float64"));
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)values;
    CALLN(FN_SetOther, "fmi3SetClock", lti_no_variables(in, vr, nvr, "Float64"));
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies) {
    (void)valueReference; (void)nDependencies;
    CALLN(FN_Unsupported, "fmi3GetNumberOfVariableDependencies",
          lti_error(in, "fmi3GetNumberOfVariableDependencies: not provided (see ModelStructure)"));
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) {
    (void)dependent; (void)elementIndicesOfDependent; (void)independents; (void)elementIndicesOfIndependents;
    (void)dependencyKinds; (void)nDependencies;
    CALLN(FN_Unsupported, "fmi3GetVariableDependencies",
          lti_error(in, "fmi3GetVariableDependencies: not provided (see ModelStructure)"));
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { CALL(GetFMUState, lti_get_state(in, FMUState)); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) { CALL(SetFMUState, lti_set_state(in, FMUState)); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { CALL(FreeFMUState, lti_free_state(in, FMUState)); }

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    CALL(SerializedFMUStateSize, lti_state_size(in, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    CALL(SerializeFMUState, lti_serialize(in, FMUState, (unsigned char *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CALL(DeserializeFMUState, lti_deserialize(in, (const unsigned char *)serializedState, size, FMUState));
}

static lti_status directional(lti_instance *in, const fmi3ValueReference unknowns[], size_t nUnknowns,
                              const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                              size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    if (nSeed != nKnowns || nSensitivity != nUnknowns)
        return lti_error(in, "fmi3GetDirectionalDerivative: array sizes do not match");
    return lti_directional(in, unknowns, nUnknowns, knowns, nKnowns, seed, sensitivity);
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    CALL(GetDirectionalDerivative,
         directional(in, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity));
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    (void)unknowns; (void)nUnknowns; (void)knowns; (void)nKnowns; (void)seed; (void)nSeed; (void)sensitivity;
    (void)nSensitivity;
    CALLN(FN_Unsupported, "fmi3GetAdjointDerivative", lti_error(in, "fmi3GetAdjointDerivative: not provided"));
}

/* ---- configuration, clocks: not provided ------------------------------- */

#define UNSUPPORTED(NAME, ARGS, UNUSED)                                                  \
    fmi3Status NAME ARGS {                                                               \
        UNUSED;                                                                          \
        CALLN(FN_Unsupported, #NAME, lti_error(in, #NAME ": not supported by this FMU")); \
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

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { CALLN(FN_Unsupported, "fmi3EvaluateDiscreteStates", LTI_S_OK); }

static lti_status update_discrete(lti_instance *in, fmi3Boolean *a, fmi3Boolean *b, fmi3Boolean *c, fmi3Boolean *d,
                                  fmi3Boolean *e, fmi3Float64 *t) {
    if (!a || !b || !c || !d || !e || !t) return lti_error(in, "fmi3UpdateDiscreteStates: NULL pointer");
    *a = *b = *c = *d = *e = fmi3False;
    *t = 0.0;
    return LTI_S_OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    /* event mode exists for model exchange only (hasEventMode = false for co-simulation) */
    CALLN(FN_NewDiscreteStates, "fmi3UpdateDiscreteStates",
          update_discrete(in, discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged,
                          valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime));
}

/* ---- model exchange ------------------------------------------------------ */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { CALL(EnterContinuousTimeMode, lti_set_mode(in, ST_CONT)); }

static lti_status completed(lti_instance *in, fmi3Boolean *enter, fmi3Boolean *terminate) {
    if (!enter || !terminate) return lti_error(in, "fmi3CompletedIntegratorStep: NULL pointer");
    *enter = fmi3False;
    *terminate = fmi3False;
    return LTI_S_OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CALL(CompletedIntegratorStep, completed(in, enterEventMode, terminateSimulation));
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { CALL(SetTime, lti_set_time(in, time)); }

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx) {
    CALL(SetContinuousStates, lti_set_states(in, x, nx));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nx) {
    CALLN(FN_GetDerivatives, "fmi3GetContinuousStateDerivatives", lti_get_derivatives(in, derivatives, nx));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t n) {
    (void)eventIndicators;
    CALL(GetEventIndicators, lti_event_indicators(in, n));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx) {
    CALL(GetContinuousStates, lti_get_states(in, x, nx));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx) {
    CALLN(FN_GetNominals, "fmi3GetNominalsOfContinuousStates", lti_get_nominals(in, nominals, nx));
}

static lti_status count(lti_instance *in, size_t *n, size_t value) {
    if (!n) return lti_error(in, "fmi3GetNumberOf*: NULL pointer");
    *n = value;
    return LTI_S_OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) {
    CALLN(FN_GetNumbers, "fmi3GetNumberOfEventIndicators", count(in, n, 0));
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) {
    CALLN(FN_GetNumbers, "fmi3GetNumberOfContinuousStates", count(in, n, in->model.nx));
}

/* ---- co-simulation -------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { CALL(EnterStepMode, lti_set_mode(in, ST_STEP)); }

static lti_status no_output_derivatives(lti_instance *in, size_t n) {
    return n == 0 ? LTI_S_OK : lti_error(in, "fmi3GetOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues) {
    (void)vr; (void)orders; (void)values; (void)nValues;
    CALLN(FN_GetOutputDerivatives, "fmi3GetOutputDerivatives", no_output_derivatives(in, nvr));
}

static lti_status do_step(lti_instance *in, fmi3Float64 t, fmi3Float64 h, fmi3Boolean *eventHandlingNeeded,
                          fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return lti_error(in, "fmi3DoStep: NULL pointer");
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    return lti_do_step(in, t, h, lastSuccessfulTime);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CALL(DoStep, do_step(in, currentCommunicationPoint, communicationStepSize, eventHandlingNeeded,
                         terminateSimulation, earlyReturn, lastSuccessfulTime));
}
