/*
 * cortex_m4_isr.c - interrupt-driven integration of the generated firmware on a Cortex-M4F
 * (example; compiled by tests/test_codegen.py::test_interrupt_example_cross_compiles).
 *
 * Two timer interrupts drive the two laws of the paper-dual case (fixed point, prefix
 * fq_paper_dual_q; the same code works for any prefix through the FW() macro):
 *   - CTL_IRQHandler, 10 kHz (FQ_PAPER_DUAL_Q_SAMPLE_PERIOD_S): read the two displacement ADC
 *     channels, scale them to the Q formats of the header, FW(output), write the two patch
 *     DACs, then hand the controller the operating point when the air-data computer has sent
 *     a new one, and FW(update) (the prediction and, after a new operating point, the gain
 *     schedule's table load) before returning;
 *   - SHUNT_IRQHandler, 20 kHz (FQ_PAPER_DUAL_Q_SHUNT_SAMPLE_PERIOD_S): read the two patch
 *     voltages, FW(shunt_step), write the two current-source DACs.
 * Give the shunt interrupt the higher priority (it is the faster and the shorter one); the
 * controller's update then runs pre-emptible and only FW(output) sits between the sample and
 * the command.
 *
 * Scheduling inputs (the gain-scheduled law, issue 26): the air-data computer (or the tunnel's
 * controller) sends the operating point at its own rate (here: registers AIRDATA_*, a new value
 * flagged in AIRDATA_STATUS bit 2) as the header's scheduling inputs: lambda, the non-dimensional
 * dynamic pressure (lambda = 2 q a^3 / (beta D110), from the dynamic pressure q in Pa: see the
 * header), as round(lambda * 2^FQ_PAPER_DUAL_Q_SCHED_LAMBDA_FRAC), and the panel temperature
 * amplitude T (K) as round(T * 2^FQ_PAPER_DUAL_Q_SCHED_T_FRAC), each with its validity bit
 * (AIRDATA_STATUS bits 0 and 1: a failed probe clears it). The ISR calls FW(set_schedule) only
 * when a new value came (it only stores it); the following FW(update) blends the grid tables
 * (the one long update; FW(output) keeps its multiply-adds), and the output of the next sample
 * uses them. Before the first sample fq_example_init sets the operating point and calls FW(reset)
 * so that sample 0 already runs on its tables (without an operating point, or with a cleared
 * validity bit, the firmware runs the most robust gain set and reports it in out.schedule and the
 * fault word's FQ_PAPER_DUAL_Q_STATUS_SCHEDULE bit: status, the law runs on). Outside the grid
 * (FQ_PAPER_DUAL_Q_SCHED_LAMBDA_MIN .. _MAX, FQ_PAPER_DUAL_Q_SCHED_T_MIN_K .. _MAX_K) an input
 * is clipped to the grid's edge, never extrapolated, and flagged in out.schedule.
 *
 * Overruns: each handler counts a period it did not finish in time (its timer's update flag
 * set again before it returned) in ctl_overruns / shunt_overruns; a non-zero count means the
 * clock is too slow or the priorities are wrong. The fault word of every step is kept in
 * ctl_fault / shunt_fault for the application's supervisor (non-zero: see the header).
 *
 * FPU context: the fixed-point firmware uses no floating point, so these handlers never touch
 * the FPU and lazy stacking (FPU->FPCCR LSPEN, the reset default) costs nothing. With the
 * float firmware (--type float) both handlers use the FPU: keep lazy stacking enabled
 * (ASPEN and LSPEN set) so that an interrupted FPU context is saved automatically, and budget
 * the 17 extra stacked words (S0-S15, FPSCR) on every pre-emption. Do not build with
 * -ffast-math (the firmware refuses it).
 *
 * FQ_EXAMPLE_QEMU: a PIL build for QEMU's mps2-an386 (harness/pil/qemu_support startup): SysTick
 * fires at 10 kHz and its handler runs CTL_IRQHandler with the firmware's test vectors as the
 * "ADC" (raw codes and valid flags) and checks every command, voltage and fault word against the
 * expected one; the "air-data computer" sends the vectors' operating point (TV_SCHED_LAMBDA,
 * TV_SCHED_T_K, both valid) before the first sample and again every AIRDATA_PERIOD samples (each
 * time a table load in the update: the same point, so the same tables); main waits for all the
 * samples and exits with the result (tests/test_pil.py runs it).
 *
 * The peripherals are placeholders (ADC/DAC data registers and timer status at made-up
 * addresses): map them to the board's. Conversion: a 16-bit ADC code c in [-32768, 32767]
 * reading +-full_scale becomes raw = c * 2^(FRAC - 15) * full_scale (a shift when full_scale
 * is a power of two); the example assumes the ADC front end is scaled to the format's full
 * scale (+-2^(31 - FRAC)), so raw = c << 16.
 */
#include <stdint.h>
#include "controller.h"
#include "shunt.h"

#define FW(name) fq_paper_dual_q_##name
#define FWM(name) FQ_PAPER_DUAL_Q_##name

#ifdef FQ_EXAMPLE_QEMU
#include <stdio.h>
#include "test_vectors.h"
static volatile uint32_t sim_adc[16];
static volatile uint32_t sim_dac[16];
static volatile uint32_t sim_sr[4];
#define ADC_CTL_DATA(i) sim_adc[(i)]
#define ADC_CTL_STATUS sim_adc[8]
#define ADC_SHUNT_DATA(j) sim_adc[9u + (j)]
#define ADC_SHUNT_STATUS sim_adc[15]
#define DAC_PATCH(i) sim_dac[(i)]
#define DAC_CURRENT(j) sim_dac[8u + (j)]
#define TIM_CTL_SR sim_sr[0]
#define TIM_SHUNT_SR sim_sr[1]
static volatile uint32_t sim_air[3];
#define AIRDATA_LAMBDA sim_air[0]
#define AIRDATA_T sim_air[1]
#define AIRDATA_STATUS sim_air[2]
#define AIRDATA_PERIOD 100u                              /* samples between air-data messages */
#else
/* placeholder peripherals (volatile: every access is a bus access) */
#define REG32(addr) (*(volatile uint32_t *)(addr))
#define ADC_CTL_DATA(i) REG32(0x40012040u + 4u * (uint32_t)(i))   /* sensor i, signed 16-bit code */
#define ADC_CTL_STATUS REG32(0x40012000u)                          /* bit i: conversion i valid */
#define ADC_SHUNT_DATA(j) REG32(0x40012140u + 4u * (uint32_t)(j))
#define ADC_SHUNT_STATUS REG32(0x40012100u)
#define DAC_PATCH(i) REG32(0x40007408u + 4u * (uint32_t)(i))       /* amplifier input, signed code */
#define DAC_CURRENT(j) REG32(0x40007508u + 4u * (uint32_t)(j))     /* current source, signed code */
#define TIM_CTL_SR REG32(0x40000010u)                              /* bit 0: update (period) flag */
#define TIM_SHUNT_SR REG32(0x40000410u)
#define AIRDATA_LAMBDA REG32(0x40013000u)   /* lambda, Q FQ_PAPER_DUAL_Q_SCHED_LAMBDA_FRAC (signed) */
#define AIRDATA_T REG32(0x40013004u)        /* temperature amplitude K, Q FQ_PAPER_DUAL_Q_SCHED_T_FRAC */
#define AIRDATA_STATUS REG32(0x40013008u)   /* bit 0: lambda valid, 1: T valid, 2: new (cleared on read) */
#endif
#define AIRDATA_LAMBDA_VALID 1u
#define AIRDATA_T_VALID 2u
#define AIRDATA_NEW 4u

static FW(state) ctl_state;
static FW(inputs) ctl_in;
static FW(outputs) ctl_out;
static FW(shunt_state) shunt_state;
static FW(shunt_inputs) shunt_in;
static FW(shunt_outputs) shunt_out;

volatile uint32_t ctl_overruns;
volatile uint32_t shunt_overruns;
volatile uint_least16_t ctl_fault;
volatile uint_least16_t shunt_fault;
volatile uint32_t ctl_operating_points;             /* operating points handed to the controller */

/* signed 16-bit ADC code (low half-word) -> a Q reading at the format's full scale */
static int32_t adc_to_q(uint32_t word)
{
#ifdef FQ_EXAMPLE_QEMU
    return (int32_t)word;                               /* the test vectors are raw Q codes already */
#else
    const int32_t code = (int32_t)(int16_t)(uint16_t)(word & 0xFFFFu);
    return code * 65536;
#endif
}

/* a Q value at the format's full scale -> a signed 16-bit DAC code (rounded toward zero) */
static uint32_t q_to_dac(int32_t q)
{
    return (uint32_t)(uint16_t)(int16_t)(q / 65536);
}

/* the air-data computer's operating point, if a new one came: stored by FW(set_schedule), loaded
   by the next FW(update) (or FW(reset)) */
static void take_operating_point(void)
{
    const uint32_t status = AIRDATA_STATUS;
    if ((status & AIRDATA_NEW) != 0u) {
        FW(set_schedule)(&ctl_state, (FW(q))AIRDATA_LAMBDA, status & AIRDATA_LAMBDA_VALID,
                         (FW(q))AIRDATA_T, status & AIRDATA_T_VALID);
        ctl_operating_points++;
    }
}

void fq_example_init(void)
{
    ctl_operating_points = 0u;
    FW(init)(&ctl_state);                             /* no operating point yet: the robust set */
    take_operating_point();
    FW(reset)(&ctl_state);                            /* sample 0 on the operating point's tables */
    FW(shunt_init)(&shunt_state);
    ctl_overruns = 0u;
    shunt_overruns = 0u;
}

void CTL_IRQHandler(void)
{
    uint32_t i;
    TIM_CTL_SR = 0u;                                    /* acknowledge this period */
    for (i = 0u; i < FWM(NY); i++) {
        ctl_in.y[i] = adc_to_q(ADC_CTL_DATA(i));
    }
    ctl_in.valid = (uint_least16_t)(ADC_CTL_STATUS & ((1u << FWM(NY)) - 1u));
    FW(output)(&ctl_state, &ctl_in, &ctl_out);        /* sample -> command: the short half */
    for (i = 0u; i < FWM(NU); i++) {
        DAC_PATCH(i) = q_to_dac(ctl_out.volts[i]);
    }
    take_operating_point();                           /* used from the next sample's output */
    FW(update)(&ctl_state, &ctl_in, &ctl_out);        /* prediction for the next sample */
    ctl_fault = ctl_out.fault;
    if ((TIM_CTL_SR & 1u) != 0u) {                     /* the next period began before we ended */
        ctl_overruns++;
    }
}

void SHUNT_IRQHandler(void)
{
    uint32_t j;
    TIM_SHUNT_SR = 0u;
    for (j = 0u; j < FWM(SHUNT_N); j++) {
        shunt_in.v[j] = adc_to_q(ADC_SHUNT_DATA(j));
    }
    shunt_in.valid = (uint_least16_t)(ADC_SHUNT_STATUS & ((1u << FWM(SHUNT_N)) - 1u));
    FW(shunt_step)(&shunt_state, &shunt_in, &shunt_out);
    for (j = 0u; j < FWM(SHUNT_N); j++) {
        DAC_CURRENT(j) = q_to_dac(shunt_out.i[j]);
    }
    shunt_fault = shunt_out.fault;
    if ((TIM_SHUNT_SR & 1u) != 0u) {
        shunt_overruns++;
    }
}

#ifdef FQ_EXAMPLE_QEMU
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYSCLK_HZ 25000000u                              /* mps2-an386 */

static volatile uint32_t sample;
static volatile uint32_t mismatches;

/* the "air-data computer": the test vectors' operating point, both inputs valid */
static void send_operating_point(void)
{
    AIRDATA_LAMBDA = (uint32_t)TV_SCHED_LAMBDA;
    AIRDATA_T = (uint32_t)TV_SCHED_T_K;
    AIRDATA_STATUS = AIRDATA_LAMBDA_VALID | AIRDATA_T_VALID | AIRDATA_NEW;
}

void SysTick_Handler(void)
{
    uint32_t i;
    const uint32_t k = sample;
    if (k >= TV_STEPS) {
        return;
    }
    for (i = 0u; i < FWM(NY); i++) {
        sim_adc[i] = (uint32_t)tv_y[k][i];
    }
    sim_adc[8] = tv_valid[k];
    if ((k % AIRDATA_PERIOD) == (AIRDATA_PERIOD - 1u)) {
        send_operating_point();
    }
    CTL_IRQHandler();
    AIRDATA_STATUS &= ~AIRDATA_NEW;                    /* read by the ISR */
    for (i = 0u; i < FWM(NU); i++) {
        if ((ctl_out.u[i] != tv_u[k][i]) || (ctl_out.volts[i] != tv_volts[k][i])) {
            mismatches++;
        }
    }
    if (ctl_out.fault != tv_fault[k]) {
        mismatches++;
    }
    sample = k + 1u;
}

int main(void)
{
    sample = 0u;
    mismatches = 0u;
    send_operating_point();
    fq_example_init();
    AIRDATA_STATUS &= ~AIRDATA_NEW;
    SYST_RVR = (SYSCLK_HZ / 10000u) - 1u;               /* 10 kHz */
    SYST_CVR = 0u;
    SYST_CSR = 7u;                                      /* processor clock, interrupt, enable */
    while (sample < TV_STEPS) {
        __asm__ volatile ("wfi");
    }
    SYST_CSR = 0u;
    printf("isr example: %u samples by SysTick, %u mismatches, %u overruns, %u operating points taken, "
           "schedule status %u\n", (unsigned)sample, (unsigned)mismatches, (unsigned)ctl_overruns,
           (unsigned)ctl_operating_points, (unsigned)ctl_out.schedule);
    return (mismatches == 0u) ? 0 : 1;
}
#endif
