"""Derived sweep keys: small arithmetic expressions over the run's values.

``derived: {grains.n: "60 * container.width"}`` keeps N proportional to W (a constant head,
as in the paper's Fig. 7). An expression may use numbers, + - * / // % **, parentheses, the
functions in ``FUNCTIONS``, and names: dotted scene keys of the run (after the grid and zip
values are set, with every default filled in), the campaign's free sweep variables, and the
grain diameter ``d`` and disk diameter ``r_c`` of the run's scene (length unit). Nothing else
is evaluated (no attribute access on objects, no imports): the expression is parsed with
``ast`` and walked node by node.
"""

from __future__ import annotations

import ast
import math
import operator

from .errors import CampaignError

#: functions an expression may call
FUNCTIONS = {"round": round, "int": int, "float": float, "min": min, "max": max, "abs": abs,
             "sqrt": math.sqrt, "floor": math.floor, "ceil": math.ceil}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
#: bounds that keep every evaluation instant: no value (and no intermediate) beyond MAX_MAGNITUDE
#: (scene values are far smaller: at most 2**31 - 1 steps or grains), at most MAX_LENGTH characters
#: and MAX_NODES syntax nodes (no loops exist in the language; these bound its work)
MAX_MAGNITUDE = 1e15
MAX_LENGTH = 500
MAX_NODES = 200


def _checked_pow(a, b):
    """``a ** b`` if the result stays within MAX_MAGNITUDE (judged from logarithms first, so that
    ``10 ** 10 ** 10`` is refused at once instead of computing a 10-billion-digit integer)."""
    if a not in (0, 1, -1) and abs(b) > 0 and abs(a) > 0:
        size = abs(b) * math.log10(abs(a))
        if b > 0 and size > math.log10(MAX_MAGNITUDE):
            raise OverflowError(f"{a!r} ** {b!r} is about 10^{size:.3g}, beyond {MAX_MAGNITUDE:g}")
    return operator.pow(a, b)


_BINARY[ast.Pow] = _checked_pow


def _dotted(node) -> str | None:
    """``a.b.c`` of a Name/Attribute chain, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


def names_in(expr: str, where: str, source: str | None = None) -> set[str]:
    """The dotted names an expression refers to (for ordering and checks)."""
    tree = _parse(expr, where, source)
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Name, ast.Attribute)):
            name = _dotted(node)
            if name is not None and name not in FUNCTIONS:
                out.add(name)
    # keep only the longest chains (a.b.c, not a.b and a)
    return {n for n in out if not any(m != n and m.startswith(n + ".") for m in out)}


def _parse(expr, where, source):
    if not isinstance(expr, str) or not expr.strip():
        raise CampaignError(where, expr, "an arithmetic expression in quotes, e.g. \"60 * container.width\"", source)
    if len(expr) > MAX_LENGTH:
        raise CampaignError(where, f"{expr[:40]}...", f"an expression of at most {MAX_LENGTH} characters "
                            f"(this one has {len(expr)})", source)
    try:
        tree = ast.parse(expr, mode="eval")
    except SyntaxError as exc:
        raise CampaignError(where, expr, f"not a valid expression ({exc.msg})", source) from None
    except (RecursionError, MemoryError):
        raise CampaignError(where, expr, "nested too deeply to be an arithmetic expression", source) from None
    if sum(1 for _ in ast.walk(tree)) > MAX_NODES:
        raise CampaignError(where, expr, f"too long an expression (more than {MAX_NODES} terms)", source)
    return tree


def evaluate(expr: str, names: dict, where: str, source: str | None = None):
    """Value of ``expr`` with ``names`` (dotted name -> value); errors name ``where`` (the key)."""
    tree = _parse(expr, where, source)

    def ev(node):
        v = _ev(node)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and not abs(v) <= MAX_MAGNITUDE:
            raise OverflowError(f"a value of {v:.3g} is beyond {MAX_MAGNITUDE:g}" if math.isfinite(v)
                                else f"a value of {v} is not finite")
        return v

    def _ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return node.value
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](ev(node.operand))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS \
                and not node.keywords:
            return FUNCTIONS[node.func.id](*[ev(a) for a in node.args])
        name = _dotted(node) if isinstance(node, (ast.Name, ast.Attribute)) else None
        if name is not None:
            if name not in names:
                raise CampaignError(where, expr, f"unknown name {name!r}: use a scene key (e.g. container.width), "
                                                 f"a sweep variable, d or r_c", source)
            v = names[name]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise CampaignError(where, expr, f"{name} = {v!r} is not a number", source)
            return v
        raise CampaignError(where, expr, "only numbers, names, + - * / // % **, parentheses and "
                                         f"{', '.join(FUNCTIONS)} are allowed", source)

    try:
        return ev(tree)
    except OverflowError as exc:
        raise CampaignError(where, expr, f"cannot be evaluated: {exc} (no scene value is that large)", source) from None
    except (ZeroDivisionError, ValueError, TypeError) as exc:
        if isinstance(exc, CampaignError):
            raise
        raise CampaignError(where, expr, f"cannot be evaluated: {exc}", source) from None
