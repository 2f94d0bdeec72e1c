/*
 * test_runner.c - replays test_vectors.h through the generated modules (host test).
 *
 * case:              paper-dual
 * design.json:       sha256 be1ed172d710fb06189509d78ebb338f221adb8bf1bf06413c369ec46bc79271
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_dual_d_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_dual_d`.
 *
 * Exit status 0 when every output matches within the tolerance of test_vectors.h, every
 * command respects its limit, a fault gives exactly zero output, the fault words and invalid
 * masks match, and fq_paper_dual_d_output + fq_paper_dual_d_update equals fq_paper_dual_d_step bit for bit; 1 otherwise.
 * Build and run: make test.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fq_paper_dual_d_controller.h"
#include "fq_paper_dual_d_shunt.h"
#include "test_vectors.h"

typedef struct {
    unsigned long checked;
    unsigned long failed;
    double worst;       /* largest |got - expected| / tolerance */
} tally;

static double absd(double x)
{
    return (x < 0.0) ? -x : x;
}

/* a == b without -Wfloat-equal noise (exact comparison intended) */
static int same(double a, double b)
{
    return ((!(a < b)) && (!(a > b))) ? 1 : 0;
}

static void compare(tally *t, const char *what, uint32_t k, uint32_t j, fq_paper_dual_d_real got,
                    fq_paper_dual_d_real expected, fq_paper_dual_d_real atol)
{
    const double err = absd((double)got - (double)expected);
    const double tol = (double)tv_rtol * absd((double)expected) + (double)atol;
    const double ratio = (tol > 0.0) ? err / tol : ((err > 0.0) ? 1.0e30 : 0.0);
    t->checked++;
    if (ratio > t->worst) {
        t->worst = ratio;
    }
    if (!(err <= tol)) {
        t->failed++;
        if (t->failed <= 10u) {
            printf("MISMATCH %s step %u [%u]: got %.17g expected %.17g (|diff| %.3g > tol %.3g)\n",
                   what, (unsigned)k, (unsigned)j, (double)got, (double)expected, err, tol);
        }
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

static void run_controller(tally *t, fq_paper_dual_d_state *s, uint32_t steps)
{
    fq_paper_dual_d_inputs in;
    fq_paper_dual_d_outputs out;
    fq_paper_dual_d_outputs out2;
    fq_paper_dual_d_state split;
    uint32_t k;
    uint32_t j;
    unsigned long saturated = 0u;

    memcpy(&split, s, sizeof split);
    for (k = 0u; k < steps; k++) {
        int sat = 0;
        for (j = 0u; j < FQ_PAPER_DUAL_D_NY; j++) {
            in.y[j] = tv_y[k][j];
        }
        fq_paper_dual_d_step(s, &in, &out);
        /* the same sample through output + update on a twin state: identical bits */
        fq_paper_dual_d_output(&split, &in, &out2);
        fq_paper_dual_d_update(&split, &in, &out2);
        expect(t, (memcmp(out.u, out2.u, sizeof out.u) == 0) && (memcmp(out.volts, out2.volts, sizeof out.volts) == 0)
                  && (out.fault == out2.fault) && (memcmp(s->xp, split.xp, sizeof s->xp) == 0)
                  && (memcmp(s->yp, split.yp, sizeof s->yp) == 0) && (memcmp(s->up, split.up, sizeof s->up) == 0),
               "output + update == step (bit for bit)", k);
        for (j = 0u; j < FQ_PAPER_DUAL_D_NU; j++) {
            compare(t, "u", k, j, out.u[j], tv_u[k][j], tv_u_atol[j]);
            compare(t, "volts", k, j, out.volts[j], tv_volts[k][j], tv_volts_atol[j]);
            expect(t, (out.u[j] <= tv_u_max) && (out.u[j] >= -tv_u_max), "|u| <= u_max", k);
            if ((same((double)out.u[j], (double)tv_u_max) != 0) || (same((double)out.u[j], -(double)tv_u_max) != 0)) {
                sat = 1;
            }
            if ((tv_fault[k] & FQ_PAPER_DUAL_D_FAULT_MASK) != 0u) {
                expect(t, (same((double)out.u[j], 0.0) != 0) && (same((double)out.volts[j], 0.0) != 0),
                       "zero command on a fault", k);
            }
        }
        if (sat != 0) {
            saturated++;
        }
        expect(t, out.fault == tv_fault[k], "controller fault word", k);
        expect(t, out.invalid == tv_input_fault[k], "controller invalid-reading mask", k);
    }
    if (steps == TV_STEPS) {
        printf("controller: %u steps, %lu saturated (reference: %u)\n", (unsigned)steps, saturated,
               (unsigned)TV_SATURATED_STEPS);
        expect(t, saturated == TV_SATURATED_STEPS, "number of saturated controller steps", steps);
    } else {
        printf("controller: first %u steps again after reset\n", (unsigned)steps);
    }
}


/* the schedule cases: status bits and the loaded gain after set_schedule + update */
static void run_schedule(tally *t, fq_paper_dual_d_state *s)
{
    fq_paper_dual_d_inputs in;
    fq_paper_dual_d_outputs out;
    uint32_t k;
    uint32_t j;
    memset(&in, 0, sizeof in);
    memset(&out, 0, sizeof out);
    for (k = 0u; k < TV_SCHED_CASES; k++) {
        const tv_sched_case *c = &tv_sched[k];
        fq_paper_dual_d_reset(s);
        fq_paper_dual_d_set_schedule(s, c->lambda, c->lambda_valid, c->temperature_K, c->temperature_valid);
        expect(t, s->sched_pending != 0u, "set_schedule marks the inputs pending", k);
        fq_paper_dual_d_update(s, &in, &out);
        expect(t, s->sched_status == c->status, "schedule status bits", k);
        for (j = 0u; j < (FQ_PAPER_DUAL_D_NU * FQ_PAPER_DUAL_D_NX); j++) {
            compare(t, "schedule K", k, j, s->K[j / FQ_PAPER_DUAL_D_NX][j % FQ_PAPER_DUAL_D_NX], c->K[j], tv_sched_tol);
        }
        fq_paper_dual_d_output(s, &in, &out);
        expect(t, out.schedule == c->status, "out.schedule", k);
        expect(t, ((out.fault & FQ_PAPER_DUAL_D_STATUS_SCHEDULE) != 0u) == (c->status != 0u), "fault-word schedule bit", k);
    }
    printf("schedule: %u cases\n", (unsigned)TV_SCHED_CASES);
}

static void run_shunt(tally *t, fq_paper_dual_d_shunt_state *s, uint32_t steps)
{
    fq_paper_dual_d_shunt_inputs in;
    fq_paper_dual_d_shunt_outputs out;
    uint32_t k;
    uint32_t j;
    unsigned long saturated = 0u;

    for (k = 0u; k < steps; k++) {
        int sat = 0;
        if (k == 0u) {
            fq_paper_dual_d_shunt_set_schedule(s, 2.1250000000000000e+02, 1u, 1.8709693308239173e+00, 1u);
        }
        if (k == 120u) {
            fq_paper_dual_d_shunt_set_schedule(s, 0.0000000000000000e+00, 0u, 0.0000000000000000e+00, 0u);
        }
        if (k == 200u) {
            fq_paper_dual_d_shunt_set_schedule(s, 2.1250000000000000e+02, 1u, 1.8709693308239173e+00, 1u);
        }
        for (j = 0u; j < FQ_PAPER_DUAL_D_SHUNT_N; j++) {
            in.v[j] = tv_v[k][j];
        }
        fq_paper_dual_d_shunt_step(s, &in, &out);
        for (j = 0u; j < FQ_PAPER_DUAL_D_SHUNT_N; j++) {
            compare(t, "i", k, j, out.i[j], tv_i[k][j], tv_i_atol[j]);
            expect(t, (out.i[j] <= tv_i_max[j]) && (out.i[j] >= -tv_i_max[j]), "|i| <= current limit", k);
            if ((same((double)out.i[j], (double)tv_i_max[j]) != 0) || (same((double)out.i[j], -(double)tv_i_max[j]) != 0)) {
                sat = 1;
            }
            if ((tv_shunt_input_fault[k] & (1u << j)) != 0u) {
                expect(t, same((double)out.i[j], 0.0), "zero current on an invalid voltage", k);
            }
        }
        if (sat != 0) {
            saturated++;
        }
        expect(t, out.fault == tv_shunt_fault[k], "shunt fault word", k);
        expect(t, out.invalid == tv_shunt_input_fault[k], "shunt invalid-voltage mask", k);
    }
    if (steps == TV_SHUNT_STEPS) {
        printf("shunt: %u steps, %lu limited (reference: %u)\n", (unsigned)steps, saturated,
               (unsigned)TV_SHUNT_SATURATED_STEPS);
        expect(t, saturated == TV_SHUNT_SATURATED_STEPS, "number of current-limited shunt steps", steps);
    } else {
        printf("shunt: first %u steps again after reset\n", (unsigned)steps);
    }
}

int main(void)
{
    tally t = {0u, 0u, 0.0};
    fq_paper_dual_d_state cs;
    fq_paper_dual_d_shunt_state ss;
    fq_paper_dual_d_init(&cs);
    expect(&t, cs.sched_status == FQ_PAPER_DUAL_D_SCHED_INPUT_INVALID, "init: the robust set", 0u);
    fq_paper_dual_d_set_schedule(&cs, TV_SCHED_LAMBDA, 1u, TV_SCHED_T_K, 1u);
    fq_paper_dual_d_reset(&cs);                  /* the test vectors' operating point from the first sample */
    fq_paper_dual_d_shunt_init(&ss);
    run_controller(&t, &cs, TV_STEPS);
    run_shunt(&t, &ss, TV_SHUNT_STEPS);
    /* reset after the run (fault latched) and replay the beginning: same outputs, fault cleared */
    fq_paper_dual_d_reset(&cs);
    fq_paper_dual_d_shunt_reset(&ss);
    run_controller(&t, &cs, TV_RESET_STEPS);
    run_shunt(&t, &ss, TV_RESET_STEPS);
    run_schedule(&t, &cs);
    printf("fq_paper_dual_d (double): %lu checks, %lu failed, worst |error| / tolerance = %.3g\n",
           t.checked, t.failed, t.worst);
    return (t.failed == 0u) ? EXIT_SUCCESS : EXIT_FAILURE;
}
