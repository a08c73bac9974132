"""Run output: ParaView frames and series, diagnostics, checkpoints, run record."""
