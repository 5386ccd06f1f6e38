"""aircdpr: a cable-driven parallel robot that recovers UAVs in flight from a carrier aircraft.

Layers (data flows one way): params, decision -> cable, rod -> statics -> workspace -> design,
mission -> optimizers -> sweep -> report, cli.
"""

__version__ = "0.1.0"
