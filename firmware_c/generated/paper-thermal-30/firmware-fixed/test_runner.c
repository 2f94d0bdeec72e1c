/*
 * test_runner.c - replays test_vectors.h through the generated fixed-point modules (host and PIL).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30_q` (formats from signal_ranges.json).
 *
 * Two checks per output: bit for bit against the integer model of codegen/fixed_point.py
 * (the operations are the same, so the results must be identical), and against the double
 * reference within the derived back-to-back bound (test_vectors.h). Also: every command
 * within its limit, zero output on an invalid input, the fault flags. Exit status 0 when
 * all pass, 1 otherwise. Build and run: make test.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fq_paper_thermal_30_q_controller.h"
#include "fq_paper_thermal_30_q_shunt.h"
#include "test_vectors.h"

typedef struct {
    unsigned long checked;
    unsigned long failed;
    double worst;       /* largest |got - reference| / bound */
} tally;

static int64_t abs64(int64_t x)
{
    return (x < 0) ? -x : x;
}

static void fail_line(tally *t, const char *what, uint32_t k, uint32_t j, int32_t got, int32_t expected)
{
    t->failed++;
    if (t->failed <= 10u) {
        printf("MISMATCH %s step %u [%u]: got %ld expected %ld\n", what, (unsigned)k, (unsigned)j,
               (long)got, (long)expected);
    }
}

/* bit-exact comparison with the integer model */
static void exact(tally *t, const char *what, uint32_t k, uint32_t j, int32_t got, int32_t expected)
{
    t->checked++;
    if (got != expected) {
        fail_line(t, what, k, j, got, expected);
    }
}

/* comparison with the double reference within the bound (LSB) */
static void bounded(tally *t, const char *what, uint32_t k, uint32_t j, int32_t got, int32_t ref, int32_t tol)
{
    const int64_t err = abs64((int64_t)got - (int64_t)ref);
    const double ratio = (tol > 0) ? ((double)err / (double)tol) : ((err > 0) ? 1.0e30 : 0.0);
    t->checked++;
    if (ratio > t->worst) {
        t->worst = ratio;
    }
    if (err > (int64_t)tol) {
        fail_line(t, what, k, j, got, ref);
    }
}

static void expect(tally *t, int ok, const char *what, uint32_t k)
{
    t->checked++;
    if (ok == 0) {
        t->failed++;
        if (t->failed <= 10u) {
            printf("FAIL %s at step %u\n", what, (unsigned)k);
        }
    }
}

static void run_controller(tally *t, fq_paper_thermal_30_q_state *s, uint32_t steps)
{
    fq_paper_thermal_30_q_inputs in;
    fq_paper_thermal_30_q_outputs out;
    fq_paper_thermal_30_q_outputs out2;
    fq_paper_thermal_30_q_state split;
    uint32_t k;
    uint32_t j;
    unsigned long saturated = 0u;

    memcpy(&split, s, sizeof split);
    for (k = 0u; k < steps; k++) {
        int sat = 0;
        for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_NY; j++) {
            in.y[j] = FQ_TV_I32(tv_y[k][j]);
        }
        in.valid = FQ_TV_U16(tv_valid[k]);
        fq_paper_thermal_30_q_step(s, &in, &out);
        /* the same sample through output + update on a twin state: identical bits */
        fq_paper_thermal_30_q_output(&split, &in, &out2);
        fq_paper_thermal_30_q_update(&split, &in, &out2);
        expect(t, (memcmp(out.u, out2.u, sizeof out.u) == 0) && (memcmp(out.volts, out2.volts, sizeof out.volts) == 0)
                  && (out.fault == out2.fault) && (memcmp(s->xp, split.xp, sizeof s->xp) == 0)
                  && (memcmp(s->yp, split.yp, sizeof s->yp) == 0) && (memcmp(s->up, split.up, sizeof s->up) == 0),
               "output + update == step (bit for bit)", k);
        for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_NU; j++) {
            exact(t, "u (model)", k, j, out.u[j], FQ_TV_I32(tv_u[k][j]));
            exact(t, "volts (model)", k, j, out.volts[j], FQ_TV_I32(tv_volts[k][j]));
            bounded(t, "u (reference)", k, j, out.u[j], FQ_TV_I32(tv_u_ref[k][j]), FQ_TV_I32(tv_u_ref_tol[j]));
            bounded(t, "volts (reference)", k, j, out.volts[j], FQ_TV_I32(tv_volts_ref[k][j]), FQ_TV_I32(tv_volts_ref_tol[j]));
            expect(t, (out.u[j] <= FQ_TV_I32(tv_u_max[j])) && (out.u[j] >= -FQ_TV_I32(tv_u_max[j])), "|u| <= u_max", k);
            if ((out.u[j] == FQ_TV_I32(tv_u_max[j])) || (out.u[j] == -FQ_TV_I32(tv_u_max[j]))) {
                sat = 1;
            }
            if ((FQ_TV_U16(tv_fault[k]) & FQ_PAPER_THERMAL_30_Q_FAULT_HALT) != 0u) {
                expect(t, (out.u[j] == 0) && (out.volts[j] == 0), "zero command on a fault", k);
            }
        }
        if (sat != 0) {
            saturated++;
        }
        expect(t, out.fault == FQ_TV_U16(tv_fault[k]), "controller fault word", k);
        expect(t, out.invalid == FQ_TV_U16(tv_input_fault[k]), "controller invalid-reading mask", k);
    }
    if (steps == TV_STEPS) {
        printf("controller: %u steps, %lu saturated (model: %u)\n", (unsigned)steps, saturated,
               (unsigned)TV_SATURATED_STEPS);
        expect(t, saturated == TV_SATURATED_STEPS, "number of saturated controller steps", steps);
    } else {
        printf("controller: first %u steps again after reset\n", (unsigned)steps);
    }
}

/* the schedule cases: status bits and the loaded gain (bit for bit) after set_schedule + update */
static void run_schedule(tally *t, fq_paper_thermal_30_q_state *s)
{
    fq_paper_thermal_30_q_inputs in;
    fq_paper_thermal_30_q_outputs out;
    uint32_t k;
    uint32_t j;
    memset(&in, 0, sizeof in);
    memset(&out, 0, sizeof out);
    for (k = 0u; k < TV_SCHED_CASES; k++) {
        const tv_sched_case *c = &tv_sched[k];
        const uint_least16_t status = FQ_TV_U16(c->status);
        fq_paper_thermal_30_q_reset(s);
        fq_paper_thermal_30_q_set_schedule(s, FQ_TV_I32(c->lambda), FQ_TV_U16(c->lambda_valid), FQ_TV_I32(c->temperature),
                               FQ_TV_U16(c->temperature_valid));
        fq_paper_thermal_30_q_update(s, &in, &out);
        exact(t, "schedule status bits", k, 0u, (int32_t)s->sched_status, (int32_t)status);
        for (j = 0u; j < (FQ_PAPER_THERMAL_30_Q_NU * FQ_PAPER_THERMAL_30_Q_NX); j++) {
            exact(t, "schedule NK", k, j, s->NK[j], FQ_TV_I32(c->NK[j]));
        }
        fq_paper_thermal_30_q_output(s, &in, &out);
        exact(t, "out.schedule", k, 0u, (int32_t)out.schedule, (int32_t)status);
        exact(t, "fault-word schedule bit", k, 0u, ((out.fault & FQ_PAPER_THERMAL_30_Q_STATUS_SCHEDULE) != 0u) ? 1 : 0,
              (status != 0u) ? 1 : 0);
    }
    printf("schedule: %u cases\n", (unsigned)TV_SCHED_CASES);
}

static void run_shunt(tally *t, fq_paper_thermal_30_q_shunt_state *s, uint32_t steps)
{
    fq_paper_thermal_30_q_shunt_inputs in;
    fq_paper_thermal_30_q_shunt_outputs out;
    uint32_t k;
    uint32_t j;
    unsigned long saturated = 0u;

    for (k = 0u; k < steps; k++) {
        int sat = 0;
        if (k == 0u) {
            fq_paper_thermal_30_q_shunt_set_schedule(s, 278528000, 1u, 47185920, 1u);
        }
        if (k == 120u) {
            fq_paper_thermal_30_q_shunt_set_schedule(s, 0, 0u, 0, 0u);
        }
        if (k == 200u) {
            fq_paper_thermal_30_q_shunt_set_schedule(s, 278528000, 1u, 47185920, 1u);
        }
        for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_SHUNT_N; j++) {
            in.v[j] = FQ_TV_I32(tv_v[k][j]);
        }
        in.valid = FQ_TV_U16(tv_shunt_valid[k]);
        fq_paper_thermal_30_q_shunt_step(s, &in, &out);
        for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_SHUNT_N; j++) {
            exact(t, "i (model)", k, j, out.i[j], FQ_TV_I32(tv_i[k][j]));
            bounded(t, "i (reference)", k, j, out.i[j], FQ_TV_I32(tv_i_ref[k][j]), FQ_TV_I32(tv_i_ref_tol[j]));
            expect(t, (out.i[j] <= FQ_TV_I32(tv_i_max[j])) && (out.i[j] >= -FQ_TV_I32(tv_i_max[j])), "|i| <= current limit", k);
            if ((out.i[j] == FQ_TV_I32(tv_i_max[j])) || (out.i[j] == -FQ_TV_I32(tv_i_max[j]))) {
                sat = 1;
            }
            if ((FQ_TV_U16(tv_shunt_input_fault[k]) & (1u << j)) != 0u) {
                expect(t, out.i[j] == 0, "zero current on an invalid voltage", k);
            }
        }
        if (sat != 0) {
            saturated++;
        }
        expect(t, out.fault == FQ_TV_U16(tv_shunt_fault[k]), "shunt fault word", k);
        expect(t, out.invalid == FQ_TV_U16(tv_shunt_input_fault[k]), "shunt invalid-voltage mask", k);
    }
    if (steps == TV_SHUNT_STEPS) {
        printf("shunt: %u steps, %lu limited (model: %u)\n", (unsigned)steps, saturated,
               (unsigned)TV_SHUNT_SATURATED_STEPS);
        expect(t, saturated == TV_SHUNT_SATURATED_STEPS, "number of current-limited shunt steps", steps);
    } else {
        printf("shunt: first %u steps again after reset\n", (unsigned)steps);
    }
}

int main(void)
{
    tally t = {0u, 0u, 0.0};
    fq_paper_thermal_30_q_state cs;
    fq_paper_thermal_30_q_shunt_state ss;
    fq_paper_thermal_30_q_init(&cs);
    exact(&t, "init: the robust set", 0u, 0u, (int32_t)cs.sched_status, (int32_t)FQ_PAPER_THERMAL_30_Q_SCHED_INPUT_INVALID);
    fq_paper_thermal_30_q_set_schedule(&cs, TV_SCHED_LAMBDA, 1u, TV_SCHED_T_K, 1u);
    fq_paper_thermal_30_q_reset(&cs);                  /* the test vectors' operating point from the first sample */
    fq_paper_thermal_30_q_shunt_init(&ss);
    run_controller(&t, &cs, TV_STEPS);
    run_shunt(&t, &ss, TV_SHUNT_STEPS);
    /* reset after the run (fault latched) and replay the beginning: same outputs, fault cleared */
    fq_paper_thermal_30_q_reset(&cs);
    fq_paper_thermal_30_q_shunt_reset(&ss);
    run_controller(&t, &cs, TV_RESET_STEPS);
    run_shunt(&t, &ss, TV_RESET_STEPS);
    run_schedule(&t, &cs);
    printf("fq_paper_thermal_30_q (fixed): %lu checks, %lu failed, worst |error| / tolerance = %.3g\n",
           t.checked, t.failed, t.worst);
    return (t.failed == 0u) ? EXIT_SUCCESS : EXIT_FAILURE;
}
