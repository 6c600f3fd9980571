"""Process entry points: `ros2 run furl_twin sim|wind|recorder`, and the runner `furl-twin` uses.

`run_graph` starts rclpy, builds nodes, spins them (multi-threaded executor), starts the sims'
step threads, and on SIGINT/SIGTERM (at any moment, start-up included: `furl_twin.signals`), the
end of `duration_s`, or the sims finishing, stops the sims, closes the recorders' bags and shuts
down cleanly with exit code 0. A bad config, wind spec, bag path or
parameter, and a bag that can no longer be written (disk full, read-only), is one line on stderr
and exit code 2, never a traceback.
"""
from __future__ import annotations

import os
import sys
import time
from typing import Callable, Sequence

from furl_twin import signals
from furl_twin.errors import FurlTwinError


# DDS maps a domain to UDP ports 7400 + 250 x domain + ...: with the default port mapping 232 is
# the highest domain whose ports fit in 16 bits (docs.ros.org, Concepts: About Domain ID)
MAX_DOMAIN_ID = 232


def domain_id_problem(env=os.environ) -> str | None:
    """Why ROS_DOMAIN_ID cannot be used (not a whole number, outside 0..232), or None."""
    text = env.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return None
    if not text.isdigit() or int(text) > MAX_DOMAIN_ID:
        return (f"ROS_DOMAIN_ID={text[:20]!r}: must be a whole number in 0..{MAX_DOMAIN_ID} (DDS's UDP ports; "
                "0..101 is safe on every platform)")
    return None


def _err(prog: str, text: str) -> int:
    print(f"{prog}: error: {text}", file=sys.stderr)
    return 2


def run_graph(prog: str, make_nodes: Callable[[], list], args: Sequence[str] | None = None, *,
              duration_s: float | None = None, multi_threaded: bool = True, threads: int | None = None,
              on_done: Callable[[list], None] | None = None, realtime_priority: int | None = None) -> int:
    """Run the nodes `make_nodes()` builds until stopped; returns the process exit code.

    One node alone runs on a single-threaded executor (rclpy dispatches callbacks about a third
    faster that way; the sim steps in its own thread anyway); `furl-twin up` asks for the
    multi-threaded one. `realtime_priority` puts every thread of the process (DDS's included) on
    SCHED_FIFO at that priority once the nodes are built, so that on a loaded machine a message
    does not wait for a core. rclpy's own signal handlers are not installed (they shut the context
    down under the running nodes): SIGINT/SIGTERM go through `furl_twin.signals`, so the context
    stays valid until every node is stopped, every bag closed and every node destroyed."""
    installed = signals.install()
    try:
        return _run_graph(prog, make_nodes, args, duration_s, multi_threaded, threads, on_done, realtime_priority)
    finally:
        if installed:
            signals.restore()


def _run_graph(prog, make_nodes, args, duration_s, multi_threaded, threads, on_done, realtime_priority) -> int:
    rclpy = None
    nodes: list = []
    executor = None
    code = 0
    try:
        import rclpy
        from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from furl_twin.ros.recorder import RecorderNode
        from furl_twin.ros.sim_node import SimNode

        problem = domain_id_problem()
        if problem:
            return _err(prog, problem)
        try:
            rclpy.init(args=list(args) if args is not None else None, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as e:  # rcl's own argument errors (bad --ros-args, unreadable params file)
            return _err(prog, f"ROS arguments: {str(e).splitlines()[0]}")
        try:
            nodes = make_nodes()
        except FurlTwinError as e:
            return _err(prog, str(e))
        except Exception as e:  # rclpy refuses a parameter (wrong type, out of range) at declaration
            name = type(e).__name__
            if name.startswith("Invalid") or name.startswith("Parameter"):
                return _err(prog, f"parameter: {str(e).splitlines()[0]}")
            raise
        executor = MultiThreadedExecutor(num_threads=threads) if multi_threaded else SingleThreadedExecutor()
        for n in nodes:
            executor.add_node(n)
        if realtime_priority:
            set_realtime(realtime_priority)
        sims = [n for n in nodes if isinstance(n, SimNode)]
        recorders = [n for n in nodes if isinstance(n, RecorderNode)]
        signals.running()
        if signals.requested.is_set():
            return 0
        for s in sims:
            s.start()
        end = None if not duration_s else time.monotonic() + duration_s
        try:
            while rclpy.ok() and not signals.requested.is_set():
                executor.spin_once(timeout_sec=0.05)
                if sims and all(s.finished.is_set() for s in sims):
                    break
                if end is not None and time.monotonic() >= end:
                    break
                if any(r.failed for r in recorders):
                    break
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        lost = [r.failed for r in recorders if r.failed]
        if lost:  # the disk is full or read-only: the user's to fix, one line
            code = _err(prog, lost[0])
        failed = [s.error for s in sims if s.error]
        if failed:  # not the user's doing: a bug, reported as such
            print(f"{prog}: internal error: {failed[0]}", file=sys.stderr)
            code = 1
    except FurlTwinError as e:
        code = _err(prog, str(e))
    finally:
        signals.stopping()
        code = _clean_up(prog, rclpy, nodes, executor, on_done, code)
    return code


def set_realtime(priority: int) -> None:
    """Every thread of this process on SCHED_FIFO at `priority` (1..99; threads made later inherit it).
    Needs CAP_SYS_NICE (or root) and Linux; else one line naming what is missing (FurlTwinError)."""
    if not hasattr(os, "sched_setscheduler") or not os.path.isdir("/proc/self/task"):
        raise FurlTwinError("--realtime-priority: SCHED_FIFO needs Linux")
    param = os.sched_param(priority)
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, param)
        except ProcessLookupError:  # a thread that ended meanwhile
            continue
        except PermissionError:
            raise FurlTwinError(f"--realtime-priority {priority}: not permitted (SCHED_FIFO needs CAP_SYS_NICE or root, "
                                "or an rtprio limit: ulimit -r)") from None


def _clean_up(prog: str, rclpy, nodes: list, executor, on_done, code: int) -> int:
    """Stop the sims, let the last messages reach their subscribers, close every bag of this
    process (also of a recorder whose graph was still being built), destroy the nodes, shut down."""
    if rclpy is None:
        return code
    from furl_twin.ros.recorder import RecorderNode
    from furl_twin.ros.sim_node import SimNode

    for n in nodes:
        if isinstance(n, SimNode):
            n.stop()
    _drain(nodes)
    for r in RecorderNode.open_recorders():
        try:
            r.close()
        except FurlTwinError as e:
            code = _err(prog, str(e))
    if on_done is not None and nodes:
        code = on_done(nodes) or code  # an on_done may return an exit code (a bag found damaged while played: 2)
    if executor is not None:
        executor.shutdown(timeout_sec=1.0)
    for n in nodes:
        n.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()
    return code


def _drain(nodes: list, timeout_s: float = 1.0) -> None:
    """Give reliable subscribers up to `timeout_s` to acknowledge what was published last, so the
    final messages are not lost with the process."""
    from rclpy.duration import Duration

    end = time.monotonic() + timeout_s
    for n in nodes:
        for o in getattr(n, "outlets", lambda: [])():
            left = end - time.monotonic()
            if left <= 0:
                return
            try:
                o.pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception:  # the context may already be shut down by the signal: nothing to wait for
                return


def sim_main(argv: Sequence[str] | None = None) -> int:
    """`ros2 run furl_twin sim [--ros-args ...]`: the simulator node alone."""
    def make() -> list:
        from furl_twin.ros.sim_node import SimNode
        return [SimNode()]

    return run_graph("sim", make, sys.argv if argv is None else argv, multi_threaded=False)


def wind_main(argv: Sequence[str] | None = None) -> int:
    """`ros2 run furl_twin wind [--ros-args ...]`: the wind node alone."""
    def make() -> list:
        from furl_twin.ros.wind_node import WindNode
        return [WindNode()]

    return run_graph("wind", make, sys.argv if argv is None else argv, multi_threaded=False)


def recorder_main(argv: Sequence[str] | None = None) -> int:
    """`ros2 run furl_twin recorder [--ros-args ...]`: the recorder node alone."""
    def make() -> list:
        from furl_twin.ros.recorder import RecorderNode
        return [RecorderNode()]

    return run_graph("recorder", make, sys.argv if argv is None else argv, multi_threaded=False)
