"""rr_twr driving rr_linplant in one fmpy co-simulation (FMU2Slave, Jacobi: at every communication point
both FMUs' outputs are read, then copied to the other's inputs, then both step), plus fmpy's validate_fmu of
both FMUs and the linear plant's analytic FRF rebuilt from docs/ports.md with scipy.

Usage: twr_fmpy.py TWR.fmu LINPLANT.fmu SETTINGS.json
SETTINGS: {"h", "stop", "twr": {name: value}, "plant": {name: value}, "frf_freqs": [Hz...]}
Prints JSON {"problems_twr", "problems_plant", "final": {output: value}, "u7": [...], "phase": [...],
"iteration": [...], "frf": [[re, im] per (f, output, input)]}."""
import contextlib, json, sys
import numpy as np
from scipy.signal import cont2discrete
from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

twr_path, plant_path, settings_path = sys.argv[1:4]
with open(settings_path) as f:
    cfg = json.load(f)
h, stop = cfg["h"], cfg["stop"]


def open_fmu(path, name):
    md = read_model_description(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    s.instantiate()
    return md, s, {v.name: v for v in md.modelVariables}


def set_start(s, vars_, values):
    for n, x in values.items():
        v = vars_[n]
        if v.type == "Real":
            s.setReal([v.valueReference], [float(x)])
        elif v.type == "Integer":
            s.setInteger([v.valueReference], [int(x)])
        elif v.type == "Boolean":
            s.setBoolean([v.valueReference], [bool(x)])
        else:
            s.setString([v.valueReference], [str(x)])


out = {}
with contextlib.redirect_stdout(sys.stderr):
    out["problems_twr"] = [str(e) for e in validate_fmu(twr_path)]
    out["problems_plant"] = [str(e) for e in validate_fmu(plant_path)]
    tmd, twr, tv = open_fmu(twr_path, "twr")
    pmd, plant, pv = open_fmu(plant_path, "plant")
    for s, vs, values in ((twr, tv, cfg["twr"]), (plant, pv, cfg["plant"])):
        s.setupExperiment(startTime=0.0)
        set_start(s, vs, values)
        s.enterInitializationMode()
        s.exitInitializationMode()
    u_twr = [tv[f"u{j}"].valueReference for j in range(1, 7)]
    u_plant = [pv[f"u{j}"].valueReference for j in range(1, 7)]
    y_plant = [pv[f"y{i}"].valueReference for i in range(1, 13)]
    y_twr = [tv[f"y{i}"].valueReference for i in range(1, 13)]
    u7, ph, it = tv["u7"].valueReference, tv["phase"].valueReference, tv["iteration"].valueReference
    n = int(round(stop / h))
    rec_u7, rec_phase, rec_it = [], [], []
    for k in range(n):
        t = k * h
        u = twr.getReal(u_twr)
        y = plant.getReal(y_plant)
        rec_u7.append(twr.getReal([u7])[0])
        p, i = twr.getInteger([ph, it])
        rec_phase.append(p)
        rec_it.append(i)
        plant.setReal(u_plant, u)
        twr.setReal(y_twr, y)
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        twr.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    names = ["err_max", "beta"] + [f"err{i}" for i in range(1, 17)]
    final = dict(zip(names, twr.getReal([tv[x].valueReference for x in names])))
    final["phase"], final["iteration"] = twr.getInteger([ph, it])
    out["final"], out["u7"], out["phase"], out["iteration"] = final, rec_u7, rec_phase, rec_it
    twr.terminate(); twr.freeInstance(); plant.terminate(); plant.freeInstance()


# The analytic FRF of rr_linplant, from its documented generator and continuous model, discretised by scipy.
def splitmix(seed):
    m = (1 << 64) - 1
    x = seed
    while True:
        x = (x + 0x9E3779B97F4A7C15) & m
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
        yield z ^ (z >> 31)


p = cfg["plant"]
seed, nm, f1, f2, zeta = int(p["seed"]), int(p["n_modes"]), float(p["f1"]), float(p["f2"]), float(p["zeta"])
g = splitmix(seed)
uni = lambda: ((next(g) >> 11) + 0.5) / 2.0 ** 53
def normal():
    a, b = uni(), uni()
    return np.sqrt(-2.0 * np.log(a)) * np.cos(2.0 * np.pi * b)
b = np.array([[normal() for _ in range(6)] for _ in range(nm)])
c = np.array([[normal() for _ in range(nm)] for _ in range(12)])
fr = [f1 * (f2 / f1) ** (r / (nm - 1)) if nm > 1 else f1 for r in range(nm)]
A = np.zeros((2 * nm, 2 * nm)); B = np.zeros((2 * nm, 6)); C = np.zeros((12, 2 * nm))
for r, fq in enumerate(fr):
    w = 2 * np.pi * fq
    A[2 * r, 2 * r + 1] = 1.0
    A[2 * r + 1, 2 * r] = -w * w
    A[2 * r + 1, 2 * r + 1] = -2 * zeta * w
    B[2 * r + 1, :] = b[r]
    C[:, 2 * r] = -w * w * c[:, r]
    C[:, 2 * r + 1] = -2 * zeta * w * c[:, r]
D = c @ b
Ad, Bd, _, _, _ = cont2discrete((A, B, C, D), h, method="zoh")
frf = []
for fq in cfg["frf_freqs"]:
    z = np.exp(2j * np.pi * fq * h)
    H = z * C @ np.linalg.solve(z * np.eye(2 * nm) - Ad, Bd) + D
    frf += [[v.real, v.imag] for v in H.ravel()]
out["frf"] = frf
print(json.dumps(out))
