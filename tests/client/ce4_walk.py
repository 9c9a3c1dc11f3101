"""Walks the CE-4 (Yutu-2) session with a client generated from the served OpenAPI document.

Usage: python ce4_walk.py BASE_URL API_KEY   (the package `hpom_client` on PYTHONPATH)

`hpom_client` is what openapi-python-client generates from `BASE_URL/api/v1/openapi.json`
with tests/client/openapi-python-client.yaml; nothing else talks to the server. The walk is
the one of tests/curl/ce4-session.sh up to acceptance: store the library (version 1) and a
job of tests/scenarios/ce4-yutu2/, start a session, at stage 1 choose each operation's option
explicitly, at stage 2 set the first perception's trial shots, advance, follow the automatic
stages, read the last iteration's report when the session waits for revision and accept;
then read the last report and the accepted command sequence. Every request and response goes through the
generated models (built from them, parsed into them); the script fails on any status that is
not the documented success, on a response that does not parse into its model, and when the
session does not end within CE4_TIMEOUT seconds (default 240). Progress goes to stderr; the
last line of stdout is the session id.
"""

import json
import os
import sys
import time
from http import HTTPStatus
from pathlib import Path

from hpom_client import AuthenticatedClient
from hpom_client.api.jobs import create_job
from hpom_client.api.libraries import create_library
from hpom_client.api.sessions import (
    create_job_session,
    get_artifact,
    get_commands,
    get_session,
    list_iterations,
    session_action,
)
from hpom_client.models import (
    ActionAccept,
    ActionAcceptType,
    ActionChooseOption,
    ActionChooseOptionType,
    ActionProceed,
    ActionProceedType,
    ActionRequest,
    ActionSetBranch,
    ActionSetBranchType,
    CommandSequence,
    GetArtifactArtifact,
    GetArtifactResponse200,
    HPOMDomainLibrary,
    IterationList,
    JobView,
    LibraryRef,
    LibraryView,
    NewJobRequest,
    PlanLimits,
    Scenario,
    SessionView,
)

DATA = Path(__file__).resolve().parent.parent / "scenarios" / "ce4-yutu2"
TIMEOUT = float(os.environ.get("CE4_TIMEOUT", "240"))


def log(*parts):
    print(*parts, file=sys.stderr, flush=True)


def ok(response, status, model):
    """The parsed body of a response that has `status` and parses into `model`."""
    if response.status_code != status or not isinstance(response.parsed, model):
        raise SystemExit(
            f"expected {status.value} {model.__name__}, got {response.status_code.value}: "
            f"{response.content.decode(errors='replace')}"
        )
    return response.parsed


def session(client, sid):
    return ok(get_session.sync_detailed(sid, client=client), HTTPStatus.OK, SessionView)


def act(client, sid, event):
    """An action at the session's current revision."""
    revision = session(client, sid).revision
    body = ActionRequest(revision=revision, event=event)
    return ok(
        session_action.sync_detailed(sid, client=client, body=body),
        HTTPStatus.OK,
        SessionView,
    )


def wait_operator(client, sid, start):
    """Polls until the session waits for the operator or has finished."""
    while True:
        s = session(client, sid)
        if s.status != "running":
            return s
        if time.monotonic() - start > TIMEOUT:
            raise SystemExit(f"session not finished after {TIMEOUT} s")
        time.sleep(0.2)


def proceed():
    return ActionProceed(type_=ActionProceedType.PROCEED)


def store(client):
    """Stores the library and the job; returns the job."""
    document = json.loads((DATA / "library.json").read_text())
    library = HPOMDomainLibrary.from_dict(document)
    if library.to_dict() != document:
        raise SystemExit("the generated library model does not keep the document as it is")
    stored = ok(
        create_library.sync_detailed(client=client, body=library, version="1"),
        HTTPStatus.CREATED,
        LibraryView,
    )
    log(f"library {stored.name} version {stored.version} stored")
    scenario = json.loads((DATA / "scenario.json").read_text())
    request = NewJobRequest(
        library=LibraryRef(name="yutu2", version="1"),
        scenario=Scenario.from_dict(scenario),
        name="ce4",
        limits=PlanLimits(timeout_seconds=60, first_only=True),
    )
    job = ok(create_job.sync_detailed(client=client, body=request), HTTPStatus.CREATED, JobView)
    log(f"job {job.id}")
    return job


def operator_stages(client, sid, start):
    """Stage 1 (each option chosen explicitly) and stage 2 (the first perception's trial
    shots set to 1)."""
    s = wait_operator(client, sid, start)
    if s.stage != "operation_planning":
        raise SystemExit(f"expected stage 1: {s.to_dict()}")
    operations = s.state.to_dict()["operations"]["operations"]
    for i, op in enumerate(operations):
        event = ActionChooseOption(
            operation=i, option=op["option"], type_=ActionChooseOptionType.CHOOSE_OPTION
        )
        act(client, sid, event)
        log(f"  operation {i + 1} {op['operation']}: option {op['option']}")
    act(client, sid, proceed())

    s = wait_operator(client, sid, start)
    if s.stage != "coarse_behaviors":
        raise SystemExit(f"expected stage 2: {s.to_dict()}")
    behaviors = s.state.to_dict()["behaviors"]["behaviors"]
    perceive = next((b["id"] for b in behaviors if "trial_shots" in (b.get("branches") or {})), None)
    if perceive is None:
        raise SystemExit("no behavior with trial_shots at stage 2")
    event = ActionSetBranch(
        behavior=perceive, name="trial_shots", value=1, type_=ActionSetBranchType.SET_BRANCH
    )
    act(client, sid, event)
    log(f"  {perceive}: trial_shots = 1")
    act(client, sid, proceed())


def report(client, sid):
    """Reads the consistency report of the session's last iteration."""
    iterations = ok(list_iterations.sync_detailed(sid, client=client), HTTPStatus.OK, IterationList)
    if not iterations.items:
        raise SystemExit("no iteration to report on")
    n = iterations.items[-1].number
    body = ok(
        get_artifact.sync_detailed(sid, n, GetArtifactArtifact.REPORT, client=client),
        HTTPStatus.OK,
        GetArtifactResponse200,
    ).to_dict()
    log(f"  report of iteration {n}: consistent={str(body['consistent']).lower()}")


def to_acceptance(client, sid, start):
    """Follows the automatic stages; reads the report and accepts when the session waits for
    revision. Returns the accepted session."""
    while True:
        s = wait_operator(client, sid, start)
        log(f"stage {s.stage} (revision {s.revision}, iteration {s.iteration})")
        if s.stage == "accepted":
            return s
        if s.stage != "awaiting_revision":
            raise SystemExit(f"session ended in stage {s.stage}: {s.to_dict()}")
        report(client, sid)
        act(client, sid, ActionAccept(type_=ActionAcceptType.ACCEPT))


def main():
    base, key = sys.argv[1], sys.argv[2]
    client = AuthenticatedClient(base_url=base, token=key, raise_on_unexpected_status=True)
    with client:
        job = store(client)
        s = ok(
            create_job_session.sync_detailed(job.id, client=client),
            HTTPStatus.CREATED,
            SessionView,
        )
        sid = s.id
        log(f"session {sid}")
        start = time.monotonic()
        operator_stages(client, sid, start)
        s = to_acceptance(client, sid, start)
        log(f"accepted at revision {s.revision} after {time.monotonic() - start:.1f} s")
        report(client, sid)
        commands = ok(
            get_commands.sync_detailed(sid, client=client), HTTPStatus.OK, CommandSequence
        )
        if not commands.commands:
            raise SystemExit("the accepted sequence has no commands")
        log(f"commands: {len(commands.commands)}, sha256 {commands.sha256}")
    print(sid)


if __name__ == "__main__":
    main()
