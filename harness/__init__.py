"""Verification harness: everything that *runs* firmware.

It reads ``design.json`` and the generated firmware and never re-designs:

* :mod:`.build`: cffi build of a firmware folder into an importable module;
* :mod:`.loop`: the closed loop firmware <-> nonlinear plant (multi-rate, ZOH);
  :mod:`.plant` (setup, cplant, cloop): the design's plant rebuilt, the plant and loop in C;
* :mod:`.sil`: the SIL scenarios and their criteria;
* :mod:`.scaling`: signal-range measurement for fixed-point firmware;
* :mod:`.backtoback`, :mod:`.firmware_eval`, :mod:`.timing`: back-to-back error, the per-type
  firmware evaluation, the timing budget; :mod:`.pil` (qemu, avr, instructions,
  target_instructions, cycle_model, stack_depth): the firmware on its target processors;
* :mod:`.fmu` (units, plant, spec, fmi3, cosim): FMI co-simulation units;
* :mod:`.envelope` (with :mod:`.operating_point`, :mod:`.stability`, :mod:`.engine`): the
  flight envelope of the fixed firmware (:mod:`.fixed_gain`: a gain-scheduled design's
  single-point law beside it; :mod:`.schedule_inputs`: the scheduling inputs and status
  bits); :mod:`.campaign` (runner, spec, sample, with :mod:`.cluster`): Monte-Carlo campaigns
  on Dask.
"""
