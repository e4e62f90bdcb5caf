"""Run an .ssp in ecospy (ecos, fixed-step Jacobi); print values after each step as JSON.

usage: master_ecos.py SSP STEP_NS STEPS VAR [VAR ...]     (VAR = component.variable, Real)
Prints {"ecos": {VAR: [...]}} or {"ecos_error": "..."} when ecospy cannot run (it needs Debian's libtbb12).
ecos names variables "component::variable".
"""
import json
import sys

ssp, step_ns, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
variables = sys.argv[4:]
out = {}
try:
    from ecospy import EcosSimulation

    with EcosSimulation(ssp_path=ssp, step_size=step_ns * 1e-9) as sim:
        sim.init()
        ids = [v.replace(".", "::", 1) for v in variables]
        rows = {v: [] for v in variables}
        for n in range(steps):
            sim.step(1)
            for v, i in zip(variables, ids):
                rows[v].append(sim.get_real(i))
        out["ecos"] = rows
        out["ecos_time"] = sim.get_time()
        sim.terminate()
except Exception as e:
    out["ecos_error"] = str(e)[:500]
print("RAILRIG_JSON " + json.dumps(out), flush=True)
