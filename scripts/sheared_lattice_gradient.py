"""The minimum-pressure gradient of still water on a sheared lattice (docs/validation.md, "The
no-slip start-up"): particle i at the origin of a cubic lattice (d0 = 1, re = 2.4), the layers
below it shifted by -delta along x, the pressure p = -z (rho g d0 = 1). Prints, per delta, the
gradient's x part from the difference terms sum (p_j - p_i) e_ij and from the form's reference
term (p_i - p_hat_i) sum e_ij (times Ds/n0), their sum, its z part and i's number density: a
plain numpy sum, no solver.

    .venv/bin/python scripts/sheared_lattice_gradient.py
"""

import numpy as np

RE = 2.4
DIMENSIONS = 3


def weight(r: np.ndarray) -> np.ndarray:
    return np.where((r > 0.0) & (r < RE), RE / np.maximum(r, 1e-12) - 1.0, 0.0)


def main() -> None:
    axis = np.arange(-4, 5)
    lattice = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3) * 1.0
    n0 = weight(np.linalg.norm(lattice, axis=1)).sum()
    print("delta | difference terms, x | reference term, x | gradient, x | gradient, z | n/n0")
    for delta in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5):
        r = lattice.copy()
        r[r[:, 2] < 0.0, 0] -= delta
        distance = np.linalg.norm(r, axis=1)
        w = weight(distance)
        near = w > 0.0
        p = -r[near, 2]
        e = r[near] * (w[near] / distance[near] ** 2)[:, None]
        lowest = min(0.0, p.min())
        difference = DIMENSIONS / n0 * (p[:, None] * e).sum(axis=0)
        reference = DIMENSIONS / n0 * (0.0 - lowest) * e.sum(axis=0)
        total = difference + reference
        print(f"{delta:.1f} | {difference[0]:+.4f} | {reference[0]:+.4f} | {total[0]:+.4f} | "
              f"{total[2]:+.4f} | {w.sum() / n0:.4f}")


if __name__ == "__main__":
    main()
