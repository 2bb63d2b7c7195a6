# Find a CPython interpreter of a given minor version; sourced by run.sh and .ci/ scripts.
#   find_python 3.12   prints the path of a working python3.12, or nothing
# Looks at python3.X on PATH first, then at pyenv's installed versions: the newest 3.X.*
# one in $(pyenv root), or in $PYENV_ROOT or ~/.pyenv when pyenv is not on PATH (a clean
# shell). A pyenv shim of a version that is not active fails to run and is skipped.

find_python() {
    local minor=$1 candidate root name
    if candidate=$(command -v "python$minor" 2>/dev/null) \
            && "$candidate" -c 'import sys' >/dev/null 2>&1; then
        echo "$candidate"
        return
    fi
    # pyenv's folder, also when pyenv itself is not on PATH (a clean shell)
    root=$(pyenv root 2>/dev/null) || root=${PYENV_ROOT:-${HOME:-}/.pyenv}
    [ -d "$root/versions" ] || return 0
    name=$(find "$root/versions" -mindepth 1 -maxdepth 1 -printf '%f\n' \
        | grep -E "^${minor//./\\.}(\.[0-9]+)?$" | sort -V | tail -n 1)
    candidate="$root/versions/$name/bin/python$minor"
    if [ -n "$name" ] && "$candidate" -c 'import sys' >/dev/null 2>&1; then
        echo "$candidate"
    fi
}

# Minor versions the project supports, each with its constraints file.
SUPPORTED_PYTHONS="3.11 3.12 3.13"
