"""The bundled scenes: YAML files shipped inside the installed package (``fisxkit_scenes``),
found by name from any folder: ``fisxkit run flood`` is ``fisxkit run <package>/flood.yaml``."""
from __future__ import annotations

import os
from importlib import resources
from pathlib import Path


def folder() -> Path:
    return Path(str(resources.files("fisxkit_scenes")))


def scenes() -> dict:
    """Bundled scene name -> path, by name."""
    return {p.stem: p for p in sorted(folder().glob("*.yaml"))}


def resolve(source):
    """``source`` itself when it names a file (or could: it has a folder or a suffix), else the
    bundled scene of that name, else ``source`` (whose reading then reports it missing)."""
    text = os.fspath(source)
    if os.path.exists(text) or os.sep in text or "/" in text or text.endswith((".yaml", ".yml")):
        return source
    return scenes().get(text, source)


def description(path: Path) -> str:
    """The scene's one-line ``scene.description`` (read without validating the scene)."""
    import yaml
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        return str((data.get("scene") or {}).get("description", "")).strip()
    except (OSError, yaml.YAMLError, AttributeError):
        return ""
