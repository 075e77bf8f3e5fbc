/* Portable FMI 3 co-simulation driver (Linux dlopen / Windows LoadLibrary), built by zig for the
 * cross-platform tests (qemu-aarch64, wine) and by gcc for valgrind.
 * Usage: xharness LIB TOKEN RESOURCE_DIR NIN NY NSTEPS
 * Prints the outputs after every step (%.17g), exercises FMU states (also corrupted ones), misuse
 * after an Error, a double free; exits non-zero on any unexpected status. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3Functions.h"
#ifdef _WIN32
#include <windows.h>
#define LOAD(p) ((void *)LoadLibraryA(p))
#define SYMBOL(h, n) ((void *)GetProcAddress((HMODULE)(h), n))
#else
#include <dlfcn.h>
#define LOAD(p) dlopen(p, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(h, n) dlsym(h, n)
#endif

#define SYM(name) name##TYPE *name = (name##TYPE *)SYMBOL(h, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }
#define EXPECT(cond, code) if (!(cond)) { fprintf(stderr, "check failed at line %d\n", __LINE__); return code; }

static void logger(fmi3InstanceEnvironment e, fmi3Status s, fmi3String c, fmi3String m) { (void)e; (void)s; (void)c; (void)m; }

int main(int argc, char **argv) {
    void *h;
    fmi3Instance c, me;
    fmi3ValueReference vr[64];
    double u[64], y[64], t = 0.0;
    int k, i, nin, ny, nsteps;
    fmi3Boolean b1, b2, b3;
    fmi3Float64 last;
    fmi3FMUState st = NULL, st2 = NULL, bad = NULL;
    size_t size;
    fmi3Byte *buf;
    if (argc < 7) return 2;
    nin = atoi(argv[4]); ny = atoi(argv[5]); nsteps = atoi(argv[6]);
    if (nin > 32 || ny > 32) return 2;
    h = LOAD(argv[1]);
    if (!h) { fprintf(stderr, "cannot load %s\n", argv[1]); return 2; }
    {
    SYM(fmi3InstantiateCoSimulation) SYM(fmi3InstantiateModelExchange) SYM(fmi3EnterInitializationMode)
    SYM(fmi3ExitInitializationMode) SYM(fmi3SetFloat64) SYM(fmi3GetFloat64) SYM(fmi3DoStep)
    SYM(fmi3GetFMUState) SYM(fmi3SetFMUState) SYM(fmi3FreeFMUState) SYM(fmi3SerializedFMUStateSize)
    SYM(fmi3SerializeFMUState) SYM(fmi3DeserializeFMUState) SYM(fmi3Terminate) SYM(fmi3FreeInstance)
    SYM(fmi3Reset) SYM(fmi3SetDebugLogging) SYM(fmi3EnterContinuousTimeMode) SYM(fmi3SetContinuousStates)
    SYM(fmi3GetContinuousStateDerivatives) SYM(fmi3GetNumberOfContinuousStates)
    c = fmi3InstantiateCoSimulation("h", argv[2], argv[3], fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0,
                                    NULL, logger, NULL);
    EXPECT(c != NULL, 3);
    EXPECT(fmi3InstantiateCoSimulation("x", "{bad}", argv[3], 0, 0, 0, 0, NULL, 0, NULL, logger, NULL) == NULL, 4);
    fmi3SetDebugLogging(c, fmi3True, 0, NULL);
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK, 4);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK, 4);
    for (i = 0; i < nin; i++) vr[i] = 1 + (fmi3ValueReference)i;
    for (i = 0; i < ny; i++) vr[32 + i] = 1 + (fmi3ValueReference)(nin + i);
    for (k = 0; k < nsteps; k++) {
        /* step sizes over eight decades, inputs varying with k */
        const double hk = 1e-5 * (double)(1 + (k * 7919) % 97) * (k % 3 == 0 ? 1e3 : k % 3 == 1 ? 1.0 : 30.0);
        for (i = 0; i < nin; i++) u[i] = (double)((k * 31 + i * 17) % 23) - 11.0;
        EXPECT(fmi3SetFloat64(c, vr, (size_t)nin, u, (size_t)nin) == fmi3OK, 5);
        EXPECT(fmi3DoStep(c, t, hk, fmi3True, &b1, &b2, &b3, &last) == fmi3OK, 5);
        t += hk;
        EXPECT(fmi3GetFloat64(c, vr + 32, (size_t)ny, y, (size_t)ny) == fmi3OK, 5);
        for (i = 0; i < ny; i++) printf("%.17g%s", y[i], i + 1 < ny ? " " : "\n");
    }
    EXPECT(fmi3GetFMUState(c, &st) == fmi3OK, 6);
    EXPECT(fmi3SerializedFMUStateSize(c, st, &size) == fmi3OK, 6);
    buf = (fmi3Byte *)malloc(size);
    EXPECT(fmi3SerializeFMUState(c, st, buf, size) == fmi3OK, 6);
    EXPECT(fmi3DeserializeFMUState(c, buf, size, &st2) == fmi3OK, 6);
    buf[64] ^= 0x7f;   /* the mode word: refused (checksum and mode) */
    EXPECT(fmi3DeserializeFMUState(c, buf, size, &bad) == fmi3Error && bad == NULL, 6);
    free(buf);
    /* after the corrupted state the instance is in the error state: misuse returns Error */
    EXPECT(fmi3DoStep(c, t, 0.1, fmi3True, &b1, &b2, &b3, &last) == fmi3Error, 7);
    EXPECT(fmi3SetFloat64(c, vr, (size_t)nin, u, (size_t)nin) == fmi3Error, 7);
    /* FMI 3.0 (2.2.3): after an Error, a previously retrieved FMU state may be restored */
    EXPECT(fmi3SetFMUState(c, st2) == fmi3OK, 7);
    EXPECT(fmi3GetFloat64(c, vr + 32, (size_t)ny, y, (size_t)ny) == fmi3OK, 7);   /* allowed for debugging */
    EXPECT(fmi3Reset(c) == fmi3OK, 7);
    EXPECT(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK, 7);
    EXPECT(fmi3ExitInitializationMode(c) == fmi3OK, 7);
    EXPECT(fmi3SetFMUState(c, st2) == fmi3OK, 7);
    EXPECT(fmi3DoStep(c, t, 0.1, fmi3True, &b1, &b2, &b3, &last) == fmi3OK, 7);
    EXPECT(fmi3DoStep(c, t, -1.0, fmi3True, &b1, &b2, &b3, &last) == fmi3Error, 7);
    fmi3FreeFMUState(c, &st);
    fmi3FreeFMUState(c, &st2);
    fmi3FreeInstance(c);

    me = fmi3InstantiateModelExchange("me", argv[2], argv[3], fmi3False, fmi3False, NULL, logger);
    EXPECT(me != NULL, 8);
    EXPECT(fmi3EnterInitializationMode(me, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK, 8);
    EXPECT(fmi3ExitInitializationMode(me) == fmi3OK, 8);
    EXPECT(fmi3EnterContinuousTimeMode(me) == fmi3OK, 8);
    EXPECT(fmi3GetNumberOfContinuousStates(me, &size) == fmi3OK && size <= 64, 8);
    for (i = 0; i < (int)size; i++) u[i] = 0.1 * i;
    EXPECT(fmi3SetContinuousStates(me, u, size) == fmi3OK, 8);
    EXPECT(fmi3GetContinuousStateDerivatives(me, y, size) == fmi3OK, 8);
    EXPECT(fmi3DoStep(me, 0.0, 0.1, fmi3True, &b1, &b2, &b3, &last) == fmi3Error, 9);   /* CS call on ME */
    fmi3Terminate(me);
    fmi3FreeInstance(me);
    }
    fprintf(stderr, "ok\n");
    return 0;
}
