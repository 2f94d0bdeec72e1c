"""A linear LQG law stepped in C inside the compiled loop (``csrc/fq_lqg.c``).

The design's candidate laws (:class:`design.control_law.ActiveLaw`: discrete LQR on the Kalman
current estimate, saturated at ``u_max``) behind a cffi callback cost a Python call per law
period, about half of a saturated switch-on run (:mod:`design.switch_on`). :class:`LQGLaw`
holds the same matrices and runs the same four lines in C, each sum in index order: no BLAS, so
the same bits on every machine for one compiler and the kernel flags (a BLAS ``dgemv`` sums in
an order its CPU kernel chooses). It equals ActiveLaw to round-off (tests/test_lqg_law.py); its
:meth:`step` is the ActiveLaw's own, for the numpy engine.
"""
from __future__ import annotations

import numpy as np


class LQGLaw:
    """The C law of an :class:`design.control_law.ActiveLaw` (``law``): its matrices K (m, n),
    M (n, p), Ad (n, n), Bd (n, m), C (p, n), D (p, m), y_offset (p) and u_max, read when the
    loop binds it. :meth:`reset` and :meth:`step` are the ActiveLaw's own (the numpy engine's
    path)."""

    def __init__(self, law):
        self.law = law
        f = lambda a: np.ascontiguousarray(a, dtype=np.float64)     # noqa: E731
        self.K, self.M, self.A, self.B, self.C, self.D = (f(a) for a in (law.K, law.M, law.Ad, law.Bd, law.C, law.D))
        self.y_offset = f(law.y_offset)
        n, p, m = self.A.shape[0], self.C.shape[0], self.K.shape[0]
        shapes = {"K": (m, n), "M": (n, p), "A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m), "y_offset": (p,)}
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise ValueError(f"LQGLaw: {name} has shape {getattr(self, name).shape}, expected {shape}")
        self.n, self.p, self.m = n, p, m

    @classmethod
    def of(cls, law) -> "LQGLaw":
        """The C law of an :class:`design.control_law.ActiveLaw`."""
        return cls(law)

    def reset(self) -> None:
        self.law.reset()

    def step(self, y) -> np.ndarray:
        """One sample in numpy (ActiveLaw's; the compiled loop runs :meth:`bind`'s C)."""
        return self.law.step(y)

    def bind(self, ffi, lib, keep: list):
        """A fresh ``fq_law *`` of this law in a loop module (its state and work kept in ``keep``)."""
        g = ffi.new("fq_lqg *")
        g.n, g.p, g.m, g.u_max = self.n, self.p, self.m, float(self.law.u_max)
        ptr = lambda a: ffi.cast("double *", ffi.from_buffer(a))     # noqa: E731
        work = [np.zeros(self.n), np.zeros(self.n), np.zeros(self.m), np.zeros(self.p)]
        g.K, g.M, g.A, g.B, g.C, g.D, g.y0 = (ptr(a) for a in (self.K, self.M, self.A, self.B, self.C, self.D,
                                                                 self.y_offset))
        g.xp, g.xh, g.u, g.r = (ptr(a) for a in work)
        law = ffi.new("fq_law *")
        lib.fq_lqg_bind(law, g)
        keep += [g, law, work]
        return law
