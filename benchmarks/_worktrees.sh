# Sourced by the compare_*.sh scripts: checkouts of OTHER_COMMIT and HEAD side by side
# in a temporary folder, removed on exit. Sets py (this checkout's venv Python), root
# (mpirun's flag for root), work (the folder; $work/other and $work/this).
# Usage: other=COMMIT; source benchmarks/_worktrees.sh
py=$(pwd)/.venv/bin/python
root=$([ "$(id -u)" = 0 ] && echo --allow-run-as-root || true)
work=$(mktemp -d)
trap 'git worktree remove --force "$work/other" >/dev/null 2>&1 || true
      git worktree remove --force "$work/this" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add -q --detach "$work/other" "$other"
git worktree add -q --detach "$work/this" HEAD
