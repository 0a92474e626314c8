"""Deck writer: a scene becomes LAMMPS commands, one object per command."""

from .writer import DECK_FILE, Deck, build, write_deck

__all__ = ["DECK_FILE", "Deck", "build", "write_deck"]
