"""The research record beside the library: the figure registry (``figures.toml``), its runner
(``reproduce.py``) and the experiment scripts that make the records under ``docs/results/``.
Not part of the wheel; run from a checkout (``airl reproduce --list``)."""
