/*
 * fmu_cycles.c - repeated instantiate -> initialise -> step -> reset -> step -> terminate -> free
 * cycles of one FMI 2.0 co-simulation unit, compiled together with the unit's sources/ (run
 * under ASan/UBSan by tests/test_fmu.py). Every allocation goes through the callbacks below,
 * which count live blocks: the run fails unless the count returns to zero.
 *
 * usage: fmu_cycles GUID PERIOD_S N_INPUTS FIRST_OUTPUT_VR N_REAL_OUTPUTS FIRST_INTEGER_VR N_INTEGER [NAN]
 * (NAN = 0: no non-finite reading mid-run, for the plant unit)
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

static long live_blocks = 0;
static long errors_logged = 0;
static int inject_nan = 1;

static void *counted_alloc(size_t n, size_t size)
{
    void *p = calloc(n, size);
    if (p != NULL) {
        live_blocks++;
    }
    return p;
}

static void counted_free(void *p)
{
    if (p != NULL) {
        live_blocks--;
    }
    free(p);
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)category; (void)message;
    if (status == fmi2Error) {
        errors_logged++;
    }
}

#define CHECK(call) do { if ((call) != fmi2OK) { fprintf(stderr, "failed: %s\n", #call); return 1; } } while (0)

static int run_steps(fmi2Component c, double period, unsigned n_in, unsigned vr_out, unsigned n_out,
                     unsigned vr_int, unsigned n_int, int steps)
{
    fmi2ValueReference vr[16];
    fmi2Real x[16];
    fmi2Integer z[4];
    unsigned j;
    int k;
    for (k = 0; k < steps; k++) {
        for (j = 0; j < n_in; j++) {
            vr[j] = j;
            x[j] = (inject_nan && k == steps / 2) ? NAN : 1e-4 * sin(0.1 * (double)(k + 1) * (double)(j + 1));
        }
        CHECK(fmi2SetReal(c, vr, n_in, x));
        for (j = 0; j < n_out; j++) {
            vr[j] = vr_out + j;
        }
        CHECK(fmi2GetReal(c, vr, n_out, x));
        for (j = 0; j < n_int; j++) {
            vr[j] = vr_int + j;
        }
        CHECK(fmi2GetInteger(c, vr, n_int, z));
        CHECK(fmi2DoStep(c, (double)k * period, period, fmi2True));
    }
    return 0;
}

int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = {logger, counted_alloc, counted_free, NULL, NULL};
    double period;
    unsigned n_in, vr_out, n_out, vr_int, n_int;
    int cycle;
    if (argc != 8 && argc != 9) {
        fprintf(stderr, "usage: %s GUID PERIOD N_IN VR_OUT N_OUT VR_INT N_INT\n", argv[0]);
        return 2;
    }
    period = atof(argv[2]);
    n_in = (unsigned)atoi(argv[3]); vr_out = (unsigned)atoi(argv[4]); n_out = (unsigned)atoi(argv[5]);
    vr_int = (unsigned)atoi(argv[6]); n_int = (unsigned)atoi(argv[7]);
    inject_nan = argc == 9 ? atoi(argv[8]) : 1;
    for (cycle = 0; cycle < 50; cycle++) {
        fmi2Component c = fmi2Instantiate("cycles", fmi2CoSimulation, argv[1], "", &cb, fmi2False, fmi2False);
        if (c == NULL) {
            fprintf(stderr, "fmi2Instantiate failed\n");
            return 1;
        }
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(c));
        CHECK(fmi2ExitInitializationMode(c));
        if (run_steps(c, period, n_in, vr_out, n_out, vr_int, n_int, 200) != 0) {
            return 1;
        }
        if (fmi2DoStep(c, 0.0, 2.5 * period, fmi2True) != fmi2Error) {
            fprintf(stderr, "a communication step of 2.5 periods was accepted\n");
            return 1;
        }
        CHECK(fmi2Reset(c));
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmi2EnterInitializationMode(c));
        CHECK(fmi2ExitInitializationMode(c));
        if (run_steps(c, period, n_in, vr_out, n_out, vr_int, n_int, 20) != 0) {
            return 1;
        }
        CHECK(fmi2Terminate(c));
        fmi2FreeInstance(c);
    }
    printf("cycles 50 live_blocks %ld errors_logged %ld\n", live_blocks, errors_logged);
    return live_blocks == 0 && errors_logged == 50 ? 0 : 1;
}
