/*
 * m4_qemu.ld - link map of a PIL program for QEMU's mps2-an386 (Cortex-M4F) and mps2-an385
 * (Cortex-M3): both boards have SSRAM1 at address 0.
 * Part of flutterquell's PIL harness (harness/pil/qemu.py); hand-written, not generated.
 *
 * Everything lives in SSRAM1 (4 MiB at address 0, where the core fetches its vector table);
 * QEMU's ELF loader writes every section at its address, so .data needs no copy. newlib's
 * rdimon crt0 takes the stack (top of this region) and the heap (from `end` up) from the
 * semihosting SYS_HEAPINFO call and zeroes __bss_start__ .. __bss_end__.
 */
ENTRY(Reset_Handler)

MEMORY
{
    SSRAM1 (rwx) : ORIGIN = 0x00000000, LENGTH = 4M
}

SECTIONS
{
    .vectors : { KEEP(*(.vectors)) } > SSRAM1

    .text :
    {
        *(.text .text.* .gnu.linkonce.t.*)
        KEEP(*(.init))
        KEEP(*(.fini))
        *(.glue_7) *(.glue_7t) *(.vfp11_veneer) *(.v4_bx)
        . = ALIGN(4);
    } > SSRAM1

    .rodata : { *(.rodata .rodata.* .gnu.linkonce.r.*) . = ALIGN(8); } > SSRAM1

    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > SSRAM1
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > SSRAM1

    .preinit_array :
    {
        PROVIDE_HIDDEN(__preinit_array_start = .);
        KEEP(*(.preinit_array))
        PROVIDE_HIDDEN(__preinit_array_end = .);
    } > SSRAM1
    .init_array :
    {
        PROVIDE_HIDDEN(__init_array_start = .);
        KEEP(*(SORT(.init_array.*)))
        KEEP(*(.init_array))
        PROVIDE_HIDDEN(__init_array_end = .);
    } > SSRAM1
    .fini_array :
    {
        PROVIDE_HIDDEN(__fini_array_start = .);
        KEEP(*(SORT(.fini_array.*)))
        KEEP(*(.fini_array))
        PROVIDE_HIDDEN(__fini_array_end = .);
    } > SSRAM1
    .ctors : { KEEP(*(SORT(.ctors.*))) KEEP(*(.ctors)) } > SSRAM1
    .dtors : { KEEP(*(SORT(.dtors.*))) KEEP(*(.dtors)) } > SSRAM1

    .data : { . = ALIGN(8); *(.data .data.* .gnu.linkonce.d.*) . = ALIGN(8); } > SSRAM1

    .bss (NOLOAD) :
    {
        . = ALIGN(8);
        __bss_start__ = .;
        *(.bss .bss.* .gnu.linkonce.b.*)
        *(COMMON)
        . = ALIGN(8);
        __bss_end__ = .;
    } > SSRAM1

    end = .;
    PROVIDE(_end = .);
    PROVIDE(__end__ = .);

    __stack_top = ORIGIN(SSRAM1) + LENGTH(SSRAM1);
    PROVIDE(__stack = __stack_top);

    /DISCARD/ : { *(.note.GNU-stack) }
}
