"""rr_carbody under fmpy.

simulate FMU INPUT.csv PARAMS.json STEP STOP OUT1,OUT2,...
    validate_fmu, then simulate_fmu with an input table (time + input columns, one row per communication point)
    and parameter start values; prints JSON {"problems": [...], "time": [...], "<output>": [...]}.
instantiate DIR GUID
    fmi2Instantiate on an extracted FMU directory (whose resources may be corrupt) with a logger that records
    every message; prints JSON {"instantiated": bool, "messages": [[status, category, text], ...]}.
"""
import ctypes, json, sys

mode = sys.argv[1]
if mode == "simulate":
    from fmpy_table import main

    main(sys.argv[2:])
elif mode == "instantiate":
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
    from fmpy import calloc, free

    directory, guid = sys.argv[2], sys.argv[3]
    messages = []

    # The FMU calls logger(env, name, status, category, "%s", text): the text is the first variadic argument,
    # which the x86-64 calling convention passes like a sixth fixed one.
    LOGGER6 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p)

    def log(env, name, status, category, fmt, text):
        messages.append([status, (category or b"").decode(), (text or b"").decode()])

    log6 = LOGGER6(log)
    cb = fmi2CallbackFunctions()
    cb.logger = ctypes.cast(log6, fmi2CallbackLoggerTYPE)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    s = FMU2Slave(guid=guid, unzipDirectory=directory, modelIdentifier="rr_carbody", instanceName="corrupt")
    try:
        s.instantiate(callbacks=cb, loggingOn=True)
        ok = True
        s.freeInstance()
    except Exception:
        ok = False
    print(json.dumps({"instantiated": ok, "messages": messages}))
else:
    sys.exit(f"unknown mode {mode}")
