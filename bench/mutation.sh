#!/usr/bin/env bash
# Mutation testing: how many deliberately broken versions of the code the tests catch.
#
#   bench/mutation.sh [java[:component,...]] [aitester[:module,...]] [uav-commands[:module,...]]   (default: all)
#
# PIT (Maven profile -Pmutation of model-handler/pom.xml) on the model handler's components evaluator, flattener
# and instances (the instance model), one PIT run each (JAVA_COMPONENTS below), niced 19, one thread; mutmut on
# aitester (modules stats, results, report, env, agents, dqn_lstm) and uav-commands (observer, commands). Prints the
# mutation score (killed / mutants) per package and module and where the reports are. Slow (hours on two shared
# cores for everything): not part of ./build.sh test. It works in a git worktree of HEAD
# ($MUTATION_WORKTREE, default ../uast-mutation beside the checkout), so that neither Maven's target/ nor
# mutmut's mutants/ touch the checkout others build in; uncommitted changes are not measured.
# MUTATION_REVISION=<commit> measures an earlier commit instead (give it another MUTATION_WORKTREE).
# mutmut measures one module at a time (e.g. `bench/mutation.sh aitester:stats,results`), niced 19, on
# $MUTATION_CHILDREN processes (default 1), with that module's own fast unit tests (PYTHON_MODULES below), in
# its own mutants-<module>/ directory of the worktree's package, which mutmut keeps to re-test only what changed
# (an edited test file re-tests every function its tests reach; another selection, everything).
# A mutant in a function no selected test calls counts as "no tests": not killed.
# MUTATION_SAMPLE=<n>:<seed> runs, per module, a uniform random sample of n of its mutants instead of all (drawn
# with Python's random.Random(seed) from the sorted mutant names), in batches of SAMPLE_BATCH in the drawn order,
# and prints killed/run with a 95 % Wilson interval over the longest run prefix of that order (whole batches when
# stopped: itself a uniform sample); a second run with the same sample continues it.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
PY=$ROOT/.venv/bin/python
WORKTREE=${MUTATION_WORKTREE:-$ROOT/../uast-mutation}
PARTS=("$@")
[ ${#PARTS[@]} -gt 0 ] || PARTS=(java aitester uav-commands)
CHILDREN=${MUTATION_CHILDREN:-1}
SAMPLE=${MUTATION_SAMPLE:-}  # <n>:<seed>: a uniform random sample of each module's mutants instead of all
SAMPLE_BATCH=25  # one mutmut run per batch: each starts with one clean run of the batch's tests
REVISION=${MUTATION_REVISION:-HEAD}  # an earlier commit, for the score before a change (its own $MUTATION_WORKTREE)
# package:module -> "files under src/ | the unit tests that cover them (never the end-to-end tests) [| the
# functions to mutate, as mutmut's mutant-name globs, where the rest of the file is only tested slowly: the
# report's measures, whose numbers fill its tables, without the Markdown, plots and pictures around them]".
declare -A PYTHON_MODULES=(
    [aitester:stats]="aitester/stats.py | tests/test_stats.py"
    [aitester:results]="aitester/results.py | tests/test_results.py tests/test_results_contract.py"
    [aitester:report]="aitester/report.py | tests/test_report_tables.py
        tests/test_report.py::test_fault_discovery_median_of_an_even_count_is_the_mean_of_the_middle_two
        tests/test_report.py::test_a_constraint_undefined_in_every_sample_of_its_states_is_not_evaluated
        tests/test_report.py::test_measures_directly | $(printf 'aitester.report.%s* ' \
        x_load_phases x_sample_tally x_violations_by_state x_path_edges x_coverage x_first_violation \
        x_shortest_violations x_budget_violations x_fault_constraints x_fault_found_after x_compare \
        xǁPairedComparisonǁcells x_fault_discovery_cell x_seeds_spread x__fmt)"
    [aitester:env]="aitester/env.py | tests/test_env.py tests/test_env_info.py"
    [aitester:agents]="aitester/agents/__init__.py aitester/agents/base.py aitester/agents/random_agent.py
        aitester/agents/falsifier.py | tests/test_agent_choices.py tests/test_baselines.py
        tests/test_agents.py::test_registry_lists_the_builtin_agents tests/test_agents.py::test_random_agent_is_uniform_over_all_actions"
    [aitester:dqn_lstm]="aitester/agents/dqn_lstm.py | tests/test_agents.py::test_paper_hyperparameters_and_epsilon_schedule
        tests/test_agents.py::test_q_network_is_three_lstm_layers_of_ten_with_one_output_per_action
        tests/test_agents.py::test_dqn_feeds_the_lstm_the_last_k_observations tests/test_dqn_learning.py
        tests/test_dqn_steps.py tests/test_dqn_archive.py tests/test_dqn_hostile_archive.py tests/test_exploration.py
        tests/test_checkpoints.py::test_load_checkpoint_restores_every_part_of_the_training_state"
    [uav-commands:observer]="uav_commands/observer.py | tests/test_observer.py"
    [uav-commands:commands]="uav_commands/commands.py | tests/test_sampling.py tests/test_command_execute.py
        tests/test_lockstep_grants.py tests/test_streams_as_read.py | $(printf 'uav_commands.commands.xǁCommandSetǁ%s* ' \
        execute wait_for _check delay_sim_time)"
)
MODULE_ORDER=(aitester:stats aitester:results aitester:report aitester:env aitester:agents aitester:dqn_lstm
              uav-commands:observer uav-commands:commands)

if [ -d "$WORKTREE" ]; then
    # the worktree's pyproject.toml files hold the last run's [tool.mutmut]: back to the committed ones first
    git -C "$WORKTREE" checkout -q -- aitester/pyproject.toml uav-commands/pyproject.toml
    git -C "$WORKTREE" checkout -q --detach "$(git rev-parse "$REVISION")"
else
    git worktree add -q --detach "$WORKTREE" "$REVISION"
fi
echo "mutation testing $(git rev-parse --short "$REVISION") in $WORKTREE"

# component -> "classes PIT mutates | the test classes run on the mutants" (package org.uast.modelhandler). The
# tests are each component's fast unit tests, whose models are loaded once per JVM; the slower end-to-end tests
# (published models, CLI) can only kill more. PIT keeps each component's history in the worktree's target/, so
# a second run re-tests only the mutants of changed classes or tests.
declare -A JAVA_COMPONENTS=(
    [evaluator]="ConstraintEvaluator* | ConstraintEvaluatorTest"
    [flattener]="Flattener* FlatMachine* | FlattenerTest"
    [instances]="InstanceModel* | InstanceModelTest ConstraintEvaluatorTest"
)
JAVA_ORDER=(evaluator flattener instances)

java_scores() {
    local component=$1 classes tests
    classes=$(echo "${JAVA_COMPONENTS[$component]}" | cut -d'|' -f1 | xargs -n1 printf 'org.uast.modelhandler.%s,')
    tests=$(echo "${JAVA_COMPONENTS[$component]}" | cut -d'|' -f2 | xargs -n1 printf 'org.uast.modelhandler.%s,')
    local target=$WORKTREE/model-handler/target
    mkdir -p "$target"
    nice -n 19 mvn -q -B -f "$WORKTREE/model-handler/pom.xml" -Pmutation -Duast.repo="$WORKTREE" \
        -Dpit.targetClasses="${classes%,}" -Dpit.targetTests="${tests%,}" -DreportsDirectory="$target/pit-$component" \
        -DhistoryInputFile="$target/pit-$component.history" -DhistoryOutputFile="$target/pit-$component.history" \
        -DtimeoutConstant=8000 test-compile org.pitest:pitest-maven:mutationCoverage >"$target/pit-$component.log" 2>&1 ||
        { tail -20 "$target/pit-$component.log"; exit 1; }
    "$PY" - "$component" "$target/pit-$component/mutations.xml" <<'EOF'
import collections, sys, xml.etree.ElementTree as ET
component, report = sys.argv[1], sys.argv[2]
mutants = list(ET.parse(report).getroot())
counts = collections.Counter(m.get("status") for m in mutants)
killed = counts["KILLED"] + counts["TIMED_OUT"] + counts["MEMORY_ERROR"]
print(f"model-handler {component:22} {killed:4d}/{len(mutants):<4d} killed  {100 * killed / max(len(mutants), 1):5.1f} %  "
      f"(survived {counts['SURVIVED']}, no coverage {counts['NO_COVERAGE']}, timed out {counts['TIMED_OUT']})")
print("surviving:")
for m in mutants:
    if m.get("status") in ("SURVIVED", "NO_COVERAGE"):
        where = m.findtext("mutatedClass").rsplit(".", 1)[1] + "." + m.findtext("mutatedMethod")
        print(f"  {m.get('status'):11} {where}:{m.findtext('lineNumber')} {m.findtext('description')}")
EOF
    echo "report: $target/pit-$component/index.html"
}

# mutmut reads [tool.mutmut] from the package's pyproject.toml: written into the worktree's copy only. The copy
# of src/ (also_copy) puts the mutants ahead of the editable install of the checkout on PYTHONPATH.
python_scores() {
    local package=${1%%:*} module=${1#*:} entry files tests functions=()
    entry=$(echo "${PYTHON_MODULES[$1]}" | tr '\n' ' ')
    files=$(echo "$entry" | cut -d'|' -f1)
    tests=$(echo "$entry" | cut -d'|' -f2)
    read -ra functions <<<"$(echo "$entry" | cut -s -d'|' -f3)"  # globs for mutmut, not for the shell
    local dir=$WORKTREE/$package
    "$PY" -c "import mutmut" 2>/dev/null || "$PY" -m pip install -q -e "$ROOT/aitester[mutation]"
    "$PY" - "$dir/pyproject.toml" "$module" "$files" "$tests" <<'EOF' || return 0
import pathlib, sys
path, module, files, tests = sys.argv[1], sys.argv[2], sys.argv[3].split(), sys.argv[4].split()
def exists(test):  # at a revision before the test file, or the named test in it, existed, it is left out
    file, _, name = test.partition("::")
    file = pathlib.Path(path).parent / file
    return file.exists() and (not name or f"def {name.split('[')[0]}(" in file.read_text())
tests = [t for t in tests if exists(t)]
if not tests:  # pytest without a selection would run every test of the repository, end-to-end ones too
    print(f"{pathlib.Path(path).parent.name:13} {' '.join(files):30} no unit tests at this revision: every mutant "
          "is a no-tests one")
    sys.exit(3)
text = open(path).read().split("\n[tool.mutmut]")[0]
text += ("\n[tool.mutmut]\n"
         f"mutants_dir = 'mutants-{module}'\n"
         f"source_paths = {[f'src/{f}' for f in files]!r}\n"
         'also_copy = ["src", "README.md"]\n'
         f"pytest_add_cli_args_test_selection = {tests!r}\n"
         'pytest_add_cli_args = ["-p", "no:cacheprovider", "-p", "pytest_file_order", "-q", "-x"]\n'
         # a mutant's tests are stopped after this many times their time on the unmutated code (wall clock: niced 19
         # on a shared machine, a run slows down many times over when others start; mutmut's default is 15)
         'timeout_multiplier = 60\n')
open(path, "w").write(text)
EOF
    # bench/pytest_file_order.py: the tests mutmut names for a mutant run in file order (one flight, in order)
    # OMP_NUM_THREADS: torch on one thread, as the CPU time limits of mutmut's runs assume
    local mutmut=(env OMP_NUM_THREADS=1 PYTHONPATH=src:$ROOT/bench nice -n 19 "$PY" -m mutmut run --max-children "$CHILDREN")
    : >"$dir/mutants-$module.log"
    if [ -z "$SAMPLE" ] && [ ${#functions[@]} -eq 0 ]; then  # mutmut runs what has no result yet
        (cd "$dir" && "${mutmut[@]}" >"mutants-$module.log" 2>&1) || { tail -20 "$dir/mutants-$module.log"; exit 1; }
    fi
    # Named mutants (the functions' globs, a sample) mutmut runs again even when they have a result: so they are
    # named only while they have none (a stopped run continues), and again once mutmut reset some (a test changed).
    local drawn pending=() ran="" batch
    while [ -n "$SAMPLE" ] || [ ${#functions[@]} -gt 0 ]; do
        # mutmut generates the mutants (as its run does first); then the sample, if any, is drawn from their names
        drawn=$(cd "$dir" && PYTHONPATH=src "$PY" - "$SAMPLE" "mutants-$module" "${functions[@]}" <<'EOF'
import contextlib, fnmatch, json, os, pathlib, random, sys
from mutmut.__main__ import (copy_also_copy_files, copy_src_dir, create_mutants, get_mutants_dir,
                             set_mutant_under_test, setup_source_paths, store_lines_covered_by_tests)
sample, mutants, functions = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3:]
set_mutant_under_test("mutant_generation")
os.makedirs(get_mutants_dir(), exist_ok=True)
with contextlib.redirect_stdout(sys.stderr):  # what mutmut says while generating; stdout is for the names
    copy_src_dir(), copy_also_copy_files(), setup_source_paths(), store_lines_covered_by_tests(), create_mutants(1)
results = {name: code for meta in mutants.rglob("*.py.meta")
           for name, code in json.load(open(meta))["exit_code_by_key"].items()
           if not functions or any(fnmatch.fnmatch(name, f) for f in functions)}
chosen = sorted(results)
if sample:
    size, seed = map(int, sample.split(":"))
    chosen = random.Random(seed).sample(chosen, min(size, len(chosen)))
    (mutants / "sample.txt").write_text(f"{len(results)} mutants, sample {sample}\n" + "".join(f"{n}\n" for n in chosen))
print(" ".join(name for name in chosen if results[name] is None))  # those not run yet, in the drawn order
EOF
) || { echo "listing the mutants of $1 failed" >&2; exit 1; }
        read -ra pending <<<"$drawn"
        [ ${#pending[@]} -gt 0 ] && [ "$drawn" != "$ran" ] || break  # all run, or mutmut could not run the rest
        ran=$drawn batch=${SAMPLE:+$SAMPLE_BATCH}
        for ((i = 0; i < ${#pending[@]}; i += ${batch:-${#pending[@]}})); do
            (cd "$dir" && "${mutmut[@]}" "${pending[@]:i:${batch:-${#pending[@]}}}" >>"mutants-$module.log" 2>&1) ||
                { tail -20 "$dir/mutants-$module.log"; exit 1; }
        done
    done
    (cd "$dir" && "$PY" - "$package" "mutants-$module" "$SAMPLE" <<'EOF'
import ast, collections, difflib, json, math, pathlib, sys
from mutmut.stats import status_by_exit_code
package, mutants, sampled = sys.argv[1], pathlib.Path(sys.argv[2]), bool(sys.argv[3])
if sampled:  # the longest prefix of the drawn order that has run: a uniform sample of its own
    header, *sample = (mutants / "sample.txt").read_text().splitlines()
    results = {name: code for meta in mutants.rglob("*.py.meta")
               for name, code in json.load(open(meta))["exit_code_by_key"].items()}
    run = next((i for i, name in enumerate(sample) if results[name] is None), len(sample))
    chosen = set(sample[:run])
survivors = []
for meta in sorted(mutants.rglob("*.py.meta")):
    codes = json.load(open(meta))["exit_code_by_key"]
    if sampled:
        codes = {name: code for name, code in codes.items() if name in chosen}
    counts = collections.Counter(status_by_exit_code[code] for code in codes.values())
    unchecked = counts.pop("not checked", 0)  # outside the functions measured (PYTHON_MODULES)
    for name, code in codes.items():
        if status_by_exit_code[code] not in ("killed", "timeout", "not checked"):
            survivors.append((status_by_exit_code[code].replace(" ", "_"), name, meta.with_suffix("")))
    killed, total = counts["killed"] + counts["timeout"], sum(counts.values())
    file = str(meta.relative_to(mutants / "src")).removesuffix(".meta")
    print(f"{package:13} {file:30} {killed:4d}/{total:<4d} killed  {100 * killed / max(total, 1):5.1f} %  "
          f"(survived {counts['survived']}, no tests {counts['no tests']}, timeout {counts['timeout']}"
          + (f"; {unchecked} mutants of other functions not run" if unchecked else "") + ")")
    if sampled and total:
        z, p = 1.96, killed / total  # Wilson's score interval
        centre, half = p + z * z / (2 * total), z * math.sqrt(p * (1 - p) / total + z * z / (4 * total * total))
        print(f"{'':13} sampled: {header}; the first {run} of the {len(sample)} drawn have run; 95 % Wilson interval "
              f"{100 * (centre - half) / (1 + z * z / total):.1f}-{100 * (centre + half) / (1 + z * z / total):.1f} %")
(mutants / "survivors.txt").write_text("".join(f"{status} {name}\n" for status, name, _ in survivors))
# each surviving mutant with the lines it changes, for docs/MUTATION.md's reasons: mutmut writes every mutant of
# a function f into the mutated file as a function f__mutmut_<n> beside the original, f__mutmut_orig (which
# `mutmut show` diffs, one slow process per mutant)
print("surviving:")
bodies = {}
for source in {source for *_, source in survivors}:
    lines = source.read_text().splitlines()
    for node in ast.walk(ast.parse(source.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            bodies[source, node.name] = lines[node.lineno - 1:node.end_lineno]
for status, name, source in survivors:
    print(f"  {status} {name}")
    mutant = name.rsplit(".", 1)[1]
    original_name = mutant.split("__mutmut_")[0] + "__mutmut_orig"
    changed = [line.replace(mutant, original_name) for line in bodies.get((source, mutant), [])]
    for line in difflib.ndiff(bodies.get((source, original_name), []), changed):
        if line.startswith(("- ", "+ ")):
            print(f"      {line[0]}{line[2:]}")
EOF
    )
}

for part in "${PARTS[@]}"; do
    case $part in
        java) for component in "${JAVA_ORDER[@]}"; do java_scores "$component"; done ;;
        java:*)
            for component in $(echo "${part#*:}" | tr , ' '); do
                [ -n "${JAVA_COMPONENTS[$component]:-}" ] ||
                    { echo "unknown component $component of java (${JAVA_ORDER[*]})" >&2; exit 2; }
                java_scores "$component"
            done ;;
        aitester | uav-commands)
            for module in "${MODULE_ORDER[@]}"; do [ "${module%%:*}" != "$part" ] || python_scores "$module"; done ;;
        aitester:* | uav-commands:*)
            for module in $(echo "${part#*:}" | tr , ' '); do
                [ -n "${PYTHON_MODULES[${part%%:*}:$module]:-}" ] ||
                    { echo "unknown module $module of ${part%%:*} (${MODULE_ORDER[*]})" >&2; exit 2; }
                python_scores "${part%%:*}:$module"
            done ;;
        *) echo "unknown part $part (java[:component,...], aitester[:module,...], uav-commands[:module,...])" >&2; exit 2 ;;
    esac
done
