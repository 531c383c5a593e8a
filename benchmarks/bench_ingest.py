"""Benchmark ``drillproc ingest`` against plain pandas / h5py reads of the same file.

Generates (in /tmp, never in the repository) a synthetic 4-channel Testlab-style
text export of ``--seconds`` s at ``--fs`` Hz (the default, 60 s at 131072 Hz with
10 significant digits, is about 500 MB) and the same signal as an HDF5 export,
then times, each in its own subprocess so peak memory (ru_maxrss) is per run:

* ``pandas.read_csv`` of the whole text file (C engine, float64) - the reference; pandas 3.1 and
  newer parse a large local file in several threads (one per core here), so it is timed both as it
  comes and held to one thread (``mode.max_threads = 1``, the C parser of pandas 2);
* the same job done plainly: ``pandas.read_csv``, a sha256 of the file and an h5py write of the
  channels, one after the other - what ingest does besides its checks;
* ``drillproc ingest`` of the text file into the canonical HDF5;
* ``drillproc ingest`` of the gzip-compressed text (optional, ``--gzip``);
* an h5py read of every dataset of the HDF5 export - the reference;
* ``drillproc ingest`` of the HDF5 export;
* with ``--mat``: ``drillproc ingest`` of the same signal as Testlab-style MATLAB v5 (read whole by
  scipy) and v7.3 (HDF5, streamed) exports, one struct per channel, beside an h5py read of the v7.3
  file's four sample datasets - the reference.

Usage::

    python benchmarks/bench_ingest.py [--seconds 60] [--fs 131072] [--gzip] [--mat] [--repeat 3] [--keep]

Times are the best of ``--repeat`` runs (the machine is shared); peak memory is the largest.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
kind, path, out = sys.argv[1], sys.argv[2], sys.argv[3]
t0 = time.perf_counter()
if kind in ("pandas", "pandas_serial"):
    import numpy as np, pandas as pd
    from pipeline.io import text
    if kind == "pandas_serial" and "max_threads" in dir(pd.options.mode):
        pd.set_option("mode.max_threads", 1)    # pandas >= 3.1 parses a local file in threads by default
    lay = text.analyse(path)
    df = pd.read_csv(path, sep="\t", skiprows=lay.data_start, header=None, dtype=np.float64, engine="c")
    n = len(df)
elif kind == "pandas_job":
    # the same job done plainly: parse, checksum, write the channels to HDF5 (one thread each, in turn)
    import hashlib, h5py, numpy as np, pandas as pd
    from pipeline.io import text
    lay = text.analyse(path)
    df = pd.read_csv(path, sep="\t", skiprows=lay.data_start, header=None, dtype=np.float64, engine="c")
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 22), b""):
            h.update(block)
    with h5py.File(out, "w") as h5:
        for j in range(1, df.shape[1]):
            h5.create_dataset(f"P{j}", data=df[j].to_numpy())
    n = len(df)
elif kind == "h5py_mat73":
    import h5py, numpy as np
    with h5py.File(path, "r") as h5:
        arrays = [h5[k]["y_values"]["values"][()] for k in h5 if k.startswith("Signal")]
    n = arrays[0].size
elif kind == "h5py":
    import h5py, numpy as np
    with h5py.File(path, "r") as h5:
        arrays = [h5["measurement"][k][()] for k in h5["measurement"]]
    n = len(arrays[0])
else:
    import warnings
    from pipeline.ingest import ingest
    with ingest(path, out, force=True) as rec:
        n = rec.n_samples
dt = time.perf_counter() - t0
print(json.dumps({"seconds": dt, "rows": n,
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""


def run_child(kind: str, path: Path, out: Path) -> dict:
    res = subprocess.run([sys.executable, "-c", CHILD, kind, str(path), str(out)], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return json.loads(res.stdout.strip().splitlines()[-1])


def generate(folder: Path, seconds: float, fs: float, gzip: bool, mat: bool = False):
    paths = {"text": folder / "bench.txt", "h5": folder / "bench_export.h5"}
    if gzip:
        paths["gzip"] = folder / "bench.txt.gz"
    if mat:
        paths["mat5"] = folder / "bench_v5.mat"
        paths["mat73"] = folder / "bench_v73.mat"
    if all(p.exists() for p in paths.values()):
        print(f"reusing the files in {folder}", file=sys.stderr)
        return paths
    import numpy as np

    from pipeline import Recording
    from pipeline.io import writers

    n = int(round(seconds * fs))
    t = np.arange(n) / fs
    rng = np.random.default_rng(0)
    channels = {}
    for i in range(1, 5):
        # percussion-like: a 50 Hz pressure cycle of 10-20 MPa with noise (synthetic)
        channels[f"P{i}"] = 1.5e7 + 5e6 * np.sin(2 * np.pi * 50.0 * t + i) + rng.normal(0, 2e4, n)
    rec = Recording(channels, fs, synthetic=True, header={"Project": "benchmark (synthetic)"})
    t0 = time.perf_counter()
    writers.write_testlab_text(rec, paths["text"], force=True)
    writers.write_h5_export(rec, paths["h5"], force=True)
    if gzip:
        writers.write_testlab_text(rec, paths["gzip"], force=True)
    if mat:
        writers.write_mat(rec, paths["mat5"], grouped=False, force=True)
        writers.write_mat(rec, paths["mat73"], grouped=False, version="7.3", force=True)
    print(f"generated {n} samples x 4 channels in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return paths


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--fs", type=float, default=131072.0)
    ap.add_argument("--gzip", action="store_true", help="also time the gzip-compressed text")
    ap.add_argument("--mat", action="store_true", help="also time MATLAB v5 and v7.3 exports of the signal")
    ap.add_argument("--keep", action="store_true", help="keep the generated files")
    ap.add_argument("--repeat", type=int, default=3, help="runs per case; the best time is reported")
    ap.add_argument("--dir", default=None, help="where to generate (default: a new folder in /tmp)")
    ap.add_argument("--generate-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    folder = Path(args.dir or tempfile.mkdtemp(prefix="drillproc-bench-", dir="/tmp"))
    folder.mkdir(parents=True, exist_ok=True)
    if args.generate_only:
        generate(folder, args.seconds, args.fs, args.gzip, args.mat)
        return
    # generate in a child so this process stays small: a forked child's ru_maxrss counts the parent's pages
    subprocess.run([sys.executable, __file__, "--generate-only", "--dir", str(folder), "--seconds", str(args.seconds),
                    "--fs", str(args.fs)] + (["--gzip"] if args.gzip else []) + (["--mat"] if args.mat else []),
                   check=True)
    paths = generate(folder, args.seconds, args.fs, args.gzip, args.mat)
    out = folder / "out.h5"
    rows = []
    import pandas as pd

    print(f"pandas {pd.__version__}", flush=True)
    plan = [("pandas.read_csv (reference)", "pandas", paths["text"]),
            ("pandas.read_csv, one thread", "pandas_serial", paths["text"]),
            ("pandas + sha256 + h5py write", "pandas_job", paths["text"]),
            ("drillproc ingest, text", "ingest", paths["text"])]
    if args.gzip:
        plan.append(("drillproc ingest, text.gz", "ingest", paths["gzip"]))
    plan += [("h5py read (reference)", "h5py", paths["h5"]), ("drillproc ingest, HDF5 export", "ingest", paths["h5"])]
    if args.mat:
        plan += [("drillproc ingest, MATLAB v5", "ingest", paths["mat5"]),
                 ("h5py read of v7.3 (reference)", "h5py_mat73", paths["mat73"]),
                 ("drillproc ingest, MATLAB v7.3", "ingest", paths["mat73"])]
    for label, kind, path in plan:
        runs = [run_child(kind, path, out) for _ in range(args.repeat)]
        r = min(runs, key=lambda x: x["seconds"])   # best of N: the machine is shared
        r["peak_mb"] = max(x["peak_mb"] for x in runs)
        size_mb = path.stat().st_size / 1e6
        r.update(label=label, file_mb=size_mb, mb_per_s=size_mb / r["seconds"])
        rows.append(r)
        print(f"{label:<32} {size_mb:8.1f} MB  {r['seconds']:7.2f} s  {r['mb_per_s']:7.1f} MB/s  "
              f"peak {r['peak_mb']:7.0f} MB  rows {r['rows']}", flush=True)
    if not args.keep:
        for p in list(paths.values()) + [out]:
            p.unlink(missing_ok=True)
        if not args.dir:
            folder.rmdir()
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
