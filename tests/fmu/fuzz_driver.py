"""Random FMI 2 / FMI 3 call sequences through ctypes (run in a subprocess by the tests).

Usage: python fuzz_driver.py BINARY GUID VERSION NCALLS SEED NVARS NX RESOURCE_DIR
Only arguments the standard lets an FMU check are randomised (NULL pointers, value
references, sizes, values, call order, corrupted serialized states); live pointers are never
forged.  Exit status 1 if a call returns OK in the error state (other than the getters, Reset,
FreeInstance, FreeFMUState, SetDebugLogging, and SetFMUState, which the standards allow after an Error
to restart from a stored state) or a corrupted serialized state is accepted.
"""
from __future__ import annotations

import ctypes as C
import random
import sys

LOG = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
LOG3 = C.CFUNCTYPE(None, C.c_void_p, C.c_int, C.c_char_p, C.c_char_p)
ALLOC = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)


class Callbacks2(C.Structure):
    _fields_ = [("logger", LOG), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", C.c_void_p), ("componentEnvironment", C.c_void_p)]


libc = C.CDLL(None)
libc.calloc.restype = C.c_void_p
libc.calloc.argtypes = [C.c_size_t, C.c_size_t]
libc.free.argtypes = [C.c_void_p]
messages = [0]


@LOG
def logger(env, name, status, cat, msg):
    messages[0] += 1


@LOG3
def logger3(env, status, cat, msg):
    messages[0] += 1


alloc = ALLOC(lambda n, s: libc.calloc(n, s))
free = FREE(lambda p: libc.free(p))


def values(rng, n):
    pool = [0.0, 1.0, -1.0, 1e300, -1e-300, float("nan"), float("inf"), -float("inf"), 1e-9, 3.5]
    return (C.c_double * max(n, 1))(*[rng.choice(pool) if rng.random() < 0.5 else rng.uniform(-1e3, 1e3)
                                        for _ in range(max(n, 1))])


def vrs(rng, n, nvars):
    return (C.c_uint * max(n, 1))(*[rng.choice([rng.randrange(nvars + 3), 2**32 - 1, nvars])
                                     for _ in range(max(n, 1))])


def main() -> int:  # noqa: C901 - one flat random dispatcher over the FMI functions reads best
    binary, guid, version, ncalls, seed, nvars, nx, resources = sys.argv[1:9]
    resource_dir = resources.encode()
    resource_uri = ("file://" + resources).encode()
    version, ncalls, nvars, nx = int(version), int(ncalls), int(nvars), int(nx)
    rng = random.Random(int(seed))
    lib = C.CDLL(binary)
    guid_b = guid.encode()
    cb = Callbacks2(logger, alloc, free, None, None)
    insts: list[int] = []
    states: dict[int, list[int]] = {}
    counts = 0
    lifetimes = 0   # instances created: each starts one random call sequence
    p = "fmi2" if version == 2 else "fmi3"
    log: list[tuple[int | None, str, object]] = []

    class Recorded:
        """A library function whose calls are logged as (instance, name, status)."""

        def __init__(self, name: str, restype) -> None:
            object.__setattr__(self, "f", getattr(lib, name))
            object.__setattr__(self, "name", name)
            self.f.restype = restype

        def __setattr__(self, key, value):
            setattr(self.f, key, value)

        def __call__(self, *args):
            rc = self.f(*args)
            first = args[0] if args else None
            h = first.value if isinstance(first, C.c_void_p) else None
            log.append((h, self.name, rc))
            return rc

    def fn(name, restype=C.c_int):
        return Recorded(name, restype)

    allowed_in_error = {f"{p}GetReal", "fmi3GetFloat64", f"{p}SetDebugLogging", f"{p}Reset",
                        f"{p}FreeFMUstate", "fmi3FreeFMUState", f"{p}FreeInstance", "fmi2GetInteger", "fmi3GetInt32",
                        "fmi2SetFMUstate", "fmi3SetFMUState"}
    errored: dict[int, bool] = {}
    violations: list[str] = []
    corrupted_ok = [0]
    for _ in range(ncalls):
        for h, name, rc in log:
            if h is None or h not in states:
                continue
            if errored.get(h) and rc == 0 and name not in allowed_in_error:
                violations.append(f"{name} returned OK in the error state")
            if rc == 3:
                errored[h] = True
            elif name in (f"{p}Reset", "fmi2SetFMUstate", "fmi3SetFMUState") and rc == 0:
                errored[h] = False   # a reset or a restored FMU state leaves the error state
        log.clear()
        counts += 1
        r = rng.random()
        inst = C.c_void_p(rng.choice(insts)) if insts and rng.random() < 0.95 else C.c_void_p(None)
        if r < 0.06 or not insts:
            kind = rng.choice([0, 1, 7])
            g = guid_b if rng.random() < 0.9 else b"{wrong}"
            nm = rng.choice([b"inst", b"", None, b"%s%n%d"])
            if version == 2:
                f = fn("fmi2Instantiate", C.c_void_p)
                f.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.c_void_p, C.c_int, C.c_int]
                h = f(nm, kind, g, resource_uri, C.byref(cb) if rng.random() < 0.95 else None, 0, rng.randrange(2))
            else:
                if kind == 0:
                    f = fn("fmi3InstantiateModelExchange", C.c_void_p)
                    f.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, C.c_void_p, LOG3]
                    h = f(nm, g, resource_dir, False, bool(rng.randrange(2)), None, logger3)
                else:
                    f = fn("fmi3InstantiateCoSimulation", C.c_void_p)
                    f.argtypes = [C.c_char_p, C.c_char_p, C.c_char_p, C.c_bool, C.c_bool, C.c_bool, C.c_bool,
                                  C.c_void_p, C.c_size_t, C.c_void_p, LOG3, C.c_void_p]
                    h = f(nm, g, resource_dir, False, bool(rng.randrange(2)), False, False, None, 0, None, logger3, None)
            if h:
                insts.append(h)
                lifetimes += 1
                states[h] = []
                errored[h] = False   # a new instance may reuse a freed one's address
            continue
        if r < 0.09:
            h = insts.pop(rng.randrange(len(insts)))
            for s in states.pop(h):
                f = fn(f"{p}FreeFMU{'state' if version == 2 else 'State'}")
                f.argtypes = [C.c_void_p, C.c_void_p]
                f(C.c_void_p(h), C.byref(C.c_void_p(s)))
            f = fn(f"{p}FreeInstance", None); f.argtypes = [C.c_void_p]; f(C.c_void_p(h))
            continue
        n = rng.choice([0, 1, 2, 5, nvars])
        which = rng.randrange(22)
        if which == 0:
            f = fn(f"{p}GetReal" if version == 2 else "fmi3GetFloat64")
            if version == 2:
                f(inst, vrs(rng, n, nvars) if rng.random() < 0.9 else None, C.c_size_t(n), values(rng, n))
            else:
                f(inst, vrs(rng, n, nvars), C.c_size_t(n), values(rng, n), C.c_size_t(n if rng.random() < 0.9 else n + 1))
        elif which == 1:
            f = fn(f"{p}SetReal" if version == 2 else "fmi3SetFloat64")
            if version == 2:
                f(inst, vrs(rng, n, nvars), C.c_size_t(n), values(rng, n) if rng.random() < 0.9 else None)
            else:
                f(inst, vrs(rng, n, nvars), C.c_size_t(n), values(rng, n), C.c_size_t(n))
        elif which == 2:
            f = fn(f"{p}DoStep")
            hstep = rng.choice([0.0, -1.0, 1e-3, 0.01, rng.uniform(0, 1), float("nan"), 1e6, 1e300])
            if version == 2:
                f.argtypes = [C.c_void_p, C.c_double, C.c_double, C.c_int]
                f(inst, C.c_double(rng.uniform(0, 10)), C.c_double(hstep), 1)
            else:
                f.argtypes = [C.c_void_p, C.c_double, C.c_double, C.c_bool, C.c_void_p, C.c_void_p, C.c_void_p, C.c_void_p]
                b1, b2, b3, d = C.c_bool(), C.c_bool(), C.c_bool(), C.c_double()
                ptrs = [C.byref(b1), C.byref(b2), C.byref(b3), C.byref(d)]
                if rng.random() < 0.1:
                    ptrs[rng.randrange(4)] = None
                f(inst, C.c_double(rng.uniform(0, 10)), C.c_double(hstep), True, *ptrs)
        elif which == 3:
            if version == 2:
                f = fn("fmi2SetupExperiment")
                f.argtypes = [C.c_void_p, C.c_int, C.c_double, C.c_double, C.c_int, C.c_double]
                f(inst, 0, 0.0, rng.choice([0.0, float("nan")]), rng.randrange(2), rng.choice([10.0, -1.0]))
            f = fn(f"{p}EnterInitializationMode")
            if version == 3:
                f.argtypes = [C.c_void_p, C.c_bool, C.c_double, C.c_double, C.c_bool, C.c_double]
                f(inst, False, 0.0, rng.choice([0.0, float("nan")]), False, 0.0)
            else:
                f.argtypes = [C.c_void_p]; f(inst)
        elif which == 4:
            f = fn(f"{p}ExitInitializationMode"); f.argtypes = [C.c_void_p]; f(inst)
        elif which == 5:
            f = fn(f"{p}Terminate"); f.argtypes = [C.c_void_p]; f(inst)
        elif which == 6:
            f = fn(f"{p}Reset"); f.argtypes = [C.c_void_p]; f(inst)
        elif which == 7 and inst.value:
            f = fn(f"{p}GetFMU{'state' if version == 2 else 'State'}"); f.argtypes = [C.c_void_p, C.c_void_p]
            s = C.c_void_p(rng.choice(states[inst.value]) if states[inst.value] and rng.random() < 0.3 else None)
            had = s.value
            if f(inst, C.byref(s)) == 0 and s.value and not had:
                states[inst.value].append(s.value)
        elif which == 8 and inst.value and states[inst.value]:
            f = fn(f"{p}SetFMU{'state' if version == 2 else 'State'}"); f.argtypes = [C.c_void_p, C.c_void_p]
            f(inst, C.c_void_p(rng.choice(states[inst.value])))
        elif which == 9 and inst.value and states[inst.value]:
            s = rng.choice(states[inst.value])
            size = C.c_size_t()
            f = fn(f"{p}SerializedFMU{'state' if version == 2 else 'State'}Size")
            f.argtypes = [C.c_void_p, C.c_void_p, C.c_void_p]
            if f(inst, C.c_void_p(s), C.byref(size)) == 0:
                buf = (C.c_char * max(size.value, 1))()
                f = fn(f"{p}SerializeFMU{'state' if version == 2 else 'State'}")
                f.argtypes = [C.c_void_p, C.c_void_p, C.c_void_p, C.c_size_t]
                f(inst, C.c_void_p(s), buf, C.c_size_t(size.value - rng.choice([0, 0, 1])))
                raw = bytearray(bytes(buf))
                if rng.random() < 0.5 and raw:
                    raw[rng.randrange(len(raw))] ^= 0xFF
                cut = len(raw) - rng.choice([0, 0, 3])
                out = C.c_void_p()
                f = fn(f"{p}{'DeSerialize' if version == 2 else 'Deserialize'}FMU{'state' if version == 2 else 'State'}")
                f.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t, C.c_void_p]
                src = (C.c_char * max(cut, 1)).from_buffer_copy(bytes(raw[:cut]) or b"\0")
                modified = bytes(raw[:cut]) != bytes(buf)[:size.value] or cut != size.value
                if f(inst, src, C.c_size_t(cut), C.byref(out)) == 0 and out.value:
                    states[inst.value].append(out.value)
                    if modified:
                        corrupted_ok[0] += 1
        elif which == 10 and inst.value and states[inst.value]:
            s = states[inst.value].pop(rng.randrange(len(states[inst.value])))
            f = fn(f"{p}FreeFMU{'state' if version == 2 else 'State'}"); f.argtypes = [C.c_void_p, C.c_void_p]
            f(inst, C.byref(C.c_void_p(s)))
        elif which == 11:
            if version == 2:
                f = fn("fmi2SetRealInputDerivatives")
                f.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t, C.c_void_p, C.c_void_p]
                f(inst, vrs(rng, n, nvars), C.c_size_t(n), (C.c_int * max(n, 1))(*[rng.choice([0, 1, 2, -5]) for _ in range(max(n, 1))]), values(rng, n))
            else:
                f = fn("fmi3EnterStepMode"); f.argtypes = [C.c_void_p]; f(inst)
        elif which == 12:
            k = rng.choice([nx, nx + 1, 0])
            buf = values(rng, k)
            for name in ("GetContinuousStates", "GetDerivatives" if version == 2 else "GetContinuousStateDerivatives",
                         "GetNominalsOfContinuousStates", "SetContinuousStates", "GetEventIndicators"):
                f = fn(p + name); f.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t]
                f(inst, buf if rng.random() < 0.9 else None, C.c_size_t(k))
        elif which == 13:
            f = fn(f"{p}SetTime"); f.argtypes = [C.c_void_p, C.c_double]
            f(inst, rng.choice([0.5, float("nan")]))
        elif which == 14:
            f = fn(f"{p}EnterEventMode"); f.argtypes = [C.c_void_p]; f(inst)
            f = fn(f"{p}EnterContinuousTimeMode"); f.argtypes = [C.c_void_p]; f(inst)
        elif which == 15:
            if version == 2:
                info = (C.c_double * 8)()
                f = fn("fmi2NewDiscreteStates"); f.argtypes = [C.c_void_p, C.c_void_p]
                f(inst, info if rng.random() < 0.9 else None)
            else:
                bs = [C.c_bool() for _ in range(5)]
                d = C.c_double()
                f = fn("fmi3UpdateDiscreteStates"); f.argtypes = [C.c_void_p] + [C.c_void_p] * 6
                f(inst, *[C.byref(b) for b in bs], C.byref(d) if rng.random() < 0.9 else None)
        elif which == 16:
            b1, b2 = C.c_int(), C.c_int()
            f = fn(f"{p}CompletedIntegratorStep"); f.argtypes = [C.c_void_p, C.c_int, C.c_void_p, C.c_void_p]
            f(inst, 1, C.byref(b1), C.byref(b2) if rng.random() < 0.9 else None)
        elif which == 17:
            cats = (C.c_char_p * 2)(b"logCalls", rng.choice([b"logStatusError", b"bogus"]))
            f = fn(f"{p}SetDebugLogging"); f.argtypes = [C.c_void_p, C.c_int, C.c_size_t, C.c_void_p]
            f(inst, rng.randrange(2), C.c_size_t(rng.choice([0, 1, 2])), cats if rng.random() < 0.9 else None)
        elif which == 18:
            nk = rng.choice([0, 1, 3])
            f = fn(f"{p}GetDirectionalDerivative")
            if version == 2:
                f.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t, C.c_void_p, C.c_size_t, C.c_void_p, C.c_void_p]
                f(inst, vrs(rng, n, nvars), C.c_size_t(n), vrs(rng, nk, nvars), C.c_size_t(nk), values(rng, nk), values(rng, n))
            else:
                f.argtypes = [C.c_void_p, C.c_void_p, C.c_size_t, C.c_void_p, C.c_size_t, C.c_void_p, C.c_size_t, C.c_void_p, C.c_size_t]
                f(inst, vrs(rng, n, nvars), C.c_size_t(n), vrs(rng, nk, nvars), C.c_size_t(nk), values(rng, nk), C.c_size_t(nk), values(rng, n), C.c_size_t(n))
        elif which == 19:
            f = fn(f"{p}GetInteger" if version == 2 else "fmi3GetInt32")
            f(inst, vrs(rng, n, nvars), C.c_size_t(n), (C.c_int * max(n, 1))(), C.c_size_t(n))
        elif which == 20 and version == 2:
            v = C.c_double()
            f = fn("fmi2GetRealStatus"); f.argtypes = [C.c_void_p, C.c_int, C.c_void_p]
            f(inst, rng.randrange(5), C.byref(v) if rng.random() < 0.9 else None)
        else:
            f = fn(f"{p}GetReal" if version == 2 else "fmi3GetFloat64")
            out = values(rng, nvars)
            allv = (C.c_uint * nvars)(*range(nvars))
            if version == 2:
                f(inst, allv, C.c_size_t(nvars), out)
            else:
                f(inst, allv, C.c_size_t(nvars), out, C.c_size_t(nvars))
    for h in insts:
        for s in states[h]:
            f = fn(f"{p}FreeFMU{'state' if version == 2 else 'State'}"); f.argtypes = [C.c_void_p, C.c_void_p]
            f(C.c_void_p(h), C.byref(C.c_void_p(s)))
        f = fn(f"{p}FreeInstance", None); f.argtypes = [C.c_void_p]; f(C.c_void_p(h))
    print(f"calls={counts} sequences={lifetimes} messages={messages[0]} violations={len(violations)} corrupted_ok={corrupted_ok[0]}")
    for v in violations[:5]:
        print(v)
    return 1 if violations or corrupted_ok[0] else 0


if __name__ == "__main__":
    sys.exit(main())
