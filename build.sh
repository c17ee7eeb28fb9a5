#!/usr/bin/env bash
# The one entry point of UAST: set-up, the main job and the tests.
#
#   ./build.sh build   set up everything (idempotent): Debian packages, .venv with the Python packages (editable),
#                      the GCS-CDS display page (npm), the Java model handler
#   ./build.sh test    build, then every test: JUnit through Maven, then pytest (unit and end-to-end)
#   ./build.sh run     build, then the main job: the ArduCopter experiment on the embedded simulator
#
# Extra arguments after `test` go to pytest, after `run` to `aitester experiment`.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$ROOT"

PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
VENV="$ROOT/.venv"
JAR="$ROOT/model-handler/target/model-handler.jar"
MODELS="$ROOT/shared-models/ArduCopter"

log() { printf '[build.sh] %s\n' "$*" >&2; }
# Maven 3.8 installs jansi's console on stdout and stderr, and jansi 2 writes a reset (ESC[0m) to each when it
# installs and uninstalls it, whatever -B and -Dstyle.color=never say; jansi.noreset (a JVM property, so in
# MAVEN_OPTS, not -D on the mvn line) keeps the output plain.
export MAVEN_OPTS="${MAVEN_OPTS:+$MAVEN_OPTS }-Djansi.noreset=true"

python_packages() { echo "$ROOT/uav-sim" "$ROOT/uav-commands" "$ROOT/aitester" "$ROOT/gcs-cds"; }
# aitester's ray extra too, so that the tests of experiments on Ray always run; uav-sim's build extra (Cython), so
# that setup_compiled can rebuild its compiled modules
python_extras() {
    case $1 in
        "$ROOT/aitester") echo test,ray ;;
        "$ROOT/uav-sim") echo test,build ;;
        *) echo test ;;
    esac
}

setup_python() {
    # Re-install only when a package's metadata changed: the install is editable, so code changes need nothing.
    local stamp="$VENV/.uast-stamp" want
    want="$(for p in $(python_packages); do cat "$p/pyproject.toml"; done | sha256sum | cut -d' ' -f1)"
    if [[ -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
        return
    fi
    log "setting up $VENV"
    [[ -x "$VENV/bin/python" ]] || "$PYTHON" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --upgrade pip
    local args=()
    for p in $(python_packages); do args+=(-e "$p[$(python_extras "$p")]"); done
    "$VENV/bin/python" -m pip install --quiet "${args[@]}"
    echo "$want" >"$stamp"
}

# The simulator's compiled modules (uav-sim/setup.py, Cython): the editable install builds them, and this rebuilds
# the ones whose .py or .pxd changed since (an unchanged module is not compiled again).
setup_compiled() {
    (cd "$ROOT/uav-sim" && "$VENV/bin/python" setup.py --quiet build_ext --inplace)
}

# Debian packages, each installed only when the program it provides is missing (program:package): Graphviz's
# dot draws the report's state machines; chromium opens the HTML report in aitester/tests/test_report_html.py
# and renders the GCS-CDS display for its image oracle, whose digits tesseract reads; gcc compiles the simulator's
# hot path (uav-sim/setup.py).
debian_packages() { echo "dot:graphviz chromium:chromium tesseract:tesseract-ocr gcc:gcc"; }

setup_debian() {
    local missing=() entry sudo=()
    for entry in $(debian_packages); do
        command -v "${entry%%:*}" >/dev/null 2>&1 || missing+=("${entry#*:}")
    done
    [[ ${#missing[@]} -eq 0 ]] && return
    command -v apt-get >/dev/null || { log "install ${missing[*]} (Debian packages; no apt-get here)"; exit 1; }
    [[ $EUID -eq 0 ]] || sudo=(sudo)
    log "installing Debian packages: ${missing[*]}"
    "${sudo[@]}" apt-get update -qq
    DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

setup_java() {
    command -v mvn >/dev/null || { log "Maven (mvn) is required: apt-get install maven"; exit 1; }
    log "building the model handler with Maven"
    mvn -B -q -Dstyle.color=never -f "$ROOT/model-handler/pom.xml" package -DskipTests
    [[ -f "$JAR" ]] || { log "Maven did not produce $JAR"; exit 1; }
}

# The GCS-CDS display page (gcs-cds/web): npm ci when the lock file changed, vite build when a source did.
setup_web() {
    local web="$ROOT/gcs-cds/web" want
    command -v npm >/dev/null || { log "Node.js with npm is required for gcs-cds/web"; exit 1; }
    want="$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)"
    if [[ ! -f "$web/node_modules/.uast-stamp" || "$(cat "$web/node_modules/.uast-stamp")" != "$want" ]]; then
        log "installing the display's npm packages"
        (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
        echo "$want" >"$web/node_modules/.uast-stamp"
    fi
    want="$(cat "$web"/index.html "$web"/vite.config.js "$web"/src/* "$ROOT"/gcs-cds/src/gcs_cds/display.json \
        "$web/package-lock.json" | sha256sum | cut -d' ' -f1)"
    if [[ ! -f "$web/dist/.uast-stamp" || "$(cat "$web/dist/.uast-stamp")" != "$want" ]]; then
        log "building the display page"
        (cd "$web" && npm run --silent build -- --logLevel error)
        echo "$want" >"$web/dist/.uast-stamp"
    fi
}

build() {
    setup_debian
    setup_python
    setup_compiled
    setup_web
    setup_java
}

run_tests() {
    log "JUnit (model handler)"
    mvn -B -Dstyle.color=never -f "$ROOT/model-handler/pom.xml" verify
    log "pytest (components and end-to-end)"
    "$VENV/bin/python" -m pytest "$@"
}

main_job() {
    log "model check of the ArduCopter system under test"
    java -jar "$JAR" check --model "$MODELS/ArduCopter.uml" --constraints "$MODELS/ArduCopter.ocl"
    log "the ArduCopter experiment on the embedded simulator"
    "$VENV/bin/aitester" experiment "$@"
}

cmd="${1:-}"
[[ $# -gt 0 ]] && shift
case "$cmd" in
    build) build ;;
    test) build; run_tests "$@" ;;
    run) build; main_job "$@" ;;
    *) echo "usage: ./build.sh build|test|run [args]" >&2; exit 2 ;;
esac
