"""Sequential causality assignment (SCAP) on a bond graph.

Sources (and SS elements that say what they impose), active bonds and
pinned bonds first; then each C and I in file order gets integral causality
if still free; then any R or SS left free imposes effort (an R: flow in,
effort out). Each choice is propagated
through junctions, TF and GY. The result names, for each bond, the element
that sets its effort, and reports storage elements forced into derivative
causality and R elements whose arbitrary choice marks an algebraic loop.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from dd2lm_sim.bondgraph.model import JUNCTIONS, Bond, BondGraph, ModelError


@dataclass(frozen=True)
class Causality:
    """``effort_from[i]`` is the element that sets the effort on bond i."""
    effort_from: tuple[str, ...]
    integral: tuple[str, ...]       # storage elements in integral causality (the states)
    derivative: tuple[str, ...]     # storage elements forced into derivative causality
    arbitrary: tuple[str, ...]      # elements/bonds assigned by choice (algebraic loops)

    def report(self, model: BondGraph) -> str:
        """Human-readable causality report."""
        lines = [f"causality of {model.name}: {len(self.integral)} states "
                 f"({', '.join(self.integral) or 'none'})"]
        lines.append("derivative causality: " + (", ".join(self.derivative) or "none"))
        lines.append("algebraic loops: " + (", ".join(self.arbitrary) or "none"))
        for b in model.bonds:
            who = self.effort_from[b.index]
            lines.append(f"  {b.label()}: effort set by {who}, flow set by {b.other(who)}")
        return "\n".join(lines)


class _Scap:
    def __init__(self, model: BondGraph):
        self.m = model
        self.cause: list[str | None] = [None] * len(model.bonds)
        self.queue: deque[str] = deque()
        self.ports = {n: model.bonds_of(n) for n in model.elements}

    def conflict(self, bond: Bond, want: str, why: str) -> ModelError:
        return ModelError(f"{self.m.source}: conflicting causality on {bond.label()}: {why} "
                          f"wants its effort set by '{want}' but it is already set by "
                          f"'{self.cause[bond.index]}'")

    def set(self, bond: Bond, who: str, why: str) -> None:
        cur = self.cause[bond.index]
        if cur == who:
            return
        if cur is not None:
            raise self.conflict(bond, who, why)
        self.cause[bond.index] = who
        self.queue.extend((bond.tail, bond.head))

    def run(self) -> None:
        while self.queue:
            self.rule(self.queue.popleft())

    def rule(self, name: str) -> None:
        el = self.m.elements[name]
        ports = self.ports[name]
        if el.kind in JUNCTIONS:
            self.junction(name, el.kind, [b for b in ports if not (b.active and b.tail == name)])
        elif el.kind in ("TF", "MTF"):
            a, b = ports
            ca, cb = self.cause[a.index], self.cause[b.index]
            if ca is not None:
                self.set(b, b.other(name) if ca == name else name, f"{el.kind} '{name}'")
            elif cb is not None:
                self.set(a, a.other(name) if cb == name else name, f"{el.kind} '{name}'")
        elif el.kind in ("GY", "MGY"):
            a, b = ports
            ca, cb = self.cause[a.index], self.cause[b.index]
            if ca is not None:
                self.set(b, name if ca == name else b.other(name), f"{el.kind} '{name}'")
            elif cb is not None:
                self.set(a, name if cb == name else a.other(name), f"{el.kind} '{name}'")

    def junction(self, name: str, kind: str, ports: list[Bond]) -> None:
        # 0: exactly one bond imposes effort on the junction (cause = other end);
        # 1: exactly one bond has its effort set by the junction (it imposes the flow).
        def special(b):
            c = self.cause[b.index]
            return None if c is None else (c != name if kind == "0" else c == name)
        marks = [special(b) for b in ports]
        what = "effort" if kind == "0" else "flow"
        if marks.count(True) > 1:
            bad = [b for b, m in zip(ports, marks) if m][1]
            raise ModelError(f"{self.m.source}: conflicting causality at {kind}-junction "
                             f"'{name}': more than one bond sets its {what} "
                             f"(second: {bad.label()})")
        normal = (lambda b: name) if kind == "0" else (lambda b: b.other(name))
        odd = (lambda b: b.other(name)) if kind == "0" else (lambda b: name)
        if marks.count(True) == 1:
            for b, m in zip(ports, marks):
                if m is None:
                    self.set(b, normal(b), f"{kind}-junction '{name}'")
        elif marks.count(None) == 1:
            self.set(ports[marks.index(None)], odd(ports[marks.index(None)]),
                     f"{kind}-junction '{name}'")
        elif marks.count(None) == 0:
            raise ModelError(f"{self.m.source}: conflicting causality at {kind}-junction "
                             f"'{name}': no bond sets its {what}")


def assign_causality(model: BondGraph) -> Causality:
    """Run SCAP on ``model``; raise :class:`ModelError` on conflicting causality."""
    s = _Scap(model)
    for b in model.bonds:
        if b.effort_from is not None:
            s.set(b, b.effort_from, "the model file (pinned)")
        if b.active:
            s.set(b, b.head, "active bond (carries the flow of its tail junction)")
    for name, el in model.elements.items():
        (b,) = s.ports[name] if el.kind in ("Se", "Sf", "SS", "C", "I", "R") else (None,)
        if el.kind == "Se" or (el.kind == "SS" and el.imposes == "effort"):
            s.set(b, name, f"{el.kind} '{name}'")
        elif el.kind == "Sf" or (el.kind == "SS" and el.imposes == "flow"):
            s.set(b, b.other(name), f"{el.kind} '{name}'")
    s.run()
    for name in model.storage():
        (b,) = s.ports[name]
        kind = model.elements[name].kind
        if s.cause[b.index] is None:
            s.set(b, name if kind == "C" else b.other(name), f"{kind} '{name}' (integral causality)")
            s.run()
    arbitrary = []
    for name, el in model.elements.items():
        if el.kind in ("R", "SS"):
            (b,) = s.ports[name]
            if s.cause[b.index] is None:
                arbitrary.append(name)
                s.set(b, name, f"{el.kind} '{name}'")
                s.run()
    for b in model.bonds:
        if s.cause[b.index] is None:
            arbitrary.append(b.label())
            s.set(b, b.head, "free bond")
            s.run()
    integral = [n for n in model.storage() if _is_integral(model, s, n)]
    derivative = [n for n in model.storage() if n not in integral]
    return Causality(tuple(s.cause), tuple(integral), tuple(derivative), tuple(arbitrary))


def _is_integral(model: BondGraph, s: _Scap, name: str) -> bool:
    (b,) = s.ports[name]
    want = name if model.elements[name].kind == "C" else b.other(name)
    return s.cause[b.index] == want
