"""Geometry generators: the node kinds that make particles."""
from fisxkit import hookimpl
from fisxkit.spec import GeneratorSpec, Param

_SPACING = Param("spacing", "float", None, "m", "lattice spacing; default twice the material radius",
                 min=0, open_min=True)
_PACKING = Param("packing", "choice", "cubic", choices=("cubic", "hex"),
                 doc="cubic (particles on a grid, lattice binders possible) or hex (face-centred cubic, densest)")
_JITTER = Param("jitter", "float", 0.0, "m", "add U(-jitter, jitter) to each coordinate", min=0)


@hookimpl
def fisxkit_plugins():
    kernel = "fisxkit_plugins.kernels.geometry"
    return [
        GeneratorSpec(
            name="particles", kernel=f"{kernel}:particles",
            doc="Particles at explicit positions, with optional per-particle velocity, radius and mass.",
            params=(Param("points", "list", doc="positions [[x, y, z], ...] in the node frame (m)"),
                    Param("velocities", "list", None, doc="one [vx, vy, vz] per point (m/s)"),
                    Param("radii", "list", None, doc="one radius per point (m); default the material's"),
                    Param("masses", "list", None, doc="one mass per point (kg); default from the material"))),
        GeneratorSpec(
            name="block", kernel=f"{kernel}:block",
            doc="A lattice filling a box, sphere (ellipsoid) or cylinder that spans `size`, centred on the node.",
            params=(Param("shape", "choice", "box", choices=("box", "sphere", "cylinder"),
                          doc="box, sphere (ellipsoid inscribed in size) or cylinder (axis z)"),
                    Param("size", "vec3", unit="m", doc="extent along x, y, z"),
                    _SPACING, _PACKING, _JITTER)),
        GeneratorSpec(
            name="bed", kernel=f"{kernel}:bed", fixed=True,
            doc="A fixed bed of particles: layers of a lattice whose top layer's centres lie at z = 0.",
            params=(Param("size", "vec3", unit="m", doc="extent along x and y, depth along z (at least one layer)"),
                    _SPACING, _PACKING, _JITTER)),
        GeneratorSpec(
            name="group", kernel=f"{kernel}:group", makes_particles=False,
            doc="No particles: a transform shared by its children."),
    ]
