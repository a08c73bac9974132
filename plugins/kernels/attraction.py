"""Pseudo-density relaxation (Clavet et al. 2005, read per PHYSICS-NOTES).

Phase 0: D_A = Σ_B (1 - d/h)² over d < h (the paper's (1 - 2d/S_R)² falls to zero at S_R/2
and grows again: a transcription error). Phase 1: F_A = k ((D_A - D0) + (D_B - D0))/2 (1 - d/h) u,
symmetric in A and B, so F_B = -F_A and momentum is conserved.
"""


def constants(params):
    return {"range": params["range"], "stiffness": params["stiffness"], "rest_density": params["rest_density"]}


def reach(range):
    return range


def density(d, range):
    q = 1.0 - d / range
    return q * q


def pair(d, ux, uy, uz, pseudo_density_i, pseudo_density_j, range, stiffness, rest_density):
    f = stiffness * (0.5 * (pseudo_density_i + pseudo_density_j) - rest_density) * (1.0 - d / range)
    return f * ux, f * uy, f * uz
