/*
 * lti_instance.h -- the FMI-version-independent instance layer (in the manner
 * of the Modelica Reference-FMUs): one state machine with an allowed-state
 * mask per FMI function, logging, memory, FMU-state snapshots and every
 * operation.  fmi2_lti.c and fmi3_lti.c are thin wrappers over it.
 *
 * Status values equal fmi2Status and fmi3Status (OK 0 ... Fatal 4).
 */
#ifndef LTI_INSTANCE_H
#define LTI_INSTANCE_H

#include <stddef.h>
#include "lti_core.h"
#include "lti_param.h"

typedef enum { LTI_S_OK = 0, LTI_S_WARNING = 1, LTI_S_DISCARD = 2, LTI_S_ERROR = 3, LTI_S_FATAL = 4 } lti_status;

/* states (bits) */
#define ST_INSTANTIATED 1
#define ST_INIT 2
#define ST_STEP 4
#define ST_EVENT 8
#define ST_CONT 16
#define ST_STEP_FAILED 32
#define ST_TERMINATED 64
#define ST_ERROR 128
#define ST_FATAL 256

#define LTI_ME 1
#define LTI_CS 2

/* FMI functions, for the table of allowed states */
typedef enum {
    FN_SetDebugLogging, FN_SetupExperiment, FN_EnterInitializationMode, FN_ExitInitializationMode,
    FN_Terminate, FN_Reset, FN_GetReal, FN_SetReal, FN_GetOther, FN_SetOther, FN_GetFMUState,
    FN_SetFMUState, FN_FreeFMUState, FN_SerializedFMUStateSize, FN_SerializeFMUState,
    FN_DeserializeFMUState, FN_GetDirectionalDerivative, FN_EnterEventMode, FN_NewDiscreteStates,
    FN_EnterContinuousTimeMode, FN_CompletedIntegratorStep, FN_SetTime, FN_SetContinuousStates,
    FN_GetDerivatives, FN_GetEventIndicators, FN_GetContinuousStates, FN_GetNominals,
    FN_SetInputDerivatives, FN_GetOutputDerivatives, FN_DoStep, FN_CancelStep, FN_GetStatus,
    FN_EnterStepMode, FN_GetNumbers, FN_Unsupported, FN_COUNT
} lti_fn;

typedef struct lti_instance lti_instance;
typedef void (*lti_log_fn)(const lti_instance *in, lti_status status, const char *category, const char *message);
typedef void (*lti_any_fn)(void);

struct lti_instance {
    unsigned long long reserved[2];   /* free() may reuse the first bytes; the magic word lies beyond */
    unsigned long long magic;
    int type, state;
    char *name;
    lti_alloc_fn alloc;
    lti_free_fn release;
    lti_log_fn log;                   /* the wrapper's logger thunk */
    lti_any_fn raw_logger;            /* the importer's callback, cast back by the thunk */
    void *env;
    int logging_on, log_calls;
    lti_model model;
    lti_core core;
    double last_successful_time;
    int fmi;                          /* 2 or 3: the value references of parameters (scalars / arrays) */
    int parametric, dirty;            /* dirty: p differs from the values of the built model */
    ltip_tape tape;                   /* the parametric model build (resources/lti_param.bin) */
    lti_model trial;                  /* a build goes here first; swapped with model on success */
    double *p, *pvalid;               /* np: current values (Get returns them), values of the model */
    double *omega, *omega_trial;      /* n: eigenpulsations (1/s), descending */
};

typedef struct {
    const char *name;       /* instance name */
    int type;               /* LTI_ME or LTI_CS */
    const char *token;      /* GUID / instantiation token passed by the importer */
    const char *resources;  /* native path of the resources directory */
    lti_alloc_fn alloc;
    lti_free_fn release;
    lti_log_fn log;
    lti_any_fn raw_logger;
    void *env;
    int logging_on;
    const char *fn;         /* name of the instantiating function, for messages */
    int fmi;                /* 2 or 3 */
} lti_instantiate_args;

lti_instance *lti_instantiate(const lti_instantiate_args *a);
void lti_free_instance(lti_instance *in);
/* native path from a file: URI (FMI 2 fmuResourceLocation); NULL if not a file URI */
char *lti_uri_to_path(const char *uri, lti_alloc_fn a);

/* begin a call: instance alive, allowed in the current state and for the type */
int lti_begin(lti_instance *in, lti_fn fn, const char *name);
/* end a call: an Error moves the instance to the error state, a Fatal to the fatal state */
lti_status lti_end(lti_instance *in, lti_status s);
lti_status lti_error(lti_instance *in, const char *fmt, ...);
void lti_log(const lti_instance *in, lti_status s, const char *category, const char *fmt, ...);

lti_status lti_set_debug_logging(lti_instance *in, int on, size_t n, const char *const cats[]);
lti_status lti_setup_experiment(lti_instance *in, double start, int stop_defined, double stop);
lti_status lti_enter_init(lti_instance *in);
lti_status lti_exit_init(lti_instance *in);
lti_status lti_terminate(lti_instance *in);
lti_status lti_reset(lti_instance *in);
/* nvalues: the number of values (FMI 3 arrays take several; FMI 2 passes n) */
lti_status lti_get_real(lti_instance *in, const unsigned int vr[], size_t n, double v[], size_t nvalues);
lti_status lti_set_real(lti_instance *in, const unsigned int vr[], size_t n, const double v[], size_t nvalues);
lti_status lti_no_variables(lti_instance *in, const unsigned int vr[], size_t n, const char *what);
lti_status lti_get_state(lti_instance *in, void **state);
lti_status lti_set_state(lti_instance *in, void *state);
lti_status lti_free_state(lti_instance *in, void **state);
lti_status lti_state_size(lti_instance *in, void *state, size_t *size);
lti_status lti_serialize(lti_instance *in, void *state, unsigned char *buf, size_t size);
lti_status lti_deserialize(lti_instance *in, const unsigned char *buf, size_t size, void **state);
lti_status lti_directional(lti_instance *in, const unsigned int unk[], size_t nu, const unsigned int kn[],
                           size_t nk, const double seed[], double out[]);
lti_status lti_set_mode(lti_instance *in, int state);
lti_status lti_set_time(lti_instance *in, double t);
lti_status lti_set_states(lti_instance *in, const double x[], size_t n);
lti_status lti_get_states(lti_instance *in, double x[], size_t n);
lti_status lti_get_derivatives(lti_instance *in, double dx[], size_t n);
lti_status lti_get_nominals(lti_instance *in, double x[], size_t n);
lti_status lti_event_indicators(lti_instance *in, size_t n);
lti_status lti_set_input_derivatives(lti_instance *in, const unsigned int vr[], size_t n, const int order[],
                                     const double v[]);
lti_status lti_do_step(lti_instance *in, double t, double h, double *last_time);

#endif
