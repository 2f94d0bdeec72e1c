/*
 * avr_main.c - start-up of the generated test runner on an ATmega2560 under simavr.
 *
 * harness/pil/avr.py compiles test_runner.c with -Dmain=fq_avr_runner_main and links this file:
 * stdout goes to USART0 (avr-libc stdio; simavr prints each transmitted line on its standard
 * error), the runner's return value is printed as "avr exit status N", and the core then sleeps
 * with interrupts disabled, which ends the simulation (simavr: "sleeping with interrupts off").
 * The free RAM between the static data and the stack is painted first, so the peak stack depth
 * of the run is measured ("avr stack N bytes": data + bss + N must stay within the 8 KiB).
 */
#include <stdio.h>
#include <stdint.h>
#include <avr/io.h>
#include <avr/interrupt.h>
#include <avr/sleep.h>

#define PAINT ((uint8_t)0xA5)
#define MARGIN (64u) /* bytes below main's frame left unpainted */

int fq_avr_runner_main(void);
int main(void);

extern uint8_t __heap_start; /* end of .data + .bss (avr-libc linker script) */

/* paint from the end of the static data to just below the current stack pointer */
static void paint_stack(void)
{
    uint8_t *p = &__heap_start;
    uint8_t *top = (uint8_t *)(SP - MARGIN);
    while (p < top) {
        *p = PAINT;
        p++;
    }
}

/* bytes of stack used so far: from RAMEND down to the first overwritten painted byte */
static unsigned stack_used(void)
{
    const uint8_t *p = &__heap_start;
    while ((p <= (const uint8_t *)RAMEND) && (*p == PAINT)) {
        p++;
    }
    return (unsigned)((const uint8_t *)RAMEND + 1 - p);
}

static int uart_putchar(char c, FILE *stream)
{
    (void)stream;
    loop_until_bit_is_set(UCSR0A, UDRE0);
    UDR0 = (uint8_t)c;
    return 0;
}

static FILE uart_out = FDEV_SETUP_STREAM(uart_putchar, NULL, _FDEV_SETUP_WRITE);

int main(void)
{
    int status;
    paint_stack();
    UCSR0B = (uint8_t)(1u << TXEN0);
    stdout = &uart_out;
    printf("avr: int %u bits, long %u bits, double %u bits, CHAR_BIT 8\n", (unsigned)(8u * sizeof(int)),
           (unsigned)(8u * sizeof(long)), (unsigned)(8u * sizeof(double)));
    status = fq_avr_runner_main();
    printf("avr stack %u bytes\n", stack_used());
    printf("avr exit status %d\n", status);
    cli();
    sleep_mode();
    for (;;) {
    }
    return status;
}
