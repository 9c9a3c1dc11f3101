#!/usr/bin/env bash
# Drives the CE-4 (Yutu-2) session against a running hpom server, taking every stage's
# defaults: creates the library (version 1) and a job from tests/scenarios/ce4-yutu2/,
# starts a session, advances through the operator stages, accepts when it waits for
# revision, and prints the accepted command sequence as CSV.
#
# Usage: tests/api/ce4.sh BASE_URL      (e.g. http://127.0.0.1:8080)
# Needs curl, and jq or python3 (CE4_JSON=python3 uses python3 even with jq present). Set
# HPOM_API_KEY to send a bearer key, CE4_TIMEOUT for the seconds to wait. Starts nothing.
set -euo pipefail

BASE="${1:?usage: $0 BASE_URL}"
BASE="${BASE%/}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
DATA="$HERE/tests/scenarios/ce4-yutu2"
TIMEOUT="${CE4_TIMEOUT:-300}"

AUTH=()
if [[ -n "${HPOM_API_KEY:-}" ]]; then AUTH=(-H "Authorization: Bearer $HPOM_API_KEY"); fi

# get FIELD < JSON: one top-level (or dotted) field as text.
if [[ "${CE4_JSON:-}" != python3 ]] && command -v jq >/dev/null 2>&1; then
  get() { jq -r ".$1 | if . == null then \"\" else . end"; }
  last_number() { jq -r '.items[-1].number // empty'; }
  job_body() { jq -n --slurpfile s "$DATA/scenario.json" \
    '{library: {name: "yutu2", version: "1"}, name: "ce4", scenario: $s[0],
      limits: {timeout_seconds: 60, first_only: true}}'; }
else
  get() { python3 -c '
import json, sys
v = json.load(sys.stdin)
for k in sys.argv[1].split("."):
    v = v.get(k) if isinstance(v, dict) else None
print("" if v is None else (v if isinstance(v, str) else json.dumps(v)))' "$1"; }
  last_number() { python3 -c '
import json, sys
items = json.load(sys.stdin).get("items") or []
print(items[-1]["number"] if items else "")'; }
  job_body() { python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
print(json.dumps({"library": {"name": "yutu2", "version": "1"}, "name": "ce4", "scenario": s,
                  "limits": {"timeout_seconds": 60, "first_only": True}}))' "$DATA/scenario.json"; }
fi

# call METHOD PATH [BODY]: prints the body; fails on a status >= 400.
call() {
  local method="$1" path="$2" body="${3:-}" out code
  out="$(mktemp)"
  if [[ -n "$body" ]]; then
    code="$(curl -sS -o "$out" -w '%{http_code}' -X "$method" "${AUTH[@]}" \
      -H 'Content-Type: application/json' --data-binary "$body" "$BASE$path")"
  else
    code="$(curl -sS -o "$out" -w '%{http_code}' -X "$method" "${AUTH[@]}" "$BASE$path")"
  fi
  if (( code >= 400 )); then
    echo "$method $path: HTTP $code: $(cat "$out")" >&2
    rm -f "$out"
    return 1
  fi
  cat "$out"
  rm -f "$out"
}

call POST "/api/v1/libraries?version=1" "$(cat "$DATA/library.json")" >/dev/null
echo "library yutu2 version 1 stored" >&2
JOB="$(call POST /api/v1/jobs "$(job_body)" | get id)"
echo "job $JOB" >&2
SESSION="$(call POST "/api/v1/jobs/$JOB/sessions" '{}' | get id)"
echo "session $SESSION" >&2

start=$SECONDS
while :; do
  if (( SECONDS - start > TIMEOUT )); then echo "not finished after ${TIMEOUT}s" >&2; exit 1; fi
  s="$(call GET "/api/v1/sessions/$SESSION")"
  stage="$(get stage <<<"$s")"; status="$(get status <<<"$s")"; rev="$(get revision <<<"$s")"
  case "$status" in
    finished) break ;;
    running) sleep 0.2 ;;
    *)
      if [[ "$stage" == awaiting_revision ]]; then action=accept; else action=advance; fi
      echo "stage $stage (revision $rev): $action" >&2
      call POST "/api/v1/sessions/$SESSION/actions" \
        "{\"revision\": $rev, \"event\": {\"type\": \"$action\"}}" >/dev/null ;;
  esac
done
if [[ "$stage" != accepted ]]; then
  echo "session ended in stage $stage: $(get last_error <<<"$s")" >&2
  exit 1
fi
echo "accepted at revision $rev" >&2
N="$(call GET "/api/v1/sessions/$SESSION/iterations" | last_number)"
consistent="$(call GET "/api/v1/sessions/$SESSION/iterations/$N/report" | get consistent)"
echo "iteration $N: consistency report says consistent=$consistent" >&2
call GET "/api/v1/sessions/$SESSION/commands.csv"
