openapi: 3.1.0
info:
  title: hpom
  description: 'Planning service for teleoperated planetary rovers. Every error has the body {code, message, details}. Authentication: `Authorization: Bearer KEY` with a key of role viewer (read, validate), operator (plan, jobs) or admin (libraries); a server without configured keys accepts every request and listens on loopback only.'
  license:
    name: Apache-2.0
  version: 0.1.0
paths:
  /api/v1/jobs:
    get:
      tags:
      - jobs
      summary: Lists jobs, newest first.
      operationId: list_jobs
      parameters:
      - name: limit
        in: query
        description: At most this many items (1 to 200, default 50).
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: before
        in: query
        description: 'The `next` cursor of the previous page: only items older than it.'
        required: false
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: A page of jobs
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '400':
          description: Bad query (code invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - jobs
      summary: Creates a job.
      operationId: create_job
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NewJobRequest'
        required: true
      responses:
        '201':
          description: Created
          headers:
            location:
              schema:
                type: string
              description: The job's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobView'
        '400':
          description: Malformed JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong fields or types (invalid_body), limits out of range (invalid_limits), no such library (unknown_library), a scenario the HPOM core refuses (invalid_scenario, every fault's JSON pointer in details.errors)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/jobs/{id}:
    get:
      tags:
      - jobs
      summary: One job.
      operationId: get_job
      parameters:
      - name: id
        in: path
        description: The job's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobView'
        '400':
          description: Not a UUID (code invalid_id)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/jobs/{id}/sessions:
    get:
      tags:
      - sessions
      summary: Lists the sessions of a job, newest first.
      operationId: list_job_sessions
      parameters:
      - name: id
        in: path
        description: The job's id
        required: true
        schema:
          type: string
          format: uuid
      - name: limit
        in: query
        description: At most this many items (1 to 200, default 50).
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: before
        in: query
        description: 'The `next` cursor of the previous page: only items older than it.'
        required: false
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: A page of the job's sessions
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionList'
        '400':
          description: Not a UUID (code invalid_id), or a bad query (invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - sessions
      summary: Starts a session for a job, at stage 1 (operation planning, waiting for the operator).
      operationId: create_job_session
      parameters:
      - name: id
        in: path
        description: The job's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '201':
          description: Created
          headers:
            location:
              schema:
                type: string
              description: The session's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
        '400':
          description: Not a UUID (code invalid_id)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Stage 1 refuses the scenario (code invalid_scenario)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/libraries:
    get:
      tags:
      - libraries
      summary: Lists library versions, newest first.
      operationId: list_libraries
      parameters:
      - name: name
        in: query
        description: Only versions of the library of this name.
        required: false
        schema:
          type: string
      - name: limit
        in: query
        description: At most this many items (1 to 200, default 50).
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: before
        in: query
        description: The `next` cursor of the previous page.
        required: false
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: A page of versions
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryList'
        '400':
          description: Bad query (code invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - libraries
      summary: |-
        Stores a library version. The same name, version and document again is a no-op (200);
        the same name and version with another document is refused (409): versions are immutable.
      operationId: create_library
      parameters:
      - name: version
        in: query
        description: |-
          The version to store the document under (1 to 100 characters; default `1`). The
          document's own `version` is its format version, so the stored version is named here.
        required: false
        schema:
          type: string
      requestBody:
        description: An HPOM domain library (format hpom-library)
        content:
          application/json:
            schema:
              type: object
        required: true
      responses:
        '200':
          description: This exact version was already stored
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryView'
        '201':
          description: Stored
          headers:
            location:
              schema:
                type: string
              description: The new version's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryView'
        '400':
          description: Malformed JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: The version exists with another document (code library_version_exists)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Not a valid library (code invalid_library, every fault's JSON pointer in details.errors)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/libraries/{id}:
    get:
      tags:
      - libraries
      summary: One library version, with its document.
      operationId: get_library
      parameters:
      - name: id
        in: path
        description: The version's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The version
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryView'
        '400':
          description: Not a UUID (code invalid_id)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such version
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/plan:
    get:
      tags:
      - planning
      summary: Lists planning runs, newest first.
      operationId: list_planning_runs
      parameters:
      - name: limit
        in: query
        description: At most this many items (1 to 200, default 50).
        required: false
        schema:
          type: integer
          format: int32
          minimum: 0
      - name: before
        in: query
        description: 'The `next` cursor of the previous page: only items older than it.'
        required: false
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: A page of runs
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunList'
        '400':
          description: Bad query (code invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - planning
      summary: |-
        Queues a planning run. The domain and problem are parsed and checked first: faults are a
        422 `invalid_pddl` whose `details.diagnostics` give file, line, column and message.
      operationId: create_planning_run
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PlanRequest'
        required: true
      responses:
        '202':
          description: Queued
          headers:
            location:
              schema:
                type: string
              description: The run's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
        '400':
          description: Malformed JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Bad PDDL (invalid_pddl), wrong fields (invalid_body) or limits (invalid_limits)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: The queue is full (queue_full)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/plan/{id}:
    get:
      tags:
      - planning
      summary: 'One planning run: status, progress, result.'
      operationId: get_planning_run
      parameters:
      - name: id
        in: path
        description: The run's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The run
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
        '400':
          description: Not a UUID (code invalid_id)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such run
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    delete:
      tags:
      - planning
      summary: |-
        Cancels a planning run. A queued run is cancelled at once (200, status `cancelled`); a
        running one stops within moments (202, `cancel_requested`; watch its status or events).
      operationId: cancel_planning_run
      parameters:
      - name: id
        in: path
        description: The run's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: Cancelled (it was queued)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
        '202':
          description: Cancellation requested (it is running)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
        '400':
          description: Not a UUID (code invalid_id)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such run
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Already finished (code run_finished)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/plan/{id}/events:
    get:
      tags:
      - planning
      summary: |-
        The run's events as server-sent events: `status` (`{"status": ...}` at every change),
        `progress` (about once a second while solving), `plan_found` (each improved plan), and
        `cancel_requested`. Each event's id is its number; reconnect with `Last-Event-ID` to
        resume. The stream ends after the run's final status.
      operationId: planning_run_events
      parameters:
      - name: id
        in: path
        description: The run's id
        required: true
        schema:
          type: string
          format: uuid
      - name: last-event-id
        in: header
        description: Resume after this event
        required: false
        schema:
          type:
          - integer
          - 'null'
          format: int64
      - name: after
        in: query
        description: Start after this event number (the `Last-Event-ID` header, if sent, wins).
        required: false
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: An event stream
          content:
            text/event-stream:
              schema:
                type: string
        '400':
          description: Bad id or Last-Event-ID
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such run
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions:
    post:
      tags:
      - sessions
      summary: Starts a session for the job named in the body.
      operationId: create_session
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NewSessionRequest'
        required: true
      responses:
        '201':
          description: Created
          headers:
            location:
              schema:
                type: string
              description: The session's URL
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
        '400':
          description: Malformed JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such job
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong fields (invalid_body) or a scenario stage 1 refuses (invalid_scenario)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}:
    get:
      tags:
      - sessions
      summary: 'One session: stage, status, revision, iteration, what it waits for, last error.'
      operationId: get_session
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: view
        in: query
        description: |-
          `summary` (default: the operator's view of the state) or `full` (the whole machine
          state, with the plans and the iteration history).
        required: false
        schema:
          type: string
      responses:
        '200':
          description: The session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
        '400':
          description: Not a UUID (code invalid_id), or an unknown view (invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/actions:
    post:
      tags:
      - sessions
      summary: |-
        An operator action. The transition and its outputs are committed in one transaction,
        only if the session is still at `revision`.
      operationId: session_action
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ActionRequest'
        required: true
      responses:
        '200':
          description: Applied; the session after it
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
        '400':
          description: Malformed JSON or not a UUID
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: A stale revision (code stale_revision, details.current), or an action the stage does not allow (code not_allowed_in_<stage>, details.stage and reason)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong fields or types (invalid_body)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/commands:
    get:
      tags:
      - sessions
      summary: The accepted command sequence as JSON.
      operationId: get_commands
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The time-tagged commands still to uplink, with their hash and sign-off
          headers:
            x-plan-sha256:
              schema:
                type: string
              description: SHA-256 of the commands.csv bytes of this sequence
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CommandSequence'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Not accepted (code not_accepted)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/commands.csv:
    get:
      tags:
      - sessions
      summary: |-
        The accepted command sequence as CSV: `seq,start,end,behavior_id,name,params` (params
        as JSON); the bytes a sign-off hashes.
      operationId: get_commands_csv
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: CSV with a header row
          headers:
            x-plan-sha256:
              schema:
                type: string
              description: SHA-256 of these bytes
          content:
            text/csv:
              schema:
                type: string
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Not accepted (code not_accepted)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/compare:
    get:
      tags:
      - sessions
      summary: The newest comparison stored with the session.
      operationId: get_comparison
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The newest comparison
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CompareResponse'
        '400':
          description: Not a UUID (code invalid_id)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session, or none compared yet
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
    post:
      tags:
      - sessions
      summary: |-
        Compares every option of the session's operations (stage 1, or awaiting revision): one
        row per (operation, option), each the whole loop run as `hpom run` runs it. The rows are
        stored with the session.
      operationId: compare_options
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CompareRequest'
        required: true
      responses:
        '200':
          description: The rows, stored with the session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CompareResponse'
        '400':
          description: Malformed JSON or not a UUID
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: A stale revision (code stale_revision, details.current), or a stage that is not operation_planning or awaiting_revision, or a stage running (code compare_not_allowed, details.stage)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong fields or types (invalid_body), or operations stage 1 refuses (invalid_operations)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/events:
    get:
      tags:
      - sessions
      summary: |-
        The session's events as server-sent events: `stage` (every transition), `planner_progress`,
        `report_ready`. Resumable with `Last-Event-ID`.
      operationId: session_events
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: after
        in: query
        description: Resume after this event number (the `Last-Event-ID` header wins).
        required: false
        schema:
          type: integer
          format: int64
      - name: last-event-id
        in: header
        description: Resume after this event
        required: false
        schema:
          type:
          - integer
          - 'null'
          format: int64
      responses:
        '200':
          description: text/event-stream
          content:
            text/event-stream:
              schema:
                type: string
        '400':
          description: Bad Last-Event-ID
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/iterations:
    get:
      tags:
      - sessions
      summary: The iterations of a session.
      operationId: list_iterations
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The iterations, in order
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/IterationList'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/iterations/{n}:
    get:
      tags:
      - sessions
      summary: One iteration and its artifacts.
      operationId: get_iteration
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: n
        in: path
        description: The iteration, from 1
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The iteration
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/IterationView'
        '404':
          description: No such session or iteration
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/iterations/{n}/diff:
    get:
      tags:
      - sessions
      summary: |-
        What changed between iteration `against` (default `n - 1`) and iteration `n`: behaviors
        added or removed, start, duration and energy shifts of the fine plan, what the later
        iteration was planned with (fed-back values, pins), the report's verdict — each with its
        cause.
      operationId: get_iteration_diff
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: n
        in: path
        description: The later iteration, from 1
        required: true
        schema:
          type: integer
          format: int64
      - name: against
        in: query
        description: The earlier iteration to compare with (from 1; default `n - 1`).
        required: false
        schema:
          type: integer
          format: int64
          minimum: 1
      responses:
        '200':
          description: The changes
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DiffView'
        '400':
          description: Bad id or query (codes invalid_id, invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session or iteration
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: '`against` is not an earlier iteration (code invalid_against)'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/iterations/{n}/margins:
    get:
      tags:
      - sessions
      summary: |-
        The Monte-Carlo margins of the iteration's fine plan executed as scheduled: per behavior
        the probability of missing its window and of hitting the energy floor and its slack's
        percentiles, and `p_success`, the probability that none of this happens anywhere. Each
        instruction's duration and energy vary around their computed values by the library's
        spreads (`uncertainty`, default from `tolerances`) times `spread`; deterministic for one
        `seed`; `spread=0` gives `p_success` 1 for an accepted plan. 404 when the iteration has no
        fine plan.
      operationId: get_margins
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: n
        in: path
        description: The iteration, from 1
        required: true
        schema:
          type: integer
          format: int64
      - name: samples
        in: query
        description: Number of samples, 1 to 100000 (default 10000).
        required: false
        schema:
          type: integer
          format: int32
          maximum: 100000
          minimum: 1
      - name: seed
        in: query
        description: 'Seed of the PRNG (ChaCha8), default 1: one seed gives one result.'
        required: false
        schema:
          type: integer
          format: int64
          minimum: 0
      - name: spread
        in: query
        description: 'Scales every instruction''s spread, 0 to 10 (default 1; 0: none).'
        required: false
        schema:
          type: number
          format: double
          maximum: 10
          minimum: 0
      responses:
        '200':
          description: The fine plan's margins
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MarginsBody'
        '404':
          description: No such session or iteration, or the iteration has no fine plan
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: A parameter out of range
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/iterations/{n}/timeline:
    get:
      tags:
      - sessions
      summary: |-
        One iteration's plan in time: the job's communication windows (0-based `index`), the fine
        plan's behaviors — each with exactly the fields of `hpom run --format json` plus
        `instructions` and, when the iteration has a coarse plan, `coarse: {start, end}` — the
        charge over time (`energy`), the `floor` and each behavior's `thresholds`. All times ISO 8601
        UTC with milliseconds.
      operationId: get_timeline
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: n
        in: path
        description: The iteration, from 1
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The iteration's plan in time
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Timeline'
        '404':
          description: No such session or iteration
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/iterations/{n}/{artifact}:
    get:
      tags:
      - sessions
      summary: |-
        One artifact of an iteration: `coarse_plan`, `planner_output`, `fine_plan`, `report`
        (JSON), `domain.pddl`, `problem.pddl` (text; `?form=extended` for the extended form, also
        `domain.extended.pddl`, `problem.extended.pddl`).
      operationId: get_artifact
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      - name: n
        in: path
        description: The iteration, from 1
        required: true
        schema:
          type: integer
          format: int64
      - name: artifact
        in: path
        description: The artifact's name
        required: true
        schema:
          type: string
      - name: form
        in: query
        description: 'For `domain.pddl` and `problem.pddl`: `standard` (default) or `extended`.'
        required: false
        schema:
          type: string
      responses:
        '200':
          description: The artifact (JSON, or text/plain for PDDL)
          content:
            application/json:
              schema:
                type: object
        '400':
          description: Bad form (code invalid_query)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session, iteration, artifact, or not made yet
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/reconciliation:
    get:
      tags:
      - sessions
      summary: |-
        The latest telemetry reconciliation of a session (earlier ones stay in the session's
        history, `GET /api/v1/sessions/{id}?view=full`, `reconciliations`).
      operationId: get_reconciliation
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      responses:
        '200':
          description: The latest reconciliation
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReconciliationView'
        '404':
          description: No such session, or no telemetry yet
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/signoff:
    post:
      tags:
      - sessions
      summary: |-
        Signs the accepted command sequence off: records the SHA-256 of the exact bytes
        `commands.csv` serves for the current iteration, who signed and when. Any later plan
        (a revision, a round from telemetry) is unsigned until signed again.
      operationId: sign_off
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SignoffRequest'
        required: true
      responses:
        '201':
          description: Signed
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SignoffView'
        '400':
          description: Malformed JSON or not a UUID
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The key's role is below operator
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: A stale revision (stale_revision), or not accepted (not_allowed_in_<stage>)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong fields (invalid_body), an empty or too long name (invalid_signoff, /by)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/sessions/{id}/telemetry:
    post:
      tags:
      - sessions
      summary: |-
        Takes a telemetry report of an accepted (or signed) session: reconciles it with the fine
        plan and, when anything is beyond the library's tolerances, starts a new planning round
        from the reported state (the completed behaviors are history; stages 4–7 run in the
        session's workers, ending accepted or awaiting revision). A report that does not fit
        (an unknown behavior, a time before the session's start, a list out of plan order, ...)
        changes nothing: 422 naming the field.
      operationId: post_telemetry
      parameters:
      - name: id
        in: path
        description: The session's id
        required: true
        schema:
          type: string
          format: uuid
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/TelemetryRequest'
        required: true
      responses:
        '202':
          description: Reconciled; a new round runs when `reconciliation.replanned`
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TelemetryAccepted'
        '400':
          description: Malformed JSON or not a UUID
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '403':
          description: The key's role is below operator
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such session
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: A stale revision (stale_revision), or not accepted (not_allowed_in_<stage>)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong fields (invalid_body), or a report that does not fit the plan (invalid_telemetry; details.errors[0].path names the field)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /api/v1/validate:
    post:
      tags:
      - planning
      summary: |-
        Validates a plan with VAL's semantics (`Validate -t 0.001` by default). An invalid plan is
        a 200 with `valid: false` and the first failure; PDDL or plan text that does not parse or
        check is a 422 `invalid_pddl` with file, line and column.
      operationId: validate_plan
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ValidateRequest'
        required: true
      responses:
        '200':
          description: The verdict
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidateResponse'
        '400':
          description: Malformed JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body over the limit
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Bad PDDL or plan text (invalid_pddl), wrong fields (invalid_body), bad tolerance (invalid_tolerance)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
  /healthz:
    get:
      tags:
      - health
      summary: 'Liveness: the process answers.'
      operationId: healthz
      responses:
        '200':
          description: The server is alive
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /readyz:
    get:
      tags:
      - health
      summary: 'Readiness: the database answers.'
      operationId: readyz
      responses:
        '200':
          description: Ready to serve
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: The database does not answer
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
components:
  schemas:
    Action:
      oneOf:
      - type: object
        description: Take the stage's state and go on (stage 1 or 2); also `advance`.
        required:
        - type
        properties:
          type:
            type: string
            enum:
            - proceed
      - type: object
        description: 'Stage 1: choose the option of the operation at index `operation`.'
        required:
        - operation
        - option
        - type
        properties:
          operation:
            type: integer
            description: 0-based index in the operation plan.
            minimum: 0
          option:
            type: string
            description: The option's name.
          type:
            type: string
            enum:
            - choose_option
      - type: object
        description: 'Stage 1: set a parameter of an operation.'
        required:
        - operation
        - name
        - value
        - type
        properties:
          name:
            type: string
            description: The parameter.
          operation:
            type: integer
            description: 0-based index in the operation plan.
            minimum: 0
          type:
            type: string
            enum:
            - set_parameter
          value:
            type: object
            description: Its value.
      - type: object
        description: |-
          Stage 1: replace the list of operations (add, remove, reorder), each
          `{operation, option?, params?}` as in a scenario.
        required:
        - operations
        - type
        properties:
          operations:
            type: array
            items:
              type: object
            description: The new list, in logical order.
          type:
            type: string
            enum:
            - set_operations
      - type: object
        description: 'Stage 2: a new order of the behaviors (every id once).'
        required:
        - order
        - type
        properties:
          order:
            type: array
            items:
              type: string
            description: Behavior instance ids.
          type:
            type: string
            enum:
            - reorder
      - type: object
        description: 'Stage 2: set a parameter of one behavior instance.'
        required:
        - behavior
        - name
        - value
        - type
        properties:
          behavior:
            type: string
            description: The behavior instance's id (`b01`, ...).
          name:
            type: string
            description: The parameter.
          type:
            type: string
            enum:
            - set_behavior_parameter
          value:
            type: object
            description: Its value.
      - type: object
        description: |-
          Stage 2: set a branch point of one behavior's instruction sequence (a repeat count,
          an optional part on or off, a choice's variant).
        required:
        - behavior
        - name
        - value
        - type
        properties:
          behavior:
            type: string
            description: The behavior instance's id.
          name:
            type: string
            description: The branch point.
          type:
            type: string
            enum:
            - set_branch
          value:
            type: object
            description: Its setting.
      - type: object
        description: 'From awaiting_revision: back to `operation_planning` or `coarse_behaviors`.'
        required:
        - to
        - type
        properties:
          to:
            type: string
            description: The stage to go back to.
          type:
            type: string
            enum:
            - revise
      - type: object
        description: 'From awaiting_revision: take the fine plan as it is.'
        required:
        - type
        properties:
          type:
            type: string
            enum:
            - accept
      - type: object
        description: Stop the session.
        required:
        - type
        properties:
          type:
            type: string
            enum:
            - cancel
      description: An operator action, mapped to the HPOM machine's event.
    ActionRequest:
      type: object
      description: An operator action with the revision it was based on.
      required:
      - revision
      - event
      properties:
        event:
          $ref: '#/components/schemas/Action'
          description: What to do.
        revision:
          type: integer
          format: int64
          description: The session's revision the operator saw.
      additionalProperties: false
    BehaviorMargins:
      type: object
      description: One behavior's margins.
      required:
      - id
      - behavior
      - p_window_miss
      - p_energy_floor
      properties:
        behavior:
          type: string
          description: Behavior kind.
        id:
          type: string
          description: Instance id (as in the timeline).
        p_energy_floor:
          type: number
          format: double
          description: Probability that the charge falls below the floor during it.
        p_window_miss:
          type: number
          format: double
          description: |-
            Probability that it ends after its window's end (the loss of signal), or, unbound but
            needing the link, does not lie inside one window.
        slack_s:
          oneOf:
          - $ref: '#/components/schemas/SlackQuantiles'
            description: |-
              Seconds to its window's end (bound or link-needing behaviors) or to the next
              behavior's planned start; null when there is neither.
          - type: 'null'
    ChangeView:
      type: object
      description: One change between two iterations.
      required:
      - item
      - field
      - from
      - to
      - cause
      properties:
        cause:
          type: string
          description: Why, in operator terms.
        field:
          type: string
          description: |-
            `behavior`, `start`, `duration`, `energy` (the fine plan), `coarse_behavior`,
            `coarse_duration`, `coarse_energy`, `pinned` (what the later iteration was planned
            with), `findings` (the report) or `fine_plan`.
        from:
          description: The earlier value (`null` when the item is new).
        item:
          type: string
          description: The behavior instance, `plan` or `report`.
        to:
          description: The later value (`null` when the item is gone).
    CoarseSpan:
      type: object
      description: Where the coarse plan had a behavior.
      required:
      - start
      - end
      properties:
        end:
          type: string
          description: End in the coarse plan.
        start:
          type: string
          description: Start in the coarse plan, ISO 8601 UTC with milliseconds.
    Command:
      type: object
      description: One time-tagged command of the accepted sequence.
      required:
      - seq
      - start
      - end
      - behavior_id
      - behavior
      - name
      - params
      properties:
        behavior:
          type: string
          description: That behavior's kind (`enter_ttc`, `perceive`, ...).
        behavior_id:
          type: string
          description: The behavior instance it belongs to.
        end:
          type: string
          description: End.
        name:
          type: string
          description: The instruction.
        params:
          type: object
          description: Its parameters.
        seq:
          type: integer
          description: 1-based position.
          minimum: 0
        start:
          type: string
          description: Start, ISO 8601 UTC.
    CommandSequence:
      type: object
      description: |-
        The accepted command sequence (what is still to uplink: behaviors the rover has done
        are left out), with its hash and sign-off.
      required:
      - session
      - iteration
      - sha256
      - signed
      - commands
      properties:
        commands:
          type: array
          items:
            $ref: '#/components/schemas/Command'
          description: In time order.
        iteration:
          type: integer
          format: int64
          description: The (session-global) iteration whose fine plan it is.
        session:
          type: string
          format: uuid
          description: The session.
        sha256:
          type: string
          description: |-
            SHA-256 (lower-case hex) of the exact bytes `commands.csv` serves for it (also the
            `X-Plan-Sha256` header of both).
        signed:
          type: boolean
          description: |-
            Whether a flight director signed exactly this sequence off (this iteration, this
            hash); a later plan is unsigned until signed again.
        signed_at:
          type:
          - string
          - 'null'
          description: When it was signed (ISO 8601 UTC with milliseconds), when signed.
        signed_by:
          type:
          - string
          - 'null'
          description: Who signed it, when signed.
    CompareRequest:
      type: object
      description: A comparison to run, based on the session's revision the operator saw.
      required:
      - revision
      properties:
        revision:
          type: integer
          format: int64
          description: The session's revision.
      additionalProperties: false
    CompareResponse:
      type: object
      description: 'A comparison: its rows and the session''s revision they were computed at.'
      required:
      - rows
      - revision
      properties:
        revision:
          type: integer
          format: int64
          description: The session's revision (send it with `choose_option`).
        rows:
          type: array
          items:
            $ref: '#/components/schemas/CompareRow'
          description: One per (operation, option), in operation order.
    CompareRow:
      type: object
      description: One (operation, option) of a comparison.
      required:
      - operation
      - name
      - option
      - current
      - best
      - outcome
      - iterations
      properties:
        best:
          type: boolean
          description: Whether it is the operation's best accepted row by makespan.
        current:
          type: boolean
          description: Whether it is the operation's current choice.
        explanation:
          type:
          - string
          - 'null'
          description: Why it is not accepted, in operator terms.
        final_energy:
          type:
          - number
          - 'null'
          format: double
          description: The charge at the end, percent.
        iterations:
          type: integer
          format: int32
          description: Iterations of stages 5–7 run.
          minimum: 0
        link_s:
          type:
          - number
          - 'null'
          format: double
          description: Time the plan uses the link, seconds.
        makespan_s:
          type:
          - number
          - 'null'
          format: double
          description: The last behavior's end minus the scenario's start, seconds.
        min_energy:
          type:
          - number
          - 'null'
          format: double
          description: The lowest charge of the plan, percent.
        name:
          type: string
          description: The operation type.
        operation:
          type: integer
          description: |-
            The operation's index in the operation plan, 1-based (`choose_option` takes it
            0-based).
          minimum: 0
        option:
          type: string
          description: The option.
        outcome:
          type: string
          description: '`accepted`, `awaiting_revision` or `failed`.'
    DiffView:
      type: object
      description: The changes from iteration `from` to iteration `to`.
      required:
      - from
      - to
      - changes
      properties:
        changes:
          type: array
          items:
            $ref: '#/components/schemas/ChangeView'
          description: What changed.
        from:
          type: integer
          format: int32
          description: The earlier iteration.
          minimum: 0
        to:
          type: integer
          format: int32
          description: The later iteration.
          minimum: 0
    EnergyPoint:
      type: object
      description: The battery charge at an instant.
      required:
      - t
      - energy
      properties:
        energy:
          type: number
          format: double
          description: Charge, percent.
        t:
          type: string
          description: ISO 8601 UTC with milliseconds.
    FailureView:
      type: object
      description: Why a plan is not valid.
      required:
      - kind
      - message
      - time
      properties:
        action:
          type:
          - string
          - 'null'
          description: The ground action or timed literal at fault.
        event:
          type:
          - string
          - 'null'
          description: 'Which point of the step: `action`, `start`, `end` or `timed_literal`.'
        kind:
          type: string
          description: |-
            A stable code: `unknown_action`, `bad_arguments`, `missing_duration`,
            `unsatisfied_precondition`, `invariant_violated`, `bad_duration`, `mutex`,
            `goal_not_satisfied`, `undefined_fluent`, `division_by_zero`, `unsupported`.
        message:
          type: string
          description: The whole explanation, as `hpom validate` prints it.
        plan_step:
          type:
          - integer
          - 'null'
          description: The plan step at fault, counted from 1.
          minimum: 0
        time:
          type: number
          format: double
          description: The time of the failing happening.
    FindingView:
      type: object
      description: One comparison of a telemetry report with the fine plan.
      required:
      - item
      - field
      - predicted
      - actual
      - delta
      - tolerance
      - beyond_tolerance
      - message
      properties:
        actual:
          type:
          - object
          - 'null'
          description: 'What the report says (null: not reported done).'
        beyond_tolerance:
          type: boolean
          description: Beyond the tolerance.
        delta:
          type: number
          format: double
          description: 'Actual minus predicted (a position: the distance).'
        field:
          type: string
          description: '`energy` (percent), `position` (metres), `heading` (degrees) or `end` (seconds).'
        item:
          type: string
          description: '`state` (the rover''s state at `at`) or a behavior''s id.'
        message:
          type: string
          description: In operator terms.
        predicted:
          type: object
          description: What the plan predicted (a number, a point, an ISO time).
        tolerance:
          type: number
          format: double
          description: The library's tolerance (`tolerances.telemetry`).
    Health:
      type: object
      description: The answer of `/healthz` and `/readyz`.
      required:
      - status
      - version
      properties:
        queued:
          type:
          - integer
          - 'null'
          description: Planning runs waiting for a solver (readiness only).
          minimum: 0
        running:
          type:
          - integer
          - 'null'
          description: Planning runs being solved (readiness only).
          minimum: 0
        status:
          type: string
          description: '`ok` (alive) or `ready` (the database answers).'
        version:
          type: string
          description: The server's version.
    IterationList:
      type: object
      description: The iterations of a session.
      required:
      - items
      properties:
        items:
          type: array
          items:
            $ref: '#/components/schemas/IterationSummary'
          description: In order.
    IterationSummary:
      type: object
      description: An iteration in a list.
      required:
      - number
      - artifacts
      - created_at
      - updated_at
      properties:
        artifacts:
          type: array
          items:
            type: string
          description: The artifacts stored so far (names as in the artifact URL).
        created_at:
          type: string
          description: When it was created.
        number:
          type: integer
          format: int64
          description: Its number, from 1 (global to the session).
        updated_at:
          type: string
          description: When an artifact was last written.
    IterationView:
      type: object
      description: One iteration with every artifact stored so far.
      required:
      - number
      - coarse_plan
      - planner_output
      - fine_plan
      - report
      - created_at
      - updated_at
      properties:
        coarse_plan:
          type:
          - object
          - 'null'
          description: The coarse plan (stage 4, or fed back).
        created_at:
          type: string
          description: When it was created.
        domain_extended:
          type:
          - string
          - 'null'
          description: Extended domain (`:processes`, procedures by name).
        domain_standard:
          type:
          - string
          - 'null'
          description: Standard PDDL 2.1 domain.
        fine_plan:
          type:
          - object
          - 'null'
          description: The fine plan.
        number:
          type: integer
          format: int64
          description: Its number, from 1.
        planner_output:
          type:
          - object
          - 'null'
          description: 'The planner''s output: plan, makespan, validated.'
        problem_extended:
          type:
          - string
          - 'null'
          description: Extended problem.
        problem_standard:
          type:
          - string
          - 'null'
          description: Standard PDDL 2.1 problem.
        report:
          type:
          - object
          - 'null'
          description: The consistency report.
        updated_at:
          type: string
          description: When an artifact was last written.
    JobLibrary:
      type: object
      description: The library version of a job.
      required:
      - id
      - name
      - version
      properties:
        id:
          type: string
          format: uuid
          description: The version's id.
        name:
          type: string
          description: The library's name.
        version:
          type: string
          description: The version.
    JobList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - type: object
        required:
        - items
        properties:
          items:
            type: array
            items:
              $ref: '#/components/schemas/JobSummaryView'
            description: The jobs.
      description: A page of jobs, newest first.
    JobSummaryView:
      type: object
      description: A job in a list.
      required:
      - id
      - library_id
      - created_at
      properties:
        created_at:
          type: string
          description: When it was created.
        id:
          type: string
          format: uuid
          description: Its id.
        library_id:
          type: string
          format: uuid
          description: The id of its library version.
        name:
          type:
          - string
          - 'null'
          description: A name for people.
    JobView:
      type: object
      description: A stored job.
      required:
      - id
      - library
      - scenario
      - limits
      - created_at
      properties:
        created_at:
          type: string
          description: When it was created.
        id:
          type: string
          format: uuid
          description: Its id.
        library:
          $ref: '#/components/schemas/JobLibrary'
          description: The library version.
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Planner limits.
        name:
          type:
          - string
          - 'null'
          description: A name for people.
        scenario:
          type: object
          description: The scenario as sent.
    LibraryList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - type: object
        required:
        - items
        properties:
          items:
            type: array
            items:
              $ref: '#/components/schemas/LibrarySummaryView'
            description: The versions.
      description: A page of library versions, newest first.
    LibraryRef:
      type: object
      description: Which library version a job uses.
      required:
      - name
      - version
      properties:
        name:
          type: string
          description: The library's name.
        version:
          type: string
          description: The version.
      additionalProperties: false
    LibrarySummaryView:
      type: object
      description: A library version in a list (without its document).
      required:
      - id
      - name
      - version
      - created_at
      properties:
        created_at:
          type: string
          description: When it was stored.
        id:
          type: string
          format: uuid
          description: The id of this version.
        name:
          type: string
          description: The library's name.
        version:
          type: string
          description: The version.
    LibraryView:
      type: object
      description: A stored library version.
      required:
      - id
      - name
      - version
      - created_at
      - body
      properties:
        body:
          type: object
          description: The document as it was sent.
        created_at:
          type: string
          description: When it was stored.
        id:
          type: string
          format: uuid
          description: The id of this version.
        name:
          type: string
          description: The library's name.
        version:
          type: string
          description: The version.
    MarginsBody:
      type: object
      description: The margins of a fine plan (the schema of [`Margins`]).
      required:
      - samples
      - seed
      - spread
      - p_success
      - behaviors
      properties:
        behaviors:
          type: array
          items:
            $ref: '#/components/schemas/BehaviorMargins'
          description: Per behavior, in plan order.
        p_success:
          type: number
          format: double
          description: Probability that no behavior misses its window or hits the floor.
        samples:
          type: integer
          format: int32
          description: Samples drawn.
          minimum: 0
        seed:
          type: integer
          format: int64
          description: The seed.
          minimum: 0
        spread:
          type: number
          format: double
          description: The spread scale.
    NewJobRequest:
      type: object
      description: A job to create.
      required:
      - library
      - scenario
      properties:
        library:
          $ref: '#/components/schemas/LibraryRef'
          description: The library version the scenario is written against (it must be stored).
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Planner limits for the job's solves.
        name:
          type:
          - string
          - 'null'
          description: A name for people.
        scenario:
          type: object
          description: 'The scenario: an HPOM scenario document (format `hpom-scenario`).'
      additionalProperties: false
    NewSessionRequest:
      type: object
      description: A session to create with `POST /api/v1/sessions`.
      required:
      - job_id
      properties:
        job_id:
          type: string
          format: uuid
          description: The job.
      additionalProperties: false
    PageInfo:
      type: object
      description: The cursor part of a page.
      properties:
        next:
          type:
          - string
          - 'null'
          format: uuid
          description: Pass as `before` to get the next (older) page; null on the last page.
    PlanLimits:
      type: object
      description: Limits of one solve.
      properties:
        first_only:
          type: boolean
          description: Stop at the first plan instead of improving it until the limit.
        memory_mib:
          type: integer
          format: int64
          description: Memory for stored search states, in MiB (default 1024, from 16 to 16384).
          default: 1024
          maximum: 16384
          minimum: 16
        planner:
          type:
          - string
          - 'null'
          description: |-
            Plan with this planner: `hpom` (ours, the default) or an entry of the server's
            planners file (`hpom serve --planners`). An outside plan is used only if it
            validates.
        portfolio:
          type:
          - array
          - 'null'
          items:
            type: string
          description: |-
            Run these planners at once (`hpom` for ours) and keep the best validated plan; the
            result lists each one's outcome. Not with `planner`.
        timeout_seconds:
          type: number
          format: double
          description: |-
            Wall-clock limit in seconds (default 10; at most the server's `--max-plan-seconds`).
            The best plan found by then is the result.
          default: 10.0
          minimum: 0
          exclusiveMinimum: 0
      additionalProperties: false
    PlanRequest:
      type: object
      description: A planning request.
      required:
      - domain
      - problem
      properties:
        domain:
          type: string
          description: The domain, PDDL 2.1 text (faults are reported against `domain.pddl`).
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Limits of the solve.
        problem:
          type: string
          description: The problem, PDDL text (faults are reported against `problem.pddl`).
      additionalProperties: false
    Problem:
      type: object
      description: The body of every error response.
      required:
      - code
      - message
      - details
      properties:
        code:
          type: string
          description: A stable, machine-readable code (`not_found`, `malformed_json`, `invalid_pddl`, ...).
        details:
          type:
          - object
          - 'null'
          description: |-
            Structured facts about the fault (the JSON pointer of a bad field, PDDL diagnostics
            with file, line and column, the current revision, ...), or null.
        message:
          type: string
          description: What went wrong, for people.
    ReconciliationView:
      type: object
      description: A telemetry report's reconciliation (the schema of [`hpom::execution::Reconciliation`]).
      required:
      - at
      - completed
      - findings
      - replanned
      - iteration
      - telemetry
      properties:
        at:
          type: string
          description: The report's time, ISO 8601 UTC with milliseconds.
        completed:
          type: array
          items:
            type: string
          description: The behaviors reported done.
        findings:
          type: array
          items:
            $ref: '#/components/schemas/FindingView'
          description: The comparisons.
        iteration:
          type: integer
          format: int64
          description: The iteration whose fine plan the report was compared with.
        new_iteration:
          type:
          - integer
          - 'null'
          format: int64
          description: The first iteration of the new planning round, when replanned.
        replanned:
          type: boolean
          description: 'A finding was beyond tolerance: the rest was planned again from the report.'
        telemetry:
          type: object
          description: The report as received.
    RunLinks:
      type: object
      description: Links of a run.
      required:
      - self
      - events
      properties:
        events:
          type: string
          description: Its server-sent event stream.
        self:
          type: string
          description: The run.
    RunList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - type: object
        required:
        - items
        properties:
          items:
            type: array
            items:
              $ref: '#/components/schemas/RunSummaryView'
            description: The runs.
      description: A page of planning runs, newest first.
    RunState:
      type: string
      description: Where a planning run is.
      enum:
      - queued
      - running
      - solved
      - unsolvable
      - no_plan
      - cancelled
      - error
    RunSummaryView:
      type: object
      description: A planning run in a list.
      required:
      - id
      - status
      - created_at
      properties:
        created_at:
          type: string
          description: When it was queued.
        finished_at:
          type:
          - string
          - 'null'
          description: When it finished.
        id:
          type: string
          format: uuid
          description: Its id.
        status:
          $ref: '#/components/schemas/RunState'
          description: Where it is.
    RunView:
      type: object
      description: A planning run.
      required:
      - id
      - status
      - cancel_requested
      - attempts
      - limits
      - progress
      - result
      - created_at
      - links
      properties:
        attempts:
          type: integer
          format: int64
          description: 'How many times a solver started it (2 or more: resumed after a restart).'
        cancel_requested:
          type: boolean
          description: Whether cancellation was asked for.
        created_at:
          type: string
          description: When it was queued.
        error:
          oneOf:
          - $ref: '#/components/schemas/Problem'
            description: 'For `error`: what went wrong, in the shape of every error.'
          - type: 'null'
        finished_at:
          type:
          - string
          - 'null'
          description: When it finished.
        id:
          type: string
          format: uuid
          description: Its id.
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Its limits.
        links:
          $ref: '#/components/schemas/RunLinks'
          description: Links.
        progress:
          type:
          - object
          - 'null'
          description: |-
            The last progress report: `elapsed_seconds`, `budget_used` (0 to 1), `expanded`,
            `generated`, `evaluated`, `stored`, `memory_bytes`, `best`, `plans_found`.
        result:
          type:
          - object
          - 'null'
          description: |-
            The result once finished: for `solved`, `plan` (IPC format), `value`, `steps`,
            `stopped` (why improving ended early, or null), `elapsed_seconds`, `statistics`; for
            `unsolvable`, `reason`; for `no_plan` and `cancelled`, `stopped`.
        started_at:
          type:
          - string
          - 'null'
          description: When a solver last started it.
        status:
          $ref: '#/components/schemas/RunState'
          description: Where it is.
    SessionList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - type: object
        required:
        - items
        properties:
          items:
            type: array
            items:
              $ref: '#/components/schemas/SessionView'
            description: The sessions.
      description: A page of a job's sessions, newest first (each as `GET /api/v1/sessions/{id}` gives it).
    SessionView:
      type: object
      description: A session.
      required:
      - id
      - job_id
      - stage
      - status
      - revision
      - iteration
      - last_error
      - state
      - created_at
      - updated_at
      properties:
        created_at:
          type: string
          description: When it was created.
        id:
          type: string
          format: uuid
          description: Its id.
        iteration:
          type: integer
          format: int64
          description: The iteration of stages 5–7 in progress or last finished (0 before the first).
        job_id:
          type: string
          format: uuid
          description: The job it runs.
        last_error:
          type:
          - object
          - 'null'
          description: The last error (a failed stage), or null.
        revision:
          type: integer
          format: int64
          description: Committed transitions so far; every action carries the revision it was based on.
        stage:
          type: string
          description: |-
            The stage: the seven of SPEC §4 (`operation_planning` … `consistency_analysis`),
            `awaiting_revision`, `accepted`, `cancelled` or `failed`.
        state:
          type: object
          description: |-
            The HPOM machine state as the operator needs it: stage, operations (stage 1),
            behaviors (stage 2), the last report, infeasibility or failure, `has_fine_plan`. The
            plans and the history are the iterations' artifacts; `?view=full` gives the whole
            machine state instead.
        status:
          type: string
          description: '`waiting_operator`, `running` or `finished`.'
        updated_at:
          type: string
          description: When its last transition was committed.
        waiting_for:
          oneOf:
          - $ref: '#/components/schemas/WaitingFor'
            description: What the session waits for (null when finished).
          - type: 'null'
    SignoffRequest:
      type: object
      description: A sign-off request.
      required:
      - revision
      - by
      properties:
        by:
          type: string
          description: Who signs (1 to 200 characters).
        revision:
          type: integer
          format: int64
          description: The session's revision the flight director saw.
      additionalProperties: false
    SignoffView:
      type: object
      description: A sign-off as recorded.
      required:
      - sha256
      - iteration
      - by
      - signed_at
      - revision
      properties:
        by:
          type: string
          description: Who signed.
        iteration:
          type: integer
          format: int64
          description: The (session-global) iteration whose commands were signed.
        revision:
          type: integer
          format: int64
          description: The session's revision after the sign-off.
        sha256:
          type: string
          description: SHA-256 (lower-case hex) of the exact `commands.csv` bytes signed.
        signed_at:
          type: string
          description: When, ISO 8601 UTC with milliseconds.
    SlackQuantiles:
      type: object
      description: Percentiles of a behavior's slack, seconds.
      required:
      - p5
      - p50
      - p95
      properties:
        p5:
          type: number
          format: double
          description: 5th percentile.
        p50:
          type: number
          format: double
          description: Median.
        p95:
          type: number
          format: double
          description: 95th percentile.
    TelemetryAccepted:
      type: object
      description: |-
        The answer to a telemetry report: its reconciliation, and whether a new planning round
        started (follow it with the session's events or `GET /api/v1/sessions/{id}`).
      required:
      - revision
      - stage
      - reconciliation
      properties:
        reconciliation:
          $ref: '#/components/schemas/ReconciliationView'
          description: The reconciliation (as `GET .../reconciliation` serves it).
        revision:
          type: integer
          format: int64
          description: The session's revision after the report.
        stage:
          type: string
          description: |-
            The session's stage after the report (`accepted`, or `instruction_expansion` when a
            round from the reported state runs).
    TelemetryRequest:
      type: object
      description: A telemetry report with the revision it was based on.
      required:
      - revision
      - at
      - completed
      - energy
      - position
      properties:
        at:
          type: string
          description: When the state was measured, ISO 8601 UTC (`2019-12-24T05:36:32.397Z`).
        completed:
          type: array
          items:
            type: string
          description: Every behavior completed so far, in plan order (`b01`, ..., inserted `c01` too).
        energy:
          type: number
          format: double
          description: Battery charge, percent.
        heading_deg:
          type:
          - number
          - 'null'
          format: double
          description: Heading, degrees from north through east, if measured.
        position:
          type: object
          description: |-
            A waypoint's name (`"S2"`) or a point of the map's frame (`{"x": -32.5, "y": -0.9}`,
            metres).
        revision:
          type: integer
          format: int64
          description: The session's revision the report was based on.
      additionalProperties: false
    Threshold:
      type: object
      description: The charge a behavior needs at its start.
      required:
      - id
      - energy
      properties:
        energy:
          type: number
          format: double
          description: Charge needed at its start, percent.
        id:
          type: string
          description: The behavior instance.
    Timeline:
      type: object
      description: One iteration's plan in time.
      required:
      - start
      - windows
      - behaviors
      - energy
      - floor
      - thresholds
      properties:
        behaviors:
          type: array
          items:
            $ref: '#/components/schemas/TimelineBehavior'
          description: The fine plan's behaviors in plan order (empty when the iteration has no fine plan).
        energy:
          type: array
          items:
            $ref: '#/components/schemas/EnergyPoint'
          description: |-
            The charge at each behavior's start and end and at each instruction's end, in time
            order.
        floor:
          type: number
          format: double
          description: 'The rover''s energy floor, percent: the charge must never fall below it.'
        start:
          type: string
          description: The plan's origin (the scenario's `start`), ISO 8601 UTC with milliseconds.
        thresholds:
          type: array
          items:
            $ref: '#/components/schemas/Threshold'
          description: The behaviors that need a least charge at their start.
        windows:
          type: array
          items:
            $ref: '#/components/schemas/TimelineWindow'
          description: The scenario's communication windows.
    TimelineBehavior:
      allOf:
      - allOf:
        - type: object
          description: |-
            The fields of one behavior of `hpom run --format json`, as a timeline behavior carries
            them (the server sends exactly what `hpom run` prints).
          required:
          - id
          - behavior
          - start
          - end
          - energy_start
          - energy_end
          - params
          - inserted
          - done
          - note
          properties:
            behavior:
              type: string
              description: Behavior kind (`enter_ttc`, `perceive`, `charge`, ...).
            done:
              type: boolean
              description: 'The rover has done it (telemetry): history, not commanded again.'
            end:
              type: string
              description: End.
            energy_end:
              type: number
              format: double
              description: Charge at the end, percent.
            energy_start:
              type: number
              format: double
              description: Charge at the start, percent.
            id:
              type: string
              description: Instance id (`b01`, ...; inserted ones too).
            inserted:
              type: boolean
              description: Inserted by the planner (a charge, ...).
            note:
              type: string
              description: The plan table's note.
            params:
              type: object
              description: Parameters and branch settings.
            start:
              type: string
              description: Start, ISO 8601 UTC with milliseconds.
        - type: object
          description: The behavior as `hpom run --format json` prints it.
      - type: object
        required:
        - instructions
        properties:
          coarse:
            oneOf:
            - $ref: '#/components/schemas/CoarseSpan'
              description: |-
                Where the iteration's coarse plan had it; absent for a behavior the coarse plan does not
                have (one the planner inserted) or an iteration without a coarse plan.
            - type: 'null'
          instructions:
            type: array
            items:
              $ref: '#/components/schemas/TimelineInstruction'
            description: Its virtual instructions, in order.
      description: |-
        One behavior of the fine plan: the fields of `hpom run --format json` ([`RunBehavior`]),
        plus `instructions` and `coarse`.
    TimelineInstruction:
      type: object
      description: A virtual instruction of a behavior.
      required:
      - name
      - start
      - end
      - params
      properties:
        end:
          type: string
          description: End.
        name:
          type: string
          description: The instruction.
        params:
          type: object
          description: Its parameter table.
        start:
          type: string
          description: Start, ISO 8601 UTC with milliseconds.
    TimelineWindow:
      type: object
      description: A communication window of the job's scenario.
      required:
      - index
      - start
      - end
      properties:
        end:
          type: string
          description: 'Loss of signal: work that needs the link ends at or before it.'
        index:
          type: integer
          description: 0-based, in the scenario's order (`forecasts.communication`).
          minimum: 0
        start:
          type: string
          description: First instant with a link, ISO 8601 UTC with milliseconds.
    ValidateRequest:
      type: object
      description: A validation request.
      required:
      - domain
      - problem
      - plan
      properties:
        domain:
          type: string
          description: The domain, PDDL text (faults are reported against `domain.pddl`).
        plan:
          type: string
          description: |-
            The plan in the IPC format, `0.000: (action arg ...) [duration]` a line (faults
            against `plan.txt`).
        problem:
          type: string
          description: The problem, PDDL text (faults against `problem.pddl`).
        tolerance:
          type: number
          format: double
          description: |-
            VAL's `-t`: the slack of duration constraints and ten times the width of a happening,
            in seconds (default 0.001).
          default: 0.001
      additionalProperties: false
    ValidateResponse:
      type: object
      description: The verdict.
      required:
      - valid
      - makespan
      - happenings
      properties:
        failure:
          oneOf:
          - $ref: '#/components/schemas/FailureView'
            description: The first failure, when not valid.
          - type: 'null'
        happenings:
          type: integer
          description: How many happenings the plan has.
          minimum: 0
        makespan:
          type: number
          format: double
          description: The time of the last happening holding a plan step.
        valid:
          type: boolean
          description: Whether VAL would say `Plan valid`.
        value:
          type:
          - number
          - 'null'
          format: double
          description: The plan's value (the metric, or VAL's step count without one), when valid.
    WaitingFor:
      type: object
      description: What a session waits for.
      required:
      - kind
      - actions
      properties:
        actions:
          type: array
          items:
            type: string
          description: The actions that apply now (`type` values of [`Action`]).
        kind:
          type: string
          description: '`operator` (an action) or `worker` (a stage function is running or queued).'
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
tags:
- name: health
  description: Liveness and readiness
- name: libraries
  description: HPOM domain libraries (immutable versions)
- name: jobs
  description: Scenarios to plan
- name: sessions
  description: 'HITL sessions: the HPOM state machine, iterations, artifacts, command sequences'
- name: planning
  description: Direct planning and validation of PDDL
