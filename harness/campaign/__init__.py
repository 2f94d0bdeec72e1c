"""Monte-Carlo robustness campaigns of a design folder's fixed firmware, on Dask.

* :mod:`.runner`: ``flutterquell campaign`` (run, resume, replay, summary);
* :mod:`.spec`: the campaign spec (TOML) and its defaults;
* :mod:`.sample`: one sample (its parameters from its seed, the perturbed plant, the run).
"""
