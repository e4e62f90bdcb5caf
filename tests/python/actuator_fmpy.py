"""rr_actuator under fmpy: validate_fmu, then simulate_fmu with an input table (CSV: time + input columns, one
row per communication point, so fmpy's interpolation returns the rows exactly) and parameter start values (JSON).

Usage: actuator_fmpy.py FMU INPUT.csv PARAMS.json STEP STOP OUT1,OUT2,...
Prints JSON {"problems": [...], "time": [...], "<output>": [...]} at every communication point (t = 0 included)."""
import sys
from fmpy_table import main

main(sys.argv[1:])
