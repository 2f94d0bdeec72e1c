/*
 * cortex_m4_isr.c - interrupt-driven integration of the generated firmware on a Cortex-M4F
 * (example; compiled by tests/test_codegen.py::test_interrupt_example_cross_compiles).
 *
 * Two timer interrupts drive the two laws of the paper-dual case (fixed point, prefix
 * fq_paper_dual_q; the same code works for any prefix through the FW() macro):
 *   - CTL_IRQHandler, 10 kHz (FQ_PAPER_DUAL_Q_SAMPLE_PERIOD_S): read the two displacement ADC
 *     channels, scale them to the Q formats of the header, FW(output), write the two patch
 *     DACs, then FW(update) (the prediction) before returning;
 *   - SHUNT_IRQHandler, 20 kHz (FQ_PAPER_DUAL_Q_SHUNT_SAMPLE_PERIOD_S): read the two patch
 *     voltages, FW(shunt_step), write the two current-source DACs.
 * Give the shunt interrupt the higher priority (it is the faster and the shorter one); the
 * controller's update then runs pre-emptible and only FW(output) sits between the sample and
 * the command.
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
 * "ADC" (raw codes and valid flags) and checks every command against the expected one; main
 * waits for all the samples and exits with the result (tests/test_pil.py runs it).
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
#endif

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

void fq_example_init(void)
{
    FW(init)(&ctl_state);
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
    CTL_IRQHandler();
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
    fq_example_init();
    sample = 0u;
    mismatches = 0u;
    SYST_RVR = (SYSCLK_HZ / 10000u) - 1u;               /* 10 kHz */
    SYST_CVR = 0u;
    SYST_CSR = 7u;                                      /* processor clock, interrupt, enable */
    while (sample < TV_STEPS) {
        __asm__ volatile ("wfi");
    }
    SYST_CSR = 0u;
    printf("isr example: %u samples by SysTick, %u mismatches, %u overruns\n", (unsigned)sample,
           (unsigned)mismatches, (unsigned)ctl_overruns);
    return (mismatches == 0u) ? 0 : 1;
}
#endif
