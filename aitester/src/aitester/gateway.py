"""Client of the Java model handler (DESIGN.md Contract 2, docs/INTERFACES.md).

The model handler — Eclipse OCL on the UML instance model — runs as a child JVM
(``java -jar model-handler/target/model-handler.jar serve --model M --constraints C [--constraints D ...]``) that listens on
127.0.0.1 only, on a free port, and accepts only clients presenting the auth token this client generates and
passes through the environment (``UAST_GATEWAY_TOKEN``). The JVM prints one ready line with its port, serves
one model, and exits when its stdin closes (that is, when this process goes away).

>>> with ModelGateway(model="shared-models/ArduCopter/ArduCopter.uml",
...                   constraints=["shared-models/ArduCopter/ArduCopter.ocl",
...                                "shared-models/ArduCopter/ArduCopter-faults.ocl"]) as gw:    # doctest: +SKIP
...     gw.evaluate("TakeOff", {"UAV.thrust": 0.5})
EvaluationResult(failed=(...), undefined=(...), micros=..., margins={...})

Every call sends JSON strings (py4j would convert collections element by element). Bad input raises
:class:`GatewayError` carrying the Java message (file, line and element); the gateway stays up. A gateway that
died is restarted on the next call, with a warning in the log; :attr:`ModelGateway.restarts` counts them.
"""

from __future__ import annotations

import json
import logging
import os
import queue
import secrets
import subprocess
import threading
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from py4j.java_gateway import GatewayParameters, JavaGateway
from py4j.protocol import Py4JError, Py4JJavaError, Py4JNetworkError

log = logging.getLogger(__name__)

REPO_ROOT = Path(__file__).resolve().parents[3]
DEFAULT_JAR = REPO_ROOT / "model-handler" / "target" / "model-handler.jar"
READY_PREFIX = "UAST-GATEWAY READY port="
TOKEN_ENV = "UAST_GATEWAY_TOKEN"
#: Environment variable naming another model-handler jar (the default is the one Maven builds in the repo).
JAR_ENV = "UAST_MODEL_HANDLER_JAR"
_STDERR_LINES_KEPT = 200
EXIT_GRACE = 2.0
"""Wall seconds a call whose connection failed waits for the JVM to be seen exited (a killed process is reaped a
moment after its socket is reset) before it reports a lost connection to a model handler that is still running."""
#: JVM options of every gateway unless told otherwise: the C1 compiler alone halves start-up (about 10 s to 5 s on
#: 2 busy cores: C2 compiling the UML/OCL start-up code competes for the cores), while evaluation inside the JVM
#: is about 1.6x slower (75 instead of 45 us of CPU per sample). Over a run C2's compiling costs more than it
#: saves: 24 masked-random episodes (about 2,000 samples) took the JVM 8.1 CPU s with C2 and 1.1 with C1
#: alone (docs/PERFORMANCE.md), and C2 would need about 3,000 episodes to win back its compiling.
QUICK_START_JVM_ARGS = ("-XX:TieredStopAtLevel=1",)


class GatewayError(RuntimeError):
    """The model handler refused a request or could not start; the message is the Java one.

    :param message: the Java message, one diagnostic (``<file:line:col>: message [element]``) per line.
    """

    @property
    def diagnostics(self) -> list[str]:
        """The Java diagnostics, one per line."""
        return [line for line in str(self).splitlines() if line.strip()]


@dataclass(frozen=True)
class EvaluationResult:
    """The constraints evaluated on one sample.

    :param failed: ids of the constraints that evaluated to ``false`` (violated).
    :param undefined: ids of the constraints that evaluated to ``invalid``/``null`` (e.g. a missing key).
    :param micros: evaluation time inside the JVM, microseconds.
    :param margins: the signed margin of every constraint evaluated, by id, in constraint order: ``> 0`` satisfied,
        ``< 0`` violated, the magnitude the distance to the bound in units of the key's scale; None where
        undefined (docs/INTERFACES.md, "Margins").
    """

    failed: tuple[str, ...]
    undefined: tuple[str, ...]
    micros: float
    margins: Mapping[str, float | None] = field(default_factory=dict)

    @classmethod
    def from_json(cls, obj: Mapping[str, Any]) -> EvaluationResult:
        return cls(tuple(obj.get("failed", ())), tuple(obj.get("undefined", ())), float(obj.get("micros", 0.0)),
                   dict(obj.get("margins", {})))


class ModelGateway:
    """A running model handler for one system under test (model + constraints).

    :param model: the ``.uml`` model (its profiles beside it).
    :param constraints: the ``.ocl`` constraint file, or several (their invariants in order; ids must be unique
        across them).
    :param jar: the model-handler jar; default ``$UAST_MODEL_HANDLER_JAR`` or the repo's Maven build.
    :param java: the Java launcher.
    :param startup_timeout: seconds to wait for the ready line before giving up (wall time: this is process
        start-up, not flight logic).
    :param jvm_args: JVM options, e.g. ``("-Xmx512m",)``; default :data:`QUICK_START_JVM_ARGS`.
    """

    def __init__(self, model: str | os.PathLike[str],
                 constraints: str | os.PathLike[str] | Sequence[str | os.PathLike[str]], *,
                 jar: str | os.PathLike[str] | None = None, java: str = "java", startup_timeout: float = 120.0,
                 jvm_args: Sequence[str] = QUICK_START_JVM_ARGS) -> None:
        self.model = str(Path(model).resolve())
        files = [constraints] if isinstance(constraints, (str, os.PathLike)) else list(constraints)
        if not files:
            raise GatewayError("no constraint file given")
        #: The constraint files, resolved, in the order the model handler reads them.
        self.constraints = tuple(str(Path(f).resolve()) for f in files)
        self.jar = Path(jar or os.environ.get(JAR_ENV) or DEFAULT_JAR)
        self.java = java
        self.startup_timeout = startup_timeout
        self.jvm_args = tuple(jvm_args)
        self.restarts = 0
        self.port: int | None = None
        #: The longest JSON request the gateway takes (``ModelHandler.MAX_REQUEST_CHARS``, docs/INTERFACES.md),
        #: read from the JVM at start; :meth:`evaluate_batch` splits longer batches.
        self.max_request_chars = 0
        self._process: subprocess.Popen[bytes] | None = None
        self._gateway: JavaGateway | None = None
        self._entry: Any = None
        self._stderr: deque[str] = deque(maxlen=_STDERR_LINES_KEPT)
        self._threads: list[threading.Thread] = []
        self._start()

    # -- lifecycle ------------------------------------------------------------------------------------------

    def _start(self) -> None:
        if not self.jar.is_file():
            raise GatewayError(f"model-handler jar not found: {self.jar} "
                               f"(build it: mvn -B -q -f model-handler/pom.xml package -DskipTests)")
        token = secrets.token_hex(32)
        env = dict(os.environ)
        env[TOKEN_ENV] = token
        cmd = [self.java, *self.jvm_args, "-jar", str(self.jar), "serve", "--model", self.model]
        for constraints in self.constraints:
            cmd += ["--constraints", constraints]
        self._stderr = deque(maxlen=_STDERR_LINES_KEPT)
        process = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   env=env)
        self._process = process
        lines: queue.Queue[str | None] = queue.Queue()
        self._threads = [threading.Thread(target=_pump, args=(process.stdout, lines.put, lambda: lines.put(None)),
                                          daemon=True, name="uast-gateway-stdout"),
                         threading.Thread(target=_pump, args=(process.stderr, self._stderr.append, lambda: None),
                                          daemon=True, name="uast-gateway-stderr")]
        for t in self._threads:
            t.start()
        port = self._await_ready(lines)
        self.port = port
        self._gateway = JavaGateway(gateway_parameters=GatewayParameters(
            address="127.0.0.1", port=port, auth_token=token, auto_convert=False, eager_load=True))
        self._entry = self._gateway.entry_point
        self.max_request_chars = int(self._gateway.jvm.org.uast.modelhandler.ModelHandler.MAX_REQUEST_CHARS)

    def _await_ready(self, lines: queue.Queue[str | None]) -> int:
        while True:
            try:
                line = lines.get(timeout=self.startup_timeout)
            except queue.Empty:
                self._kill()
                raise GatewayError(f"model handler gave no ready line within {self.startup_timeout:.0f} s"
                                   f"{self._stderr_tail()}") from None
            if line is None:
                code = self._process.wait() if self._process else None
                self._join_pumps()
                raise GatewayError(f"model handler exited with code {code} before it was ready"
                                   f"{self._stderr_tail()}")
            if line.startswith(READY_PREFIX):
                return int(line[len(READY_PREFIX):].strip())
            log.debug("model handler: %s", line)

    def _stderr_tail(self) -> str:
        tail = "\n".join(self._stderr)
        return f":\n{tail}" if tail else " (no output on stderr)"

    def _join_pumps(self) -> None:
        for t in self._threads:
            t.join(timeout=5)

    def _kill(self) -> None:
        if self._process and self._process.poll() is None:
            self._process.kill()
            self._process.wait()
        self._join_pumps()

    def _alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def _restart(self, why: str) -> None:
        log.warning("model gateway died (%s); restarting it on %s", why, self.model)
        self._shutdown_client()
        self._kill()
        self.restarts += 1
        self._start()

    def _shutdown_client(self) -> None:
        if self._gateway is not None:
            try:
                self._gateway.close(keep_callback_server=False, close_callback_server_connections=False)
            except Py4JError:
                pass
            self._gateway = None
            self._entry = None

    def close(self) -> None:
        """Stops the JVM: closing its stdin makes it exit; it is killed if it does not within 10 s."""
        self._shutdown_client()
        process = self._process
        if process is None:
            return
        if process.poll() is None:
            try:
                process.stdin.close()  # type: ignore[union-attr]
                process.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                process.kill()
                process.wait()
        self._join_pumps()
        for stream in (process.stdin, process.stdout, process.stderr):
            if stream is not None:
                stream.close()
        self._process = None

    def __enter__(self) -> ModelGateway:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        if getattr(self, "_process", None) is not None:
            self.close()

    @property
    def pid(self) -> int | None:
        """The JVM's process id (None when closed)."""
        return self._process.pid if self._process else None

    # -- calls ----------------------------------------------------------------------------------------------

    def _call(self, method: str, *args: str) -> Any:
        if self._process is None:
            raise GatewayError("the gateway is closed")
        if not self._alive():
            self._restart(f"exit code {self._process.returncode}")
        try:
            return getattr(self._entry, method)(*args)
        except Py4JJavaError as e:
            raise GatewayError(_java_message(e)) from None
        except Py4JError as e:
            # A socket that fails mid-call raises Py4JNetworkError, or, where py4j gives up retrying it, the bare
            # Py4JError of its own ERROR answer; a JVM that died (it may take a moment to be reaped) is restarted
            try:
                code = self._process.wait(timeout=EXIT_GRACE)
            except subprocess.TimeoutExpired:
                lost = "lost the connection to" if isinstance(e, Py4JNetworkError) else f"{e} from"
                raise GatewayError(f"{lost} the model handler during {method}{self._stderr_tail()}") from None
            self._restart(f"exit code {code} during {method}")
            try:
                return getattr(self._entry, method)(*args)
            except Py4JJavaError as e:
                raise GatewayError(_java_message(e)) from None

    def describe(self) -> dict[str, Any]:
        """States, events, transitions, observations and constraints of the model (docs/INTERFACES.md)."""
        return json.loads(self._call("describe"))

    def evaluate(self, state: str, sample: Mapping[str, float]) -> EvaluationResult:
        """Evaluates, on one sample, the constraints that apply in the flattened ``state``."""
        return EvaluationResult.from_json(json.loads(self._call("evaluate", state, json.dumps(dict(sample)))))

    def evaluate_batch(self, state: str, samples: Sequence[Mapping[str, float]]) -> list[EvaluationResult]:
        """:meth:`evaluate` for many samples: one call, or several when the batch's JSON is longer than the
        gateway takes in one request (:attr:`max_request_chars`), the results in the samples' order."""
        results: list[EvaluationResult] = []
        for payload in self._batches([json.dumps(dict(s)) for s in samples]):
            results += [EvaluationResult.from_json(r) for r in json.loads(self._call("evaluateBatch", state, payload))]
        return results

    def _batches(self, encoded: Sequence[str]) -> list[str]:
        """JSON arrays of the ``encoded`` samples, in order, each at most :attr:`max_request_chars` long (a
        single sample longer than that goes alone, for the gateway to refuse with its message)."""
        limit = self.max_request_chars
        batches: list[str] = []
        chunk: list[str] = []
        length = 2  # the brackets
        for sample in encoded:
            added = len(sample) + (2 if chunk else 0)  # ", " between samples
            if chunk and length + added > limit:
                batches.append("[" + ", ".join(chunk) + "]")
                chunk, length, added = [], 2, len(sample)
            chunk.append(sample)
            length += added
        if chunk or not batches:
            batches.append("[" + ", ".join(chunk) + "]")
        return batches

    def resolve(self, state: str, event: str, sample: Mapping[str, float]) -> str | None:
        """The target of ``event`` from ``state``, guards evaluated on ``sample``; None when no guard holds."""
        return self._call("resolve", state, event, json.dumps(dict(sample)))

    def save_instance_model(self, path: str | os.PathLike[str]) -> Path:
        """Saves the instance model, with the slot values of the last sample, as UML."""
        return Path(self._call("saveInstanceModel", str(Path(path).resolve())))

    def check(self) -> dict[str, Any]:
        """Counts and lint findings of the model and its constraints."""
        return json.loads(self._call("check"))


def _pump(stream: Any, sink: Any, at_end: Any) -> None:
    """Forwards a child stream line by line (so that its pipe never fills), then calls ``at_end``."""
    try:
        for raw in iter(stream.readline, b""):
            sink(raw.decode("utf-8", "replace").rstrip("\n"))
    except (OSError, ValueError):
        pass
    at_end()


def _java_message(error: Py4JJavaError) -> str:
    try:
        message = error.java_exception.getMessage()
    except Py4JError:
        message = None
    return str(message) if message else str(error)
