"""Sweeps: the grid, the chunked and sharded driver over devices, the runner that writes a result
file, continuation (orbit diagrams), boundary refinement and closed-loop traces.

Imports the engine, io and config layers; used by the CLI, notebooks and the explorer.
"""
