"""rr_bolster under fmpy: validate_fmu, then simulate_fmu with an input table (time + input columns, CSV with a
header, one row per communication point) and parameter start values (JSON object).

Usage: bolster_fmpy.py FMU INPUT.csv PARAMS.json STEP STOP OUT1,OUT2,...
Prints JSON {"problems": [...], "time": [...], "<output>": [...]} (outputs at every communication point,
including t = 0 after initialization)."""
import sys
from fmpy_table import main

main(sys.argv[1:])
