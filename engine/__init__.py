"""roombactl's behavior engine: load, validate and compile FSMs and behavior trees.

The engine knows nothing of the simulator: compiled behaviors read sensors from locals
and write a velocity command (see ``engine.library``), and ``sim`` composes the two.
"""
