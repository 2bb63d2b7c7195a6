/* Times fmi2DoStep of an FMI 2.0 Co-Simulation FMU from C, without any Python in the loop.
 * usage: dostep_timer LIBRARY GUID STEP N [VR=VALUE ...]   prints: ns_per_dostep */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env; (void)status; (void)category;
    va_start(args, message);
    fprintf(stderr, "%s: ", name);
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOAD(T, NAME) T NAME = (T)dlsym(lib, #NAME); if (!NAME) { fprintf(stderr, "no %s\n", #NAME); return 1; }

int main(int argc, char **argv) {
    void *lib;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c;
    double h, t = 0.0;
    long n, k;
    int i;
    struct timespec t0, t1;
    if (argc < 5) { fprintf(stderr, "usage: %s LIBRARY GUID STEP N [VR=VALUE ...]\n", argv[0]); return 2; }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    LOAD(fmi2InstantiateTYPE *, fmi2Instantiate)
    LOAD(fmi2SetupExperimentTYPE *, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE *, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE *, fmi2ExitInitializationMode)
    LOAD(fmi2SetRealTYPE *, fmi2SetReal)
    LOAD(fmi2DoStepTYPE *, fmi2DoStep)
    LOAD(fmi2FreeInstanceTYPE *, fmi2FreeInstance)
    h = atof(argv[3]);
    n = atol(argv[4]);
    c = fmi2Instantiate("timer", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
    if (!c) return 1;
    fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    fmi2EnterInitializationMode(c);
    fmi2ExitInitializationMode(c);
    for (i = 5; i < argc; i++) {
        fmi2ValueReference vr = (fmi2ValueReference)atoi(argv[i]);
        char *eq = argv[i];
        double value;
        while (*eq && *eq != '=') eq++;
        value = atof(eq + 1);
        fmi2SetReal(c, &vr, 1, &value);
    }
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (k = 0; k < n; k++) {
        if (fmi2DoStep(c, t, h, fmi2True) != fmi2OK) { fprintf(stderr, "doStep failed at step %ld\n", k); return 1; }
        t = (k + 1) * h;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("%.1f\n", ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / n);
    fmi2FreeInstance(c);
    return 0;
}
