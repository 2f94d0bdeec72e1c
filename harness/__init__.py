"""Verification harness: everything that *runs* firmware.

It reads ``design.json`` and the generated firmware and never re-designs:

* :mod:`.build`: cffi build of a firmware folder into an importable module;
* :mod:`.loop`: the closed loop firmware <-> nonlinear plant (multi-rate, ZOH);
* :mod:`.sil`: the SIL scenarios and their criteria;
* :mod:`.scaling`: signal-range measurement for fixed-point firmware;
* :mod:`.backtoback`, :mod:`.instructions`, :mod:`.pil`, :mod:`.firmware_eval`: back-to-back
  error, instruction counts, processor-in-the-loop, the per-type firmware evaluation;
* :mod:`.envelope` (with :mod:`.operating_point`, :mod:`.stability`, :mod:`.engine`): the
  flight envelope of the fixed firmware; :mod:`.campaign` (with :mod:`.campaign_spec`,
  :mod:`.campaign_sample`, :mod:`.cluster`): Monte-Carlo campaigns on Dask.
"""
