"""The gust controller: changes the wind-drag dynamic's wind through ctx.set_params."""
from fisxkit.errors import ParamError


class Gust:
    @staticmethod
    def check(params, scene):
        if "wind-drag" not in scene.dynamics:
            raise ValueError("a gust changes the wind of the wind-drag dynamic: declare wind-drag under dynamics")
        if params["end"] <= params["start"]:
            raise ParamError("end", f"the gust must end after it starts ({params['start']} s), got {params['end']} s")

    def __init__(self, params, ctx):
        self.gust, self.start, self.end = tuple(params["gust"]), params["start"], params["end"]
        self.calm = tuple(ctx.config.dynamics["wind-drag"]["wind"])
        self.blowing = None  # the wind set last; decided from the time alone, so a resumed run continues exactly

    def __call__(self, ctx):
        wind = self.gust if self.start <= ctx.time < self.end else self.calm
        if wind != self.blowing:
            ctx.set_params("wind-drag", wind=wind)  # effective from this step's force pass
            self.blowing = wind
