/*
 * fmu3_cycles.c - as fmu_cycles.c for an FMI 3.0 co-simulation unit (memory: the unit's own
 * calloc/free, checked by LeakSanitizer): 50 instantiate -> initialise -> step -> bad step ->
 * reset -> step -> terminate -> free cycles.
 *
 * usage: fmu3_cycles TOKEN PERIOD_S N_INPUTS FIRST_OUTPUT_VR N_REAL_OUTPUTS FIRST_INT32_VR N_INT32 [NAN]
 * (NAN = 0: no NaN reading mid-run, for the plant unit, which refuses a non-finite drive)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi3Functions.h"

static long errors_logged = 0;
static int inject_nan = 1;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env; (void)category; (void)message;
    if (status == fmi3Error) {
        errors_logged++;
    }
}

#define CHECK(call) do { if ((call) != fmi3OK) { fprintf(stderr, "failed: %s\n", #call); return 1; } } while (0)

static int run_steps(fmi3Instance c, double period, unsigned n_in, unsigned vr_out, unsigned n_out,
                     unsigned vr_int, unsigned n_int, int steps)
{
    fmi3ValueReference vr[16];
    fmi3Float64 x[16];
    fmi3Int32 z[4];
    fmi3Boolean event, term, early;
    fmi3Float64 last;
    unsigned j;
    int k;
    for (k = 0; k < steps; k++) {
        for (j = 0; j < n_in; j++) {
            vr[j] = j;
            x[j] = (inject_nan && k == steps / 2) ? NAN : 1e-4 * sin(0.1 * (double)(k + 1) * (double)(j + 1));
        }
        CHECK(fmi3SetFloat64(c, vr, n_in, x, n_in));
        for (j = 0; j < n_out; j++) {
            vr[j] = vr_out + j;
        }
        CHECK(fmi3GetFloat64(c, vr, n_out, x, n_out));
        for (j = 0; j < n_int; j++) {
            vr[j] = vr_int + j;
        }
        CHECK(fmi3GetInt32(c, vr, n_int, z, n_int));
        CHECK(fmi3DoStep(c, (double)k * period, period, fmi3True, &event, &term, &early, &last));
    }
    return 0;
}

static int initialise(fmi3Instance c)
{
    CHECK(fmi3EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0));
    CHECK(fmi3ExitInitializationMode(c));
    return 0;
}

int main(int argc, char **argv)
{
    double period;
    unsigned n_in, vr_out, n_out, vr_int, n_int;
    int cycle;
    fmi3Boolean event, term, early;
    fmi3Float64 last;
    if (argc != 8 && argc != 9) {
        fprintf(stderr, "usage: %s TOKEN PERIOD N_IN VR_OUT N_OUT VR_INT N_INT [NAN]\n", argv[0]);
        return 2;
    }
    period = atof(argv[2]);
    n_in = (unsigned)atoi(argv[3]); vr_out = (unsigned)atoi(argv[4]); n_out = (unsigned)atoi(argv[5]);
    vr_int = (unsigned)atoi(argv[6]); n_int = (unsigned)atoi(argv[7]);
    inject_nan = argc == 9 ? atoi(argv[8]) : 1;
    for (cycle = 0; cycle < 50; cycle++) {
        fmi3Instance c = fmi3InstantiateCoSimulation("cycles", argv[1], NULL, fmi3False, fmi3False, fmi3False,
                                                     fmi3False, NULL, 0, NULL, logger, NULL);
        if (c == NULL) {
            fprintf(stderr, "fmi3InstantiateCoSimulation failed\n");
            return 1;
        }
        if (initialise(c) != 0 || run_steps(c, period, n_in, vr_out, n_out, vr_int, n_int, 200) != 0) {
            return 1;
        }
        if (fmi3DoStep(c, 0.0, 2.5 * period, fmi3True, &event, &term, &early, &last) != fmi3Error) {
            fprintf(stderr, "a communication step of 2.5 periods was accepted\n");
            return 1;
        }
        CHECK(fmi3Reset(c));
        if (initialise(c) != 0 || run_steps(c, period, n_in, vr_out, n_out, vr_int, n_int, 20) != 0) {
            return 1;
        }
        CHECK(fmi3Terminate(c));
        fmi3FreeInstance(c);
    }
    printf("cycles 50 errors_logged %ld\n", errors_logged);
    return errors_logged == 50 ? 0 : 1;
}
