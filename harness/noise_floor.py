"""The noise floor of a controlled loop: what the sensor noise alone sustains in the stable loop.

A stable active loop with noisy readings never decays to zero: the white sensor noise drives it
to a stationary random response. Its standard deviation ``sigma`` (of the judged displacement,
w / h at (0.75 a, 0.5 b), what ``amplitude_w_over_h`` measures) is the floor below which a
residual oscillation is noise, not flutter.

The loop (:func:`noisy_loop`): the plant linearised about its static equilibrium at its
(lambda, T) and sampled at the firmware rate (ZOH; :func:`harness.stability.plant_discrete`'s
convention), the firmware's law at the point (:func:`harness.do_no_harm.law_at`: the scheduled
blend at the point it reads), the extra delay samples at the actuator
(:func:`design.reduced_order.loop_matrix`), and the readings' noise ``v_k`` as plant states that
the white input ``e_k`` sets each step (``v_{k+1} = e_k``, ``y_k = C x_k + D u_{k-1} + v_k``), so
the one loop construction also carries the noise. Its stationary covariance solves the discrete
Lyapunov equation ``S = Phi S Phi^T + G Q G^T`` (:func:`floor`).

The verdict's threshold (:func:`threshold`): the amplitude is half the peak-to-peak of the last
window of ``n`` samples. For a zero-mean stationary Gaussian sequence ``x_k`` of standard deviation
``sigma`` and lag-one correlation ``rho``, ``(max - min) / 2 > c sigma`` needs ``max > c sigma`` or
``min < -c sigma``; ``max > u`` needs ``x_0 > u`` or an up-crossing of ``u`` between two samples. So
(Boole) ``P <= 2 [Q(c) + (n - 1) P(x_k <= u < x_{k+1})]``, the last an exact one-dimensional
integral of the bivariate normal. ``c`` solves ``P = ALPHA``. For a narrow-band response it is
close to Rice's ``sqrt(2 ln(2 N / ALPHA))`` with ``N = (n - 1) arccos(rho) / (2 pi)`` the expected
zero up-crossings (cycles) in the window: ``sqrt(2 ln N)`` for the peak, plus the margin ``ALPHA``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from flutterquell.design import statespace
from flutterquell.design.reduced_order import loop_matrix
from flutterquell.design.sensors import output_matrices
from scipy import integrate, linalg, optimize, special

ALPHA = 1e-3
"""Probability that a response which is the noise floor alone exceeds the threshold in its window
(a false "not decayed" per sample, whatever the window length): the verdict's stated margin."""


@dataclass
class Floor:
    """The stationary response of a loop to its sensor noise: ``sigma`` (w / h), ``rho`` the
    lag-one (one firmware period) correlation of the judged displacement, ``radius`` the loop's
    spectral radius per sample."""

    sigma: float
    rho: float
    radius: float


def noisy_loop(setup, sensors, law, Ts: float, delay: int = 0, dropped: int | None = None):
    """``(Phi, G, h)`` of the sampled active loop at the setup's (lambda, T): the transition
    matrix, the noise input (one column per sensor, sensor units) and the judged output row
    (w / h at (0.75 a, 0.5 b)). ``law``: a :class:`harness.stability.Law`; ``delay``: extra
    samples at the actuator (0 or 1); ``dropped``: the index of a sensor that reads 0 (a
    dropout: no signal, no noise)."""
    rom = setup.rom
    lam, T = setup.case.flow.lambda_, setup.dT
    q0 = statespace.equilibrium(rom, lam, T)
    lp = statespace.linearize(rom, lam, setup.case.flow.mu_over_mach, T, q0)
    Ad, Bd = statespace.discretize(lp.A, lp.B, Ts)
    C, D = output_matrices(sensors, rom, lp)
    nx, m, ns = Ad.shape[0], Bd.shape[1], C.shape[0]
    # plant state [x, u_applied_prev, v]: v the readings' noise of this sample
    Ap = np.zeros((nx + m + ns, nx + m + ns))
    Ap[:nx, :nx] = Ad
    Bp = np.vstack([Bd, np.eye(m), np.zeros((ns, m))])
    Cp = np.hstack([C, D, np.eye(ns)])
    if dropped is not None:
        Cp[int(dropped)] = 0.0
    Phi = loop_matrix((Ap, Bp, Cp), law.controller(), 1.0, int(delay))
    G = np.zeros((Phi.shape[0], ns))
    G[nx + m:nx + m + ns] = np.eye(ns)
    h = np.zeros(Phi.shape[0])
    h[:rom.n] = rom.response_row / rom.h
    return Phi, G, h


def floor(Phi, G, h, sigma_noise) -> Floor | None:
    """The stationary response of ``Phi`` driven by white noise of standard deviation
    ``sigma_noise`` per column of ``G``; None when the loop is not stable (no stationary state)."""
    radius = float(np.max(np.abs(np.linalg.eigvals(Phi))))
    if not radius < 1.0:
        return None
    Gs = G * np.asarray(sigma_noise, float)[None, :]
    S = linalg.solve_discrete_lyapunov(Phi, Gs @ Gs.T)
    var = float(h @ S @ h)
    if not var > 0.0:
        return Floor(0.0, 1.0, radius)
    return Floor(math.sqrt(var), float(h @ Phi @ S @ h) / var, radius)


def upcrossing_probability(c: float, rho: float) -> float:
    """``P(x_k <= c < x_{k+1})`` of standard normals with correlation ``rho``:
    ``int_c^inf phi(y) Phi((c - rho y) / sqrt(1 - rho^2)) dy``."""
    rho = min(max(float(rho), -1.0), 1.0)
    if rho >= 1.0:
        return 0.0
    s = math.sqrt(1.0 - rho * rho)
    f = lambda y: math.exp(-0.5 * y * y) / math.sqrt(2 * math.pi) * special.ndtr((c - rho * y) / s)
    return float(integrate.quad(f, c, math.inf, epsabs=0.0, epsrel=1e-10, limit=200)[0])


def exceedance(c: float, rho: float, n: int) -> float:
    """The bound on ``P((max - min) / 2 > c sigma)`` over ``n`` samples (module docstring)."""
    return 2.0 * (float(special.ndtr(-c)) + max(int(n) - 1, 0) * upcrossing_probability(c, rho))


def threshold(rho: float, n: int, alpha: float = ALPHA) -> float:
    """``c``: a noise-only response's half peak-to-peak over ``n`` samples stays below ``c sigma``
    with probability at least ``1 - alpha``."""
    return float(optimize.brentq(lambda c: exceedance(c, rho, n) - alpha, 0.0, 40.0, xtol=1e-10))


def window_samples(t: np.ndarray, frequency_hz) -> int:
    """Samples of the amplitude's window: the last ten cycles of the uncontrolled limit cycle
    (:func:`design.suppression.suppression_metrics`'s rule)."""
    period = 1.0 / frequency_hz if frequency_hz else (t[-1] - t[0]) / 20
    return int(np.count_nonzero(t > t[-1] - 10 * period))
