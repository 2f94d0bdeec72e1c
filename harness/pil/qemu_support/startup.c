/*
 * startup.c - minimal Cortex-M startup for processor-in-the-loop runs under QEMU
 * (machines mps2-an386, Cortex-M4F, and mps2-an385, Cortex-M3) with newlib's semihosting
 * runtime (--specs=rdimon.specs).
 *
 * Part of flutterquell's PIL harness (harness/pil/qemu.py); hand-written, not generated.
 *
 * The vector table sits at address 0 (section .vectors, see m4_qemu.ld). On a core with an
 * FPU (__ARM_FP defined: the -mfloat-abi=hard build) the reset handler enables it (CP10/CP11
 * full access in CPACR) BEFORE newlib's _start runs: otherwise the first floating-point
 * instruction raises a UsageFault (NOCP). The Cortex-M3 has no CPACR and no FPU.
 * _start (rdimon-crt0) asks the
 * debugger for the heap/stack layout (SYS_HEAPINFO), zeroes .bss, runs the constructors,
 * calls main and passes its return value to exit(), which ends QEMU by semihosting.
 *
 * Any fault or unexpected interrupt prints a line on the semihosting console and stops QEMU
 * with a run-time-error exit (QEMU exit status 1) instead of spinning until the time-out.
 */
#include <stdint.h>

extern void _start(void);
extern uint32_t __stack_top;

void Reset_Handler(void);
void Fault_Handler(void);
/* a program may define SysTick_Handler (firmware_c/examples/cortex_m4_isr.c does); else a fault */
void SysTick_Handler(void) __attribute__((weak, alias("Fault_Handler")));

#define CPACR (*(volatile uint32_t *)0xE000ED88u)
#define CFSR  (*(volatile uint32_t *)0xE000ED28u)

#define SYS_WRITE0 0x04u
#define SYS_EXIT   0x18u
#define ADP_Stopped_RunTimeError 0x20023u

static uint32_t semihost(uint32_t op, const void *arg)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile ("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void Reset_Handler(void)
{
#if defined(__ARM_FP)
    CPACR |= (0xFu << 20);              /* CP10, CP11: full access (FPU on) */
    __asm__ volatile ("dsb\n\tisb" ::: "memory");
#endif
    _start();
    for (;;) {
    }
}

static void put_hex(char *p, uint32_t v)
{
    int k;
    for (k = 7; k >= 0; k--) {
        uint32_t d = v & 0xFu;
        p[k] = (char)((d < 10u) ? ('0' + d) : ('a' + d - 10u));
        v >>= 4;
    }
}

void Fault_Handler(void)
{
    static char msg[] = "PIL: CPU fault, IPSR=xxxxxxxx CFSR=xxxxxxxx\n";
    uint32_t ipsr;
    __asm__ volatile ("mrs %0, ipsr" : "=r"(ipsr));
    put_hex(&msg[21], ipsr);
    put_hex(&msg[35], CFSR);
    (void)semihost(SYS_WRITE0, msg);
    (void)semihost(SYS_EXIT, (const void *)ADP_Stopped_RunTimeError);
    for (;;) {
    }
}

typedef void (*vector)(void);

__attribute__((section(".vectors"), used))
const vector vector_table[16] = {
    (vector)(uintptr_t)&__stack_top,    /* initial main stack pointer */
    Reset_Handler,
    Fault_Handler,                      /* NMI */
    Fault_Handler,                      /* HardFault */
    Fault_Handler,                      /* MemManage */
    Fault_Handler,                      /* BusFault */
    Fault_Handler,                      /* UsageFault */
    0, 0, 0, 0,                         /* reserved */
    Fault_Handler,                      /* SVCall */
    Fault_Handler,                      /* DebugMonitor */
    0,                                  /* reserved */
    Fault_Handler,                      /* PendSV */
    SysTick_Handler,                    /* SysTick */
};
