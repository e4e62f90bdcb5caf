"""Run an .ssp in ecospy (ecos, fixed-step Jacobi); print values after each step as JSON.

usage: master_ecos.py SSP STEP_NS STEPS PARAMETER_SET VAR [VAR ...]     (VAR = component.variable, Real)

ecos reads the SSD's parameter bindings into sets named by their ssv:ParameterSet name and applies a set only
when init() is given its name, so the .ssp runs twice: with init(parameter_set=PARAMETER_SET) ("ecos") and
with a plain init() ("ecos_plain", what the ecos CLI does: no binding applied).
Prints {"ecos": {VAR: [...]}, "ecos_plain": {...}} or {"ecos_error": "..."} when ecospy cannot run (it needs
Debian's libtbb12). ecos names variables "component::variable".
"""
import json
import sys

ssp, step_ns, steps, parameter_set = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
variables = sys.argv[5:]
out = {}


def run(parameter_set):
    from ecospy import EcosSimulation

    with EcosSimulation(ssp_path=ssp, step_size=step_ns * 1e-9) as sim:
        if parameter_set is None:
            sim.init()
        else:
            sim.init(parameter_set=parameter_set)
        ids = [v.replace(".", "::", 1) for v in variables]
        rows = {v: [] for v in variables}
        for n in range(steps):
            sim.step(1)
            for v, i in zip(variables, ids):
                rows[v].append(sim.get_real(i))
        t = sim.get_time()
        sim.terminate()
    return rows, t


try:
    out["ecos"], out["ecos_time"] = run(parameter_set)
    out["ecos_plain"], _ = run(None)
except Exception as e:
    out["ecos_error"] = str(e)[:500]
print("RAILRIG_JSON " + json.dumps(out), flush=True)
