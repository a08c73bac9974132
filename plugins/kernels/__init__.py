"""Implementations of the built-in plugins, imported only when a scene declares them."""
