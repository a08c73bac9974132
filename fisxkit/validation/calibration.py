"""Materials in physical units: ``{preset: honey}``, or ``viscosity_pa_s``, ``surface_tension`` and
``conductivity`` on a material, turned into the model's parameters by the calibrated maps of the
validation cases (:mod:`.viscosity`, :mod:`.surface_tension`, :mod:`.heat`), and refused outside
the range each map was measured on (docs/validation.md).

What each physical value sets, when the scene declares the dynamic that models it (a preset's
other values are unused; a value given by name needs its dynamic):

* ``viscosity_pa_s`` (Pa s): the material's ``viscosity`` field (``viscosity`` dynamic);
* ``conductivity`` (W/(m K)): the material's ``conductance`` field (``thermal``; a lattice packing);
* ``surface_tension`` (N/m): the ``attraction`` dynamic's ``stiffness`` at its range and rest
  density (one value for the scene: every material that gives one must agree);
* a preset's ``density`` (kg/m^3), unless the material gives its own.

The maps depend on the particle spacing (the packing's number density): the material's
``spacing`` key, default twice its radius (a block's default lattice).
"""
from __future__ import annotations

import math

from . import heat, surface_tension, viscosity

# Properties near 20 degC. Water: CRC Handbook of Chemistry and Physics, 97th ed. (2016),
# "Properties of water in the range 0-100 degC" (density 998.2 kg/m^3, viscosity 1.002 mPa s,
# thermal conductivity 0.598 W/(m K)) and "Surface tension of common liquids" (72.8 mN/m).
# Glycerol: the same handbook's tables of viscosity (1.41 Pa s), surface tension (63.4 mN/m),
# density (1261 kg/m^3) and thermal conductivity of liquids (0.285 W/(m K)).
# Honey (17 % moisture): viscosity about 10 Pa s at 20 degC, Yanniotis, Skaltsi and Karaburnioti
# (2006), "Effect of moisture content on the viscosity of honey at different temperatures",
# J. Food Eng. 72, 372-377 (their Fig. 2); density 1420 kg/m^3 (same samples' range 1.39-1.45
# g/cm^3 is typical); its surface tension and conductivity vary too widely between honeys for a
# preset: give them by name if the scene models them.
PRESETS = {
    "water": {"density": 998.2, "viscosity_pa_s": 1.002e-3, "surface_tension": 0.0728, "conductivity": 0.598},
    "glycerol": {"density": 1261.0, "viscosity_pa_s": 1.41, "surface_tension": 0.0634, "conductivity": 0.285},
    "honey": {"density": 1420.0, "viscosity_pa_s": 10.0},
}
PHYSICAL = ("viscosity_pa_s", "surface_tension", "conductivity")
# physical key -> (the dynamic that models it, the parameter it sets, on the material or the dynamic)
TARGET = {"viscosity_pa_s": ("viscosity", "viscosity", "material"),
          "conductivity": ("thermal", "conductance", "material"),
          "surface_tension": ("attraction", "stiffness", "dynamic")}


def apply(c, raw_materials, materials, dynamics, raw_dynamics) -> None:
    """Set the model parameters that ``materials``' physical values (their own or their preset's)
    ask for, into ``materials`` and ``dynamics`` (validated sections; ``raw_*``: as written);
    each problem is added to the scene's checker ``c`` at its key."""
    tension = {}  # material -> the attraction stiffness its surface tension asks for
    for name, mat in materials.items():
        raw = (raw_materials or {}).get(name) or {}
        preset = PRESETS.get(mat.get("preset")) or {}
        given = {k: raw[k] for k in PHYSICAL if k in raw}
        values = {**{k: v for k, v in preset.items() if k in PHYSICAL}, **given}
        if preset and "density" not in raw and "mass" not in raw:
            mat["density"] = preset["density"]
        spacing = mat.get("spacing") or 2.0 * mat["radius"]
        where = f"materials/{name}"
        for key, value in values.items():
            dynamic, target, on = TARGET[key]
            path = ("materials", name, key if key in given else "preset")
            if dynamic not in dynamics:
                if key in given:
                    c.add(path, where, path[-1], f"{key} sets the {dynamic} dynamic's {target}, which the scene does "
                                            f"not declare; add {dynamic} under dynamics or remove {key}")
                continue
            if on == "material" and target in raw:
                c.add(path, where, path[-1], f"give {target} (the model's parameter) or "
                                             f"{key if key in given else 'the preset'} (physical), not both")
                continue
            problem, model_value = _convert(key, value, mat["radius"], spacing, dynamics)
            if problem:
                source = f"{mat['preset']}: " if key not in given else ""
                c.add(path, where, path[-1], f"{source}{key} = {value:g}: {problem}")
            elif on == "material":
                mat[target] = model_value
            else:
                tension[name] = (model_value, path)
    if tension:
        stiffness = {round(k, 12) for k, _ in tension.values()}
        name, (k, path) = next(iter(tension.items()))
        if "stiffness" in ((raw_dynamics or {}).get("attraction") or {}):
            c.add(path, f"materials/{name}", path[-1], "surface_tension sets the attraction's stiffness, which the "
                                                       "scene also gives: remove one")
        elif len(stiffness) > 1:
            c.add(path, f"materials/{name}", path[-1], "the materials ask for different surface tensions; the "
                                                       "attraction dynamic has one stiffness for the scene")
        else:
            dynamics["attraction"]["stiffness"] = k


def _convert(key, value, radius, spacing, dynamics):
    """(problem or None, the model's value) for one physical value."""
    if key == "viscosity_pa_s":
        v = viscosity.VALID
        c = viscosity.viscosity_parameter(value, radius, spacing)
        lo, hi = (viscosity.effective_viscosity(x, radius, spacing) for x in v["viscosity"])
        if not math.isclose(2 * radius / spacing, 1.0, rel_tol=1e-9) or not (
                v["radius"][0] <= radius <= v["radius"][1] and v["spacing"][0] <= spacing <= v["spacing"][1]):
            return (f"the viscosity calibration holds for radius {v['radius'][0]:g}..{v['radius'][1]:g} m at spacing "
                    f"2 r (got radius {radius:g} m, spacing {spacing:g} m)"), None
        if not v["viscosity"][0] <= c <= v["viscosity"][1]:
            return (f"outside the calibrated range {lo:.3g}..{hi:.3g} Pa s at radius {radius:g} m and spacing "
                    f"{spacing:g} m (the model's fluid at this resolution is not that "
                    f"{'thin' if c < v['viscosity'][0] else 'thick'}; docs/validation.md)"), None
        return None, c
    if key == "conductivity":
        v = heat.VALID
        rho = 4.0 * radius / spacing
        if not (v["reach_over_spacing"][0] <= rho <= v["reach_over_spacing"][1]
                and v["spacing"][0] <= spacing <= v["spacing"][1]):
            return (f"the conductivity calibration holds for lattices with 4 r / s in {v['reach_over_spacing'][0]:g}.."
                    f"{v['reach_over_spacing'][1]:g}, spacing {v['spacing'][0]:g}..{v['spacing'][1]:g}"
                    f" m (got 4 r / s = {rho:.4g}, spacing {spacing:g} m: give the material's spacing)"), None
        g = heat.conductance_parameter(value, spacing, radius)
        lo, hi = v["conductance"]
        if not lo <= g <= hi:
            k_lo, k_hi = (heat.effective_conductivity(x, spacing, radius) for x in (lo, hi))
            return f"outside the calibrated range {k_lo:.3g}..{k_hi:.3g} W/(m K) at this radius and spacing", None
        return None, g
    v = surface_tension.VALID
    h, d0 = dynamics["attraction"]["range"], dynamics["attraction"]["rest_density"]
    if not (v["rest_density"][0] <= d0 <= v["rest_density"][1]
            and math.isclose(radius / h, v["radius_over_range"][0], rel_tol=1e-9)):
        return (f"the surface tension calibration holds for attraction rest_density {v['rest_density'][0]:g}.."
                f"{v['rest_density'][1]:g} and range = {1 / v['radius_over_range'][0]:g} radii (got {d0:g} and "
                f"{h / radius:.4g} radii)"), None
    repulsion = dynamics.get("repulsion")
    if repulsion is None or repulsion["restitution"] != v["restitution"][0] or repulsion["law"] != "linear":
        return (f"the surface tension calibration holds with the linear repulsion at restitution "
                f"{v['restitution'][0]:g}"), None
    k = surface_tension.attraction_stiffness(value, h, d0, radius)
    lo, hi = (repulsion["stiffness"] * h / ratio for ratio in v["stiffness_ratio"][::-1])
    if not lo <= k <= hi:
        s_lo, s_hi = (surface_tension.effective_surface_tension(x, h, d0, radius) for x in (lo, hi))
        return (f"outside the calibrated range {s_lo:.3g}..{s_hi:.3g} N/m with this repulsion (stiffness "
                f"{repulsion['stiffness']:g} N/m), range and rest density (docs/validation.md)"), None
    return None, k
