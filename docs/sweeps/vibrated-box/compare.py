import csv, math, sys
def rows(path):
    return [r for r in csv.DictReader(l for l in open(path) if not l.startswith('#'))]
def ms(v):
    m = sum(v)/len(v)
    if len(v) < 2: return m, float('nan')
    s = math.sqrt(sum((x-m)**2 for x in v)/(len(v)-1)/len(v))
    return m, s
keys = [('heat_flux_base','Q(0) = P'),('t_bottom','T(0)'),('delta','Δ'),('circulation','|Φ|'),('temperature','⟨T⟩'),('c_tot','C_tot'),('collisions_per_second','coll/CPU s')]
out = ["| base | A | f | Aω | Γ | " + " | ".join(k[1] for k in keys) + " |", "|---|---|---|---|---|" + "---|"*len(keys)]
def line(label, A, f, aw, gamma, group):
    cells=[]
    for k,_ in keys:
        v=[abs(float(r[k])) if k=='circulation' else float(r[k]) for r in group]
        m,s=ms(v)
        cells.append(f"{m:.3e}" if k=='collisions_per_second' else f"{m:.4f} ± {s:.4f}")
    out.append(f"| {label} | {A} | {f} | {aw} | {gamma} | " + " | ".join(cells) + " |")
th=[r for r in rows('docs/sweeps/paper-box/runs.csv') if float(r['qn'])==20]
line('thermal (paper-box, qN = 20)', '—', '—', '—', '—', th)
vb=rows('docs/sweeps/vibrated-box/runs.csv')
groups={}
for r in vb: groups.setdefault((r['walls.waveform'], r['walls.amplitude'], r['walls.frequency']), []).append(r)
g=float(vb[0]['gravity'])
for (w,A,f),grp in groups.items():
    A_,f_=float(A),float(f); aw=A_*2*math.pi*f_
    line(w, A, f, f"{aw:.3f}", f"{A_*(2*math.pi*f_)**2/g:.0f}", grp)
print("\n".join(out))
