"""One line per run of rk_fixed.py output (JSON lines): python experiments/fixed_step/show.py FILE.jsonl ..."""
import json, sys
for f in sys.argv[1:]:
    print("==", f)
    for l in open(f):
        r=json.loads(l)
        rough=" ".join(f"{k[6:-4]} {v:.3g}" for k,v in r.items() if k.startswith('rough'))
        if r['success']:
            print(f"{r['scheme']} {r['h_s']:.3g} {r['d_mm']:.0f} ok v={r['v']:.4f} f={r['f']:.3f} rear={r['rear_return_ms']:.3f} fl={r['p2_fluct_braking_mpa']:.3f} pk={r['p2_peak_braking_mpa']:.2f} front={r['front_ms']:.3f} wall={r['wall_s']} | rough {rough}")
        else:
            print(f"{r['scheme']} {r['h_s']:.3g} {r['d_mm']:.0f} FAIL {r.get('message','')[:100]} | " + " ".join(f"{k}={v:.4g}" for k,v in r.items() if k.endswith('raw')) + " | rough " + rough)
