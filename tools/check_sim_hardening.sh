#!/bin/sh
# pathmpc-sim on inputs that fuzzing found to crash it, which need raw bytes or a
# working directory of their own, so they are not check_sim.cmake tests:
#   invalid UTF-8 in --set values and in the scenario's file name, and a scenario name that tries
#   to leave the output folder.
# usage: check_sim_hardening.sh PATHMPC_SIM SCENARIO.json WORK_DIR
set -u
sim=$1
scenario=$2
work=$3
failed=0
fail() { echo "FAILED: $*"; failed=1; }

# expect RC STDERR_FRAGMENT ARGS...: runs pathmpc-sim, checks the exit status and stderr.
expect() {
  want_rc=$1; want_err=$2; shift 2
  "$sim" "$@" >"$work/out.txt" 2>"$work/err.txt"
  rc=$?
  [ "$rc" = "$want_rc" ] || fail "exit $rc, expected $want_rc: $*"
  [ -z "$want_err" ] || grep -qF -- "$want_err" "$work/err.txt" || fail "stderr lacks '$want_err': $(cat "$work/err.txt")"
}

rm -rf "$work" && mkdir -p "$work/run/a/b" || exit 1
short="--set simulation.distance_m=0.5"
bad=$(printf '\377')

# 1. Invalid UTF-8 as a --set value: exit 2 naming the key (it used to abort in nlohmann's dump).
expect 2 "controller.horizon: --set: the value is not valid UTF-8" "$scenario" --quiet \
  --set "controller.horizon=$bad"
expect 2 "name: --set: the value is not valid UTF-8" "$scenario" --quiet --set "name=a$bad"

# 2. A scenario file whose own name is not UTF-8 and that has no "name": the name's bytes are
#    replaced, the run completes and summary.json is valid UTF-8 text.
sed 's/"name": *"[^"]*",//' "$scenario" >"$work/bad${bad}name.json"
expect 0 "" "$work/bad${bad}name.json" --quiet --no-plot $short --out "$work/utf8"
grep -q '"name": "bad?name"' "$work/utf8/summary.json" || fail "summary name: $(head -3 "$work/utf8/summary.json")"

# 3. A name that points outside the working directory: the default output folder stays under
#    pathmpc-sim-out/ (the name is made one file-name component).
cd "$work/run/a/b" || exit 1
expect 0 "" "$scenario" --quiet --no-plot $short --set 'name="../../escape"'
[ -f "pathmpc-sim-out/_.._.._escape/summary.json" ] || fail "no pathmpc-sim-out/_.._.._escape/summary.json"
[ ! -e "$work/run/escape" ] || fail "wrote $work/run/escape, outside the working directory"
rm -rf /tmp/pathmpc-escape-test
expect 0 "" "$scenario" --quiet --no-plot $short --set 'name="/tmp/pathmpc-escape-test"'
[ -f "pathmpc-sim-out/_tmp_pathmpc-escape-test/summary.json" ] || fail "absolute name not contained"
[ ! -e /tmp/pathmpc-escape-test ] || fail "wrote /tmp/pathmpc-escape-test"

[ $failed = 0 ] && echo "all hardening checks passed"
exit $failed
