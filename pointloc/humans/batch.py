"""People detection over many frames or files, in parallel through Dask (chapter 6).

:func:`run_inputs` expands the inputs (depth PNGs, clouds, recordings, sample folders; see
:func:`pointloc.recordings.iter_frames`) into tasks, one per file or recording (or one for the
whole list when tracking a sequence of files), and runs them on Dask: local worker processes
by default (a ``LocalCluster``), or an existing cluster when given a scheduler address. Each
task keeps its own detector (so the floor is cached along a recording) and its own tracker.
A single task runs in this process, with no Dask start-up cost.

:func:`map_frames` is the generic helper the notebook's parameter sweeps use: a function
applied to many arguments on the same Dask scheduler.

Notebook: ``notebooks/06-human-detection.ipynb``.
"""
from __future__ import annotations

import statistics
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ..errors import InputError, PointlocError
from .detector import STAGES, PeopleDetector
from .tracker import Tracker

__all__ = ["run_inputs", "map_frames", "dask_client"]


def _task_records(task: Any, kw: dict[str, Any], intrinsics: Any, depth_scale: float | None, repeat: int,
                  track: bool, backend: str, bar: Any = None) -> Iterator[dict[str, Any]]:
    """The records of one task (one expanded input, or a list of them tracked as one sequence).

    An input that cannot be read gives one ``"error"`` record naming that input's file, and the
    task goes on with the next input of its list (the tracker carries on across the gap).
    """
    from ..recordings import open_source

    state: dict[str, Any] = {"tracker": Tracker() if track else None, "det": None}
    cfg = kw.get("config")
    color = bool(cfg is not None and cfg.classifier.hog)  # only the HOG check reads the colour image
    for item in task if isinstance(task, list) else [task]:
        try:
            for fr in open_source(item, intrinsics, depth_scale, backend, color=color):  # streamed (live never ends)
                yield _detect_one(fr, kw, repeat, state)
                if bar is not None:
                    bar.update(1)
        except PointlocError as e:
            yield {"source": str(item[1]), "frame": 0, "status": "error", "message": str(e), "count": 0,
                   "people": [], "floor": None, "timing_ms": {}}


def _run_item(item: Any, kw: dict[str, Any], intrinsics: Any, depth_scale: float | None, repeat: int,
              track: bool, backend: str) -> list[dict[str, Any]]:
    """One task: every frame of one expanded input (runs on a Dask worker)."""
    return list(_task_records(item, kw, intrinsics, depth_scale, repeat, track, backend))


def dask_client(scheduler: str | None = None, workers: int | None = None) -> Any:
    """A Dask ``Client``: to ``scheduler`` when given, else on a new local process cluster.

    Raises
    ------
    InputError
        The scheduler cannot be reached.
    """
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s")
        except (OSError, ValueError, TypeError) as e:
            reason = str(e).splitlines()[0] if str(e) else e.__class__.__name__
            raise InputError(f"cannot reach the Dask scheduler {scheduler!r} ({reason})") from None
    import os

    if workers is not None and int(workers) < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    import logging
    import signal

    n = workers or max(1, min(2, os.cpu_count() or 1))
    # the worker processes ignore Ctrl-C (they inherit SIG_IGN): this process alone handles it,
    # closes the cluster and reports one line, instead of a traceback from every worker
    main = _main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        # dashboard on a free port: no "port 8787 is already in use" warning on stderr
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, old if old is not None else signal.SIG_DFL)
    return Client(cluster)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def run_inputs(
    inputs: Sequence[str],
    detector_kwargs: dict[str, Any] | None = None,
    intrinsics: Any = None,
    depth_scale: float | None = None,
    repeat: int = 1,
    track: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    parallel: bool | None = None,
    progress: bool = True,
    backend: str = "auto",
) -> Iterator[dict[str, Any]]:
    """Detect people in every frame of the inputs, in input order.

    Parameters
    ----------
    inputs : sequence of str
        Paths (see :func:`pointloc.recordings.iter_frames`) or ``"realsense"``.
    detector_kwargs : dict, optional
        :class:`PeopleDetector` arguments.
    intrinsics, depth_scale :
        For PNG inputs without ``intrinsics.json``.
    repeat : int
        Detection runs per frame (median timings).
    track : bool
        Track people across the whole list of files (one sequential task); recordings are
        always tracked within themselves.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``).
    workers : int, optional
        Local worker processes (default: up to 2).
    parallel : bool, optional
        Force (True) or avoid (False) Dask; default: Dask when there is more than one task.
    progress : bool
        A tqdm bar on stderr for long inputs.
    backend : str
        Recording reader.

    Yields
    ------
    dict
        One JSON object per frame (see :meth:`Detection.to_dict`); an unreadable input gives one
        object with ``status`` ``"error"`` and a ``message``.
    """
    from ..recordings import _expand, count_frames

    items = _expand(inputs)
    if not items:
        raise InputError("no inputs")
    kw = dict(detector_kwargs or {})
    live = any(k == "live" for k, _ in items)
    if track and len(items) > 1:
        tasks: list[Any] = [items]
    else:
        tasks = list(items)
    use_dask = (len(tasks) > 1 and not live) if parallel is None else parallel
    total = None if live else (count_frames(inputs) if progress else None)
    bar = None
    if progress and (total is None or total > 1):
        from tqdm import tqdm

        bar = tqdm(total=total, unit="frame", file=sys.stderr, desc="people", leave=False)
    try:
        if not use_dask:
            for t in tasks:
                seq = track or isinstance(t, list) or t[0] in ("recording", "live")
                yield from _task_records(t, kw, intrinsics, depth_scale, repeat, seq, backend, bar)
            return
        client = dask_client(scheduler, workers)
        try:
            futs = [client.submit(_run_item, t, kw, intrinsics, depth_scale, repeat,
                                  bool(track or (not isinstance(t, list) and t[0] == "recording")), backend, pure=False)
                    for t in tasks]
            for f in futs:  # in input order; the bar follows completed tasks
                res = f.result()
                if bar is not None:
                    bar.update(len(res))
                yield from res
        finally:  # bounded: after Ctrl-C a busy cluster must not keep the command waiting
            if sys.exc_info()[0] is not None:  # interrupted: the shutdown's own complaints are noise
                import logging

                for name in ("distributed", "tornado", "asyncio"):
                    logging.getLogger(name).setLevel(logging.CRITICAL)
            client.close(timeout=10)
            if not scheduler and getattr(client, "cluster", None) is not None:
                client.cluster.close(timeout=10)
    finally:
        if bar is not None:
            bar.close()


def _detect_one(fr: Any, kw: dict[str, Any], repeat: int, state: dict[str, Any]) -> dict[str, Any]:
    """One frame through the detector and tracker kept in ``state`` (one per sequence)."""
    intr = fr.intrinsics if fr.intrinsics is not None else kw.get("intrinsics")
    det = state.get("det")
    if det is None or (fr.intrinsics is not None and fr.depth is not None and intr != det.intrinsics):
        det = state["det"] = PeopleDetector(**{**kw, "intrinsics": intr})
    runs = [det.detect(fr.depth, fr.color) if fr.depth is not None else det.detect_points(fr.points, fr.color)
            for _ in range(repeat)]
    res = runs[-1]
    if repeat > 1:
        res.timing_ms = {k: statistics.median(r.timing_ms.get(k, 0.0) for r in runs) for k in (*STAGES, "total")}
    tracker = state.get("tracker")
    if tracker is not None:
        if res.status == "ok":
            tracker.update(res)
    else:
        for i, p in enumerate(res.people):
            p.id = i + 1
    d = res.to_dict(source=fr.source, frame=fr.index)
    if repeat > 1:
        d["repeat"] = repeat
    return d


def map_frames(func: Callable[..., Any], args: Sequence[Any], scheduler: str | None = None,
               workers: int | None = None, client: Any = None) -> list[Any]:
    """``[func(a) for a in args]`` computed on Dask (local processes, or ``scheduler``).

    Parameters
    ----------
    func : callable
        Picklable (a module-level function).
    args : sequence
        One task per element.
    client : dask.distributed.Client, optional
        Reuse a client (not closed here).
    """
    own = client is None
    c = client if client is not None else dask_client(scheduler, workers)
    try:
        futs = c.map(func, list(args), pure=False)
        return c.gather(futs)
    finally:
        if own:
            c.close()
            if not scheduler and getattr(c, "cluster", None) is not None:
                c.cluster.close()
