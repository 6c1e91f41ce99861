"""Design and tolerance runs in a background thread. The engine releases the GIL while it
works, so FreeCAD's GUI stays responsive; the GUI polls a job (done, fraction, status) from a
timer and touches the document only from its own thread, once the job is done."""
import threading
import time

import caustic


class Job:
    """A run of `work(progress, cancel)` in a daemon thread."""

    def __init__(self):
        self._cancel = threading.Event()
        self._lock = threading.Lock()
        self._thread = None
        self.fraction = 0.0
        self.status = "waiting"
        self.result = None
        self.error = None
        self.started = None
        self.seconds = 0.0

    def start(self):
        self.started = time.monotonic()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def _run(self):
        try:
            self.result = self.work()
        except BaseException as e:  # reported to the GUI, never lost in the thread
            self.error = e
        finally:
            self.seconds = time.monotonic() - self.started

    def work(self):
        raise NotImplementedError

    def cancel(self):
        self._cancel.set()

    @property
    def cancelled(self):
        return self._cancel.is_set()

    @property
    def done(self):
        return self._thread is not None and not self._thread.is_alive()

    def wait(self, timeout=None):
        self._thread.join(timeout)
        return self.done

    def _report(self, fraction, status):
        with self._lock:
            self.fraction, self.status = fraction, status


class DesignJob(Job):
    """caustic.design(scene, output_dir, **options) with its progress and cancel."""

    def __init__(self, scene, output_dir, **options):
        super().__init__()
        self.scene, self.output_dir, self.options = scene, str(output_dir), options
        self.status = "calibrating"
        self.records = []

    def work(self):
        def progress(record, heights):
            self.records.append(record)
            total = max(1, record["total_iterations"])
            done = record["done"]
            self._report(min(1.0, done / total),
                         "iteration %d of %d, MSE %.3e (best %.3e)"
                         % (done, total, record["mse"], record["best_mse"]))

        result = caustic.design(self.scene, self.output_dir, progress=progress,
                                cancel=self._cancel, **self.options)
        self._report(1.0, "%s after %d iterations: best MSE %.3e (start %.3e)"
                     % ("cancelled" if result.cancelled else "done", result.iterations,
                        result.best_mse, result.initial_mse))
        return result


class ToleranceJob(Job):
    """caustic.tolerance(design_dir, report_dir, **options) with its progress and cancel."""

    def __init__(self, design_dir, report_dir, **options):
        super().__init__()
        self.design_dir, self.report_dir, self.options = str(design_dir), str(report_dir), options
        self.status = "nominal render"

    def work(self):
        def progress(done, total, phase):
            self._report(done / max(1, total), "%d of %d renders (%s)" % (done, total, phase))

        report = caustic.tolerance(self.design_dir, self.report_dir, progress=progress,
                                   cancel=self._cancel, **self.options)
        self._report(1.0, "report written")
        return report
