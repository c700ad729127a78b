"""Onsets of granular hydrodynamics across system sizes and Froude numbers.

Usage: python3 docs/theory/scan.py [GRANCONV]
Runs `granconv theory` (default binary target/release/granconv) for the
paper's box (area fraction 0.18, square) at several N (Fr = 0.1) and several
Fr (N = 2300), with both wall conditions, and prints a Markdown table of the
critical qN of the box and of the channel of the same size. Standard library only.
"""
import json
import subprocess
import sys
import tempfile

binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/granconv"


def onsets(sets, jump):
    with tempfile.TemporaryDirectory() as out:
        args = [binary, "theory", "--jump", jump, "--out", out]
        for s in sets:
            args += ["--set", s]
        subprocess.run(args, check=True, capture_output=True)
        t = json.load(open(f"{out}/theory.json"))
    o = t["onset"]
    fmt = lambda x: "none" if x is None else f"{x['qn_critical']:.2f} (j = {x['mode_number']})"
    return t["conductive"]["knudsen"], fmt(o["box_walls"]), fmt(o["channel"])


print("| N | Fr | Kn | box qN_c, kinetic jump | box qN_c, no jump | channel qN_c, kinetic jump | channel qN_c, no jump |")
print("|---|---|---|---|---|---|---|")
cases = [(n, 0.1) for n in (575, 1150, 2300, 4600, 9200)] + [(2300, f) for f in (0.025, 0.05, 0.2, 0.4)]
for n, fr in cases:
    sets = [f"system.n={n}", f"system.froude={fr}"]
    kn, box_k, ch_k = onsets(sets, "kinetic")
    _, box_n, ch_n = onsets(sets, "none")
    print(f"| {n} | {fr} | {kn:.4f} | {box_k} | {box_n} | {ch_k} | {ch_n} |")
