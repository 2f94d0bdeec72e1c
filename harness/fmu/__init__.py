"""FMI co-simulation units of a design folder, and driving them.

* :mod:`.units`: the controller and shunt units, the ``flutterquell fmu`` command;
* :mod:`.plant`: the plant unit (the compiled reduced plant of :mod:`harness.plant`);
* :mod:`.spec`: the unit description the builders share (variables, signal names);
* :mod:`.fmi3`: FMI 3.0 specifics; ``templates/``: the C and XML templates of the units;
* :mod:`.cosim`: a unit driven by FMPy as a firmware object of :mod:`harness.loop`.
"""
