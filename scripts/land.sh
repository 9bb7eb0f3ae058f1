#!/usr/bin/env bash
# Developer helper: lands the current branch of a worktree on main (fast-forward only).
# Run from a worktree with everything committed:
#   scripts/land.sh            (BUILD=dir picks the build directory, default build)
# It rebases on main, builds the rebased tree and runs ctest there (a rebase can combine two
# changes that were each green into a red tree), then moves main with a compare-and-swap so that
# concurrent landings never lose each other's commits, and refreshes the main checkout.
set -euo pipefail
build=${BUILD:-build}
[ -z "$(git status --porcelain --untracked-files=no)" ] || { echo "land: commit first" >&2; exit 1; }
for attempt in 1 2 3 4 5; do
  old=$(git rev-parse main)
  git rebase -q main || { echo "land: rebase conflict; resolve, then rerun" >&2; exit 1; }
  tested=$(git rev-parse HEAD)
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" -j "$(nproc)" >/dev/null || { echo "land: the rebased tree does not build" >&2; exit 1; }
  ctest --test-dir "$build" -j "$(nproc)" --output-on-failure >"$build/land-ctest.log" 2>&1 ||
    { echo "land: tests fail on the rebased tree (see $build/land-ctest.log)" >&2; exit 1; }
  [ "$(git rev-parse main)" = "$old" ] || { echo "land: main moved during the tests; again" >&2; continue; }
  if git update-ref refs/heads/main "$tested" "$old" 2>/dev/null; then
    main_wt=$(git worktree list --porcelain | awk '/^worktree /{wt=$2} /^branch refs\/heads\/main$/{print wt}')
    [ -n "$main_wt" ] && git -C "$main_wt" reset -q --hard main
    echo "land: main is now $(git rev-parse --short "$tested") (built, ctest green)"
    exit 0
  fi
  sleep 1
done
echo "land: main kept moving; try again" >&2
exit 1
