"""The live view: a run's log messages served to Foxglove over WebSocket as the run goes."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from co_sim.errors import UsageError
from co_sim.log.scene import pose_transform, scene_update, world_to_ned_transform
from co_sim.log.schemas import (
    CDR_ENCODING,
    ROS2_SCHEMA_ENCODING,
    SCENE_TOPIC,
    SCENE_UPDATE_SCHEMA,
    SCENE_UPDATE_SCHEMA_NAME,
    STEP_SCHEMA,
    STEP_SCHEMA_NAME,
    STEP_TOPIC,
    TF_SCHEMA,
    TF_SCHEMA_NAME,
    TF_TOPIC,
)
from co_sim.log.step_layout import step_messages
from co_sim.log.writer import RunLogWriter

__all__ = [
    "LIVE_HOST",
    "DEFAULT_LIVE_PORT",
    "DEFAULT_PACE",
    "LIVE_TOPICS",
    "LIVE_SUBPROTOCOL",
    "LiveStats",
    "LiveView",
]

LIVE_HOST = "127.0.0.1"
"""The live view listens on loopback only."""
DEFAULT_LIVE_PORT = 8765
"""Foxglove's default port for a Foxglove WebSocket connection."""
DEFAULT_PACE = 1.0
"""Simulated seconds per wall-clock second (0: as fast as the run goes)."""
LIVE_TOPICS = (STEP_TOPIC, TF_TOPIC, SCENE_TOPIC)
"""The channels served live: the ones the shipped Foxglove layout shows."""
LIVE_SUBPROTOCOL = "foxglove.sdk.v1"
"""The WebSocket subprotocol foxglove-sdk's server accepts (the Foxglove WebSocket
protocol v1 under its current name; a client offering only the older name
``foxglove.websocket.v1`` is answered with HTTP 400)."""

_SERVER_NAME = "ftc-cosim"
"""The ``name`` of the server's ``serverInfo``."""
# The channels' schemas and message encodings, as RunLogWriter registers them
# (tests/co_sim/run/test_live.py holds the advertised channels against a log's).
_CHANNELS = {
    topic: (name, ROS2_SCHEMA_ENCODING, schema, CDR_ENCODING)
    for topic, name, schema in (
        (STEP_TOPIC, STEP_SCHEMA_NAME, STEP_SCHEMA),
        (TF_TOPIC, TF_SCHEMA_NAME, TF_SCHEMA),
        (SCENE_TOPIC, SCENE_UPDATE_SCHEMA_NAME, SCENE_UPDATE_SCHEMA),
    )
}
_BACKLOG_MESSAGES = 8192
"""Messages queued per client before the oldest is dropped: about 70 simulated
seconds at 10 ms, so a run at ``pace = 0`` reaches a local client whole."""
_SETTLE_S = 0.25
"""After the first subscription to ``/odin/step``, time left for the client's
other subscriptions (Foxglove sends them together) before the run starts (s)."""
_DRAIN_S = 1.0
"""Time a subscribed client is given to receive the last messages before the
server stops (s)."""
_WAIT_POLL_S = 0.1
"""Poll period of :meth:`LiveView.wait_for_viewer`, so Ctrl-C is seen (s)."""
_INSTALL_HINT = "pip install 'odin-ftc-cosim[live]' (or pip install foxglove-sdk)"


@dataclass(frozen=True)
class LiveStats:
    """How the served steps kept pace: ``steps`` served, the simulated time from
    the first served step to the last (s), and the wall time from the run's start
    (:meth:`LiveView.attach`, when the first step is due) to the last (s)."""

    steps: int
    sim_time_s: float
    wall_time_s: float

    @property
    def rate(self) -> float:
        """Achieved pace: simulated seconds per wall-clock second (nan if unmeasured)."""
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.nan


def _import_foxglove():
    try:
        import foxglove
    except ImportError as exc:
        msg = f"--live needs the foxglove-sdk package ({exc}): {_INSTALL_HINT}"
        raise UsageError(msg) from None
    return foxglove


class _Listener:
    """The server's callbacks (called on its threads): who is subscribed to what."""

    def __init__(self, step_channel_id: int):
        self._step_channel_id = step_channel_id
        self._lock = threading.Lock()
        self.subscriptions: set[tuple[int, int]] = set()  # (client id, channel id)
        self.step_subscribed = threading.Event()

    def on_subscribe(self, client, channel) -> None:
        with self._lock:
            self.subscriptions.add((client.id, channel.id))
        if channel.id == self._step_channel_id:
            self.step_subscribed.set()

    def on_unsubscribe(self, client, channel) -> None:
        with self._lock:
            self.subscriptions.discard((client.id, channel.id))


class LiveView:
    """A Foxglove WebSocket server on loopback that serves a run's messages live.

    The server starts when the view is made. :meth:`attach` wraps the run's log
    writer before the step loop (the master's one hook): every block of steps
    the master logs is then also served, one message at a time, on
    :data:`LIVE_TOPICS` with the log's schemas and the log's bytes, each
    message's timestamp its log time (simulation time, ns). Serving holds wall
    time at ``sim_time / pace`` from the moment of :meth:`attach` by sleeping
    before each step (never when behind), so the run itself is paced; the log's
    bytes do not change.

    Parameters
    ----------
    port : int
        TCP port on :data:`LIVE_HOST` (0: any free port, see :attr:`port`).
    pace : float
        Simulated seconds per wall-clock second, >= 0; 0 serves as fast as the
        run goes.
    host : str
        Address to listen on; loopback by default.

    Raises
    ------
    UsageError
        If foxglove-sdk is not installed, ``pace`` or ``port`` is out of range,
        or the port cannot be bound (in use).
    """

    def __init__(
        self,
        port: int = DEFAULT_LIVE_PORT,
        pace: float = DEFAULT_PACE,
        *,
        host: str = LIVE_HOST,
    ):
        if not (math.isfinite(pace) and pace >= 0.0):
            msg = f"--pace must be a finite number >= 0 (0: as fast as possible), got {pace!r}"
            raise UsageError(msg)
        if not 0 <= port <= 65535:
            msg = f"--port must be in 0..65535, got {port}"
            raise UsageError(msg)
        foxglove = _import_foxglove()
        self.pace = float(pace)
        self.host = host
        self._context = foxglove.Context()
        self._channels = {
            topic: foxglove.Channel(
                topic,
                schema=foxglove.Schema(name=name, encoding=schema_encoding, data=data),
                message_encoding=message_encoding,
                context=self._context,
            )
            for topic, (name, schema_encoding, data, message_encoding) in _CHANNELS.items()
        }
        self._listener = _Listener(self._channels[STEP_TOPIC].id())
        try:
            self._server = foxglove.start_server(
                name=_SERVER_NAME,
                host=host,
                port=port,
                server_listener=self._listener,
                context=self._context,
                message_backlog_size=_BACKLOG_MESSAGES,
            )
        except RuntimeError as exc:
            self._close_channels()
            msg = f"--live cannot serve on {host} port {port} ({exc}); choose another --port"
            raise UsageError(msg) from None
        self._start: float | None = None  # perf_counter() at attach: the pacing clock
        self._period_ns = 0
        self._tf_every = 1
        self._next_step = 0  # the next step to serve
        self._scenes: list[tuple[int, bytes]] = []  # (step, data), in step order
        self._served: tuple[int, int, float] | None = None  # (first, last step, wall)

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return self._server.port

    @property
    def url(self) -> str:
        """The address to open in Foxglove (Open connection > Foxglove WebSocket)."""
        return f"ws://{self.host}:{self.port}"

    def wait_for_viewer(self, timeout: float | None = None) -> bool:
        """Wait until a client subscribes to ``/odin/step`` (then a moment for its
        other subscriptions); ``timeout`` in s, None for no limit.

        Returns
        -------
        bool
            True if a client subscribed in time.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        subscribed = self._listener.step_subscribed
        while not subscribed.wait(_WAIT_POLL_S):
            if deadline is not None and time.monotonic() >= deadline:
                return False
        time.sleep(_SETTLE_S)
        return True

    def attach(self, log: RunLogWriter | None) -> _LiveLog:
        """Serve what ``log`` logs from now on: the run's one hook, before its loop.

        Serves the fixed ``world -> ned`` transform (the log's first ``/tf``
        message), queues the scene updates ``log`` holds for its next steps (a
        mission's path, drawn before the view attached) and starts the pacing clock.

        Returns
        -------
        _LiveLog
            A stand-in for ``log`` that logs exactly as ``log`` does and serves
            each logged step.

        Raises
        ------
        UsageError
            Without a log (the view serves the log's messages).
        """
        if log is None:
            msg = "the live view serves the run's log messages: the run needs a log"
            raise UsageError(msg)
        self._scenes, self._served = [], None
        self._period_ns, self._tf_every = log.period_ns, log.tf_every
        self._next_step = log.steps_written
        for k, data in log.queued(SCENE_TOPIC):
            self._add_scene(k, data)
        self._start = time.perf_counter()
        self._channels[TF_TOPIC].log(world_to_ned_transform(), log_time=0)
        return _LiveLog(self, log)

    def _add_scene(self, k: int, data: bytes) -> None:
        """Queue step ``k``'s scene update, served before its step message."""
        self._scenes.append((k, data))
        self._scenes.sort(key=lambda scene: scene[0])

    def _serve(self, records: np.ndarray, stop: int, *, paced: bool) -> None:
        """Serve the steps from the next unserved one to ``stop - 1`` of ``records``.

        Each step's scene updates, its ``/odin/step`` message, then its ``/tf``
        pose every ``tf_every`` steps (the log's order and bytes); when ``paced``,
        sleep first to hold wall time at ``sim_time / pace``.
        """
        step_ch, tf_ch, scene_ch = (self._channels[t] for t in LIVE_TOPICS)
        period_ns, tf_every, scenes = self._period_ns, self._tf_every, self._scenes
        first = self._next_step
        messages = step_messages(records[first:stop])
        wall_per_step = period_ns / 1e9 / self.pace if paced and self.pace > 0 else 0.0
        start = self._start
        first_served = first if self._served is None else self._served[0]
        for k in range(first, stop):
            if wall_per_step:
                ahead = start + k * wall_per_step - time.perf_counter()
                if ahead > 0:
                    time.sleep(ahead)
            t_ns = k * period_ns
            while scenes and scenes[0][0] <= k:
                scene_ch.log(scenes.pop(0)[1], log_time=t_ns)
            step_ch.log(messages[k - first].tobytes(), log_time=t_ns)
            if k % tf_every == 0:
                tf_ch.log(pose_transform(t_ns, records["eta_true"][k].tolist()), log_time=t_ns)
            self._next_step = k + 1
            self._served = (first_served, k, time.perf_counter())

    def stats(self) -> LiveStats:
        """The steps served so far and the pace they were served at."""
        if self._served is None or self._start is None:
            return LiveStats(0, 0.0, 0.0)
        first, last, wall = self._served
        sim_time_s = (last - first) * self._period_ns / 1e9
        return LiveStats(last - first + 1, sim_time_s, wall - self._start)

    def close(self) -> None:
        """Stop the server; a subscribed client first gets a moment to receive the
        last messages."""
        if self._server is None:
            return
        if self._listener.subscriptions:
            time.sleep(_DRAIN_S)
        self._server.stop()
        self._server = None
        self._close_channels()

    def _close_channels(self) -> None:
        for channel in self._channels.values():
            channel.close()

    def __enter__(self) -> LiveView:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class _LiveLog:
    """The run's log writer as the master sees it with a live view: it logs
    exactly as the wrapped :class:`~co_sim.log.writer.RunLogWriter` (which it
    forwards everything else to) and serves every step it logs.

    :meth:`write_steps` serves paced; :meth:`close` serves the steps it logs
    last without waiting (an interrupted run ends at once).
    """

    def __init__(self, view: LiveView, log: RunLogWriter):
        self._view = view
        self._log = log

    def __getattr__(self, name: str) -> Any:
        return getattr(self._log, name)

    def write_scene(
        self,
        k: int,
        fault: np.ndarray,
        efficiency: np.ndarray,
        thruster_xyz: np.ndarray,
        hull_radius: float,
    ) -> None:
        """As :meth:`RunLogWriter.write_scene`; the same message is served with step ``k``."""
        self._log.write_scene(k, fault, efficiency, thruster_xyz, hull_radius)
        data = scene_update(k * self._log.period_ns, fault, efficiency, thruster_xyz, hull_radius)
        self._view._add_scene(k, data)

    def write_steps(self, records: np.ndarray, stop: int) -> None:
        """As :meth:`RunLogWriter.write_steps`, then serve the steps logged (paced)."""
        self._log.write_steps(records, stop)
        self._view._serve(records, self._log.steps_written, paced=True)

    def close(
        self,
        result: dict[str, Any] | None = None,
        *,
        records: np.ndarray | None = None,
        stop: int = 0,
    ) -> None:
        """As :meth:`RunLogWriter.close`, then serve the steps it logged (unpaced)."""
        self._log.close(result, records=records, stop=stop)
        if records is not None:
            self._view._serve(records, self._log.steps_written, paced=False)
