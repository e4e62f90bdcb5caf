"""rr_switch through fmpy: validate_fmu, then its String ports through fmpy's own FMI 2.0 binding (FMU2Slave:
fmi2SetString on `mode`, fmi2GetString on `sign`) for each (u, mode) given.

usage: master_string_fmpy.py FMU K U:MODE [U:MODE ...]
Prints RAILRIG_JSON {"problems": [...], "rows": [[u, mode, y, sign], ...], "bad_mode": "..."}: y and sign read
after one doStep with those inputs; bad_mode is fmpy's exception text when `mode` is set to "x" and stepped.
"""
import json
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

fmu, k = sys.argv[1], float(sys.argv[2])
cases = [(float(c.split(":", 1)[0]), c.split(":", 1)[1]) for c in sys.argv[3:]]
out = {"problems": [str(e) for e in validate_fmu(fmu)]}
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
d = extract(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="s")
s.instantiate()
s.setReal([vr["k"]], [k])
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
rows, t, h = [], 0.0, 1e-3
for u, mode in cases:
    s.setReal([vr["u"]], [u])
    s.setString([vr["mode"]], [mode])
    s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    t += h
    y = s.getReal([vr["y"]])[0]
    sign = s.getString([vr["sign"]])[0]
    rows.append([u, mode, y, sign.decode() if isinstance(sign, bytes) else sign])
out["rows"] = rows
s.setString([vr["mode"]], ["x"])
try:
    s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    out["bad_mode"] = None
except Exception as e:
    out["bad_mode"] = str(e)
try:  # after fmi2Error only fmi2FreeInstance (and reset) may be called
    s.freeInstance()
except Exception:
    pass
shutil.rmtree(d, ignore_errors=True)
print("RAILRIG_JSON " + json.dumps(out), flush=True)
