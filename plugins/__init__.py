"""fisxkit's built-in plugins, registered through the ``fisxkit.plugins`` entry-point group
exactly as a third-party package registers its own (see ``pyproject.toml``).

Entry modules (this folder) hold cheap descriptors only; implementations live in
``kernels/`` and are imported when a scene declares the plugin.
"""
