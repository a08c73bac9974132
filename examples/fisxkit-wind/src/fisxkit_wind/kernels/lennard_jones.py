"""The Lennard-Jones force F = -dU/dd u, U = 4 epsilon ((sigma/d)^12 - (sigma/d)^6), for d < cutoff
(u points from B to A, so a positive F pushes A away). A function of d times u: the partner
gets exactly the opposite, as the default reaction rule "opposite" requires."""


def reach(cutoff):
    return cutoff


def pair(d, ux, uy, uz, epsilon, sigma):
    s6 = (sigma / d) ** 6
    f = 24.0 * epsilon * s6 * (2.0 * s6 - 1.0) / d
    return f * ux, f * uy, f * uz
