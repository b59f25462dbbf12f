"""The hand every default names, apart from `vrdagger.sim.embodiment` (which loads specs with MuJoCo), so that
what only needs the name (the streaming client, the session schemas) does not import the simulator."""

DEFAULT_EMBODIMENT = "xhand_right"
"""The hand of every default: scripted demonstrations, a session that names none, rows and checkpoints recorded
before episodes named their hand."""
