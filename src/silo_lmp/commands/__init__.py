"""Sub-commands of the ``silo-lmp`` command line (see ``silo_lmp.cli``)."""
