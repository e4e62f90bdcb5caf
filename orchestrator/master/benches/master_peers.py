"""Peer masters for the criterion bench `master_overhead`: serves timed runs of one .ssp on stdin/stdout so
criterion (iter_custom) measures fmpy, libcosimpy and ecospy in the same run as railrig.

usage: master_peers.py TOOL SSP STEP_NS      TOOL = fmpy | libcosim | ecos
Protocol: prints "READY" (or "UNAVAILABLE <reason>" and exits); then for each line "N" on stdin it runs N
macro steps and prints the seconds they took (time.perf_counter, this process only; the pipe is not timed).
  fmpy:     simulate_ssp(stop_time = N·h): its whole loop, including its per-call setup (criterion's linear
            sampling fits the per-step slope, so the fixed setup cost drops out of the estimate);
  libcosim: one CosimExecution kept open, ex.step(N);
  ecos:     one EcosSimulation kept open, sim.step(N).
"""
import os
import sys
import tempfile
import time
import zipfile

tool, ssp, step_ns = sys.argv[1], sys.argv[2], int(sys.argv[3])
h = step_ns * 1e-9


def serve(run):
    # tools log on stdout too: the protocol lines are marked, the reader skips everything else
    print("PEER READY", flush=True)
    for line in sys.stdin:
        n = int(line)
        t0 = time.perf_counter()
        run(n)
        print("PEER " + repr(time.perf_counter() - t0), flush=True)


if tool == "fmpy":
    from fmpy.ssp.simulation import simulate_ssp

    serve(lambda n: simulate_ssp(ssp, stop_time=n * h, step_size=h))
elif tool == "libcosim":
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    # its default logs every FMI call (trace): that would time the logging, not the master
    log_output_level(CosimLogLevel.ERROR)

    with tempfile.TemporaryDirectory() as d:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(d)
        ex = CosimExecution.from_ssp_file(os.path.join(d, "SystemStructure.ssd"), step_size=step_ns)
        ex.step(10)
        serve(lambda n: ex.step(n))
elif tool == "ecos":
    try:
        from ecospy import EcosSimulation

        sim = EcosSimulation(ssp_path=ssp, step_size=h)
        # ecos applies the SSD's bindings only as a named set (docs/master.md, "Agreement"): the same k = 0.5
        sim.init(parameter_set="railrig")
    except Exception as e:  # not installed (needs Debian's libtbb12) or failed: reported, not hidden
        print("PEER UNAVAILABLE " + str(e).replace("\n", " ")[:300], flush=True)
        sys.exit(0)
    serve(lambda n: sim.step(n))
    sim.terminate()
else:
    print("PEER UNAVAILABLE unknown tool " + tool, flush=True)
