"""Logged fuel of mission OC files: integrates `/time/fuel_rate_lph` (bin means, `opcycle.time` step)
and reads the mission distance from `opcycle.mission`. Prints one line per file: litres, km,
l/100 km. Used to set `opcycle sim` results beside the logged fuel (docs/sim.md).
Run: python scripts/logged_fuel.py DIR_OR_FILES..."""
import struct
import sys
from pathlib import Path

from mcap.reader import make_reader

files = []
for a in sys.argv[1:]:
    p = Path(a)
    files += sorted(p.rglob("*.oc.mcap")) if p.is_dir() else [p]
for f in files:
    with open(f, "rb") as fh:
        r = make_reader(fh)
        meta = {m.name: m.metadata for m in r.iter_metadata()}
        step = float(meta["opcycle.time"]["step_s"])
        dist_km = float(meta["opcycle.mission"]["distance_m"]) / 1000.0
        litres = 0.0
        n = 0
        for _, ch, msg in r.iter_messages(topics=["/time/fuel_rate_lph"]):
            v = struct.unpack("<d", msg.data[-8:])[0]
            if v == v:
                litres += v * step / 3600.0
                n += 1
    print(f"{f}: logged {litres:.3f} L over {dist_km:.3f} km = {100 * litres / dist_km:.2f} l/100km ({n} bins)")
