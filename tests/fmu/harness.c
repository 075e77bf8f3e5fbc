/* Python-free FMI 2 co-simulation / model-exchange driver for valgrind (dlopen the FMU binary). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e; (void)n; (void)s; (void)c; (void)m;
}

#define SYM(name) name##TYPE *name = (name##TYPE *)dlsym(h, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
    void *h;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c[2], me;
    fmi2ValueReference vr[64];
    double val[64], y[64];
    int k, i, nin, nvars, nx;
    fmi2FMUstate st = NULL, st2 = NULL;
    size_t size;
    fmi2Byte *buf;
    fmi2EventInfo info;
    if (argc < 7) return 2;
    nin = atoi(argv[3]); nvars = atoi(argv[4]); nx = atoi(argv[5]);
    h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
    SYM(fmi2Instantiate) SYM(fmi2SetupExperiment) SYM(fmi2EnterInitializationMode)
    SYM(fmi2ExitInitializationMode) SYM(fmi2SetReal) SYM(fmi2GetReal) SYM(fmi2DoStep)
    SYM(fmi2SetRealInputDerivatives) SYM(fmi2GetFMUstate) SYM(fmi2SetFMUstate) SYM(fmi2FreeFMUstate)
    SYM(fmi2SerializedFMUstateSize) SYM(fmi2SerializeFMUstate) SYM(fmi2DeSerializeFMUstate)
    SYM(fmi2Terminate) SYM(fmi2FreeInstance) SYM(fmi2Reset) SYM(fmi2NewDiscreteStates)
    SYM(fmi2EnterContinuousTimeMode) SYM(fmi2SetContinuousStates) SYM(fmi2GetDerivatives)
    SYM(fmi2SetDebugLogging)
    for (i = 0; i < 2; i++) {
        c[i] = fmi2Instantiate("h", fmi2CoSimulation, argv[2], argv[6], &cb, fmi2False, fmi2True);
        if (!c[i]) return 3;
        fmi2SetDebugLogging(c[i], fmi2True, 0, NULL);
        fmi2SetupExperiment(c[i], fmi2False, 0.0, 0.0, fmi2False, 0.0);
        fmi2EnterInitializationMode(c[i]);
        fmi2ExitInitializationMode(c[i]);
    }
    if (fmi2DoStep(NULL, 0.0, 0.1, 1) != fmi2Error) return 4;
    if (fmi2DoStep(c[0], 0.0, -0.1, 1) != fmi2Error) return 4;
    if (fmi2GetReal(c[0], NULL, 3, val) != fmi2Error) return 4;
    if (fmi2Instantiate("x", fmi2CoSimulation, "{bad}", argv[6], &cb, 0, 0) != NULL) return 4;
    /* the Errors moved c[0] to the error state: only a reset brings it back */
    if (fmi2DoStep(c[0], 0.0, 0.1, 1) != fmi2Error) return 4;
    if (fmi2Reset(c[0]) != fmi2OK) return 4;
    fmi2SetupExperiment(c[0], fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c[0]);
    fmi2ExitInitializationMode(c[0]);
    for (i = 0; i < nin; i++) { vr[i] = 1 + i; val[i] = 0.5 * (i + 1); }
    for (k = 0; k < 200; k++) {
        for (i = 0; i < 2; i++) {
            fmi2SetReal(c[i], vr, nin, val);
            if (k % 3 == 0) fmi2SetRealInputDerivatives(c[i], vr, nin, (const fmi2Integer[]){1,1,1,1,1,1,1,1}, val);
            /* 50 distinct step sizes: exercises the LRU cache eviction */
            if (fmi2DoStep(c[i], k * 0.01, 0.001 * (1 + k % 50), fmi2True) != fmi2OK) return 5;
        }
        if (k == 100) {
            fmi2GetFMUstate(c[0], &st);
            fmi2SerializedFMUstateSize(c[0], st, &size);
            buf = (fmi2Byte *)malloc(size);
            fmi2SerializeFMUstate(c[0], st, buf, size);
            fmi2DeSerializeFMUstate(c[0], buf, size, &st2);
            buf[0] ^= 1;
            { fmi2FMUstate bad = NULL; if (fmi2DeSerializeFMUstate(c[0], buf, size, &bad) != fmi2Error || bad) return 6; }
            free(buf);
            /* the Error moved c[0] to the error state: stepping is refused until a reset */
            if (fmi2DoStep(c[0], k * 0.01, 0.001, fmi2True) != fmi2Error) return 6;
            if (fmi2Reset(c[0]) != fmi2OK) return 6;
            fmi2SetupExperiment(c[0], fmi2False, 0.0, 0.0, fmi2False, 0.0);
            fmi2EnterInitializationMode(c[0]);
            fmi2ExitInitializationMode(c[0]);
            if (fmi2SetFMUstate(c[0], st2) != fmi2OK) return 6;
        }
    }
    for (i = 0; i < nvars; i++) vr[i] = i;
    if (fmi2GetReal(c[0], vr, nvars, y) != fmi2OK) return 7;
    fmi2SetFMUstate(c[0], st2);
    fmi2GetFMUstate(c[0], &st);   /* reuse an existing state */
    fmi2FreeFMUstate(c[0], &st);
    fmi2FreeFMUstate(c[0], &st2);
    fmi2Reset(c[1]);
    for (i = 0; i < 2; i++) { fmi2Terminate(c[i]); fmi2FreeInstance(c[i]); }

    me = fmi2Instantiate("me", fmi2ModelExchange, argv[2], argv[6], &cb, fmi2False, fmi2False);
    if (!me) return 8;
    fmi2SetupExperiment(me, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(me);
    fmi2ExitInitializationMode(me);
    fmi2NewDiscreteStates(me, &info);
    fmi2EnterContinuousTimeMode(me);
    for (i = 0; i < nx && i < 64; i++) val[i] = 0.1 * i;
    fmi2SetContinuousStates(me, val, nx);
    fmi2GetDerivatives(me, y, nx);
    if (fmi2DoStep(me, 0.0, 0.1, 1) != fmi2Error) return 9;   /* CS call on an ME instance */
    fmi2Terminate(me);
    fmi2FreeInstance(me);
    }
    dlclose(h);
    printf("ok\n");
    return 0;
}
