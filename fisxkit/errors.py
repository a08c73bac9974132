"""Error types. Each maps to a CLI exit code: bad input 2, simulation failure 1."""
import reprlib


MESSAGE_CHARS = 500  # a problem's message is cut here, whatever it quotes


class FisxError(Exception):
    exit_code = 1


class PluginError(FisxError):
    exit_code = 2


class SceneError(FisxError):
    """Every problem found in a scene, each a ``Problem``; raised once, after checking all."""

    exit_code = 2

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def excerpt(value, limit=60) -> str:
    """``repr(value)`` cut to about ``limit`` characters, built only as far as needed (a list
    shared through aliases may expand to millions of items): a message never quotes a huge value."""
    r = reprlib.Repr()
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = 6
    r.maxstring = r.maxother = r.maxlong = limit
    r.maxlevel = 3
    text = r.repr(value)
    return text if len(text) <= limit else text[:limit - 4] + " ..."


class Problem:
    """One scene problem: ``file:line:col: node path: key: message``."""

    def __init__(self, file, line, col, where, key, message):
        self.file, self.line, self.col = file, line, col
        self.where, self.key, self.message = where, key, message

    def __str__(self):
        loc = f"{self.file}:{self.line}:{self.col}" if self.line else str(self.file)
        message = self.message if len(self.message) <= MESSAGE_CHARS else self.message[:MESSAGE_CHARS - 4] + " ..."
        parts = [loc]
        if self.where:
            parts.append(self.where)
        if self.key:
            parts.append(f"key '{self.key}'")
        return ": ".join(parts) + f": {message}"


class ParamError(ValueError):
    """A plugin's complaint about one of its parameters (``key``), raised by a generator or a
    topology builder; the scene problem then points at that key's line."""

    def __init__(self, key, message):
        self.key = key
        super().__init__(message)


class SimulationFailure(FisxError):
    """The run became non-finite or unstable; the message names step, dynamic and particle ids."""

    exit_code = 1
