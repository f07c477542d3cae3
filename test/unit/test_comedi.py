"""The Comedi adapter (dd2lm_hw.comedi) against a fake libcomedi: its ctypes functions replaced
by a model of a board (an MPV901A-like input subdevice with ±10, ±5, ±2.5, ±1.25 V ranges and
a ±10 V output subdevice). Channel, range and reference selection (table 3.1: link 2's
channels on ±2.5 V), the calibration check, the 3-link arm's channel sets, and in a running
hardware node: read/write errors (0 V, the error reported, the node leaves active) and a board
too slow for the rate (an overrun on /diagnostics)."""
import contextlib
import ctypes
import threading
import time

import numpy as np
import pytest

from dd2lm_hw import comedi
from dd2lm_hw.calibration import check_daq, input_ranges
from dd2lm_hw.comedi import AREF, ComediDaq, ComediError

AI_RANGES = (10.0, 5.0, 2.5, 1.25)
AO_RANGES = (10.0,)
MAXDATA = 4095


class FakeComedi:
    """libcomedi as the adapter calls it; ``volts[(sub, chan)]`` is what the board sees."""

    def __init__(self, ai_ranges=AI_RANGES):
        self.ranges = {0: ai_ranges, 1: AO_RANGES}
        self.volts: dict[tuple[int, int], float] = {}
        self.reads: list[tuple] = []
        self.writes: list[tuple] = []  # (sub, chan, range, aref, raw, ok)
        self.fail_read = self.fail_write = False
        self.read_delay = 0.0  # [s] each conversion takes (a slow board)
        self.opened = self.closed = 0
        self._ptrs = {}

    def comedi_open(self, path):
        self.opened += 1
        return 0x1234

    def comedi_close(self, dev):
        self.closed += 1

    def comedi_find_range(self, dev, sub, chan, unit, lo, hi):
        fits = [k for k, v in enumerate(self.ranges[sub]) if -v <= lo and hi <= v]
        return min(fits, key=lambda k: self.ranges[sub][k]) if fits else -1

    def comedi_get_range(self, dev, sub, chan, rng):
        v = self.ranges[sub][rng]
        return self._ptrs.setdefault((sub, rng), ctypes.pointer(comedi._Range(-v, v, 0)))

    def comedi_get_maxdata(self, dev, sub, chan):
        return MAXDATA

    def comedi_to_phys(self, raw, r, maxdata):
        return r.contents.min + raw * (r.contents.max - r.contents.min) / maxdata

    def comedi_from_phys(self, v, r, maxdata):
        lo, hi = r.contents.min, r.contents.max
        return int(round(min(max((v - lo) / (hi - lo), 0.0), 1.0) * maxdata))

    def comedi_data_read(self, dev, sub, chan, rng, aref, ref):
        self.reads.append((sub, chan, rng, aref))
        if self.read_delay:
            time.sleep(self.read_delay)
        if self.fail_read:
            return -1
        ref._obj.value = self.comedi_from_phys(self.volts.get((sub, chan), 0.0),
                                               self.comedi_get_range(dev, sub, chan, rng), MAXDATA)
        return 1

    def comedi_data_write(self, dev, sub, chan, rng, aref, raw):
        self.writes.append((sub, chan, rng, aref, raw, not self.fail_write))
        return -1 if self.fail_write else 1


@pytest.fixture
def fake(monkeypatch, tmp_path):
    lib = FakeComedi()
    monkeypatch.setattr(comedi, "_library", lambda: lib)
    device = tmp_path / "comedi0"
    device.write_text("")
    lib.device = str(device)
    return lib


def zero_raw():
    return FakeComedi().comedi_from_phys(0.0, ctypes.pointer(comedi._Range(-10.0, 10.0, 0)), MAXDATA)


def test_channels_ranges_and_reference_are_selected_per_channel(fake, params):
    ranges = input_ranges(params)
    assert ranges == (10.0, 10.0, 2.5, 2.5, 10.0, 2.5)  # pot1 tach1 pot2 tach2 vmon1 vmon2 (table 3.1)
    daq = ComediDaq(fake.device, ai_subdevice=0, ao_subdevice=1, ai_channels=(8, 9, 10, 11, 12, 13),
                    ao_channels=(2, 3), ai_ranges=ranges, ao_range=params.daq.dac_range, aref="diff")
    assert daq.input_ranges == ranges and check_daq(params, daq) is not None
    board = dict(zip((8, 9, 10, 11, 12, 13), (3.0, -7.5, 1.2, -2.1, 9.0, 0.4)))
    fake.volts = {(0, c): v for c, v in board.items()}
    got = daq.read_inputs()
    assert [r[:2] for r in fake.reads] == [(0, c) for c in board]  # each channel, in channel order
    assert [r[2] for r in fake.reads] == [0, 0, 2, 2, 0, 2]  # link 2's on the ±2.5 V range
    assert {r[3] for r in fake.reads} == {AREF["diff"]}
    lsb = [2 * v / MAXDATA for v in ranges]
    assert np.all(np.abs(np.array(got) - list(board.values())) <= np.array(lsb) / 2 + 1e-12)
    daq.write_outputs([2.5, -10.0])
    (s1, c1, r1, a1, raw1, _), (s2, c2, r2, a2, raw2, _) = fake.writes
    assert (s1, c1, s2, c2, r1, r2, a1, a2) == (1, 2, 1, 3, 0, 0, AREF["diff"], AREF["diff"])
    assert (raw1, raw2) == (round(12.5 / 20 * MAXDATA), 0)
    daq.close()
    assert fake.closed == 1


def test_a_board_without_the_2_5_volt_range_is_refused_by_the_calibration_check(monkeypatch, tmp_path, params):
    lib = FakeComedi(ai_ranges=(10.0, 5.0))
    monkeypatch.setattr(comedi, "_library", lambda: lib)
    (tmp_path / "c").write_text("")
    daq = ComediDaq(str(tmp_path / "c"), ai_ranges=input_ranges(params))
    assert daq.input_ranges == (10.0, 10.0, 5.0, 5.0, 10.0, 5.0)  # the smallest that holds ±2.5 V
    with pytest.raises(ValueError, match=r"DAQ input pot2: range ±5 V, the calibration expects ±2.5 V \(daq.adc_range_2\)"):
        check_daq(params, daq)


def test_no_range_holds_the_volts_or_a_bad_reference_is_a_clear_error(fake):
    with pytest.raises(ComediError, match=r"no range of subdevice 0 channel 0 holds ±20 V"):
        ComediDaq(fake.device, ai_ranges=(20.0,) * 6)
    assert fake.closed == 1  # (what was opened is closed)
    with pytest.raises(ComediError, match=r"aref = 'earth': must be one of ground, common, diff"):
        ComediDaq(fake.device, aref="earth")


def test_read_and_write_errors_raise_naming_the_channel(fake):
    daq = ComediDaq(fake.device)
    fake.fail_read = True
    with pytest.raises(ComediError, match="comedi_data_read failed on subdevice 0 channel 0"):
        daq.read_inputs()
    fake.fail_write = True
    with pytest.raises(ComediError, match="comedi_data_write failed on subdevice 1 channel 0"):
        daq.write_outputs([1.0, 1.0])


def three_link_params():
    from dd2lm_sim.params import load_params
    from dd2lm_sim.paths import config_dir
    return load_params(config_dir() / "three_link.yaml")


def test_a_three_joint_arm_reads_and_writes_its_own_channel_set(fake):
    from dd2lm_sim.daq import input_channels

    p = three_link_params()
    ai = tuple(range(16, 25))
    daq = ComediDaq(fake.device, ai_channels=ai, ao_channels=(5, 6, 7), ai_ranges=input_ranges(p),
                    ao_range=p.daq.dac_range, joints=3)
    assert daq.input_channels == input_channels(3) and daq.output_channels == ("ao1", "ao2", "ao3")
    assert check_daq(p, daq) is not None  # the calibration's channels and ranges
    fake.volts = {(0, c): 0.1 * k for k, c in enumerate(ai)}
    got = daq.read_inputs()
    assert [r[1] for r in fake.reads] == list(ai)
    assert [r[2] for r in fake.reads] == [0, 0, 2, 2, 2, 2, 0, 2, 2]  # links 2 and 3 on ±2.5 V
    np.testing.assert_allclose(got, [0.1 * k for k in range(9)], atol=10.0 / MAXDATA)
    fake.reads.clear()
    monitors = daq.read_monitor()
    assert [r[1] for r in fake.reads] == [22, 23, 24]  # vmon1..vmon3
    np.testing.assert_allclose(monitors, [0.6, 0.7, 0.8], atol=10.0 / MAXDATA)  # half a ±10 V LSB
    daq.write_outputs([1.0, -1.0, 0.0])
    assert [w[1] for w in fake.writes] == [5, 6, 7]


def test_channel_lists_that_do_not_fit_the_joints_are_named(fake):
    with pytest.raises(ComediError, match=r"ai_channels: 6 board channels for the 9 channels "
                                          r"pot1, tach1, .*, vmon3 of 3 joints"):
        ComediDaq(fake.device, ai_channels=range(6), joints=3)
    with pytest.raises(ComediError, match=r"ao_channels: 2 board channels for the 3 channels ao1, ao2, ao3"):
        ComediDaq(fake.device, ao_channels=(0, 1), joints=3)
    with pytest.raises(ComediError, match=r"ai_ranges: 6 ranges for the 9 channels"):
        ComediDaq(fake.device, ai_ranges=(10.0,) * 6, joints=3)
    assert fake.opened == 0  # refused before the device is opened


def test_the_hardware_node_opens_a_board_for_the_model_s_joints_on_the_given_channels(fake):
    from dd2lm.nodes.hw_node import HwParameters, open_backend
    from dd2lm_sim.paths import config_dir

    p = HwParameters(arm=three_link_params(), model_file=str(config_dir() / "models" / "three_link.yaml"),
                     backend="comedi", comedi_device=fake.device, comedi_ao_channels=(3, 2, 1))
    daq = open_backend(p, None)
    assert daq.output_channels == ("ao1", "ao2", "ao3") and len(daq.input_channels) == 9
    daq.write_outputs([0.0, 0.0, 0.0])
    assert [w[1] for w in fake.writes] == [3, 2, 1]
    daq.read_inputs()
    assert [r[1] for r in fake.reads] == list(range(9))  # empty: consecutive from 0


@pytest.mark.parametrize("value, why", [([0, 1.5], "not an integer"), ([0, -1], "out of range"),
                                        (3, "wrong type")])
def test_a_bad_channel_list_parameter_is_named_with_its_range(value, why):
    from dd2lm.nodes.hw_node import HwParameters
    from dd2lm_sim import schema

    spec = next(s for s in schema.specs(HwParameters) if s.name == "comedi_ai_channels")
    with pytest.raises(schema.ParamError, match=rf"parameter 'comedi_ai_channels' = .* is invalid \({why}\): "
                                                r"must be a list of integers in \[0, 1023\] "):
        spec.validate(value, "/dd2lm/dd2lm_hw")
    assert spec.validate([4, 5], "/dd2lm/dd2lm_hw") == (4, 5)


# --- the hardware node on the fake board -----------------------------------------------------
@contextlib.contextmanager
def hardware_node(fake, rate_hz=200.0):
    """A hardware node on the fake board at ``rate_hz``, spun on its own thread with a probe
    collecting /diagnostics statuses: yields (node, statuses); unconfigured at first."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from fault_harness import domain
    from rclpy.experimental import EventsExecutor

    from dd2lm.nodes.hw_node import HwNode
    from dd2lm.ros import qos
    from dd2lm_control import interface

    argv = ["dd2lm_hw_node", "--ros-args", "-p", "backend:=comedi", "-p", f"comedi_device:={fake.device}",
            "-p", f"rate_hz:={rate_hz}", "-p", "rt_priority:=0", "-p", "diagnostics_period:=0.1"]
    rclpy.init(args=argv, domain_id=domain())
    node = probe = spinner = None
    stop = threading.Event()
    try:
        node = HwNode(argv)
        probe = rclpy.create_node("dd2lm_comedi_probe", namespace=interface.NAMESPACE)
        statuses = []
        probe.create_subscription(DiagnosticArray, interface.DIAGNOSTICS,
                                  lambda m: statuses.extend(m.status), qos.profile(interface.diagnostics_qos()))
        executor = EventsExecutor()  # (as dd2lm.ros.runtime spins the nodes)
        executor.add_node(node)
        executor.add_node(probe)
        spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.02) for _ in iter(stop.is_set, True)],
                                   daemon=True)
        spinner.start()
        yield node, statuses
    finally:
        stop.set()
        if spinner is not None:
            spinner.join(5)
        for n in (node, probe):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown()


def wait_for(condition, seconds):
    end = time.monotonic() + seconds
    while not condition() and time.monotonic() < end:
        time.sleep(0.01)
    return condition()


@pytest.mark.parametrize("failure", ["read", "write"])
def test_a_board_error_mid_run_gives_zero_volts_reports_it_and_leaves_active(fake, failure):
    from rclpy.lifecycle import TransitionCallbackReturn as R

    with hardware_node(fake) as (node, statuses):
        assert node.lifecycle_state == "unconfigured" and fake.opened == 0  # nothing open yet
        assert node.trigger_configure() == R.SUCCESS and fake.opened == 1
        assert node.trigger_activate() == R.SUCCESS
        assert wait_for(lambda: len(fake.writes) >= 40, 20), "the clock did not run"
        fake.volts[(1, 0)] = 0.0
        if failure == "read":
            fake.fail_read = True
        else:
            fake.fail_write = True
        assert wait_for(lambda: node.lifecycle_state == "finalized", 10)
        assert node.finished and node.exit_code == 1
        last = {}
        for sub, chan, _, _, raw, _ in fake.writes:
            last[chan] = raw
        assert last == {0: zero_raw(), 1: zero_raw()}, "0 V is the last thing written to both outputs"
        assert fake.closed == 1
        want = f"comedi_data_{failure} failed on subdevice {0 if failure == 'read' else 1} channel 0"
        assert wait_for(lambda: any(s.level == s.ERROR and want in s.message for s in statuses), 5), \
            [s.message for s in statuses][-3:]


def test_a_board_too_slow_for_the_rate_is_an_overrun_on_diagnostics(fake):
    """Six conversions of 1.5 ms each make a 9 ms tick at 200 Hz (5 ms): on any host the clock
    skips ticks, and /diagnostics says so (WARN), with the count."""
    from rclpy.lifecycle import TransitionCallbackReturn as R

    fake.read_delay = 1.5e-3
    with hardware_node(fake, rate_hz=200.0) as (node, statuses):
        assert node.trigger_configure() == R.SUCCESS and node.trigger_activate() == R.SUCCESS

        def overruns():
            return [s for s in list(statuses) if "overrun: the clock skipped" in s.message]
        assert wait_for(overruns, 10), [s.message for s in statuses][-3:]
        s = overruns()[0]
        assert s.level == s.WARN
        assert s.message.startswith("output: ")
        skipped = int({kv.key: kv.value for kv in s.values}["window_skipped_ticks"])
        assert skipped > 0 and f"skipped {skipped} of the last" in s.message
        assert "does not hold 200 Hz" in s.message
