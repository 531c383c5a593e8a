"""One line per run of rk_fixed.py / rk_adaptive.py output (JSON lines).

    python scripts/fixed_step/show.py FILE.jsonl ...
"""
import argparse
import json

ap = argparse.ArgumentParser(description="One line per run of rk_fixed.py / rk_adaptive.py output.")
ap.add_argument("files", nargs="+", help="JSON-lines files written by rk_fixed.py or rk_adaptive.py")
for path in ap.parse_args().files:
    print("==", path)
    for line in open(path):
        r = json.loads(line)
        rough = " ".join(f"{k[6:-4]} {v:.3g}" for k, v in r.items() if k.startswith("rough"))
        head = f"{r['scheme']} {r['h_s']:.3g} {r['d_mm']:.0f}"
        if r["success"]:
            print(f"{head} ok v={r['v']:.4f} f={r['f']:.3f} rear={r['rear_return_ms']:.3f} "
                  f"fl={r['p2_fluct_braking_mpa']:.3f} pk={r['p2_peak_braking_mpa']:.2f} front={r['front_ms']:.3f} "
                  f"wall={r['wall_s']} | rough {rough}")
        else:
            raw = " ".join(f"{k}={v:.4g}" for k, v in r.items() if k.endswith("raw"))
            print(f"{head} FAIL {r.get('message', '')[:100]} | {raw} | rough {rough}")
