"""Where the trials of a sweep run: a local process pool, or Ray tasks on a cluster.

Both executors take ``[(trial_id, config_dict), ...]`` and yield ``(trial_id, result)`` in the
order the trials finish, where ``result`` is what :func:`run_trial` returns. They never touch the
results store: the sweep's own process writes each result as it is yielded.

- :class:`LocalExecutor`: :class:`concurrent.futures.ProcessPoolExecutor` on a ``forkserver``
  context (``spawn`` where there is none); the server imports cpgait and runs a tiny walk once
  (:mod:`._worker_warmup`), so each forked worker starts with the library imported and its numba
  kernels loaded. Workers ignore SIGINT: a Ctrl-C reaches the parent,
  which stops submitting and terminates the workers. Workers and the forkserver end when the sweep
  process ends however it ends (SIGKILL too: :func:`die_with_parent` and a watchdog thread), so no
  process goes on with trials whose results nobody would store. A terminated worker leaves no named
  semaphore for multiprocessing's resource tracker to warn about (:func:`_worker_init`). A worker
  that dies (a segfault, the OOM killer) breaks the pool; the trials in flight are then re-run one
  at a time in a fresh pool, and the one that kills its worker again is recorded as an ``error``,
  so the sweep goes on.
- :class:`RayExecutor`: one ``@ray.remote`` task per trial (``num_cpus=1``, no retries), on the
  cluster at ``address`` or on a local Ray instance started for the sweep. The cluster's workers
  need cpgait installed (and any robot TOML or CTRNN file a trial names, at the same path).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import traceback
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from ..errors import CpgaitError, check_choice, check_int

EXECUTORS = ("local", "ray")


def run_trial(config: dict) -> dict:
    """Run one walk; never raises. Returns ``{"status", "metrics", "error", "wall_s"}``.

    status: ``"ok"``; ``"fell"`` when ``metrics["fell"]`` is true or the backend stopped the run
    because the robot fell; ``"error"`` for any exception (``error`` is the :class:`CpgaitError`
    message, or the exception type, message and where it was raised); ``"interrupted"`` when the
    walk was cut short by an interrupt (not a result: the sweep does not record it).
    metrics: the walk's metrics without ``config`` (``{}`` on an error). wall_s: seconds.
    """
    t0 = time.perf_counter()
    try:
        from ..pipeline.walk import run_walk
        from ..pipeline.config import from_dict, resolve

        metrics = dict(run_walk(resolve(from_dict(config))).metrics)
        metrics.pop("config", None)
        if metrics.get("stop_reason") == "interrupted":
            status, error = "interrupted", "interrupted"
        else:
            status = "fell" if metrics.get("fell") else "ok"
            error = metrics.get("error")
            error = str(error) if error else None
    except CpgaitError as exc:
        status, metrics, error = "error", {}, str(exc)
    except Exception as exc:   # the sweep goes on: anything a trial raises is its result
        if getattr(exc, "reason", None) == "fell":   # a backend's BackendStop("fell", ...)
            status, metrics, error = "fell", {"fell": True}, str(exc)
        else:
            status, metrics, error = "error", {}, _describe_exception(exc)
    return {"status": status, "metrics": metrics, "error": error, "wall_s": time.perf_counter() - t0}


def _describe_exception(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {os.path.basename(tb[-1].filename)}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def default_workers() -> int:
    """The CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not Linux
        return os.cpu_count() or 1


def make_executor(backend: str, workers: int | None = None, address: str | None = None, fn=None):
    """The executor called ``backend`` (``local`` | ``ray``); checks that it can run before anything is written."""
    check_choice("sweep backend", backend, EXECUTORS)
    if workers is not None:
        check_int("workers", workers, lo=1)
    if backend == "local":
        if address is not None:
            raise CpgaitError("--address is only for --backend ray")
        return LocalExecutor(workers, fn)
    return RayExecutor(workers, address, fn)


def _worker_init(sweep_pid: int | None = None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # and a terminate() from the parent ends the worker at once
    if sweep_pid is not None:
        die_with_parent()
        _watch(sweep_pid)
    # A worker starts no process of its own. Under the start method it inherits ('forkserver'), numba's
    # thread launch below guards its set-up with a multiprocessing RLock, a named POSIX semaphore
    # registered with the resource tracker, which a worker terminated mid-trial (a stopped sweep) never
    # unlinks: the tracker then warns of "leaked semaphore objects" after cpgait's own last line. Under
    # 'spawn' numba takes a process-local no-op lock (nothing forks while this worker launches threads).
    mp.set_start_method("spawn", force=True)
    from ..pipeline.ahead import SWITCH   # nor a compile helper (pipeline.ahead): the pool is the parallelism
    os.environ[SWITCH] = "0"
    try:   # the pool is the parallelism: one thread per worker, no oversubscription by batch kernels
        import numba
        numba.set_num_threads(1)
    except Exception:   # numba without a threading layer: nothing to limit
        pass


def die_with_parent() -> None:
    """Linux: have the kernel SIGKILL this process when its parent dies (``prctl(PR_SET_PDEATHSIG)``).

    A pool worker's parent is the forkserver, whose parent is the sweep; both set this, so a
    SIGKILL of the sweep takes the whole tree down. Elsewhere a no-op (:func:`_watch` covers it)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    try:
        pr_set_pdeathsig = 1
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):   # no libc prctl: the watchdog is the fallback
        pass


def _watch(pid: int) -> None:
    """Start a daemon thread that ends this worker when process ``pid`` (the sweep) ends: its
    results would be lost, and on resume the trial runs again. Blocks on a pidfd where there is one
    (Linux >= 5.3), else polls twice a second."""
    import threading

    def gone() -> None:
        os._exit(70)

    def wait_pidfd(fd: int) -> None:
        import select
        select.select([fd], [], [])
        gone()

    def poll(ppid: int) -> None:
        while True:
            time.sleep(0.5)
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                gone()
            except PermissionError:   # alive, someone else's: the pid was reused, ours is gone
                gone()
            if os.getppid() != ppid:   # re-parented: the process that started us died
                gone()

    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:   # already gone
        gone()
    except (AttributeError, OSError):
        threading.Thread(target=poll, args=(os.getppid(),), name="cpgait-watchdog", daemon=True).start()
        return
    threading.Thread(target=wait_pidfd, args=(fd,), name="cpgait-watchdog", daemon=True).start()


def _pool_context():
    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["cpgait.experiments._worker_warmup"])   # import + load the kernels once
        return ctx
    return mp.get_context("spawn")


class LocalExecutor:
    """A process pool of ``workers`` (default :func:`default_workers`) running ``fn`` (default :func:`run_trial`)."""

    def __init__(self, workers: int | None = None, fn=None):
        self.workers = int(workers) if workers else default_workers()
        self.fn = fn or run_trial

    def start(self) -> None:
        """Nothing to do: the pool starts with :meth:`run` (and ends with it)."""

    def close(self) -> None:
        """Nothing to do (see :meth:`start`)."""

    def _pool(self, n: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(n, mp_context=_pool_context(), initializer=_worker_init, initargs=(os.getpid(),))

    def run(self, items):
        """Yield ``(trial_id, result)`` as the trials finish (module docstring)."""
        queue = deque(items)
        if not queue:
            return
        suspects: deque = deque()   # trials that were in flight when a worker died: re-run one by one
        pool = self._pool(min(self.workers, len(queue)))
        pending: dict = {}
        try:
            while queue or suspects or pending:
                if suspects:   # isolate: one suspect at a time, nothing else in flight
                    if not pending:
                        tid, cfg = suspects.popleft()
                        pending[pool.submit(self.fn, cfg)] = (tid, cfg, True)
                else:
                    while queue and len(pending) < 2 * self.workers:
                        tid, cfg = queue.popleft()
                        pending[pool.submit(self.fn, cfg)] = (tid, cfg, False)
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                broken = []
                for f in done:
                    tid, cfg, suspect = pending.pop(f)
                    try:
                        result = f.result()
                    except BrokenProcessPool:
                        broken.append((tid, cfg, suspect))
                        continue
                    except Exception as exc:   # fn raised (run_trial never does) or its result did not pickle
                        result = {"status": "error", "metrics": {}, "wall_s": None, "error": _describe_exception(exc)}
                    yield tid, result
                if broken:
                    for f, (tid, cfg, suspect) in list(pending.items()):
                        broken.append((tid, cfg, suspect))
                    pending.clear()
                    _terminate(pool)
                    pool = self._pool(min(self.workers, len(queue) + len(suspects) + len(broken)))
                    for tid, cfg, suspect in broken:
                        if suspect:   # it killed its worker while running alone
                            yield tid, {"status": "error", "metrics": {}, "wall_s": None,
                                        "error": "the worker process died while running this trial "
                                                 "(a crash in native code, or out of memory)"}
                        else:
                            suspects.append((tid, cfg))
        except BaseException:   # KeyboardInterrupt, or the consumer stopped: drop the running trials
            _terminate(pool)
            raise
        finally:
            thread = _manager_thread(pool)
            pool.shutdown(wait=True, cancel_futures=True)
            _forget(thread)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Kill a pool's workers now (running trials are abandoned, not recorded) and shut it down."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    thread = _manager_thread(pool)
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:   # already gone
            pass
    for p in procs:
        p.join(timeout=5)
    _forget(thread)


def _manager_thread(pool: ProcessPoolExecutor):
    """The pool's manager thread, or None; read it before ``shutdown``, which forgets it."""
    return getattr(pool, "_executor_manager_thread", None)


def _forget(thread) -> None:
    """Drop a shut-down pool's manager ``thread`` from concurrent.futures' exit list once it has ended:
    Python 3.11's exit handler would otherwise write to the thread's closed wake-up pipe (a traceback
    ending in "Bad file descriptor" after a stopped sweep; Python 3.12 checks for it itself)."""
    import concurrent.futures.process as cfp
    if thread is None:
        return
    thread.join(timeout=30)
    if not thread.is_alive():
        getattr(cfp, "_threads_wakeups", {}).pop(thread, None)


class RayExecutor:
    """One Ray task per trial (module docstring); ``workers`` caps the trials in flight
    (default: the cluster's CPUs)."""

    def __init__(self, workers: int | None = None, address: str | None = None, fn=None):
        try:
            import ray  # noqa: F401
        except ImportError:
            raise CpgaitError("--backend ray needs the ray package: pip install 'cpgait[ray]'") from None
        self.workers = int(workers) if workers else None
        self.address = address
        self.fn = fn or run_trial
        self._started = False

    def start(self) -> None:
        """Connect to the cluster (or start a local instance) unless Ray is already initialised here."""
        import ray

        if ray.is_initialized() or self._started:
            return
        kw = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
        # ray.init installs a SIGTERM handler and sets environment variables in this process that
        # ray.shutdown leaves behind: close() puts back the handlers and the variables ray.init changed
        handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        environ = dict(os.environ)
        try:
            if self.address:
                ray.init(address=self.address, **kw)
            else:
                ray.init(num_cpus=self.workers or default_workers(), **kw)
        except Exception as exc:   # no cluster at the address, ...
            raise CpgaitError(f"cannot start Ray{' at ' + self.address if self.address else ''}: {exc}") from None
        changed = {k for k in set(os.environ) | set(environ) if os.environ.get(k) != environ.get(k)}
        self._before_ray = (handlers, {k: environ.get(k) for k in changed})
        self._started = True

    def close(self) -> None:
        """Shut down what :meth:`start` started."""
        if self._started:
            import ray
            ray.shutdown()
            self._started = False
            handlers, environ = self._before_ray
            if threading.current_thread() is threading.main_thread():
                for s, h in handlers.items():
                    signal.signal(s, h)
            for k, v in environ.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def run(self, items):
        """Yield ``(trial_id, result)`` as the trials finish (connects first if :meth:`start` was not called)."""
        import ray

        queue = deque(items)
        if not queue:
            return
        self.start()
        limit = self.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        task = ray.remote(num_cpus=1, max_retries=0)(self.fn)
        pending: dict = {}
        try:
            while queue or pending:
                while queue and len(pending) < 2 * limit:
                    tid, cfg = queue.popleft()
                    pending[task.remote(cfg)] = tid
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    tid = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except Exception as exc:   # the worker died (WorkerCrashedError, ...): that trial's error
                        result = {"status": "error", "metrics": {}, "wall_s": None,
                                  "error": f"Ray task failed: {type(exc).__name__}: {str(exc).splitlines()[0]}"}
                    yield tid, result
        finally:
            for ref in pending:
                try:
                    ray.cancel(ref, force=True)
                except Exception:   # already finished
                    pass
