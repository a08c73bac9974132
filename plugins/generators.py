"""Geometry generators: the node kinds that make particles."""
from fisxkit import hookimpl
from fisxkit.spec import GeneratorSpec, Param

_SPACING = Param("spacing", "float", None, "m", "lattice spacing; default twice the material radius",
                 min=0, open_min=True)
_PACKING = Param("packing", "choice", "cubic", choices=("cubic", "hex"),
                 doc="cubic (particles on a grid, lattice binders possible) or hex (face-centred cubic, densest)")
_JITTER = Param("jitter", "float", 0.0, "m", "add U(-jitter, jitter) to each coordinate", min=0)


_SIZE = Param("size", "vec3", unit="m", doc="extent along x, y, z")
_MESH_SPACING = Param("spacing", "float", None, "m", "distance between vertices; default twice the material radius",
                      min=0, open_min=True)


@hookimpl
def fisxkit_plugins():
    kernel = "fisxkit_plugins.kernels.geometry"
    stock = "fisxkit_plugins.kernels.stock"
    return [
        GeneratorSpec(
            name="particles", kernel=f"{kernel}:particles", count=f"{kernel}:particles_count",
            doc="Particles at explicit positions, with optional per-particle velocity, radius and mass.",
            params=(Param("points", "list", doc="positions [[x, y, z], ...] in the node frame (m)"),
                    Param("velocities", "list", None, doc="one [vx, vy, vz] per point (m/s)"),
                    Param("radii", "list", None, doc="one radius per point (m); default the material's"),
                    Param("masses", "list", None, doc="one mass per point (kg); default from the material"),
                    Param("faces", "list", None, doc="triangles [[a, b, c], ...] of point indices (for the face dynamic)"),
                    Param("cylinders", "list", None, doc="segments [[a, b], ...] of point indices (for cylinder dynamics)"))),
        GeneratorSpec(
            name="block", kernel=f"{kernel}:block", count=f"{kernel}:block_count",
            doc="A lattice filling a box, sphere (ellipsoid) or cylinder that spans `size`, centred on the node.",
            params=(Param("shape", "choice", "box", choices=("box", "sphere", "cylinder"),
                          doc="box, sphere (ellipsoid inscribed in size) or cylinder (axis z)"),
                    Param("size", "vec3", unit="m", doc="extent along x, y, z"),
                    _SPACING, _PACKING, _JITTER)),
        GeneratorSpec(
            name="bed", kernel=f"{kernel}:bed", count=f"{kernel}:bed_count", fixed=True,
            doc="A fixed bed of particles: layers of a lattice whose top layer's centres lie at z = 0.",
            params=(Param("size", "vec3", unit="m", doc="extent along x and y, depth along z (at least one layer)"),
                    _SPACING, _PACKING, _JITTER)),
        GeneratorSpec(
            name="group", kernel=f"{kernel}:group", makes_particles=False,
            doc="No particles: a transform shared by its children."),
        GeneratorSpec(name="box", kernel=f"{stock}:box", count=f"{stock}:box_count", fixed=True, params=(_SIZE, _MESH_SPACING),
                      doc="A closed box surface of faces (vertices are particles), centred on the node."),
        GeneratorSpec(name="tray", kernel=f"{stock}:tray", count=f"{stock}:box_count", fixed=True, params=(_SIZE, _MESH_SPACING),
                      doc="An open-topped box of faces: floor at z = 0, walls up to size[2]."),
        GeneratorSpec(
            name="funnel", kernel=f"{stock}:funnel", count=f"{stock}:funnel_count", fixed=True,
            doc="A frustum of faces open at both ends, axis z, from bottom_radius at z = 0 to top_radius "
                "at z = height.",
            params=(Param("bottom_radius", "float", unit="m", min=0, open_min=True),
                    Param("top_radius", "float", unit="m", min=0, open_min=True),
                    Param("height", "float", unit="m", min=0, open_min=True), _MESH_SPACING)),
        GeneratorSpec(
            name="terrain", kernel=f"{stock}:terrain", count=f"{stock}:sheet_count", fixed=True,
            doc="A heightfield of faces over size x, y: height times a named function on [-1, 1]^2 "
                "(l-membrane: the L-shaped membrane's first eigenmode, the MATLAB logo; peaks; bowl; "
                "flat) or a grayscale image.",
            params=(Param("size", "vec3", unit="m", doc="extent along x and y (z unused)"),
                    Param("height", "float", 1.0, "m", "scale of the heights: l-membrane, peaks and images reach "
                          "about 1 x height, bowl 2 x height at the corners"),
                    Param("function", "choice", "l-membrane", choices=("l-membrane", "peaks", "bowl", "flat")),
                    Param("image", "path", None, doc="grayscale PNG (or .npy array) of heights; overrides function"),
                    _MESH_SPACING)),
        GeneratorSpec(
            name="blanket", kernel=f"{stock}:blanket", count=f"{stock}:sheet_count",
            doc="A flat grid of particles in the node's xy plane linked by faces and cylinders; hold its "
                "shape with binders: {connect: edges}.",
            params=(Param("size", "vec3", unit="m", doc="extent along x and y (z unused)"), _MESH_SPACING,
                    Param("faces", "bool", True, doc="make the grid's triangles faces"),
                    Param("cylinders", "bool", True, doc="make the grid's edges cylinders"))),
        GeneratorSpec(
            name="chain", kernel=f"{stock}:chain", count=f"{stock}:chain_count",
            doc="A rope of cylinders along x from the node origin; hold it with binders: {connect: edges}.",
            params=(Param("links", "int", min=1, doc="number of cylinders"), _MESH_SPACING)),
        GeneratorSpec(
            name="mesh", kernel=f"{stock}:mesh", fixed=True,
            doc="A mesh file (OBJ, STL, PLY, OFF, GLB via trimesh): vertices become particles, triangles "
                "faces, edges cylinders if asked; a closed mesh makes a container.",
            params=(Param("file", "path", doc="mesh file, relative to the working folder"),
                    Param("scale", "float", 1.0, min=0, open_min=True),
                    Param("cylinders", "bool", False, doc="also make every mesh edge a cylinder"))),
        GeneratorSpec(
            name="winged", kernel=f"{stock}:winged", count=f"{stock}:winged_count",
            doc="A procedural winged model (body, two swept wings, tail fin) of faces, nose at +x, for the "
                "paper's flight scenes; hold it with binders: {connect: edges}.",
            params=(Param("length", "float", 1.0, "m", "nose to tail", min=0, open_min=True), _MESH_SPACING)),
    ]
