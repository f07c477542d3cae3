"""Model transformations: cut actuators or friction, isolate actuators, add observer inputs (figure 5.2, 5.3, 6.2)."""
from __future__ import annotations

from collections import deque

from dd2lm_sim.bondgraph.model import Bond, BondGraph, Element, ModelError


def _rebuild(model: BondGraph, elements: dict[str, Element], pairs: list[tuple]) -> BondGraph:
    bonds = tuple(Bond(i, t, h, a, c) for i, (t, h, a, c) in enumerate(pairs))
    return model.replace(elements=elements, bonds=bonds)


def _pairs(model: BondGraph) -> list[tuple]:
    return [(b.tail, b.head, b.active, b.effort_from) for b in model.bonds]


def _side(model: BondGraph, start: str, cut: str) -> set[str]:
    """Elements reachable from ``start`` without passing through ``cut``."""
    seen, todo = {start}, deque([start])
    while todo:
        name = todo.popleft()
        for b in model.bonds_of(name):
            nxt = b.other(name)
            if nxt != cut and nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    if cut in seen:
        raise ModelError(f"{model.source}: actuator '{start}' is not a separate sub-graph "
                         f"of junction '{cut}'")
    return seen


def replace_actuators(model: BondGraph, kind: str, names: list[str],
                      friction: bool = True) -> tuple[BondGraph, list[int]]:
    """Replace each joint's actuator sub-graph by a source ``kind`` (Se or Sf).

    Source ``<kind>_<names[i]>`` with input ``names[i]`` drives joint i's
    velocity junction; with
    ``friction=False`` the joint's friction elements go too. Returns the new
    model and the indices of the new source bonds.
    """
    if not model.joints or any(j.actuator is None for j in model.joints):
        raise ModelError(f"{model.source}: every joint needs an 'actuator' for this form")
    drop: set[str] = set()
    for j in model.joints:
        drop |= _side(model, j.actuator, j.velocity)
        if not friction:
            drop |= set(j.friction)
    elements = {n: e for n, e in model.elements.items() if n not in drop}
    pairs = [p for p in _pairs(model) if p[0] not in drop and p[1] not in drop]
    bonds = []
    for j, name in zip(model.joints, names):
        element = f"{kind}_{name}"            # the input keeps the plain name
        if element in elements:
            raise ModelError(f"{model.source}: element name '{element}' is taken")
        elements[element] = Element(element, kind, input=name)
        bonds.append(len(pairs))
        pairs.append((element, j.velocity, False, None))
    return _rebuild(model, elements, pairs), bonds


def remove_friction(model: BondGraph) -> BondGraph:
    """The model without its joints' friction elements (the ``friction:`` R of each joint) and
    their bonds: the frictionless model getgains.m linearises (appendix E)."""
    drop = {r for j in model.joints for r in j.friction}
    if not drop:
        raise ModelError(f"{model.source}: no joint names friction elements to remove")
    elements = {n: e for n, e in model.elements.items() if n not in drop}
    pairs = [p for p in _pairs(model) if p[0] not in drop and p[1] not in drop]
    return _rebuild(model, elements, pairs)


def isolate_actuators(model: BondGraph, velocities: list[str]) -> tuple[BondGraph, list[int]]:
    """Each joint's actuator sub-graph alone, driving a flow source ``Sf_<velocities[i]>``
    (input ``velocities[i]``: the joint velocity) in place of the joint's velocity junction.

    The effort on that source's bond is the actuator's torque for its own inputs (the motor
    voltage) at that joint velocity. Returns the new model (no outputs, no joints) and the
    indices of the source bonds, one per joint.
    """
    if not model.joints or any(j.actuator is None for j in model.joints):
        raise ModelError(f"{model.source}: every joint needs an 'actuator' for this form")
    elements, pairs, bonds = {}, [], []
    for j, name in zip(model.joints, velocities):
        side = _side(model, j.actuator, j.velocity)
        elements.update({n: e for n, e in model.elements.items() if n in side})
        pairs += [p for p in _pairs(model) if p[0] in side and p[1] in side]
        source = f"Sf_{name}"
        if source in model.elements:
            raise ModelError(f"{model.source}: element name '{source}' is taken")
        elements[source] = Element(source, "Sf", input=name)
        cross = [p for p in _pairs(model) if j.velocity in p[:2] and {p[0], p[1]} & side]
        if len(cross) != 1:
            raise ModelError(f"{model.source}: actuator '{j.actuator}' of joint angle '{j.angle}' meets "
                             f"junction '{j.velocity}' by {len(cross)} bonds; it needs exactly one")
        tail, head, active, _ = cross[0]
        bonds.append(len(pairs))
        pairs.append((source if tail == j.velocity else tail, source if head == j.velocity else head,
                      active, None))
    return _rebuild(model.replace(outputs={}, joints=()), elements, pairs), bonds


def add_observer_inputs(model: BondGraph, prefix: str = "l_") -> tuple[BondGraph, list[str]]:
    """Karnopp's observer: one input per state added at the state's junction (§5.2.1).

    An I on a 1 junction gets an effort source there (case 2), a C on a 0
    junction a flow source (case 1); otherwise a new junction of the right
    kind is inserted between the element and its neighbour (cases 3, 4).
    Only integral-causality storage gets an input; pass states in ``model``
    order. Returns the new model and the input names.
    """
    from dd2lm_sim.bondgraph.causality import assign_causality
    states = assign_causality(model).integral
    elements = dict(model.elements)
    pairs = _pairs(model)
    names = []
    for s in states:
        kind = elements[s].kind
        (b,) = model.bonds_of(s)
        nb = b.other(s)
        want = "1" if kind == "I" else "0"
        src = prefix + s
        if src in elements:
            raise ModelError(f"{model.source}: element name '{src}' is taken")
        names.append(src)
        elements[src] = Element(src, "Se" if kind == "I" else "Sf", input=src)
        if elements[nb].kind == want and not b.active:
            pairs.append((src, nb, False, None))
            continue
        junction = f"obs_{s}"
        elements[junction] = Element(junction, want)
        old = pairs[b.index]
        if b.tail == s:
            pairs[b.index] = (s, junction, False, None)
            pairs.append((junction, nb, False, None))
        else:
            pairs[b.index] = (nb, junction, old[2], None)
            pairs.append((junction, s, False, None))
        pairs.append((src, junction, False, None))
    return _rebuild(model, elements, pairs), names
