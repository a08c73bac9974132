"""Contact law: F_A = (k_eff δ - c v_n) u for δ = r_A + r_B - d > 0 (a spring-dashpot).

u points from B to A, v_n = (v_A - v_B)·u (negative while approaching); k_eff = k (linear) or
k sqrt(δ) (hertz). The dashpot c = 2 ζ sqrt(k_eff μ), μ = 1/(1/m_A + 1/m_B) (a fixed particle
has 1/m = 0), with ζ from the restitution e: ζ = -ln e / sqrt(π² + ln² e), ζ = 1 (critical) for
e = 0. For the linear law this is exact: a contact that ends when δ returns to 0 leaves with
e times its approach speed. The force is not clipped at zero: clipping would make e = 0
unreachable (the pair leaves as soon as the dashpot outweighs the spring).
"""
import math


def constants(params):
    e = params["restitution"]
    zeta = 1.0 if e <= 0.0 else -math.log(e) / math.sqrt(math.pi ** 2 + math.log(e) ** 2)
    return {"stiffness": params["stiffness"], "zeta": zeta, "hertz": 1.0 if params["law"] == "hertz" else 0.0}


def reach(radius_i, radius_j):
    return radius_i + radius_j


def pair(d, ux, uy, uz, vn, radius_i, radius_j, inv_mass_i, inv_mass_j, stiffness, zeta, hertz):
    overlap = radius_i + radius_j - d
    if overlap <= 0.0:
        return 0.0, 0.0, 0.0
    k = stiffness * math.sqrt(overlap) if hertz > 0.0 else stiffness
    inv_mu = inv_mass_i + inv_mass_j
    c = 2.0 * zeta * math.sqrt(k / inv_mu) if inv_mu > 0.0 else 0.0
    fn = k * overlap - c * vn
    return fn * ux, fn * uy, fn * uz



def time_step(state, constants, tables, near=None):
    """Contact: sqrt(μ/k) for the lightest free pair (μ = m/2), the scale of a contact's period;
    with ``near`` (the cfl controller's mask of particles close to a contact), only those."""
    free = ~state.fixed if near is None else near
    if not free.any():
        return {}
    m = float(state.mass[free].min())
    k = constants["stiffness"]
    if constants["hertz"]:
        k *= math.sqrt(0.1 * float(state.radius.min()))  # stiffness at an overlap of a tenth of a radius
    return {"contact": math.sqrt(0.5 * m / k)}
