"""The scenes that ship with fisxkit (package data: ``fisxkit scenes`` lists them and
``fisxkit run NAME`` runs one from any folder; fisxkit/bundled.py finds them)."""
