"""The emitter: shot times, nozzle patterns, and placing each shot where it has flown to."""
import math
import zlib

import numpy as np

from fisxkit.build import material_mass
from fisxkit.errors import ParamError, excerpt
from fisxkit.scene.bounds import name_problem
from fisxkit.selection import Selection

TOL = 1e-9  # relative slack on shot times, so a shot due exactly at a frame's end is not missed
MAX_SHOT = 1_000_000  # particles in one shot
_SIZE_KEY = {"rectangle": "nx", "circle": "nozzle_radius", "tetrahedron": "layers"}


def pattern_count(params, spacing) -> float:
    """Particles in one shot of ``pattern`` (an upper bound, in floats; 0 for shape node)."""
    shape = params["shape"]
    if shape == "rectangle":
        return float(params["nx"] or 4) * float(params["ny"] or 4)
    if shape == "circle":
        rows = params["nozzle_radius"] / spacing + 1
        return (2 * rows + 1) * (2 * rows + 3)
    if shape == "tetrahedron":
        n = float(params["layers"] or 2)
        return n * (n + 1) * (n + 2) / 6
    return 0.0


def pattern(params, spacing) -> np.ndarray:
    """The shot's particle offsets in the nozzle frame (axis along z), centred on the nozzle."""
    shape = params["shape"]
    if shape == "rectangle":
        nx, ny = params["nx"] or 4, params["ny"] or 4
        i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        pts = np.stack([i.ravel() - (nx - 1) / 2, j.ravel() - (ny - 1) / 2, np.zeros(i.size)], axis=1) * spacing
    elif shape == "circle":
        rows = int(params["nozzle_radius"] / spacing) + 1
        pts = [((x + 0.5 * (j % 2)) * spacing, j * spacing * math.sqrt(3) / 2)
               for j in range(-rows, rows + 1) for x in range(-rows - 1, rows + 1)]
        pts = np.array([(x, y, 0.0) for x, y in pts if math.hypot(x, y) <= params["nozzle_radius"] + 1e-12])
    elif shape == "tetrahedron":
        e = np.array([[1, 0, 0], [0.5, math.sqrt(3) / 2, 0], [0.5, math.sqrt(3) / 6, math.sqrt(2 / 3)]])
        n = params["layers"] or 2
        pts = np.array([a * e[0] + b * e[1] + c * e[2] for c in range(n) for b in range(n - c)
                        for a in range(n - b - c)]) * spacing
        pts = pts - pts.mean(axis=0)
    else:
        return np.zeros((0, 3))
    return pts


def frame(direction):
    """Rotation whose third column is the unit axis."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(helper, d)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(d, u), d], axis=1)


class Emitter:
    @staticmethod
    def check(params, scene):
        material = params["material"]
        if material not in scene.materials:
            raise ParamError("material", f"unknown material {excerpt(material)}; declared: {', '.join(scene.materials)}")
        if name_problem(params["name"]):
            raise ParamError("name", name_problem(params["name"]))
        shape = params["shape"]
        radius = scene.materials[material].get("radius")
        if radius is None:
            return  # the material's own problem is reported
        spacing = params["spacing"] or 2 * radius
        if shape != "node" and (shape != "circle" or params["nozzle_radius"] is not None):
            count = pattern_count(params, spacing)
            if count > MAX_SHOT:
                raise ParamError(_SIZE_KEY[shape], f"one shot would hold about {count:.3g} particles; at most "
                                                   f"{MAX_SHOT:,} are allowed")
        for key, owner in (("nx", "rectangle"), ("ny", "rectangle"), ("nozzle_radius", "circle"),
                           ("layers", "tetrahedron"), ("source", "node")):
            if params[key] is not None and shape != owner:
                raise ParamError(key, f"{key} applies to shape {owner}, not {shape}")
        if shape == "node" and params["randomise"]:
            raise ParamError("randomise", "shape node emits from its source's particles as they are: it cannot "
                                          "be turned")
        if not any(params["direction"]):
            raise ParamError("direction", "direction must not be zero")
        if shape == "circle" and params["nozzle_radius"] is None:
            raise ParamError("shape", "shape circle needs nozzle_radius")
        if shape == "node":
            if params["source"] is None:
                raise ParamError("shape", "shape node needs source: the path of the emitting node")
            if params["source"] not in scene.nodes or params["source"] in scene.filled:
                raise ParamError("source", f"expected a scene node (its particles at the start set the shot), got "
                                           f"{excerpt(params['source'])}; scene nodes: {', '.join(n for n in scene.nodes if n not in scene.filled) or 'none'}")
        if params["temperature"] is not None and "temperature" not in scene.fields:
            raise ParamError("temperature", "emitting at a temperature needs the thermal dynamic; declare it "
                                            "under dynamics")
        stop = params["stop"]
        if stop is not None and stop <= params["start"]:
            raise ParamError("stop", f"stop ({stop:g} s) must be later than start ({params['start']:g} s)")
        for w in params["bursts"] or ():
            if (not isinstance(w, list) or len(w) != 2 or not all(isinstance(v, (int, float)) for v in w)
                    or isinstance(w[0], bool) or w[1] <= w[0]):
                raise ParamError("bursts", f"expected [[from, to], ...] with to > from (s), got {excerpt(w)}")
        speed = params["speed"]
        if params["rate"] is None and (speed.kind != "constant" or speed.args[0] <= 0):
            raise ParamError("speed", "a continuous stream (no rate) needs a constant speed > 0; give a rate "
                                      "(particles/s) for a varying speed")
        if shape != "node" and params["rate"] is not None:
            local = pattern(params, spacing)
            depth = float(np.ptp(local[:, 2])) if len(local) else 0.0  # the shot's extent along the axis
            gap = speed.bounds[0] * len(local) / params["rate"]
            if gap < (spacing + depth) * (1 - 1e-9):
                raise ParamError("rate", f"shots would overlap: at {params['rate']:g} particles/s and speed "
                                         f"{speed.bounds[0]:g} m/s they leave {gap:.3g} m apart, less than the "
                                         f"{'shot depth plus ' if depth else ''}spacing {spacing + depth:.3g} m; "
                                         f"lower the rate or raise the speed")

    @staticmethod
    def most_particles(params, materials, duration):
        """Upper bound on the particles emitted in the first ``duration`` seconds (None for
        shape node: its shots copy a node, counted elsewhere)."""
        if params["shape"] == "node":
            return None
        spacing = params["spacing"] or 2 * materials[params["material"]]["radius"]
        count = pattern_count(params, spacing)
        rate = params["rate"] or count * params["speed"].bounds[1] / spacing
        end = duration if params["stop"] is None else min(duration, params["stop"])
        total = (max(end - params["start"], 0.0) * rate / count + 1) * count
        return min(total, params["max_particles"]) if params["max_particles"] else total

    def __init__(self, params, ctx):
        self.p = params
        names = ctx.material_names
        mat = ctx.config.materials[params["material"]]
        self.material = names.index(params["material"])
        self.radius = mat["radius"]
        self.mass = material_mass(mat, self.radius)
        self.spacing = params["spacing"] or 2 * self.radius
        self.local = pattern(params, self.spacing)
        self.rotation = frame(params["direction"])
        self.axis = self.rotation[:, 2]
        self.node = ctx.node_index("/" + params["name"])
        self.stream = zlib.crc32(params["name"].encode())
        if params["shape"] == "node":
            self.source = Selection({"nodes": [params["source"]]})
            count = len(self.source(ctx))
            if not count:
                raise ValueError(f"emitter {params['name']!r}: its source {params['source']} has no particles at the "
                                 f"start; shape node emits one particle from each")
        else:
            count = len(self.local)
        rate = params["rate"] or count * params["speed"].args[0] / self.spacing
        self.interval = count / rate
        self.count = count
        self.randomise = params["randomise"] if params["randomise"] is not None else \
            params["shape"] in ("circle", "tetrahedron")
        self.budget = ctx.config.scene.get("max_particles")
        self.done = 0  # shots whose time has passed (emitted, dropped or skipped)
        self.emitted = 0
        self.skipped = 0

    # -- shot times --------------------------------------------------------------------
    def due(self, t) -> int:
        """Shots with a time at or before ``t`` (ignoring stop and bursts)."""
        if t < self.p["start"] - TOL * self.interval:
            return 0
        return int(math.floor((t - self.p["start"]) / self.interval + TOL)) + 1

    def active(self, t) -> bool:
        stop, bursts = self.p["stop"], self.p["bursts"]
        if stop is not None and t >= stop - TOL * self.interval:
            return False
        return not bursts or any(a - TOL * self.interval <= t < b - TOL * self.interval for a, b in bursts)

    # -- a shot ------------------------------------------------------------------------
    def shot_time(self, k) -> float:
        return self.p["start"] + k * self.interval

    def shot(self, ctx, k, now):
        """Positions, velocities of shot ``k`` at time ``now``."""
        t_k = self.shot_time(k)
        rng = ctx.rng_for(self.stream, k)
        speed = self.p["speed"](t_k)
        if self.p["shape"] == "node":
            src = ctx.gather_rows(self.source(ctx), ("position", "velocity"))  # in id order, from every process
            pos = src["position"] + self.spacing * self.axis
            vel = src["velocity"] + speed * self.axis
        else:
            local = self.local
            if self.randomise:
                a = rng.uniform(0, 2 * math.pi)
                c, sn = math.cos(a), math.sin(a)
                local = local @ np.array([[c, sn, 0], [-sn, c, 0], [0, 0, 1.0]])
            pos = self.p["position"] + local @ self.rotation.T
            vel = np.repeat((speed * self.axis)[None, :], len(pos), axis=0)
        if self.p["spread"] > 0:
            vel = self._spread(vel, speed, rng)
        if self.p["velocity_sigma"] > 0:
            vel = vel + rng.normal(0.0, self.p["velocity_sigma"], vel.shape)
        return pos + vel * (now - t_k), vel

    def _spread(self, vel, speed, rng):
        """Tilt each particle's axial velocity by a random angle, uniform over the cone's solid angle."""
        m = len(vel)
        cos_max = math.cos(math.radians(self.p["spread"]))
        cz = rng.uniform(cos_max, 1.0, m)
        phi = rng.uniform(0, 2 * math.pi, m)
        sz = np.sqrt(1 - cz ** 2)
        local = np.stack([sz * np.cos(phi), sz * np.sin(phi), cz], axis=1)
        return vel - speed * self.axis + speed * local @ self.rotation.T

    def __call__(self, ctx):
        now = ctx.time
        due = self.due(now)
        limit = self.p["max_particles"]
        positions, velocities, temps = [], [], []
        total = ctx.reduce(ctx.state.n)  # over every process of the run
        while self.done < due:
            k = self.done
            self.done += 1
            t_k = self.shot_time(k)
            if not self.active(t_k) or (limit is not None and self.emitted + self.count > limit):
                continue
            if self.budget is not None and total + self.count > self.budget:
                self.skipped += 1
                continue
            pos, vel = self.shot(ctx, k, now)
            positions.append(pos)
            velocities.append(vel)
            if self.p["temperature"] is not None:
                temps.append(np.full(len(pos), self.p["temperature"](t_k)))
            total += len(pos)
            self.emitted += len(pos)
        if positions:
            values = dict(position=np.concatenate(positions), velocity=np.concatenate(velocities),
                          radius=self.radius, mass=self.mass, material=self.material, node=self.node)
            if temps:
                values["temperature"] = np.concatenate(temps)
            ctx.add_particles(values)

    # -- checkpoints ---------------------------------------------------------------------
    def state(self) -> dict:
        return {"done": self.done, "emitted": self.emitted, "skipped": self.skipped}

    def restore(self, saved: dict):
        self.done, self.emitted, self.skipped = saved["done"], saved["emitted"], saved["skipped"]
