"""Wall friction: F_A = -(C_f / 2) (mu / (2 r_A)) |v_t| v_t for a particle A touching a shadow B.

v_t = dv - v_n u is the tangential part of the relative velocity dv = v_A - v_B. A layer of fluid
of depth h = 2 r_A over the footprint S of one particle has the mass rho S h = m, so the wall
shear stress tau = (1/2) rho C_f |v_t|^2 (a turbulent, Fanning skin-friction law) acts on it as
tau S = (1/2) C_f (m / h) |v_t|^2: the depth-averaged bed friction of open-channel hydraulics,
dv/dt = -C_f |v| v / (2 h). m is the pair's reduced mass 1 / (1/m_A + 1/m_B) (m_A against a
fixed wall) and C_f the geometry's (``skin_friction_j``: the shadow interpolates its vertices').
In a face or cylinder contact A is the particle; between two cylinders, the first's shadow.
The force is tangential (it neither pushes nor pulls along u) and B takes its opposite.
"""
import math


def constants(params):
    return {}


def reach(radius_i, radius_j):
    return radius_i + radius_j


def pair(d, ux, uy, uz, dvx, dvy, dvz, vn, radius_i, radius_j, inv_mass_i, inv_mass_j, skin_friction_j):
    inv_mu = inv_mass_i + inv_mass_j
    if d >= radius_i + radius_j or inv_mu <= 0.0:
        return 0.0, 0.0, 0.0
    tx = dvx - vn * ux
    ty = dvy - vn * uy
    tz = dvz - vn * uz
    vt = math.sqrt(tx * tx + ty * ty + tz * tz)
    f = -0.25 * skin_friction_j * vt / (radius_i * inv_mu)
    return f * tx, f * ty, f * tz


def time_step(state, constants, tables):
    """Explicit drag: the tangential speed relaxes at the rate C_f |v_t| / (4 r); the step is
    kept below the inverse of the fastest rate (|v_t| bounded by the fastest free particle's
    speed, r by the smallest free radius)."""
    free = ~state.fixed
    c = float(state.skin_friction.max()) if state.n else 0.0
    if not free.any() or c <= 0:
        return {}
    v = float(max(abs(state.velocity[free]).max(), 0.0)) * math.sqrt(3.0)
    if v <= 0:
        return {}
    return {"wall friction": 4.0 * float(state.radius[free].min()) / (c * v)}
