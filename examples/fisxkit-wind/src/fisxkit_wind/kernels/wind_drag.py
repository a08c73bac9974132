"""F = c (w - v): a body dynamic reads particle fields by their bare names. No constants():
the parameters are the constants (the vec3 wind arrives as a tuple)."""


def body(velocity, wind, drag):
    return (drag * (wind[0] - velocity[0]), drag * (wind[1] - velocity[1]), drag * (wind[2] - velocity[2]))
