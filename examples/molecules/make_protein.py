#!/usr/bin/env python3
"""Writes a synthetic protein-sized molecule (a bundle of 12 alpha helices,
40 residues each, about 4,300 atoms) as protein.pdb and protein.xyz here.

The geometry is idealized, not a real structure: each residue's backbone
(N, CA, C, O) sits on an alpha helix (1.5 A rise, 100 degrees per residue)
and a side chain of 1-4 atoms (C, N, O, S) points outwards. Deterministic
(fixed seed), so the examples and pictures can be remade exactly.
Usage: python3 make_protein.py
"""
import math
import os
import random

rng = random.Random(1993)
here = os.path.dirname(os.path.abspath(__file__))
atoms = []  # (name, element, residue index, x, y, z)

# Backbone atoms: (name, element, radius from the helix axis, phase offset, rise offset).
backbone = [("N", "N", 1.55, -28.0, -0.45), ("CA", "C", 2.30, 0.0, 0.0),
            ("C", "C", 1.65, 30.0, 0.55), ("O", "O", 2.05, 52.0, 1.45)]
side = ["C", "C", "O", "N", "C", "S"]

for h in range(12):
    cx, cy = 10.0 * (h % 4) - 15.0, 10.0 * (h // 4) - 10.0
    up = 1 if h % 2 == 0 else -1  # antiparallel neighbours
    phase0 = rng.uniform(0, 360)
    for r in range(40):
        residue = h * 40 + r
        z0 = up * (1.5 * r - 30.0)
        for name, el, rad, dphi, dz in backbone:
            phi = math.radians(phase0 + 100.0 * r + dphi)
            atoms.append((name, el, residue, cx + rad * math.cos(phi), cy + rad * math.sin(phi),
                          z0 + up * dz))
        # The side chain: outwards from CA, 1.5 A per atom.
        phi = math.radians(phase0 + 100.0 * r)
        for k in range(rng.randint(1, 4)):
            rad = 3.3 + 1.45 * k
            el = "C" if k == 0 else rng.choice(side)
            atoms.append(("CB" if k == 0 else "X%d" % k, el, residue,
                          cx + rad * math.cos(phi + 0.15 * k), cy + rad * math.sin(phi + 0.15 * k),
                          z0 + up * 0.4 * k))

with open(os.path.join(here, "protein.pdb"), "w") as f:
    f.write("REMARK   synthetic 12-helix bundle written by make_protein.py (not a real structure)\n")
    for i, (name, el, res, x, y, z) in enumerate(atoms, 1):
        f.write("ATOM  %5d %-4s ALA A%4d    %8.3f%8.3f%8.3f  1.00  0.00          %2s\n"
                % (i % 100000, name if len(name) == 4 else " " + name, res % 10000, x, y, z, el))
    f.write("END\n")
with open(os.path.join(here, "protein.xyz"), "w") as f:
    f.write("%d\nsynthetic 12-helix bundle (make_protein.py)\n" % len(atoms))
    for name, el, res, x, y, z in atoms:
        f.write("%s %.3f %.3f %.3f\n" % (el, x, y, z))
print(len(atoms), "atoms")
