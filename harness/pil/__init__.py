"""The firmware on its target processors, emulated, and what it costs there.

* :mod:`.qemu`: processor-in-the-loop on QEMU Cortex-M4F / M3 (``qemu_support/``: startup, linker script);
* :mod:`.avr`: the fixed-point firmware on an ATmega2560 under simavr (``avr_support/``);
* :mod:`.instructions`: instructions per step on the host (valgrind callgrind);
* :mod:`.target_instructions`: instructions per step on the Cortex-M target (QEMU trace);
* :mod:`.cycle_model`: cycles per step from the cores' documented cycle counts;
* :mod:`.stack_depth`: the worst-case stack of a function's whole call tree.
"""
