#!/usr/bin/env bash
# Walks the CE-4 (Yutu-2) session against a running hpom server as an operator would:
# stores the library (version 1) and a job from tests/scenarios/ce4-yutu2/, starts a session,
# at stage 1 reviews every operation and chooses its option, at stage 2 reviews the coarse
# behavior sequence and sets the trial shots of the first perception, advances, follows the
# automatic stages, reads the consistency report of the last iteration, accepts when the
# session waits for revision, prints the uplink packages (checking that they hold every
# command once and are of the same commands), signs the command sequence off (checking
# X-Plan-Sha256 against the bytes, and the uplink hash the sign-off shows), reports telemetry at the end of b04 with 50 % charge, follows the round planned
# from it (revising to the quicker option at S3 when window 0 cannot hold the charge), checks
# that the new commands have another hash and are unsigned, and prints them (CSV) on stdout.
# The session id is the last line of stdout. Progress goes to stderr. Exits non-zero on any
# failure (an HTTP status >= 400, a session that fails, or no end within CE4_TIMEOUT seconds).
#
# Usage: tests/curl/ce4-session.sh BASE_URL      (e.g. http://127.0.0.1:8080)
# Needs curl and jq. HPOM_API_KEY sends a bearer key (operator or admin role: the script
# stores a library, so admin); CE4_TIMEOUT is the seconds to wait (default 300); CE4_SIGNER
# the name signing off (default "flight director"). Needs sha256sum or shasum.
set -euo pipefail

BASE="${1:?usage: $0 BASE_URL}"
BASE="${BASE%/}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
DATA="$HERE/tests/scenarios/ce4-yutu2"
TIMEOUT="${CE4_TIMEOUT:-300}"
for cmd in curl jq; do
  command -v "$cmd" >/dev/null || { echo "$0 needs $cmd on PATH" >&2; exit 2; }
done

AUTH=()
if [[ -n "${HPOM_API_KEY:-}" ]]; then AUTH=(-H "Authorization: Bearer $HPOM_API_KEY"); fi

# call METHOD PATH [BODY]: prints the response body; fails on a status >= 400.
call() {
  local method="$1" path="$2" body="${3:-}" out code
  out="$(mktemp)"
  local args=(-sS -o "$out" -w '%{http_code}' -X "$method" "${AUTH[@]}")
  if [[ -n "$body" ]]; then args+=(-H 'Content-Type: application/json' --data-binary "$body"); fi
  if ! code="$(curl "${args[@]}" "$BASE$path")"; then
    rm -f "$out"; echo "$method $path: no answer from $BASE" >&2; return 1
  fi
  if (( code >= 400 )); then
    echo "$method $path: HTTP $code: $(cat "$out")" >&2
    rm -f "$out"
    return 1
  fi
  cat "$out"
  rm -f "$out"
}

# act EVENT_JSON: an operator action at the session's current revision; prints the session.
act() {
  local rev
  rev="$(call GET "/api/v1/sessions/$SESSION" | jq -r .revision)"
  call POST "/api/v1/sessions/$SESSION/actions" \
    "$(jq -cn --argjson r "$rev" --argjson e "$1" '{revision: $r, event: $e}')"
}

# wait_operator: polls until the session waits for the operator or has finished; prints it.
wait_operator() {
  local start=$SECONDS s
  while :; do
    if (( SECONDS - start > TIMEOUT )); then echo "not finished after ${TIMEOUT}s" >&2; return 1; fi
    s="$(call GET "/api/v1/sessions/$SESSION")"
    case "$(jq -r .status <<<"$s")" in
      running) sleep 0.2 ;;
      *) echo "$s"; return 0 ;;
    esac
  done
}

LIB="$(cat "$DATA/library.json")"
call POST "/api/v1/libraries?version=1" "$LIB" >/dev/null
echo "library yutu2 version 1 stored" >&2
JOB="$(jq -cn --slurpfile s "$DATA/scenario.json" \
  '{library: {name: "yutu2", version: "1"}, name: "ce4", scenario: $s[0],
    limits: {timeout_seconds: 60, first_only: true}}' | { read -r body; call POST /api/v1/jobs "$body"; } | jq -r .id)"
echo "job $JOB" >&2
SESSION="$(call POST "/api/v1/jobs/$JOB/sessions" '{}' | jq -r .id)"
echo "session $SESSION" >&2

# Stage 1, operation planning: review each operation and choose its option explicitly (the
# library's default unless the job already chose one).
s="$(wait_operator)"
[[ "$(jq -r .stage <<<"$s")" == operation_planning ]] || { echo "expected stage 1: $s" >&2; exit 1; }
n_ops="$(jq '.state.operations.operations | length' <<<"$s")"
for ((i = 0; i < n_ops; i++)); do
  op="$(jq -r ".state.operations.operations[$i].operation" <<<"$s")"
  option="$(jq -r ".state.operations.operations[$i].option" <<<"$s")"
  options="$(jq -r --arg op "$op" '[.operations[] | select(.name == $op) | .options[].name] | join("|")' <<<"$LIB")"
  echo "  operation $((i + 1)) $op: option $option (of $options)" >&2
  act "$(jq -cn --argjson i "$i" --arg o "$option" '{type: "choose_option", operation: $i, option: $o}')" >/dev/null
done
act '{"type": "advance"}' >/dev/null

# Stage 2, coarse behaviors: review the sequence, set the first perception's trial shots.
s="$(wait_operator)"
[[ "$(jq -r .stage <<<"$s")" == coarse_behaviors ]] || { echo "expected stage 2: $s" >&2; exit 1; }
jq -r '.state.behaviors.behaviors[] | "  \(.id) \(.behavior) (\(.operation)/\(.option)) \(.params | tostring)"' <<<"$s" >&2
perceive="$(jq -r '[.state.behaviors.behaviors[] | select(.branches.trial_shots != null)][0].id // empty' <<<"$s")"
if [[ -n "$perceive" ]]; then
  act "$(jq -cn --arg b "$perceive" '{type: "set_branch", behavior: $b, name: "trial_shots", value: 1}')" >/dev/null
  echo "  $perceive: trial_shots = 1" >&2
fi
act '{"type": "advance"}' >/dev/null

# Stages 3-7 run on the server; when it waits for revision, read the report and accept.
while :; do
  s="$(wait_operator)"
  stage="$(jq -r .stage <<<"$s")"
  echo "stage $stage (revision $(jq -r .revision <<<"$s"), iteration $(jq -r .iteration <<<"$s"))" >&2
  case "$stage" in
    accepted) break ;;
    awaiting_revision)
      N="$(call GET "/api/v1/sessions/$SESSION/iterations" | jq -r '.items[-1].number // empty')"
      if [[ -z "$N" ]]; then echo "waiting for revision with no iteration: $(jq -c .last_error <<<"$s")" >&2; exit 1; fi
      call GET "/api/v1/sessions/$SESSION/iterations/$N/report" \
        | jq -r '"  report of iteration '"$N"': consistent=\(.consistent)"' >&2
      act '{"type": "accept"}' >/dev/null ;;
    *) echo "session ended in stage $stage: $(jq -c .last_error <<<"$s")" >&2; exit 1 ;;
  esac
done

N="$(call GET "/api/v1/sessions/$SESSION/iterations" | jq -r '.items[-1].number')"
call GET "/api/v1/sessions/$SESSION/iterations/$N/report" \
  | jq -r '"consistency report of iteration '"$N"': consistent=\(.consistent), \(.items | length) findings"' >&2
echo "accepted at revision $(jq -r .revision <<<"$s")" >&2

# sha256 FILE: the SHA-256 of a file's bytes, lower-case hex.
sha256() { if command -v sha256sum >/dev/null; then sha256sum "$1" | cut -d' ' -f1; else shasum -a 256 "$1" | cut -d' ' -f1; fi; }

# fetch_csv FILE: saves the served commands.csv; prints the X-Plan-Sha256 header, checked
# against the bytes.
fetch_csv() {
  local headers header
  headers="$(mktemp)"
  curl -sS -f "${AUTH[@]}" -D "$headers" -o "$1" "$BASE/api/v1/sessions/$SESSION/commands.csv"
  header="$(tr -d '\r' <"$headers" | awk -F': ' 'tolower($1) == "x-plan-sha256" {print $2}')"
  rm -f "$headers"
  [[ "$header" == "$(sha256 "$1")" ]] || { echo "X-Plan-Sha256 $header is not the hash of the bytes" >&2; return 1; }
  echo "$header"
}

# Sign-off: the flight director signs the command sequence as served, by its hash.
CSV="$(mktemp)"
trap 'rm -f "$CSV"' EXIT
HASH="$(fetch_csv "$CSV")"

# The uplink: the packages the commands are sent in, each inside its window, and their
# hashes; every command of commands.csv is in exactly one package.
UPLINK="$(call GET "/api/v1/sessions/$SESSION/uplink")"
jq -r '"uplink: \(.packages | length) packages, \([.packages[].bytes] | add) bytes, uplink sha256 \(.uplink_sha256)",
  (.packages[] | "  package \(.package) in window \(.window): \(.uplink_start) - \(.uplink_end), \(.bytes) bytes, commands \(.commands[0])-\(.commands[-1]) (\(.commands | length)), sha256 \(.sha256)"),
  (.windows[] | "  window \(.window): \(.used_bytes) of \(.capacity_bytes) bytes")' <<<"$UPLINK" >&2
(( $(jq '.packages | length' <<<"$UPLINK") > 0 )) || { echo "no uplink packages" >&2; exit 1; }
[[ "$(jq -r .commands_sha256 <<<"$UPLINK")" == "$HASH" ]] || { echo "the uplink is of other commands" >&2; exit 1; }
rows="$(($(wc -l <"$CSV") - 1))"
[[ "$(jq '[.packages[].commands[]] | sort == ([range(1; '"$rows"' + 1)])' <<<"$UPLINK")" == true ]] \
  || { echo "the packages do not hold each of the $rows commands once" >&2; exit 1; }
call GET "/api/v1/sessions/$SESSION/uplink/1/seq.json" \
  | jq -r '"  package 1 as SeqJSON: \(.id), \(.steps | length) steps, first \(.steps[0].stem) at \(.steps[0].time.tag)"' >&2
rev="$(call GET "/api/v1/sessions/$SESSION" | jq -r .revision)"
signed="$(call POST "/api/v1/sessions/$SESSION/signoff" \
  "$(jq -cn --argjson r "$rev" --arg by "${CE4_SIGNER:-flight director}" '{revision: $r, by: $by}')")"
[[ "$(jq -r .sha256 <<<"$signed")" == "$HASH" ]] || { echo "signed another hash: $signed" >&2; exit 1; }
[[ "$(jq -r .uplink_sha256 <<<"$signed")" == "$(jq -r .uplink_sha256 <<<"$UPLINK")" ]] \
  || { echo "the sign-off shows another uplink: $signed" >&2; exit 1; }
echo "signed off by $(jq -r .by <<<"$signed") at $(jq -r .signed_at <<<"$signed"): iteration $(jq -r .iteration <<<"$signed"), sha256 $HASH, uplink sha256 $(jq -r .uplink_sha256 <<<"$signed")" >&2
[[ "$(call GET "/api/v1/sessions/$SESSION/commands" | jq -r .signed)" == true ]] || { echo "not signed" >&2; exit 1; }

# Telemetry: the rover reports at the end of b04 with 50 % charge at S2 (the plan predicts
# about 75 %): beyond the library's tolerance, so the rest is planned again from there.
N="$(call GET "/api/v1/sessions/$SESSION" | jq -r .iteration)"
AT="$(call GET "/api/v1/sessions/$SESSION/iterations/$N/timeline" | jq -r '.behaviors[] | select(.id == "b04") | .end')"
rev="$(call GET "/api/v1/sessions/$SESSION" | jq -r .revision)"
rec="$(call POST "/api/v1/sessions/$SESSION/telemetry" \
  "$(jq -cn --argjson r "$rev" --arg at "$AT" \
      '{revision: $r, at: $at, completed: ["b01", "b02", "b03", "b04"], energy: 50, position: "S2"}')")"
jq -r '.reconciliation | "telemetry at \(.at): replanned=\(.replanned)", (.findings[] | "  \(.item) \(.field): \(.message)")' <<<"$rec" >&2
[[ "$(jq -r .reconciliation.replanned <<<"$rec")" == true ]] || { echo "expected a new round" >&2; exit 1; }

# The round from the report: when window 0 cannot hold the longer charge, the session waits
# for revision; take the quicker option for the perception at S3 (operation 6, not done).
while :; do
  s="$(wait_operator)"
  stage="$(jq -r .stage <<<"$s")"
  echo "stage $stage (revision $(jq -r .revision <<<"$s"), iteration $(jq -r .iteration <<<"$s"))" >&2
  case "$stage" in
    accepted) break ;;
    awaiting_revision)
      jq -r '.state.infeasibility.reasons[]? | "  \(.message) (suggestion: \(.suggestion))"' <<<"$s" >&2
      act '{"type": "revise", "to": "operation_planning"}' >/dev/null
      act '{"type": "choose_option", "operation": 5, "option": "quick"}' >/dev/null
      echo "  operation 6: option quick" >&2
      act '{"type": "advance"}' >/dev/null ;;
    operation_planning | coarse_behaviors) act '{"type": "advance"}' >/dev/null ;;
    *) echo "session ended in stage $stage: $(jq -c .last_error <<<"$s")" >&2; exit 1 ;;
  esac
done
NEW_HASH="$(fetch_csv "$CSV")"
[[ "$NEW_HASH" != "$HASH" ]] || { echo "the new plan has the old hash" >&2; exit 1; }
[[ "$(call GET "/api/v1/sessions/$SESSION/commands" | jq -r .signed)" == false ]] || { echo "the new plan inherited the sign-off" >&2; exit 1; }
echo "new plan from the report: sha256 $NEW_HASH, unsigned (the old sign-off of $HASH stays in the history)" >&2
call GET "/api/v1/sessions/$SESSION/reconciliation" | jq -r '"latest reconciliation: at \(.at), replanned=\(.replanned), iteration \(.iteration) -> \(.new_iteration)"' >&2
cat "$CSV"
echo "$SESSION"
