#!/usr/bin/env bash
# The project's two entry points; each sets up what it needs first, and both are idempotent.
#   ./run.sh paper   build the FMUs from modelica/, fly the paper's Table 1 scenario and
#                    analyse its controllers, write results/
#   ./run.sh test    run the linter and the test suite
# Set-up: a virtual environment in .venv with the pinned versions of pyproject.toml,
# reinstalled only when pyproject.toml changes. PYTHON picks the interpreter (python3).
set -euo pipefail
cd "$(dirname "$0")"

usage() { echo "usage: ./run.sh paper|test [extra arguments]" >&2; exit 2; }
[ $# -ge 1 ] || usage
job=$1; shift

setup() {
    local python=${PYTHON:-python3} stamp=.venv/.setup-stamp want
    command -v "$python" >/dev/null || { echo "run.sh: $python not found" >&2; exit 1; }
    command -v gcc >/dev/null || command -v cc >/dev/null \
        || { echo "run.sh: a C compiler (gcc) is needed to build the FMUs" >&2; exit 1; }
    want=$("$python" -c 'import hashlib,sys;print(hashlib.sha256(open("pyproject.toml","rb").read()).hexdigest())')
    if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -x .venv/bin/cosim-formation ]; then
        return
    fi
    if [ ! -x .venv/bin/python ]; then
        "$python" -m venv .venv || {
            echo "run.sh: '$python -m venv' failed; on Debian/Ubuntu: apt-get install python3-venv" >&2
            exit 1
        }
    fi
    .venv/bin/python -m pip install --quiet --upgrade pip
    .venv/bin/python -m pip install --quiet -e ".[test]"
    echo "$want" > "$stamp"
}

case "$job" in
    paper)
        setup
        .venv/bin/cosim-formation build-fmus --out fmus
        .venv/bin/cosim-formation run scenarios/paper-table1.toml --out results/paper-table1
        .venv/bin/cosim-formation analyze scenarios/paper-table1.toml --out results/analysis
        ;;
    test)
        setup
        .venv/bin/ruff check src tests bench
        .venv/bin/mypy
        # pytest exits 5 when it collects no test: that must fail, and it does here.
        .venv/bin/python -m pytest "$@"
        ;;
    *) usage ;;
esac
