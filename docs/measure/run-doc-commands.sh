#!/usr/bin/env bash
# Runs the slow shell blocks of the README, the getting-started page and the tutorials (fenced
# as ```sh slow): the quick ones (```sh) run in the test suite (tests/cli/guide.rs). The blocks
# run in order in one scratch copy of the repository's committed tree (HEAD), with
# `cargo install --path .` installing into that scratch directory, so nothing outside it changes
# but its own cargo target directory (beside the usual one: a build from another path must not
# share one, or cargo would take one copy's artifacts for the other's). A block needing what this machine lacks (Slurm, GNU parallel,
# trackpy) is reported as skipped, not run. Exit 0 when every block that ran exited 0.
#
#   bash docs/measure/run-doc-commands.sh [--all]     (--all: the quick blocks too)
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
want="slow"
[ "${1:-}" = "--all" ] && want="all"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}-doc-commands"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
export CARGO_INSTALL_ROOT="$scratch/install"
export PATH="$CARGO_INSTALL_ROOT/bin:$PATH"
export LEIDENFROST_CACHE="$scratch/cache"

# The blocks of a page, NUL-separated, as the test reads them (the fence's info string).
blocks() {
    python3 - "$1" "$want" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
for m in re.finditer(r"^```([^\n]*)\n(.*?)^```", text, re.M | re.S):
    info = m.group(1).strip()
    if info == "sh slow" or (sys.argv[2] == "all" and info == "sh"):
        sys.stdout.write(m.group(2) + "\0")
PY
}

missing() {
    case "$1" in
        *sbatch*) sinfo -h >/dev/null 2>&1 || { echo "a reachable Slurm controller"; return; } ;;
    esac
    case "$1" in
        *"parallel -j"*) command -v parallel >/dev/null || { echo "GNU parallel"; return; } ;;
    esac
    case "$1" in
        *track_video.py*) python3 -c "import trackpy" 2>/dev/null || { echo "trackpy"; return; } ;;
    esac
}

ran=0 failed=0 skipped=0
work="$scratch/repo"
mkdir -p "$work"
git -C "$repo" archive HEAD | tar -x -C "$work"
for page in README.md docs/getting-started.md docs/tutorials/*.md; do
    while IFS= read -r -d '' block; do
        why="$(missing "$block")"
        if [ -n "$why" ]; then
            echo "== $page: skipped (no $why):"; echo "$block"
            skipped=$((skipped + 1)); continue
        fi
        echo "== $page:"; echo "$block"
        start=$(date +%s)
        if (cd "$work" && bash -euo pipefail -c "$block"); then
            echo "== ok ($(( $(date +%s) - start )) s)"
            ran=$((ran + 1))
        else
            echo "== FAILED: $page"
            failed=$((failed + 1))
        fi
    done < <(blocks "$repo/$page")
done
echo "blocks run: $ran, failed: $failed, skipped: $skipped"
[ "$failed" -eq 0 ]
