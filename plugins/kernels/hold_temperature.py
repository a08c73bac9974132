"""Hold selected particles at a (possibly time-dependent) temperature."""
from fisxkit.selection import Selection, check as check_selection


class HoldTemperature:
    @staticmethod
    def check(params, scene):
        check_selection(params, scene)

    def __init__(self, params, ctx):
        self.select = Selection(params)
        self.temperature = params["temperature"]

    def __call__(self, ctx):
        ctx.state.temperature[self.select(ctx)] = self.temperature(ctx.time)
