# shellcheck shell=bash
# What the cli script tests share (source it after setting $work, a scratch directory, and
# $case_name, the CTest case): fail and expect.

# fail MESSAGE: the case fails, naming itself.
fail() { echo "FAIL ($case_name): $*" >&2; exit 1; }

# expect CODE PATTERN COMMAND...: runs COMMAND (stdin /dev/null), checks its exit code and that
# its stdout+stderr match the extended regex PATTERN. Leaves stdout in $work/out, stderr in
# $work/err and both (stdout first) in $work/all for the checks that follow.
expect() {
  local want="$1" pattern="$2"; shift 2
  local rc=0
  "$@" > "$work/out" 2> "$work/err" < /dev/null || rc=$?
  cat "$work/out" "$work/err" > "$work/all"
  [[ "$rc" == "$want" ]] || fail "exit $rc, wanted $want: $*: $(head -c 2000 "$work/all")"
  grep -Eq -- "$pattern" "$work/all" || fail "no /$pattern/ in the output of $*: $(head -c 2000 "$work/all")"
}
