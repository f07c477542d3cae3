"""What a run leaves behind: run_stack removes the launcher's own temporary directory after a
run that went well with its bag elsewhere (nothing of the run but the bag is left), keeps it
when the run failed (the logs its failures name) or when the bag is inside it, and never
removes a directory the caller chose."""
import shutil

import pytest

from dd2lm.stack import launcher

STACK_FILE = launcher.DEFAULT_PARAMS_FILE.parent / "stack" / "computed_torque.yaml"


class QuietStack(launcher.Stack):
    """The launcher's Stack without processes: one log written, a failure if asked for."""
    fail = False

    def start(self):
        log = self.logs["dd2lm_hw"] = self.run_dir / "dd2lm_hw.log"
        log.write_text("clock started\n")
        if self.fail:
            self.failures.append(f"dd2lm_hw exited with code 1 (logs in {self.run_dir})")

    def wait_ready(self):
        return True

    def wait_hw(self, limit, during):
        return None

    def cpu(self):
        return {}

    def stop(self):
        return {}


@pytest.mark.parametrize("bag_given, run_dir_given, fail, removed", [
    (True, False, False, True),     # the bench's and the tests' runs: nothing left behind
    (True, False, True, False),     # a failed run keeps its logs
    (False, False, False, False),   # the bag is in the directory: the caller takes it away
    (True, True, False, False),     # the caller's directory is the caller's
])
def test_the_launcher_removes_only_its_own_directory_of_a_run_that_went_well(
        monkeypatch, tmp_path, bag_given, run_dir_given, fail, removed):
    made = []

    class Recorded(QuietStack):
        def __init__(self, plan):
            super().__init__(plan)
            made.append(self.run_dir)

    Recorded.fail = fail
    monkeypatch.setattr(launcher, "Stack", Recorded)
    plan = launcher.make_plan(STACK_FILE, 1.0, bag=tmp_path / "bag" if bag_given else None, domain_id=7)
    if run_dir_given:
        plan.run_dir = tmp_path / "run"
    result = launcher.run_stack(plan)
    (run_dir,) = made
    try:
        assert result.ok is not fail
        assert run_dir.exists() is not removed
        if removed:
            assert result.logs == {}
        else:
            assert result.logs["dd2lm_hw"].read_text() == "clock started\n"
    finally:
        shutil.rmtree(run_dir, ignore_errors=True)  # (what the launcher kept, the test removes)
