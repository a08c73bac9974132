"""Wall friction: F_A = -(C_f / 2) (m_A / (2 r_A)) |v_t| v_t for a particle A touching a shadow B.

v_t = dv - v_n u is the tangential part of the relative velocity dv = v_A - v_B. A layer of fluid
of depth h = 2 r_A over the footprint S of one particle has the mass rho S h = m_A, so the wall
shear stress tau = (1/2) rho C_f |v_t|^2 (a turbulent, Fanning skin-friction law) acts on it as
tau S = (1/2) C_f (m_A / h) |v_t|^2: the depth-averaged bed friction of open-channel hydraulics,
dv/dt = -C_f |v| v / (2 h). The stress is the fluid's: it does not depend on the wall's mass (a
fixed particle A meeting moving geometry takes the geometry's effective mass instead). C_f is
the geometry's (``skin_friction_j``: the shadow interpolates its vertices'). A is the particle of
a face or cylinder contact; between two cylinders the law does not act (fisxkit/pairgen.py). The
force is tangential (it neither pushes nor pulls along u); B takes its opposite at the contact
point, so momentum is conserved and angular momentum is not (the pair's torque is d x F).
"""
import math

import numpy as np


def constants(params):
    return {}


def reach(radius_i, radius_j):
    return radius_i + radius_j


def pair(d, ux, uy, uz, dvx, dvy, dvz, vn, radius_i, radius_j, inv_mass_i, inv_mass_j, skin_friction_j):
    inv_m = inv_mass_i if inv_mass_i > 0.0 else inv_mass_j
    if d >= radius_i + radius_j or inv_m <= 0.0:
        return 0.0, 0.0, 0.0
    tx = dvx - vn * ux
    ty = dvy - vn * uy
    tz = dvz - vn * uz
    vt = math.sqrt(tx * tx + ty * ty + tz * tz)
    f = -0.25 * skin_friction_j * vt / (radius_i * inv_m)
    return f * tx, f * ty, f * tz


def time_step(state, constants, tables):
    """Explicit drag: linearised, the tangential speed relaxes at the rate C_f |v_t| / (2 r) (a
    light free wall relaxes faster: its reaction, not bounded here), stable for dt below twice
    its inverse; |v_t| is bounded by twice the fastest free particle's speed (against a moving
    wall), r by the smallest free radius: dt < 2 r / (C_f v)."""
    free = ~state.fixed
    c = float(state.skin_friction.max()) if state.n else 0.0
    if not free.any() or c <= 0:
        return {}
    v = float(np.sqrt((state.velocity[free] ** 2).sum(axis=1)).max())
    if v <= 0:
        return {}
    return {"friction": 2.0 * float(state.radius[free].min()) / (c * v)}
