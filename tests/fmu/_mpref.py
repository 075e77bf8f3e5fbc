"""40-digit references for co-simulation steps, and a plain master loop over fmpy's slaves.

The reference is computed with mpmath from the same double matrices the FMU holds, by an
eigendecomposition at 40 digits (or the 40-digit matrix exponential for defective matrices),
so it shares nothing with the FMU's algorithm.
"""
from __future__ import annotations

import shutil
from typing import Any

import mpmath as mp
import numpy as np

DPS = 40


def _mpmat(a: np.ndarray) -> mp.matrix:
    return mp.matrix([[mp.mpf(float(v)) for v in row] for row in np.atleast_2d(a)])


class ZohReference:
    """Exact ZOH stepping of ``dx/dt = A x + B u, y = C x + D u`` at 40 digits."""

    def __init__(self, A: object, B: object, C: object, D: object, x0: object, defective: bool = False) -> None:
        mp.mp.dps = DPS
        self.A, self.B, self.C, self.D = (_mpmat(np.asarray(M, dtype=float)) for M in (A, B, C, D))
        self.n, self.m = self.B.rows, self.B.cols
        self.x = _mpmat(np.asarray(x0, dtype=float).reshape(-1, 1))
        self.defective = defective
        if not defective:
            lam, V = mp.eig(self.A)
            self.lam, self.V = lam, V
            self.W = mp.inverse(V)
            self.WB = self.W * self.B
            self.CV = self.C * V
            self.z = self.W * self.x

    def step(self, h: float, u: np.ndarray) -> None:
        mp.mp.dps = DPS
        uu = _mpmat(np.asarray(u, dtype=float).reshape(-1, 1))
        hh = mp.mpf(float(h))
        if self.defective:
            n, m = self.n, self.m
            M = mp.zeros(n + m, n + m)
            for i in range(n):
                for j in range(n):
                    M[i, j] = self.A[i, j] * hh
                for j in range(m):
                    M[i, n + j] = self.B[i, j] * hh
            E = mp.expm(M)
            xn = mp.zeros(n, 1)
            for i in range(n):
                xn[i] = mp.fsum(E[i, j] * self.x[j] for j in range(n)) + mp.fsum(E[i, n + j] * uu[j] for j in range(m))
            self.x = xn
            return
        bu = self.WB * uu
        for i in range(self.n):
            x = self.lam[i] * hh
            phi1 = mp.expm1(x) / x if x != 0 else mp.mpf(1)
            self.z[i] = mp.exp(x) * self.z[i] + hh * phi1 * bu[i]

    def outputs(self, u: np.ndarray) -> np.ndarray:
        mp.mp.dps = DPS
        uu = _mpmat(np.asarray(u, dtype=float).reshape(-1, 1))
        y = (self.C * self.x if self.defective else self.CV * self.z) + self.D * uu
        return np.array([float(mp.re(v)) for v in y])


def random_steps(rng: np.random.Generator, n: int, lo: float = 1e-6, hi: float = 10.0) -> np.ndarray:
    """Step sizes log-uniform in [lo, hi] s."""
    return np.exp(rng.uniform(np.log(lo), np.log(hi), size=n))


def run_fmu(path: str, version: int, inputs: list[str], outputs: list[str], steps: np.ndarray,
            u: np.ndarray) -> np.ndarray:
    """Master loop: set u_k, step h_k, read y; returns y after each step (fmpy's FMU2/3Slave)."""
    import fmpy
    from fmpy import read_model_description

    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = fmpy.extract(path)
    ident = md.coSimulation.modelIdentifier
    try:
        if version == 2:
            from fmpy.fmi2 import FMU2Slave
            s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=ident, instanceName="ref")
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
            set_, get = s.setReal, s.getReal
        else:
            from fmpy.fmi3 import FMU3Slave
            s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip, modelIdentifier=ident, instanceName="ref")
            s.instantiate()
            s.enterInitializationMode(startTime=0.0)
            s.exitInitializationMode()
            set_, get = s.setFloat64, s.getFloat64
        ins = [vr[n] for n in inputs]
        outs = [vr[n] for n in outputs]
        t = 0.0
        ys = []
        for h, uk in zip(steps, u, strict=True):
            set_(ins, [float(v) for v in uk])
            s.doStep(t, float(h))
            t += float(h)
            ys.append(get(outs))
        s.terminate()
        s.freeInstance()
    finally:
        shutil.rmtree(unzip, ignore_errors=True)
    return np.array(ys)


def reference_run(sys: Any, x0: np.ndarray, steps: np.ndarray, u: np.ndarray, defective: bool = False) -> np.ndarray:
    ref = ZohReference(sys.A, sys.B, sys.C, sys.D, x0, defective)
    ys = []
    for h, uk in zip(steps, u, strict=True):
        ref.step(h, uk)
        ys.append(ref.outputs(uk))
    return np.array(ys)


def channel_errors(y: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per output channel: max |y − ref| / max |ref|."""
    peak = np.max(np.abs(ref), axis=0)
    return np.max(np.abs(y - ref), axis=0) / np.where(peak > 0, peak, 1.0)
