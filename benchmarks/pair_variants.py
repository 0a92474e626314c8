"""The three pair styles the benchmark times, each rendering its own pair commands.

All three act on the same disks (diameter r_c, mass 1) with the same
cutoff r_c (gran/wca: 2^(1/6) sigma from pair_coeff; the granular styles:
the sum of the two radii), so with the same skin every style builds its
neighbour list over the same pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

from silo_state import SiloSpec
from stiffness import ContactMatch


@dataclass(frozen=True)
class GranWCA:
    """The paper's force, our plugin: pair_style gran/wca."""

    name: str = "gran/wca"

    def commands(self, spec: SiloSpec, match: ContactMatch) -> list[str]:
        return [
            "pair_style gran/wca",
            f"pair_coeff * * {spec.eps} {spec.sigma} {spec.gamma_n} {spec.gamma_s} {spec.mu}",
        ]


@dataclass(frozen=True)
class Granular:
    """LAMMPS pair granular: hooke normal, velocity damping, linear_nohistory tangential.

    "damping velocity" makes eta_n a plain force-per-velocity coefficient, like
    gran/wca's gamma_n; linear_nohistory gives F_t = -min(mu |F_n|, eta_t |v_t|)
    with eta_t = x_gamma_t eta_n, like gran/wca's Eq. (5).
    """

    name: str = "granular"

    def commands(self, spec: SiloSpec, match: ContactMatch) -> list[str]:
        return [
            "pair_style granular",
            f"pair_coeff * * hooke {match.k_n:.12g} {match.eta_n:.12g} "
            f"tangential linear_nohistory {match.x_gamma_t:.12g} {match.mu:.12g} damping velocity",
        ]


@dataclass(frozen=True)
class GranHooke:
    """LAMMPS pair gran/hooke (no history): linear overlap using the atom diameters.

    gran/hooke's gamma_n and gamma_t are per unit mass (it multiplies them by
    m_eff); Kt only enters gran/hooke/history, so it is given as NULL;
    dampflag 1 keeps the tangential damping.
    """

    name: str = "gran/hooke"

    def commands(self, spec: SiloSpec, match: ContactMatch) -> list[str]:
        return [
            f"pair_style gran/hooke {match.k_n:.12g} NULL {match.gamma_n_per_mass:.12g} "
            f"{match.gamma_t_per_mass:.12g} {match.mu:.12g} 1",
            "pair_coeff * *",
        ]


@dataclass(frozen=True)
class CandidateWCA:
    """Another build of the gran/wca force law (e.g. a faster kernel under review).

    plugin: path of a LAMMPS plugin .so that registers ``style`` (which must not be
    "gran/wca" itself: that name is taken by the installed silo-lmp plugin); it is
    given gran/wca's pair_coeff arguments.
    """

    plugin: str
    style: str
    name: str = "candidate"

    def commands(self, spec: SiloSpec, match: ContactMatch) -> list[str]:
        return [
            f"plugin load {self.plugin}",
            f"pair_style {self.style}",
            f"pair_coeff * * {spec.eps} {spec.sigma} {spec.gamma_n} {spec.gamma_s} {spec.mu}",
        ]


@dataclass(frozen=True)
class GranWCADissipation:
    """gran/wca with its dissipation tally on (``compute dissipation/atom``, the scene's dump column
    ``dissipation`` / ``outputs.energy``): the cost of the tally, against GranWCA in the same run."""

    name: str = "wca+diss"

    def commands(self, spec: SiloSpec, match: ContactMatch) -> list[str]:
        return GranWCA().commands(spec, match) + ["compute diss all dissipation/atom"]


def parse_candidate(text: str) -> CandidateWCA:
    """CandidateWCA from "PLUGIN.so=STYLE" (the --candidate option); ValueError if malformed."""
    path, sep, style = text.partition("=")
    if not sep or not path or not style:
        raise ValueError(f"--candidate expects PLUGIN.so=STYLE (e.g. build/fast.so=gran/wca/fast), got '{text}'")
    if style == "gran/wca":
        raise ValueError("--candidate style must have its own name, not 'gran/wca' (already registered)")
    return CandidateWCA(plugin=path, style=style)


#: timing order of the first repeat; later repeats rotate it so no style is always first
VARIANTS = (GranWCA(), Granular(), GranHooke())
