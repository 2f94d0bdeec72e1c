/*
 * fq_tv_progmem.h - the test vector tables of a generated fixed-point firmware in AVR flash.
 *
 * Force-included (avr-gcc -include) before test_runner.c by harness/pil/avr.py: the tables of
 * test_vectors.h are placed in program memory (PROGMEM: an ATmega2560's 8 KiB of RAM cannot
 * hold them) and every element is read back with pgm_read_dword / pgm_read_word. These read
 * through the 16-bit Z pointer (LPM), so the tables must lie in the first 64 KiB of flash;
 * avr-gcc places .progmem data right after the vector table, and harness/pil/avr.py checks the
 * linked addresses.
 */
#ifndef FQ_TV_PROGMEM_H
#define FQ_TV_PROGMEM_H

#include <stdint.h>
#include <avr/pgmspace.h>

#define FQ_TV_STORAGE PROGMEM
#define FQ_TV_I32(x) ((int32_t)pgm_read_dword(&(x)))
#define FQ_TV_U16(x) ((uint16_t)pgm_read_word(&(x)))

#endif /* FQ_TV_PROGMEM_H */
