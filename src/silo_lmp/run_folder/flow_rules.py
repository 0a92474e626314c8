"""Rules shared by everything that runs or measures a flow, defined once.

* the flow modes with a steady flux (measured in blocks after a transient) and those whose
  recycler writes an exit log;
* how blocks and fine samples are fitted to a run's flow when not given: room for
  ``AUTO_TRANSIENT_BLOCKS`` blocks of transient besides the blocks, at least
  ``MIN_FINE_SAMPLES`` fine samples per run (steady-state detection needs a series);
* the "auto" engine: in-process python for one rank, ``mpirun -np N lmp`` otherwise.
"""

from __future__ import annotations

#: flow modes with a steady flux
STEADY_FLOW_MODES = ("recycle", "periodic")
#: flow modes whose recycler writes an exit log
EXIT_LOGGED_MODES = ("recycle", "periodic", "single")
#: blocks left for the transient after the hole opens (block length fitted to the run; flow budget default)
AUTO_TRANSIENT_BLOCKS = 2
#: at least this many fine samples per run (steady-state detection needs a series)
MIN_FINE_SAMPLES = 20
#: the engines a run may ask for
ENGINES = ("auto", "python", "lmp")


def fitted_block_steps(flow_steps: int, n_blocks: int, cap: int) -> int:
    """Block length (steps) so that ``n_blocks`` blocks and the transient fit in the flow, at most ``cap``."""
    return min(cap, max(1, flow_steps // (n_blocks + AUTO_TRANSIENT_BLOCKS)))


def fitted_sample_steps(flow_steps: int, cap: int) -> int:
    """Fine-sample length (steps): at most ``cap``, at least MIN_FINE_SAMPLES samples in the flow."""
    return max(1, min(cap, flow_steps // MIN_FINE_SAMPLES))


def resolve_engine(engine: str, ranks: int) -> str:
    """The engine "auto" stands for: python (in-process) on one rank, else lmp."""
    if engine != "auto":
        return engine
    return "python" if ranks == 1 else "lmp"
