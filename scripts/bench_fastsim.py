"""Times NREL FASTSim 3.1 (its Rust core, history kept: save_interval 1) on its class-8 line-haul truck
(`Line_Haul_Conv.yaml`) over the HHDDT cruise cycle (`HHDDTCruiseSmooth.csv` with `cycRoadType` dropped).
Prints one JSON line: steps, simulated seconds, median wall seconds per run, ns per step, simulated s per
wall s, and the fuel energy. Used by `examples/bench_sim.rs`; run alone with
`python scripts/bench_fastsim.py data/fastsim`."""
import json
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import fastsim as fsim
import pandas as pd

warnings.filterwarnings("ignore")
d = Path(sys.argv[1] if len(sys.argv) > 1 else "data/fastsim")
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 30
veh = fsim.Vehicle.from_f2_file(str(d / "Line_Haul_Conv.yaml"))
df = pd.read_csv(d / "HHDDTCruiseSmooth.csv").drop(columns=["cycRoadType"])
with tempfile.TemporaryDirectory() as tmp:
    p = Path(tmp) / "hhddt.csv"
    df.to_csv(p, index=False)
    cyc = fsim.Cycle.from_file(str(p))
walls = []
for _ in range(reps):
    v = veh.copy()
    v.set_save_interval(1)
    sd = fsim.SimDrive(v, cyc.copy())
    t = time.perf_counter()
    sd.walk()
    walls.append(time.perf_counter() - t)
steps = cyc.len() - 1
sim_s = float(df["cycSecs"].iloc[-1] - df["cycSecs"].iloc[0])
w = statistics.median(walls)
out = sd.to_dict()
fuel_j = out["veh"]["pt_type"]["Conv"]["fc"]["state"]["energy_fuel_joules"]
print(json.dumps({"steps": steps, "sim_s": sim_s, "wall_s_median": w, "ns_per_step": w / steps * 1e9, "sim_s_per_wall_s": sim_s / w, "fuel_mj": fuel_j / 1e6, "reps": reps}))
