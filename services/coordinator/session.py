"""A task run through a running stack: the coordinator of ``toolcog demo``.

:class:`StackSession` logs in to the stack as a client, waits until every service of the
task is alive, loads the scene into ``sim`` and runs :func:`toolcog.tooluse.pipeline.run_task`
with a :class:`~toolcog_services.coordinator.task_world.ServiceTaskWorld` (seeing through
``perception``, doing through ``executor``) and the augmentation service's planner. It
keeps the camera frames and joint states the stack publishes, for the report's snapshots
and the Rerun recording. The coordinator is a client, not a service: it asks, it never
answers, and it cannot command the robot's joints (only the executor does).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from toolcog.errors import ToolcogError
from toolcog.layout import WorldLayout
from toolcog.messages import Keys
from toolcog.messages.tree import from_tree
from toolcog.tooluse.pipeline import TaskOptions, run_task
from toolcog.tooluse.report import write_report
from toolcog.tooluse.scene import Scene
from toolcog_services import control
from toolcog_services.bus import Bus, Closeable
from toolcog_services.coordinator.frames import StreamKeeper
from toolcog_services.coordinator.task_world import ServiceTaskWorld
from toolcog_services.run_dir import RunDir
from toolcog_services.sim import client as sim

#: The services a task needs, alive.
TASK_SERVICES = ("sim", "perception", "augmentation", "executor")


class StackSession:
    """A client session on a running stack, for one task after another."""

    def __init__(
        self,
        bus: Bus,
        keys: Keys,
        timeout_s: float,
        progress: Callable[[str], None] | None = None,
    ) -> None:
        self.bus, self.keys, self.timeout_s = bus, keys, timeout_s
        self.progress = progress or (lambda _text: None)
        self.streams = StreamKeeper()
        self._declared: list[Closeable] = [
            bus.subscribe(keys.sim_camera_pattern, self.streams.on_frame),
            bus.subscribe(keys.sim_joint_states, self.streams.on_joints),
        ]

    @staticmethod
    def connect(
        run_dir: RunDir, timeout_s: float, progress: Callable[[str], None] | None = None
    ) -> StackSession:
        """Log in to the stack running in ``run_dir`` and wait for its task services."""
        from toolcog_services.zenoh_bus import ZenohBus

        state = control.status(run_dir)
        if state is None:
            raise ToolcogError(
                f"no stack is running in {run_dir.path}: start one with 'toolcog up'"
            )
        bus = ZenohBus.connect([state["connect"]], control.client_credentials(None, state))
        session = StackSession(bus, Keys(state["namespace"]), timeout_s, progress)
        session.wait_for_services(min(timeout_s, 120.0))
        return session

    def wait_for_services(self, timeout_s: float) -> None:
        """Until a live instance of every task service is on the bus; ToolcogError naming the
        missing ones after ``timeout_s`` [s]."""
        deadline = time.monotonic() + timeout_s
        while True:
            alive = {
                parsed[0]
                for key in self.bus.alive(self.keys.alive_pattern(), timeout_s=1.0)
                if (parsed := self.keys.parse_alive(key)) is not None
            }
            missing = [s for s in TASK_SERVICES if s not in alive]
            if not missing:
                return
            if time.monotonic() > deadline:
                raise ToolcogError(
                    f"services not alive after {timeout_s:g} s: {', '.join(missing)} "
                    "(see 'toolcog status')"
                )
            time.sleep(0.2)

    def run_scene(
        self,
        scene: Scene,
        seed: int,
        options: TaskOptions,
        folder: Path,
        record: Path | None,
    ) -> dict[str, Any]:
        """Load ``scene`` into the sim, run the task through the services, write the report
        folder (and the recording); returns the ``toolcog task --json`` object."""
        started = time.perf_counter()
        self.streams.clear()

        def say(stage: str) -> None:
            self.progress(f"[{time.perf_counter() - started:6.1f} s] {scene.name}: {stage}")

        say("loading the scene into the sim")
        info = sim.load_scene(
            self.bus, self.keys, scene.to_mapping(), seed, timeout_s=self.timeout_s
        )
        loaded = time.perf_counter() - started
        world = ServiceTaskWorld(self.bus, self.keys, info, self.streams, self.timeout_s)
        planner = world.planner()
        report = run_task(scene, world, planner, options, progress=say)
        write_report(folder, report, world.snapshots)
        outcome = report.to_json()
        outcome["stack_stages"] = {"load_scene": loaded}
        outcome["stack_calls"] = {
            "executor": dict(world.actions),
            "augmentation": dict(planner.asked),
        }
        if record is not None:
            say("writing the recording")
            from toolcog_services.coordinator.recording import record_task  # rerun on use

            layout: WorldLayout = from_tree(WorldLayout, info.layout, "layout")
            record_task(record, report, outcome, folder, self.streams, info.robot, layout)
        say("done" if report.success else f"failed ({report.failure_stage}): {report.reason}")
        return outcome

    def close(self) -> None:
        for declared in self._declared:
            declared.close()
        self._declared.clear()
        self.bus.close()
