"""Shared by the *_fmpy.py drivers: validate an FMU with fmpy, then simulate_fmu it with an input table.

The table is a CSV file with a header row (time + input columns) and one row per communication point, so fmpy's
interpolation returns the rows exactly; start values come from a JSON object. The result is the dict the Rust tests
read: {"problems": [...], "time": [...], "<output>": [...]} at every communication point, t = 0 included."""
import contextlib, json, sys
import numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu


def simulate_table(fmu, table, params, step, stop, outputs):
    problems = [str(e) for e in validate_fmu(fmu)]
    with open(table) as f:
        names = f.readline().strip().split(',')
    data = np.loadtxt(table, delimiter=',', skiprows=1, ndmin=2)
    signals = np.zeros(data.shape[0], dtype=[(n, np.float64) for n in names])
    for i, n in enumerate(names):
        signals[n] = data[:, i]
    with open(params) as f:
        start_values = json.load(f)
    # fmpy prints "missing input" warnings for unconnected inputs (held at their starts) on stdout, which
    # carries the JSON result: send them to stderr.
    with contextlib.redirect_stdout(sys.stderr):
        res = simulate_fmu(fmu, start_values=start_values, input=signals, output=outputs, step_size=step,
                           output_interval=step, stop_time=stop, fmi_type='CoSimulation')
    out = {"problems": problems, "time": res['time'].tolist()}
    for n in outputs:
        out[n] = res[n].tolist()
    return out


def main(argv):
    """argv = FMU INPUT.csv PARAMS.json STEP STOP OUT1,OUT2,... → prints the JSON result."""
    fmu, table, params, step, stop, outputs = argv[0], argv[1], argv[2], float(argv[3]), float(argv[4]), argv[5].split(',')
    print(json.dumps(simulate_table(fmu, table, params, step, stop, outputs)))
