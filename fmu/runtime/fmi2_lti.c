/*
 * fmi2_lti.c -- FMI 2.0 Model Exchange and Co-Simulation: a thin wrapper over
 * the shared instance layer (lti_instance.c).  Each function checks the
 * allowed states (lti_begin), runs one operation and maps an Error to the
 * error state (lti_end).
 */
#include <string.h>
#include "fmi2Functions.h"
#include "lti_instance.h"

#define CALLN(FN, NAME, EXPR) do {                                          \
        lti_instance *in = (lti_instance *)c;                               \
        if (!lti_begin(in, FN, NAME)) return fmi2Error;                     \
        return (fmi2Status)lti_end(in, (EXPR));                             \
    } while (0)
#define CALL(F, EXPR) CALLN(FN_##F, "fmi2" #F, EXPR)

static void log_fmi2(const lti_instance *in, lti_status s, const char *category, const char *message) {
    const fmi2CallbackLogger logger = (fmi2CallbackLogger)in->raw_logger;
    char esc[1100];
    size_t i, j = 0;
    if (!logger) return;
    for (i = 0; message[i] && j < sizeof esc - 3; i++) {   /* the logger is printf-like */
        if (message[i] == '%') esc[j++] = '%';
        esc[j++] = message[i];
    }
    esc[j] = '\0';
    logger(in->env, in->name ? in->name : "?", (fmi2Status)s, category, esc);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CALL(SetDebugLogging, lti_set_debug_logging(in, loggingOn, nCategories, categories));
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    lti_instantiate_args a;
    lti_instance *in;
    char *dir;
    (void)visible;
    if (!functions) return NULL;
    memset(&a, 0, sizeof a);
    a.name = instanceName;
    a.type = fmuType == fmi2ModelExchange ? LTI_ME : LTI_CS;
    a.token = fmuGUID;
    a.alloc = functions->allocateMemory;
    a.release = functions->freeMemory;
    a.log = log_fmi2;
    a.raw_logger = (lti_any_fn)functions->logger;
    a.env = functions->componentEnvironment;
    a.logging_on = loggingOn;
    a.fn = "fmi2Instantiate";
    a.fmi = 2;
    if (fmuType != fmi2ModelExchange && fmuType != fmi2CoSimulation) {
        lti_instance tmp;
        memset(&tmp, 0, sizeof tmp);
        tmp.log = log_fmi2; tmp.raw_logger = a.raw_logger; tmp.env = a.env; tmp.name = (char *)"?";
        lti_error(&tmp, "fmi2Instantiate: unknown fmuType %d", (int)fmuType);
        return NULL;
    }
    dir = a.alloc ? lti_uri_to_path(fmuResourceLocation, a.alloc) : NULL;
    a.resources = dir;
    in = lti_instantiate(&a);
    if (dir) a.release(dir);
    return in;
}

void fmi2FreeInstance(fmi2Component c) { lti_free_instance((lti_instance *)c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance;
    CALL(SetupExperiment, lti_setup_experiment(in, startTime, stopTimeDefined, stopTime));
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { CALL(EnterInitializationMode, lti_enter_init(in)); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { CALL(ExitInitializationMode, lti_exit_init(in)); }
fmi2Status fmi2Terminate(fmi2Component c) { CALL(Terminate, lti_terminate(in)); }
fmi2Status fmi2Reset(fmi2Component c) { CALL(Reset, lti_reset(in)); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CALL(GetReal, lti_get_real(in, vr, nvr, value, nvr));
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CALL(SetReal, lti_set_real(in, vr, nvr, value, nvr));
}

#define NO_VARIABLES(NAME, T, CONSTNESS, FN)                                                         \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CONSTNESS T value[]) { \
        (void)value;                                                                                 \
        CALLN(FN, #NAME, lti_no_variables(in, vr, nvr, "Real"));                                     \
    }
#define NOCONST
NO_VARIABLES(fmi2GetInteger, fmi2Integer, NOCONST, FN_GetOther)
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean, NOCONST, FN_GetOther)
NO_VARIABLES(fmi2GetString, fmi2String, NOCONST, FN_GetOther)
NO_VARIABLES(fmi2SetInteger, fmi2Integer, const, FN_SetOther)
NO_VARIABLES(fmi2SetBoolean, fmi2Boolean, const, FN_SetOther)
NO_VARIABLES(fmi2SetString, fmi2String, const, FN_SetOther)

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CALLN(FN_GetFMUState, "fmi2GetFMUstate", lti_get_state(in, FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CALLN(FN_SetFMUState, "fmi2SetFMUstate", lti_set_state(in, FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CALLN(FN_FreeFMUState, "fmi2FreeFMUstate", lti_free_state(in, FMUstate));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CALLN(FN_SerializedFMUStateSize, "fmi2SerializedFMUstateSize", lti_state_size(in, FMUstate, size));
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CALLN(FN_SerializeFMUState, "fmi2SerializeFMUstate",
          lti_serialize(in, FMUstate, (unsigned char *)serializedState, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CALLN(FN_DeserializeFMUState, "fmi2DeSerializeFMUstate",
          lti_deserialize(in, (const unsigned char *)serializedState, size, FMUstate));
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CALL(GetDirectionalDerivative, lti_directional(in, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown));
}

/* ---- model exchange ------------------------------------------------------ */

fmi2Status fmi2EnterEventMode(fmi2Component c) { CALL(EnterEventMode, lti_set_mode(in, ST_EVENT)); }

static lti_status new_discrete_states(lti_instance *in, fmi2EventInfo *info) {
    if (!info) return lti_error(in, "fmi2NewDiscreteStates: NULL pointer");
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return LTI_S_OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    CALL(NewDiscreteStates, new_discrete_states(in, info));
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { CALL(EnterContinuousTimeMode, lti_set_mode(in, ST_CONT)); }

static lti_status completed(lti_instance *in, fmi2Boolean *enter, fmi2Boolean *terminate) {
    if (!enter || !terminate) return lti_error(in, "fmi2CompletedIntegratorStep: NULL pointer");
    *enter = fmi2False;
    *terminate = fmi2False;
    return LTI_S_OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CALL(CompletedIntegratorStep, completed(in, enterEventMode, terminateSimulation));
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { CALL(SetTime, lti_set_time(in, time)); }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    CALL(SetContinuousStates, lti_set_states(in, x, nx));
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    CALL(GetDerivatives, lti_get_derivatives(in, derivatives, nx));
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators;
    CALL(GetEventIndicators, lti_event_indicators(in, ni));
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    CALL(GetContinuousStates, lti_get_states(in, x, nx));
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    CALLN(FN_GetNominals, "fmi2GetNominalsOfContinuousStates", lti_get_nominals(in, x_nominal, nx));
}

/* ---- co-simulation -------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CALLN(FN_SetInputDerivatives, "fmi2SetRealInputDerivatives", lti_set_input_derivatives(in, vr, nvr, order, value));
}

static lti_status no_output_derivatives(lti_instance *in, size_t n) {
    return n == 0 ? LTI_S_OK : lti_error(in, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)order; (void)value; (void)vr;
    CALLN(FN_GetOutputDerivatives, "fmi2GetRealOutputDerivatives", no_output_derivatives(in, nvr));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint) {
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    CALL(DoStep, lti_do_step(in, currentCommunicationPoint, communicationStepSize, NULL));
}

fmi2Status fmi2CancelStep(fmi2Component c) { CALL(CancelStep, LTI_S_ERROR); }

static lti_status status_value(lti_instance *in, const fmi2StatusKind s, int kind, void *value) {
    if (!value) return lti_error(in, "fmi2Get*Status: NULL pointer");
    if (kind == 0 && s == fmi2DoStepStatus) { *(fmi2Status *)value = fmi2OK; return LTI_S_OK; }
    if (kind == 1 && s == fmi2LastSuccessfulTime) { *(fmi2Real *)value = in->last_successful_time; return LTI_S_OK; }
    if (kind == 3 && s == fmi2Terminated) { *(fmi2Boolean *)value = fmi2False; return LTI_S_OK; }
    return LTI_S_DISCARD;   /* the status is not provided */
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CALLN(FN_GetStatus, "fmi2GetStatus", status_value(in, s, 0, value));
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CALLN(FN_GetStatus, "fmi2GetRealStatus", status_value(in, s, 1, value));
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CALLN(FN_GetStatus, "fmi2GetIntegerStatus", status_value(in, s, 2, value));
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CALLN(FN_GetStatus, "fmi2GetBooleanStatus", status_value(in, s, 3, value));
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CALLN(FN_GetStatus, "fmi2GetStringStatus", status_value(in, s, 4, value));
}
