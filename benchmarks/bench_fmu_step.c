/* Native timing of fmi2DoStep (cached and new step sizes) against a hand-written x <- Phi x + Gamma u. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"
static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...) { (void)e; (void)n; (void)s; (void)c; (void)m; }
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char **argv) {
    void *h = dlopen(argv[1], RTLD_NOW);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    int nx = 12, nu = 6, i, j, k, r, N = 400000;
    double best;
    double Phi[144], G[72], x[12] = {0}, xn[12], u[6] = {1, 2, 3, 4, 5, 6}, t0, acc = 0;
    fmi2ValueReference vr[6] = {1, 2, 3, 4, 5, 6};
    if (!h) return 2;
    fmi2Component c = ((fmi2InstantiateTYPE *)dlsym(h, "fmi2Instantiate"))("b", fmi2CoSimulation, argv[2], argv[3], &cb, 0, 0);
    fmi2DoStepTYPE *step = (fmi2DoStepTYPE *)dlsym(h, "fmi2DoStep");
    ((fmi2SetupExperimentTYPE *)dlsym(h, "fmi2SetupExperiment"))(c, 0, 0, 0, 0, 0);
    ((fmi2EnterInitializationModeTYPE *)dlsym(h, "fmi2EnterInitializationMode"))(c);
    ((fmi2ExitInitializationModeTYPE *)dlsym(h, "fmi2ExitInitializationMode"))(c);
    ((fmi2SetRealTYPE *)dlsym(h, "fmi2SetReal"))(c, vr, 6, u);
    step(c, 0.0, 1e-4, 1);
    /* best of 7 repetitions: the machine is shared, the minimum is the code's own cost */
    for (r = 0, best = 1e30; r < 7; r++) {
        t0 = now(); for (k = 0; k < N; k++) step(c, 0.0, 1e-4, 1);
        if ((now() - t0) / N < best) best = (now() - t0) / N;
    }
    printf("cached %.3f\n", best * 1e9);
    for (r = 0, best = 1e30; r < 7; r++) {
        t0 = now(); for (k = 0; k < 5000; k++) step(c, 0.0, 1e-4 * (1.0 + 1e-6 * (k + 5000 * r)), 1);
        if ((now() - t0) / 5000 < best) best = (now() - t0) / 5000;
    }
    printf("new %.3f\n", best * 1e9);
    for (i = 0; i < 144; i++) Phi[i] = 1e-3 * (i % 7); for (i = 0; i < 72; i++) G[i] = 1e-4 * (i % 5);
    for (r = 0, best = 1e30; r < 7; r++) {
        t0 = now();
        for (k = 0; k < N; k++) {
            for (i = 0; i < nx; i++) { double s = 0; for (j = 0; j < nx; j++) s += Phi[i * nx + j] * x[j]; for (j = 0; j < nu; j++) s += G[i * nu + j] * u[j]; xn[i] = s; }
            for (i = 0; i < nx; i++) x[i] = xn[i];
            __asm__ volatile("" ::: "memory");
        }
        if ((now() - t0) / N < best) best = (now() - t0) / N;
    }
    for (i = 0; i < nx; i++) acc += x[i];
    printf("loop %.3f %g\n", best * 1e9, acc);
    return 0;
}
