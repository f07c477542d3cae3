"""The stack nodes' garbage-collection schedule, run between callbacks (nodes/runtime.py)."""
import gc
import weakref

import pytest

from dd2lm.ros import runtime


class Cycle:
    def __init__(self):
        self.me = self


@pytest.fixture
def manual_gc(monkeypatch):
    """Automatic collection off, small thresholds, and a log of the generations collected."""
    was_enabled, thresholds = gc.isenabled(), gc.get_threshold()
    gc.collect()
    gc.disable()
    gc.set_threshold(50, 3, 2)
    log = []
    real = gc.collect
    monkeypatch.setattr(runtime.gc, "collect", lambda generation=2: (log.append(generation),
                                                                      real(generation))[1])
    yield log
    gc.set_threshold(*thresholds)
    if was_enabled:
        gc.enable()


def test_collections_follow_the_thresholds_generation_by_generation(manual_gc):
    hold = []
    for _ in range(12):
        hold.append([[] for _ in range(60)])  # 60 more live containers than before: > 50
        runtime.collect_when_due()
    # after 3 young collections one of generation 1, and after 2 of those one of 2
    assert manual_gc == [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 2]


def test_nothing_is_collected_below_the_threshold(manual_gc):
    runtime.collect_when_due()
    assert manual_gc == []


def test_cyclic_garbage_is_freed_with_the_automatic_collector_off(manual_gc):
    cycle = Cycle()
    alive = weakref.ref(cycle)
    del cycle
    hold = []
    for _ in range(20):
        hold.append([[] for _ in range(60)])
        runtime.collect_when_due()
    assert alive() is None
