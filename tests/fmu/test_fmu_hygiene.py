"""FMU state hygiene and hostile files (issue 13): every corrupted serialized state is refused,
huge steps are exact or refused with a message, killed exports leave nothing behind."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import control
import fmpy
import numpy as np
import pytest
from fmi_callbacks import logging_callbacks
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

import fmu

W = 2 * np.pi * 7.3


def slave(path: str, version: int, messages: list[str]):
    md = read_model_description(path)
    unzip = fmpy.extract(path)
    if version == 2:
        from fmpy.fmi2 import FMU2Slave
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        s._keep = logging_callbacks(messages)
        s.instantiate(callbacks=s._keep)
        s.setupExperiment(startTime=0.0)
    else:
        from fmpy.fmi3 import FMU3Slave
        s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip, modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate(logMessage=lambda env, st, cat, msg: messages.append(msg.decode()))
    if version == 2:
        s.enterInitializationMode()
    else:
        s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    return s


@pytest.mark.parametrize("version", [2, 3])
def test_every_corrupted_byte_of_a_serialized_state_is_refused(fmus, version):
    msgs: list[str] = []
    s = slave(fmus[version], version, msgs)
    get, ser, deser = ((s.getFMUstate, s.serializeFMUstate, s.deSerializeFMUstate) if version == 2 else
                       (s.getFMUState, s.serializeFMUState, s.deserializeFMUState))
    blob = bytes(ser(get()))
    refused = 0
    for pos in range(len(blob)):
        for flip in (0x01, 0x80, 0xFF):
            bad = bytearray(blob)
            bad[pos] ^= flip
            with pytest.raises(FMICallException) as info:
                deser(bytes(bad))
            assert info.value.status == 3
            refused += 1
            s.reset()                       # the Error moved the instance to the error state
            if version == 2:
                s.setupExperiment(startTime=0.0)
                s.enterInitializationMode()
            else:
                s.enterInitializationMode(startTime=0.0)
            s.exitInitializationMode()
    for cut in (1, 8, len(blob) // 2):
        with pytest.raises(FMICallException):
            deser(blob[:-cut])
        s.reset()
        s.setupExperiment(startTime=0.0) if version == 2 else None
        s.enterInitializationMode() if version == 2 else s.enterInitializationMode(startTime=0.0)
        s.exitInitializationMode()
    assert refused == 3 * len(blob)
    assert any("not a state of this model" in m for m in msgs)
    deser(blob)                             # the intact bytes are accepted


@pytest.mark.parametrize("version", [2, 3])
def test_huge_steps_exact_or_discarded_with_message(version, tmp_path):
    undamped = control.ss([[0.0, 1.0], [-W * W, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]],
                          inputs=["F"], outputs=["q"], states=["qs", "vs"])
    p = fmu.export(undamped, tmp_path / "u.fmu", fmi_version=version, start_state=[1e-3, 0.0])
    msgs: list[str] = []
    s = slave(str(p), version, msgs)
    vr = {v.name: v.valueReference for v in read_model_description(str(p)).modelVariables}
    get = s.getReal if version == 2 else s.getFloat64
    before = get([vr["qs"], vr["vs"]])
    with pytest.raises(FMICallException) as info:
        s.doStep(0.0, 1e300)               # phase 4.6e301 rad: not resolvable, amplitude not zero
    assert info.value.status == 2          # Discard
    assert any("2^45 rad" in m for m in msgs)
    assert get([vr["qs"], vr["vs"]]) == before   # state unchanged
    # damped: e^{σh} underflows to 0, so the step is exact (x → the static response, here 0)
    damped = control.ss([[0.0, 1.0], [-W * W, -0.2 * W]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    p2 = fmu.export(damped, tmp_path / "d.fmu", fmi_version=version, start_state=[1e-3, 0.0])
    s2 = slave(str(p2), version, [])
    s2.doStep(0.0, 1e300)
    get2, set2 = (s2.getReal, s2.setReal) if version == 2 else (s2.getFloat64, s2.setFloat64)
    assert get2([3, 4]) == [0.0, 0.0]
    set2([1], [2.0])                       # a constant force: the step ends at the static response
    s2.doStep(1e300, 1e300)
    q, v = get2([3, 4])
    assert q == pytest.approx(2.0 / W**2, rel=1e-14) and abs(v) < 1e-14 * q * W   # round-off only


def test_sigterm_during_export_leaves_no_partial_file(tmp_path):
    code = f"""
import time, control, fmu, fmu._build as b
real = b.zipfile.ZipFile.writestr
def slow(self, *a, **k):
    print("writing", flush=True); time.sleep(30); return real(self, *a, **k)
b.zipfile.ZipFile.writestr = slow
fmu.export(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), {str(tmp_path / 'k.fmu')!r})
"""
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            env=dict(os.environ))
    assert proc.stdout.readline().strip() == "writing"
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")]
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    time.sleep(0.1)
    assert proc.returncode == 143
    assert list(tmp_path.iterdir()) == []
