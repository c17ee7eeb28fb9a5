#!/usr/bin/env bash
# Mutation testing: how many deliberately broken versions of the code the tests catch.
#
#   bench/mutation.sh [java] [aitester] [uav-commands]      (default: all three)
#
# PIT (Maven profile -Pmutation of model-handler/pom.xml) on the model handler's evaluator, flattener and
# instance model; mutmut on aitester (env, agents, stats, report, results) and uav-commands (commands,
# observer). Prints the mutation score (killed / mutants) per package and where the reports are. Slow (hours on
# two shared cores for everything): not part of ./build.sh test. It works in a git worktree of HEAD
# ($MUTATION_WORKTREE, default ../uast-mutation beside the checkout), so that neither Maven's target/ nor
# mutmut's mutants/ touch the checkout others build in; uncommitted changes are not measured.
# Narrow a run with AITESTER_MUTATE / UAV_COMMANDS_MUTATE (space-separated files under src/) and the tests run
# on the mutants with AITESTER_TESTS / UAV_COMMANDS_TESTS.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
PY=$ROOT/.venv/bin/python
WORKTREE=${MUTATION_WORKTREE:-$ROOT/../uast-mutation}
PARTS=("$@")
[ ${#PARTS[@]} -gt 0 ] || PARTS=(java aitester uav-commands)
AITESTER_MUTATE=${AITESTER_MUTATE:-"aitester/env.py aitester/agents aitester/stats.py aitester/report.py aitester/results.py"}
UAV_COMMANDS_MUTATE=${UAV_COMMANDS_MUTATE:-"uav_commands/commands.py uav_commands/observer.py"}
AITESTER_TESTS=${AITESTER_TESTS:-"tests/test_env.py tests/test_agents.py tests/test_dqn_learning.py tests/test_checkpoints.py tests/test_stats.py tests/test_report.py tests/test_report_seeds.py tests/test_results.py"}
UAV_COMMANDS_TESTS=${UAV_COMMANDS_TESTS:-tests}

if [ -d "$WORKTREE" ]; then
    git -C "$WORKTREE" checkout -q --detach "$(git rev-parse HEAD)"
else
    git worktree add -q --detach "$WORKTREE" HEAD
fi
echo "mutation testing $(git rev-parse --short HEAD) in $WORKTREE"

java_scores() {
    nice -n 10 mvn -q -B -f "$WORKTREE/model-handler/pom.xml" -Pmutation -Duast.repo="$WORKTREE" \
        test-compile org.pitest:pitest-maven:mutationCoverage
    "$PY" - "$WORKTREE/model-handler/target/pit-reports/mutations.xml" <<'EOF'
import collections, sys, xml.etree.ElementTree as ET
per = collections.defaultdict(lambda: [0, 0])
survivors = []
for m in ET.parse(sys.argv[1]).getroot():
    cls = m.findtext("mutatedClass").split("$")[0].rsplit(".", 1)[1]
    killed = m.get("status") in ("KILLED", "TIMED_OUT", "MEMORY_ERROR")
    per[cls][0] += killed
    per[cls][1] += 1
    if not killed:
        survivors.append(f"  {m.get('status'):10} {cls}:{m.findtext('lineNumber')} {m.findtext('description')}")
total = [sum(v[0] for v in per.values()), sum(v[1] for v in per.values())]
for cls, (k, n) in sorted(per.items()):
    print(f"model-handler {cls:22} {k:4d}/{n:<4d} killed  {100 * k / n:5.1f} %")
print(f"model-handler {'(all)':22} {total[0]:4d}/{total[1]:<4d} killed  {100 * total[0] / total[1]:5.1f} %")
print("surviving:", *survivors, sep="\n")
EOF
    echo "report: $WORKTREE/model-handler/target/pit-reports/index.html"
}

# mutmut reads [tool.mutmut] from the package's pyproject.toml: written into the worktree's copy only. The copy
# of src/ (also_copy) puts the mutants ahead of the editable install of the checkout on PYTHONPATH.
python_scores() {
    local package=$1 files=$2 tests=$3
    local dir=$WORKTREE/$package
    "$PY" -m pip install -q -e "$ROOT/aitester[mutation]"
    rm -rf "$dir/mutants"
    "$PY" - "$dir/pyproject.toml" "$files" "$tests" <<'EOF'
import sys
path, files, tests = sys.argv[1], sys.argv[2].split(), sys.argv[3].split()
text = open(path).read().split("\n[tool.mutmut]")[0]
text += ("\n[tool.mutmut]\n"
         f"source_paths = {[f'src/{f}' for f in files]!r}\n"
         'also_copy = ["src", "README.md"]\n'
         f"pytest_add_cli_args_test_selection = {tests!r}\n"
         'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q"]\n')
open(path, "w").write(text)
EOF
    (cd "$dir" && PYTHONPATH=src nice -n 10 "$PY" -m mutmut run >/dev/null &&
        "$PY" -m mutmut export-cicd-stats >/dev/null &&
        "$PY" - "$package" <<'EOF'
import json, sys
s = json.load(open("mutants/mutmut-cicd-stats.json"))
print(f"{sys.argv[1]:13} {'(mutated files)':22} {s['killed']:4d}/{s['total']:<4d} killed  "
      f"{100 * s['killed'] / max(s['total'], 1):5.1f} %  (survived {s['survived']}, no tests {s['no_tests']}, "
      f"timeout {s['timeout']})")
EOF
        echo "surviving:"; "$PY" -m mutmut results | sed 's/^/  /')
}

for part in "${PARTS[@]}"; do
    case $part in
        java) java_scores ;;
        aitester) python_scores aitester "$AITESTER_MUTATE" "$AITESTER_TESTS" ;;
        uav-commands) python_scores uav-commands "$UAV_COMMANDS_MUTATE" "$UAV_COMMANDS_TESTS" ;;
        *) echo "unknown part $part (java, aitester, uav-commands)" >&2; exit 2 ;;
    esac
done
