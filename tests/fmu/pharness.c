/* FMI 2 co-simulation driver of a parametric FMU for valgrind: usage BINARY GUID RESOURCE_URI VR_M1 VR_OMEGA1.
   Tunable sets between steps (valid, then a refused one), a snapshot restored after the Error,
   serialisation round trip, reset; prints "ok". */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) {
    (void)e; (void)n; (void)s; (void)c; (void)m;
}

#define SYM(name) name##TYPE *name = (name##TYPE *)dlsym(h, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }
#define EXPECT(cond, code) do { if (!(cond)) { fprintf(stderr, "failed at line %d\n", __LINE__); return code; } } while (0)

int main(int argc, char **argv) {
    void *h;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    fmi2ValueReference vm, vo, vin[1] = {1};
    fmi2FMUstate st = NULL, st2 = NULL;
    double v, om[3], om2[3], u = 1.0;
    size_t size;
    fmi2Byte *buf;
    int k;
    if (argc < 6) return 2;
    vm = (fmi2ValueReference)atoi(argv[4]); vo = (fmi2ValueReference)atoi(argv[5]);
    h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
    SYM(fmi2Instantiate) SYM(fmi2SetupExperiment) SYM(fmi2EnterInitializationMode) SYM(fmi2ExitInitializationMode)
    SYM(fmi2SetReal) SYM(fmi2GetReal) SYM(fmi2DoStep) SYM(fmi2GetFMUstate) SYM(fmi2SetFMUstate) SYM(fmi2FreeFMUstate)
    SYM(fmi2SerializedFMUstateSize) SYM(fmi2SerializeFMUstate) SYM(fmi2DeSerializeFMUstate) SYM(fmi2Terminate)
    SYM(fmi2FreeInstance) SYM(fmi2Reset)
    c = fmi2Instantiate("p", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2True);
    EXPECT(c, 3);
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    v = 3.0;
    EXPECT(fmi2SetReal(c, &vm, 1, &v) == fmi2OK, 3);          /* deferred to the end of initialisation */
    EXPECT(fmi2EnterInitializationMode(c) == fmi2OK, 3);
    EXPECT(fmi2ExitInitializationMode(c) == fmi2OK, 3);
    for (k = 0; k < 50; k++) {
        fmi2SetReal(c, vin, 1, &u);
        EXPECT(fmi2DoStep(c, k * 0.01, 0.01, fmi2True) == fmi2OK, 4);
        if (k == 10) { v = 2.5; EXPECT(fmi2SetReal(c, &vm, 1, &v) == fmi2OK, 4); }   /* tunable, rebuilt now */
        if (k == 20) {
            EXPECT(fmi2GetFMUstate(c, &st) == fmi2OK, 5);
            EXPECT(fmi2GetReal(c, &vo, 1, om) == fmi2OK, 5);
            v = -1.0;
            EXPECT(fmi2SetReal(c, &vm, 1, &v) == fmi2Error, 5);  /* refused: Error state */
            EXPECT(fmi2DoStep(c, k * 0.01, 0.01, fmi2True) == fmi2Error, 5);
            EXPECT(fmi2SetFMUstate(c, st) == fmi2OK, 5);         /* allowed after an Error */
            EXPECT(fmi2GetReal(c, &vo, 1, om2) == fmi2OK && om2[0] == om[0], 5);
            EXPECT(fmi2SerializedFMUstateSize(c, st, &size) == fmi2OK, 6);
            buf = (fmi2Byte *)malloc(size);
            EXPECT(fmi2SerializeFMUstate(c, st, buf, size) == fmi2OK, 6);
            EXPECT(fmi2DeSerializeFMUstate(c, buf, size, &st2) == fmi2OK, 6);
            free(buf);
        }
    }
    EXPECT(fmi2Reset(c) == fmi2OK, 7);
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    fmi2ExitInitializationMode(c);
    EXPECT(fmi2SetFMUstate(c, st2) == fmi2OK, 7);                /* rebuilds the model of the state */
    EXPECT(fmi2GetReal(c, &vo, 1, om2) == fmi2OK && om2[0] == om[0], 7);
    EXPECT(fmi2DoStep(c, 0.2, 0.01, fmi2True) == fmi2OK, 7);
    fmi2FreeFMUstate(c, &st);
    fmi2FreeFMUstate(c, &st2);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    }
    dlclose(h);
    printf("ok\n");
    return 0;
}
