# Sourced by the sweep scripts (REPO set): `dir=$(frozen_worktree SHA)` gives the detached
# worktree of commit SHA beside the repository ($FROZEN if set, else ../frozen-<sha:7>),
# adding it if missing, and stops the script (set -e) if that folder is at another commit,
# so a sweep never trains or scores with code other than the commit it names.
frozen_worktree() {
    local commit=$1 dir=${FROZEN:-$REPO/../frozen-${1:0:7}}
    [ -d "$dir" ] || git -C "$REPO" worktree add --detach "$dir" "$commit" >&2
    [ "$(git -C "$dir" rev-parse HEAD)" = "$commit" ] || { echo "$dir is not at $commit" >&2; return 1; }
    echo "$dir"
}
