"""Emitters: particles of a material leave a nozzle at a rate or in bursts (the paper's 4x4
waterfall, 5x5 viscosity test, tetrahedron and circular substrate emitters)."""
from fisxkit import hookimpl
from fisxkit.spec import ControllerSpec, Param


@hookimpl
def fisxkit_plugins():
    return [ControllerSpec(
        name="emitter", kernel="fisxkit_plugins.kernels.emitter:Emitter", at=("end-of-step",), makes_node="name",
        doc="Emits whole shots of particles (one copy of the nozzle's pattern each) at the times start + k "
            "interval, interval = pattern size / rate, inside [start, stop) and the bursts. A shot whose "
            "time falls inside a step is placed where it would have flown by the step's end. The emitted "
            "particles belong to the node /NAME.",
        params=(
            Param("material", "str", doc="material of the emitted particles"),
            Param("name", "str", "emitter", doc="names the node /NAME the emitted particles join (and their "
                  "random stream)"),
            Param("shape", "choice", "rectangle", choices=("rectangle", "circle", "tetrahedron", "node"),
                  doc="rectangle: an nx x ny grid; circle: a hexagonal disc of nozzle_radius; tetrahedron: a "
                      "tetrahedral cluster of `layers` layers; node: one particle at each particle of `source`"),
            Param("position", "vec3", (0.0, 0.0, 0.0), "m", "centre of the nozzle"),
            Param("direction", "vec3", (0.0, 0.0, -1.0), doc="the nozzle's axis: particles leave along it"),
            Param("speed", "signal", 1.0, "m/s", "speed along the axis (a number or a time function)", min=0),
            Param("rate", "float", None, "particles/s", "default: a continuous stream, one shot every spacing "
                  "travelled at the (constant) speed", min=0, open_min=True),
            Param("spacing", "float", None, "m", "distance between neighbours in a shot (default the particle "
                  "diameter)", min=0, open_min=True),
            Param("nx", "int", None, min=1, doc="rectangle: particles across (default 4)"),
            Param("ny", "int", None, min=1, doc="rectangle: particles along (default 4)"),
            Param("nozzle_radius", "float", None, "m", "circle: radius of the disc", min=0, open_min=True),
            Param("layers", "int", None, min=1, doc="tetrahedron: layers, 1, 4, 10, 20 ... particles (default 2)"),
            Param("source", "str", None, doc="node: path of the scene node whose particles emit"),
            Param("randomise", "bool", None, doc="turn each shot by a random angle about the axis (default: "
                  "true for circle and tetrahedron; not for node); the angles follow from scene.seed"),
            Param("spread", "float", 0.0, "deg", "half-angle of a random cone about the axis for each "
                  "particle's velocity", min=0),
            Param("start", "float", 0.0, "s", "time of the first shot", min=0),
            Param("stop", "float", None, "s", "no shot at or after this time"),
            Param("bursts", "list", None, doc="[[from, to], ...] s: shots only inside these windows"),
            Param("max_particles", "int", None, min=1, doc="this emitter stops after emitting this many"),
            Param("temperature", "signal", None, "K", "temperature of the emitted particles (needs thermal; "
                  "default the material's)", min=0, open_min=True),
            Param("velocity_sigma", "float", 0.0, "m/s", "add Normal(0, sigma) to each velocity component", min=0),
        ),
        reads=("position",), writes=())]
