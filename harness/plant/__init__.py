"""The plant side of the harness: the plant a design was made for, and the plant in C.

* :mod:`.setup`: the plant rebuilt from ``design.json`` (never re-designed);
* :mod:`.cplant`: the compiled reduced plant (``csrc/fq_plant.c``) behind the numpy plant's interface;
* :mod:`.cloop`: the whole SIL scenario loop in C (``csrc/fq_loop.c``), plant and firmware in one module.
"""
