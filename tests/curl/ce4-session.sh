#!/usr/bin/env bash
# Walks the CE-4 (Yutu-2) session against a running hpom server as an operator would:
# stores the library (version 1) and a job from tests/scenarios/ce4-yutu2/, starts a session,
# at stage 1 reviews every operation and chooses its option, at stage 2 reviews the coarse
# behavior sequence and sets the trial shots of the first perception, advances, follows the
# automatic stages, reads the consistency report of the last iteration, accepts when the
# session waits for revision, and prints the accepted command sequence (CSV) on stdout.
# The session id is the last line of stdout. Progress goes to stderr. Exits non-zero on any
# failure (an HTTP status >= 400, a session that fails, or no end within CE4_TIMEOUT seconds).
#
# Usage: tests/curl/ce4-session.sh BASE_URL      (e.g. http://127.0.0.1:8080)
# Needs curl and jq. HPOM_API_KEY sends a bearer key (operator or admin role: the script
# stores a library, so admin); CE4_TIMEOUT is the seconds to wait (default 300).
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
csv="$(call GET "/api/v1/sessions/$SESSION/commands.csv")"
printf '%s\n' "$csv"
echo "$SESSION"
