"""rr_player judged by fmpy: validate_fmu, then simulate_fmu with start values (JSON) and no inputs.
argv = FMU PARAMS.json STEP STOP OUT1,OUT2,... -> prints {"problems": [...], "time": [...], "<output>": [...]}."""
import contextlib, json, sys
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

fmu, params, step, stop, outputs = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), sys.argv[5].split(',')
problems = [str(e) for e in validate_fmu(fmu)]
with open(params) as f:
    start_values = json.load(f)
with contextlib.redirect_stdout(sys.stderr):
    res = simulate_fmu(fmu, start_values=start_values, output=outputs, step_size=step, output_interval=step,
                       stop_time=stop, fmi_type='CoSimulation')
out = {"problems": problems, "time": res['time'].tolist()}
for n in outputs:
    out[n] = res[n].tolist()
print(json.dumps(out))
