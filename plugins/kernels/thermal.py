"""Pair heat exchange: q_A = g_AB (T_B - T_A) within d < 2 (r_A + r_B), g_AB = (g_A + g_B)/2.

The paper's T = i (B_tcp / A_tcp) ((A_ter + B_ter)/2) (B_r - A_r) reads the radii where the
temperatures are meant, and its capacity ratio does not conserve Σ c T when capacities differ.
Here the pair moves heat (W), antisymmetric in A and B; ``advance`` turns it into temperature:
T_A += dt q_A / c_A (explicit), so Σ c T changes by dt Σ q = 0 up to round-off.
"""


def constants(params):
    return {"hold_fixed": 1.0 if params["hold_fixed"] else 0.0}


ON_REACH = 1e-5  # a pair within this relative distance of the reach is out, whatever the round-off


def reach(radius_i, radius_j):
    """2 (r_A + r_B), less ON_REACH of it: the law is a step at the reach, so a lattice whose shell
    lies on it (a cubic block at its default spacing 2r: the 2s shell at 4r) would couple pair by
    pair as the positions' round-off falls; the pairs there are consistently out (d < reach,
    strict). 1e-5 also covers ``precision: float32`` copies (round-off 6e-8 of a coordinate)
    within about 80 reaches of the origin; a lattice compressed onto the reach is physics."""
    return 2.0 * (radius_i + radius_j) * (1.0 - ON_REACH)


def pair(temperature_i, temperature_j, conductance_i, conductance_j):
    return 0.5 * (conductance_i + conductance_j) * (temperature_j - temperature_i)


def advance(dt, temperature, heat, heat_capacity, inv_mass, hold_fixed):
    if inv_mass == 0.0 and hold_fixed > 0.0:
        return temperature
    return temperature + dt * heat / heat_capacity


def time_step(state, constants, tables):
    """Thermal: c / g_total, g_total ~ 12 neighbours times the largest conductance (the
    explicit temperature update is stable while dt Σ g / c < 1)."""
    g = float(state.conductance.max()) if state.n else 0.0
    if g <= 0:
        return {}
    return {"thermal": float(state.heat_capacity.min()) / (12.0 * g)}
