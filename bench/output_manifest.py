"""Hashes of the outputs under a folder, for bench/output_manifest.sh: one line per HDF5 dataset,
CSV/text body and JSON body, with fields that differ between identical runs (paths, times, git
revision, configs, provenance) left out and the folder's own path replaced by OUT.
Usage: output_manifest.py FOLDER > manifest.txt"""
import sys, os, hashlib, json, re
import h5py, numpy as np
root = sys.argv[1]
AROOT=os.path.abspath(root)
def norm(t): return re.sub(r'\S*/bin/splash','BIN',t.replace(AROOT,'OUT'))
SKIP = re.compile(r'(git|revision|time|date|host|elapsed|seconds|wall|provenance|config|command|version|path|dir|file|_s$|per_frame|ms|created|source)', re.I)
def h(b): return hashlib.sha1(b).hexdigest()[:12]
out = []
for dp, dn, fn in sorted(os.walk(root)):
    dn.sort()
    for f in sorted(fn):
        p = os.path.join(dp, f); r = os.path.relpath(p, root)
        if f in ('manifest.txt','log.txt','stderr.txt'): continue
        try:
            if f.endswith('.h5'):
                with h5py.File(p, 'r') as F:
                    def v(name, obj):
                        if isinstance(obj, h5py.Dataset) and not SKIP.search(name.split('/')[-1]):
                            try: a = obj[()]
                            except Exception as e: a = str(e)
                            out.append(f"{r}:{name} {h(np.asarray(a).tobytes() if not isinstance(a,str) else a.encode())}")
                    F.visititems(v)
            elif f.endswith('.csv') or f.endswith('.txt'):
                lines = [l for l in open(p, errors='replace') if not l.startswith('#') and not SKIP.search(l[:40]) ]
                if f=='stdout.txt': lines=[re.sub(r'[0-9.]+ ?(ms|s)\b','T',l) for l in lines]
                out.append(f"{r} {h(norm(''.join(lines)).encode())}")
            elif f.endswith('.json'):
                def strip(x):
                    if isinstance(x, dict): return {k: strip(v) for k, v in x.items() if not SKIP.search(k)}
                    if isinstance(x, list): return [strip(v) for v in x]
                    return x
                out.append(f"{r} {h(norm(json.dumps(strip(json.load(open(p))), sort_keys=True)).encode())}")
            else:
                out.append(f"{r} present")
        except Exception as e:
            out.append(f"{r} ERROR {e}")
print("\n".join(out))
