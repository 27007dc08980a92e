"""The benchmark's results page in headless Chromium (docs/design.md §8.8).

    /usr/bin/python3 tests/report/page_check.py BUILD_DIR SOURCE_DIR
    /usr/bin/python3 tests/report/page_check.py --page FILE.html --screenshot OUT.png

The first form is the ctest `benchmark_page`: a one-task, one-cell suite is
run by `demogym benchmark run` (which must end with `page: DIR/index.html`),
the page is opened in Chromium over the DevTools protocol (a pipe, no
network) and must load with no console error, no exception and every <img>
decoded (naturalWidth > 0); a screenshot is written to
BUILD_DIR/benchmark_page.png. Without Python (DEMOGYM_PYTHON pointing at
nothing) the run still succeeds and prints the command instead. The same summary with a synthetic
"robustness" key must draw the robustness bars. The checker must catch a
page with a broken image and one with a console error. Exit 77 (skipped)
only when no chromium is installed.
The second form checks one page and writes its screenshot."""
from __future__ import annotations

import base64
import fcntl
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, Dict, List, Optional

SKIP = 77
WIDTH = 1300

TINY_SUITE = {
    "format": "demogym-benchmark-suite", "name": "tiny-page", "version": "0.1",
    "seeds": 2, "bootstrap": {"reps": 200, "profile_reps": 20, "seed": 1},
    "learners": [{"name": "bc", "kind": "bc"}, {"name": "bc-ensemble", "kind": "bc-ensemble",
                                               "members": 2, "member_restarts": 1}],
    "tasks": [{"name": "cartpole-swingup", "env_id": "CartPoleSwingUp-v0",
               "teacher": "bangbang-pd",
               "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1},
               "init": "fixed", "episode_duration_s": 5,
               "train": {"inputs": ["theta", "theta_dot"], "hidden": [3], "epochs": 5,
                         "restarts": 1},
               "budgets": [250], "protocols": ["grid36"]}]}


def chromium() -> Optional[str]:
    return next((shutil.which(n) for n in ("chromium", "chromium-browser")
                 if shutil.which(n)), None)


def _pipe_fds(to_read: int, from_write: int) -> None:  # runs in the child
    """Chromium's fd 3 and 4 (inheritable; os.pipe's own fds close at exec)."""
    high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_read, from_write)]
    os.dup2(high[0], 3)
    os.dup2(high[1], 4)


class Browser:
    """Chromium over --remote-debugging-pipe: JSON messages ending in NUL on
    fds 3 (to it) and 4 (from it)."""

    def __init__(self, binary: str, profile: pathlib.Path) -> None:
        to_r, self._to = os.pipe()
        self._from, from_w = os.pipe()
        self._proc = subprocess.Popen(
            [binary, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--remote-debugging-pipe", f"--user-data-dir={profile}", "--no-first-run",
             "--disable-extensions", "--disable-background-networking", "about:blank"],
            close_fds=False, start_new_session=True, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=lambda: _pipe_fds(to_r, from_w))
        os.close(to_r)
        os.close(from_w)
        self._buf = b""
        self._id = 0
        self.events: List[Dict[str, Any]] = []

    def close(self) -> None:
        """Browser.close, then the process group this started is ended."""
        try:
            self.call("Browser.close", timeout_s=10)
        except (OSError, RuntimeError, TimeoutError):
            pass
        try:
            self._proc.wait(10)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(self._proc.pid, signal.SIGKILL)  # its renderers, if any are left
        except ProcessLookupError:
            pass
        self._proc.wait()
        os.close(self._to)
        os.close(self._from)

    def _read(self, deadline: float) -> Dict[str, Any]:
        while b"\0" not in self._buf:
            if time.monotonic() > deadline:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self._from, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buf += chunk
        message, self._buf = self._buf.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, session: Optional[str] = None, timeout_s: float = 60,
             **params: Any) -> Dict[str, Any]:
        self._id += 1
        message: Dict[str, Any] = {"id": self._id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self._to, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout_s
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]
            self.events.append(reply)

    def wait_for(self, method: str, timeout_s: float = 60) -> None:
        deadline = time.monotonic() + timeout_s
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._read(deadline))


IMAGES_JS = """JSON.stringify(Array.from(document.images).map((i, k) => ({
  index: k, alt: i.alt, complete: i.complete, width: i.naturalWidth,
  src: i.src.slice(0, 40)})))"""


def check_page(binary: str, page: pathlib.Path, screenshot: Optional[pathlib.Path]) -> List[str]:
    """The problems of `page` in Chromium: console errors, exceptions, error
    log entries, images not decoded; writes the full-page screenshot."""
    with tempfile.TemporaryDirectory(prefix="demogym-chromium-",
                                     ignore_cleanup_errors=True) as profile:
        browser = Browser(binary, pathlib.Path(profile))
        try:
            target = browser.call("Target.createTarget", url="about:blank")["targetId"]
            session = browser.call("Target.attachToTarget", targetId=target,
                                   flatten=True)["sessionId"]
            for domain in ("Runtime", "Log", "Page"):
                browser.call(f"{domain}.enable", session)
            browser.call("Page.navigate", session, url=page.resolve().as_uri())
            browser.wait_for("Page.loadEventFired")
            images = json.loads(browser.call("Runtime.evaluate", session, expression=IMAGES_JS,
                                             returnByValue=True)["result"]["value"])
            if screenshot is not None:  # WIDTH wide, as high as the page is at that width
                metrics = dict(width=WIDTH, deviceScaleFactor=1, mobile=False)
                browser.call("Emulation.setDeviceMetricsOverride", session, height=800, **metrics)
                height = browser.call("Runtime.evaluate", session, returnByValue=True,
                                      expression="document.documentElement.scrollHeight")
                browser.call("Emulation.setDeviceMetricsOverride", session,
                             height=int(height["result"]["value"]), **metrics)
                shot = browser.call("Page.captureScreenshot", session, format="png",
                                    captureBeyondViewport=True)
                screenshot.write_bytes(base64.b64decode(shot["data"]))
            browser.call("Runtime.evaluate", session, expression="0")  # drain the events
        finally:
            browser.close()
    problems = []
    for e in browser.events:
        method, params = e.get("method"), e.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            args = " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"])
            problems.append(f"console {params['type']}: {args}")
        elif method == "Runtime.exceptionThrown":
            problems.append(f"exception: {params['exceptionDetails'].get('text')}")
        elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
            problems.append(f"log error: {params['entry']['text']}")
    problems += [f"image {i['index']} ({i['alt']!r}, {i['src']}...) did not load"
                 for i in images if not i["complete"] or i["width"] == 0]
    if not images:
        problems.append("the page has no images")
    return problems


def fail(message: str) -> None:
    print(f"benchmark_page: FAILED: {message}", file=sys.stderr)
    sys.exit(1)


def synthetic_robustness(summary: Dict[str, Any]) -> Dict[str, Any]:
    """The lead's robustness schema filled with made-up numbers for the run's tasks."""
    axes = {"pole-mass": [0.05, 0.1, 0.2], "delay": [0, 2, 4]}
    learners = summary["selection"]["learners"]
    tasks = {}
    for t in summary["selection"]["tasks"]:
        rows = {}
        for k, name in enumerate(learners):
            a = {n: {"values": v, "success_mean": [1.0, 0.8 - 0.2 * k, 0.5],
                     "score": 0.77 - 0.07 * k} for n, v in axes.items()}
            rows[name] = {"score": 0.77 - 0.07 * k, "score_ci": [0.6 - 0.07 * k, 0.9 - 0.07 * k],
                          "axes": a}
        ref = {"teacher": {"score": 0.95, "axes": {n: {"values": v, "success": [1, 1, 0.85]}
                                                   for n, v in axes.items()}}}
        tasks[t] = {"budget": 250, "protocol": "grid36", "learners": rows, "reference": ref}
    return {"tasks": tasks, "across_tasks": {n: {"score": 0.7, "score_ci": [0.6, 0.8]}
                                             for n in learners}}


def ctest(build: pathlib.Path, source: pathlib.Path, binary: str) -> None:
    work = pathlib.Path(tempfile.mkdtemp(prefix="demogym-page-"))
    try:
        suite = work / "tiny.json"
        suite.write_text(json.dumps(TINY_SUITE))
        run_dir = work / "run"
        done = subprocess.run([str(build / "bin" / "demogym"), "benchmark", "run",
                               "--suite-file", str(suite), "--out", str(run_dir)],
                              capture_output=True, text=True, timeout=400)
        if done.returncode != 0:
            fail(f"demogym benchmark run exited {done.returncode}: {done.stderr[-2000:]}")
        page = run_dir / "index.html"
        if f"page: {page}" not in done.stdout:
            fail(f"the run did not end with 'page: {page}':\n{done.stdout[-1500:]}\n"
                 f"{done.stderr[-1500:]}")
        text = page.read_text()
        provenance = json.loads((run_dir / "provenance.json").read_text())
        for needed in ("tiny-page (version 0.1)", provenance["commit"], "--suite-file",
                       "No robustness axes in this run", "image/gif", "Probability of improvement"):
            if needed not in text:
                fail(f"{page} does not contain {needed!r}")
        if len(re.findall(r"<img ", text)) < 6:
            fail(f"{page} has {len(re.findall(r'<img ', text))} images, expected the 4 figures, "
                 "the outcome map and a GIF per learner")
        shot = build / "benchmark_page.png"
        problems = check_page(binary, page, shot)
        if problems:
            fail(f"{page}: " + "; ".join(problems))
        if shot.stat().st_size < 10000:
            fail(f"{shot} is only {shot.stat().st_size} bytes")

        # without Python the run still succeeds and prints the command to run
        again = subprocess.run([str(build / "bin" / "demogym"), "benchmark", "run",
                                "--suite-file", str(suite), "--out", str(run_dir)],
                               capture_output=True, text=True, timeout=400,
                               env=dict(os.environ, DEMOGYM_PYTHON=str(work / "no-python3")))
        if again.returncode != 0 or "page: not made" not in again.stdout or \
                f"no-python3' -m demogym.report '{run_dir}'" not in again.stdout:
            fail(f"a run without Python exited {again.returncode} and printed:\n{again.stdout}")

        # the same run with robustness axes: the bars are drawn
        robust = work / "robust"
        shutil.copytree(run_dir, robust)
        summary = json.loads((robust / "summary.json").read_text())
        summary["robustness"] = synthetic_robustness(summary)
        (robust / "summary.json").write_text(json.dumps(summary))
        env = dict(os.environ, PYTHONPATH=str(source / "clients" / "python"),
                   DEMOGYM_SERVER=str(build / "bin" / "demogym-server"))
        made = subprocess.run(["/usr/bin/python3", "-m", "demogym.report", str(robust)],
                              capture_output=True, text=True, env=env, timeout=300)
        if made.returncode != 0:
            fail(f"demogym.report on {robust}: {made.stderr[-2000:]}")
        text = (robust / "index.html").read_text()
        if 'alt="robustness bars"' not in text or "No robustness axes" in text:
            fail("the page of a summary with 'robustness' has no robustness bars")
        problems = check_page(binary, robust / "index.html", build / "benchmark_page_robust.png")
        if problems:
            fail(f"{robust}/index.html: " + "; ".join(problems))

        # the checker catches a broken image and a console error
        broken = work / "broken.html"
        broken.write_text(text.replace('src="data:image/png;base64,', 'src="data:image/png;base64,'
                                       'AAAA', 1))
        if not any("did not load" in p for p in check_page(binary, broken, None)):
            fail("the checker did not catch a broken image")
        noisy = work / "noisy.html"
        noisy.write_text(text.replace("</body>", "<script>console.error('boom')</script></body>"))
        if not any("console error: boom" in p for p in check_page(binary, noisy, None)):
            fail("the checker did not catch a console error")
        print(f"benchmark_page: {page} loads with every image; screenshot {shot}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main(argv: List[str]) -> int:
    binary = chromium()
    if binary is None:
        print("benchmark_page: SKIPPED: no chromium installed (apt-get install chromium, or "
              "bash scripts/setup.sh)")
        return SKIP
    if argv[:1] == ["--page"]:
        page, shot = pathlib.Path(argv[1]), pathlib.Path(argv[3]) if len(argv) > 3 else None
        problems = check_page(binary, page, shot)
        print("\n".join(problems) or f"{page}: loads with every image")
        return 1 if problems else 0
    ctest(pathlib.Path(argv[0]), pathlib.Path(argv[1]), binary)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
