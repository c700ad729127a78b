"""The conductive state of `granconv theory` against the MD below onset.

Usage: python3 docs/theory/compare.py SWEEP_DIR [GRANCONV]
SWEEP_DIR: a finished sweep of docs/theory/knudsen-sweep.toml (its
aggregated.csv); GRANCONV: the binary (default target/release/granconv).
Prints a Markdown table: per (N, qN) the Knudsen number, the MD's Δ, Q(0),
T of the end rows (mean ± standard error over seeds), the theory's with the
kinetic temperature jump and with none, and the relative differences.
Standard library only.
"""
import csv
import json
import subprocess
import sys
import tempfile

sweep = sys.argv[1]
binary = sys.argv[2] if len(sys.argv) > 2 else "target/release/granconv"
lines = [l for l in open(f"{sweep}/aggregated.csv") if not l.startswith("#")]
rows = list(csv.DictReader(lines))

print("| N | qN | Kn | quantity | MD | theory, kinetic jump | (MD − theory)/theory | theory, no jump | (MD − theory)/theory |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    n, qn = r["system.n"], r["collisions.qn"]
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [binary, "theory", "--set", f"system.n={n}", "--set", f"collisions.qn={qn}",
             "--set", "walls.sides=elastic", "--no-onset", "--out", out],
            check=True, capture_output=True)
        t = json.load(open(f"{out}/theory.json"))
    kin, none = t["conductive"], t["conductive_other_jump"]
    for label, md, th in [
        ("Δ", "delta", "delta"),
        ("Q(0)", "heat_flux_base", "heat_flux_base"),
        ("T bottom row", "t_bottom", "t_bottom_row"),
        ("T top row", "t_top", "t_top_row"),
    ]:
        m, e = float(r[f"{md}_mean"]), float(r[f"{md}_stderr"])
        a, b = kin[th], none[th]
        print(f"| {n} | {qn} | {kin['knudsen']:.4f} | {label} | {m:.4f} ± {e:.4f} | {a:.4f} | {(m - a) / a:+.1%} | {b:.4f} | {(m - b) / b:+.1%} |")
