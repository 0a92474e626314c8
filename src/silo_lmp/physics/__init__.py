"""Physics of the paper's contact law, in one place (no scene objects).

``contact``: the WCA repulsion (Eq. 3) and the linear dashpot (Eq. 4) as formulas --
force, energy, stiffness at a distance, the distance where the force or energy reaches
a value, reduced masses, and the linearised two-body contact (frequency, damping ratio,
restitution). ``modes``: the velocity-Verlet stability limit of a linear mode
(``verlet_limit``) and the fast modes of a pile (the linearised lattice). Both are pure
formulas, without LAMMPS. ``collision``: a head-on two-disk collision run in LAMMPS
(through ``silo_lmp.lmp``), measuring the restitution of the real pair style.
"""
