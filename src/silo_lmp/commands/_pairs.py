"""``NAME=VALUE`` options given several times (``run --var``, ``analyze --column``)."""

from __future__ import annotations


def parse_pairs(items, option: str, form: str) -> dict:
    """{NAME: VALUE} from ``items`` (each "NAME=VALUE", spaces around either stripped); a missing
    "=" or a NAME given twice is a ValueError naming ``option`` and the expected ``form``."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"{option} expects {form}, got {item!r}")
        k, v = item.split("=", 1)
        if k.strip() in out:
            raise ValueError(f"{option} {k.strip()} given twice")
        out[k.strip()] = v.strip()
    return out
