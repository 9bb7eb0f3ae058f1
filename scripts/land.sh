#!/usr/bin/env bash
# Developer helper: lands the current branch of a worktree on main (fast-forward only).
# Run from a worktree with everything committed and the build + tests green:
#   scripts/land.sh
# It rebases on main, then moves main with a compare-and-swap so that concurrent landings never
# lose each other's commits, and refreshes the main checkout.
set -euo pipefail
[ -z "$(git status --porcelain --untracked-files=no)" ] || { echo "land: commit first" >&2; exit 1; }
for attempt in 1 2 3 4 5; do
  old=$(git rev-parse main)
  git rebase -q main || { echo "land: rebase conflict; resolve, then rerun" >&2; exit 1; }
  if git update-ref refs/heads/main HEAD "$old" 2>/dev/null; then
    main_wt=$(git worktree list --porcelain | awk '/^worktree /{wt=$2} /^branch refs\/heads\/main$/{print wt}')
    [ -n "$main_wt" ] && git -C "$main_wt" reset -q --hard main
    echo "land: main is now $(git rev-parse --short HEAD)"
    exit 0
  fi
  sleep 1
done
echo "land: main kept moving; try again" >&2
exit 1
