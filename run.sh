#!/usr/bin/env bash
# The project's entry points; each sets up what it needs first, and all are idempotent.
#   ./run.sh paper   build the FMUs from modelica/, fly the paper's Table 1 scenario and
#                    analyse its controllers, write fmus/ and results/
#   ./run.sh test    run the linter and the test suite (arguments go to pytest)
#   ./run.sh lock    re-resolve constraints/python3.X.txt from pyproject.toml for every
#                    supported Python found (python3.X on PATH, or pyenv)
# Set-up: a virtual environment (.venv, or $VENV) with the exact versions of
# constraints/python3.X.txt for the interpreter's minor version, reinstalled when
# pyproject.toml or that file changes, replaced when it was made by another Python.
# PYTHON picks the interpreter (python3); 3.11 or newer.
set -euo pipefail
cd "$(dirname "$0")"
# shellcheck source=.ci/pythons.sh
. .ci/pythons.sh

usage() { echo "usage: ./run.sh paper|test|lock [extra arguments]" >&2; exit 2; }
say() { echo "run.sh: $*" >&2; }
fail() { say "$*"; exit 1; }
# pip's progress, one line per package, without the "already satisfied" noise
pip_lines() { grep --line-buffered -E '^(Collecting|Building|Installing|Successfully)' >&2 || true; }
[ $# -ge 1 ] || usage
job=$1; shift
venv=${VENV:-.venv}

python_version() { "$1" -c 'import sys; print("%d.%d" % sys.version_info[:2])'; }

check_python() {
    local python=$1 version
    command -v "$python" >/dev/null || fail "$python not found (PYTHON=python3.11 ./run.sh ... picks another)"
    version=$(python_version "$python") || fail "$python does not run"
    "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
        || fail "$python is Python $version; 3.11 or newer is needed (PYTHON=python3.11 ./run.sh ...)"
    echo "$version"
}

setup() {
    local python=${PYTHON:-python3} version constraints stamp want have start
    version=$(check_python "$python")
    command -v gcc >/dev/null || command -v cc >/dev/null \
        || fail "a C compiler (gcc) is needed to build the FMUs"
    constraints=constraints/python$version.txt
    if [ ! -f "$constraints" ]; then
        say "warning: no $constraints (supported: $SUPPORTED_PYTHONS); installing the newest" \
            "versions pyproject.toml allows, so results may differ from the committed reference"
        constraints=
    fi
    stamp=$venv/.setup-stamp
    want=$(cat pyproject.toml ${constraints:+"$constraints"} | "$python" -c \
        'import hashlib,sys;print(hashlib.sha256(sys.stdin.buffer.read()).hexdigest())')
    want="$version $want"
    if [ -e "$venv" ]; then
        have=$(python_version "$venv/bin/python" 2>/dev/null || echo "none")
        if [ "$have" != "$version" ]; then
            say "replacing $venv (made by Python $have) with one for Python $version"
            rm -rf "$venv"
        fi
    fi
    if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -x "$venv/bin/cosim-formation" ]
    then
        return
    fi
    start=$SECONDS
    say "setting up $venv with Python $version from ${constraints:-pyproject.toml}:" \
        "about 70 packages, 1-3 minutes the first time (seconds from pip's cache)"
    [ -x "$venv/bin/python" ] || "$python" -m venv "$venv" || {
        fail "'$python -m venv' failed; on Debian/Ubuntu: apt-get install python3-venv"
    }
    say "step 1/2: pip and setuptools"
    "$venv/bin/python" -m pip install --progress-bar off --upgrade \
        ${constraints:+-c "$constraints"} pip setuptools | pip_lines
    say "step 2/2: cosim-formation and its test tools"
    # no build isolation: the project is built by the pinned setuptools just installed
    "$venv/bin/python" -m pip install --progress-bar off --no-build-isolation \
        ${constraints:+-c "$constraints"} -e ".[test]" | pip_lines
    echo "$want" > "$stamp"
    say "set up $venv in $((SECONDS - start)) s"
}

lock() {
    local minor python tmp file
    for minor in $SUPPORTED_PYTHONS; do
        file=constraints/python$minor.txt
        python=$(find_python "$minor")
        if [ -z "$python" ]; then
            say "lock: no Python $minor found (python$minor on PATH or pyenv); $file kept"
            continue
        fi
        say "lock: resolving $file with $python (1-3 minutes)"
        tmp=$(mktemp -d)
        "$python" -m venv "$tmp/venv"
        "$tmp/venv/bin/python" -m pip install --progress-bar off --upgrade pip setuptools \
            | pip_lines
        "$tmp/venv/bin/python" -m pip install --progress-bar off --no-build-isolation \
            -e ".[test]" | pip_lines
        {
            echo "# Exact versions for Python $minor, resolved from pyproject.toml by"
            echo "# './run.sh lock'; './run.sh' installs from this file."
            "$tmp/venv/bin/python" -m pip freeze --all --exclude-editable
        } > "$file.new"
        mv "$file.new" "$file"
        rm -rf "$tmp"
        say "lock: wrote $file"
    done
}

# list the files of the given folders written since the marker file was made
list_outputs() {
    local marker=$1 dir files
    shift
    echo
    echo "./run.sh paper wrote (in $PWD):"
    for dir in "$@"; do
        files=$(find "$dir" -maxdepth 1 -type f -newer "$marker" -printf '%f\n' | sort \
            | tr '\n' ' ')
        echo "  $dir/: ${files:-nothing new}"
    done
}

case "$job" in
    paper)
        setup
        marker=$(mktemp)
        trap 'rm -f "$marker"' EXIT
        say "building the FMUs (a few seconds)"
        "$venv/bin/cosim-formation" build-fmus --out fmus
        say "flying Table 1: 100 s of flight, a few seconds"
        "$venv/bin/cosim-formation" run scenarios/paper-table1.toml --out results/paper-table1
        say "analysing the controllers"
        "$venv/bin/cosim-formation" analyze scenarios/paper-table1.toml --out results/analysis
        list_outputs "$marker" fmus results/paper-table1 results/analysis
        ;;
    test)
        setup
        "$venv/bin/ruff" check src tests bench
        "$venv/bin/mypy"
        # pytest exits 5 when it collects no test: that must fail, and it does here.
        "$venv/bin/python" -m pytest "$@"
        ;;
    lock)
        [ $# -eq 0 ] || usage
        mkdir -p constraints
        lock
        ;;
    *) usage ;;
esac
