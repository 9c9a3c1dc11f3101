components:
  responses:
    BadRequest:
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Problem'
      description: 'The request does not parse: malformed JSON (code malformed_json), a path parameter (invalid_id), a query (invalid_query) or a Last-Event-ID (invalid_last_event_id) that does not parse or is out of range'
    Forbidden:
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Problem'
      description: The key's role may not do this (code forbidden, details.required and details.role)
    PayloadTooLarge:
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Problem'
      description: The body is over the server's limit (code payload_too_large, details.limit)
    Unauthorized:
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Problem'
      description: No valid API key (code unauthorized)
      headers:
        www-authenticate:
          description: Always `Bearer`
          schema:
            type: string
    UnsupportedMediaType:
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Problem'
      description: The body is not JSON (code unsupported_media_type)
  schemas:
    Action:
      description: An operator action, mapped to the HPOM machine's event.
      discriminator:
        mapping:
          accept: '#/components/schemas/ActionAccept'
          cancel: '#/components/schemas/ActionCancel'
          choose_option: '#/components/schemas/ActionChooseOption'
          proceed: '#/components/schemas/ActionProceed'
          reorder: '#/components/schemas/ActionReorder'
          revise: '#/components/schemas/ActionRevise'
          set_behavior_parameter: '#/components/schemas/ActionSetBehaviorParameter'
          set_branch: '#/components/schemas/ActionSetBranch'
          set_operations: '#/components/schemas/ActionSetOperations'
          set_parameter: '#/components/schemas/ActionSetParameter'
        propertyName: type
      oneOf:
      - $ref: '#/components/schemas/ActionProceed'
      - $ref: '#/components/schemas/ActionChooseOption'
      - $ref: '#/components/schemas/ActionSetParameter'
      - $ref: '#/components/schemas/ActionSetOperations'
      - $ref: '#/components/schemas/ActionReorder'
      - $ref: '#/components/schemas/ActionSetBehaviorParameter'
      - $ref: '#/components/schemas/ActionSetBranch'
      - $ref: '#/components/schemas/ActionRevise'
      - $ref: '#/components/schemas/ActionAccept'
      - $ref: '#/components/schemas/ActionCancel'
    ActionAccept:
      description: 'From awaiting_revision: take the fine plan as it is.'
      properties:
        type:
          enum:
          - accept
          type: string
      required:
      - type
      type: object
    ActionCancel:
      description: Stop the session.
      properties:
        type:
          enum:
          - cancel
          type: string
      required:
      - type
      type: object
    ActionChooseOption:
      description: 'Stage 1: choose the option of the operation at index `operation`.'
      properties:
        operation:
          description: 0-based index in the operation plan.
          minimum: 0
          type: integer
        option:
          description: The option's name.
          type: string
        type:
          enum:
          - choose_option
          type: string
      required:
      - operation
      - option
      - type
      type: object
    ActionProceed:
      description: Take the stage's state and go on (stage 1 or 2); also `advance`.
      properties:
        type:
          enum:
          - proceed
          type: string
      required:
      - type
      type: object
    ActionReorder:
      description: 'Stage 2: a new order of the behaviors (every id once).'
      properties:
        order:
          description: Behavior instance ids.
          items:
            type: string
          type: array
        type:
          enum:
          - reorder
          type: string
      required:
      - order
      - type
      type: object
    ActionRequest:
      additionalProperties: false
      description: An operator action with the revision it was based on.
      properties:
        event:
          $ref: '#/components/schemas/Action'
          description: What to do.
        revision:
          description: The session's revision the operator saw.
          format: int64
          minimum: 0
          type: integer
      required:
      - revision
      - event
      type: object
    ActionRevise:
      description: 'From awaiting_revision: back to `operation_planning` or `coarse_behaviors`.'
      properties:
        to:
          $ref: '#/components/schemas/RevisionTarget'
          description: The stage to go back to.
        type:
          enum:
          - revise
          type: string
      required:
      - to
      - type
      type: object
    ActionSetBehaviorParameter:
      description: 'Stage 2: set a parameter of one behavior instance.'
      properties:
        behavior:
          description: The behavior instance's id (`b01`, ...).
          type: string
        name:
          description: The parameter.
          type: string
        type:
          enum:
          - set_behavior_parameter
          type: string
        value:
          $ref: '#/components/schemas/hpom.Value'
      required:
      - behavior
      - name
      - value
      - type
      type: object
    ActionSetBranch:
      description: |-
        Stage 2: set a branch point of one behavior's instruction sequence (a repeat count,
        an optional part on or off, a choice's variant).
      properties:
        behavior:
          description: The behavior instance's id.
          type: string
        name:
          description: The branch point.
          type: string
        type:
          enum:
          - set_branch
          type: string
        value:
          $ref: '#/components/schemas/hpom.Value'
      required:
      - behavior
      - name
      - value
      - type
      type: object
    ActionSetOperations:
      description: |-
        Stage 1: replace the list of operations (add, remove, reorder), each
        `{operation, option?, params?}` as in a scenario.
      properties:
        operations:
          items:
            $ref: '#/components/schemas/hpom.PlannedOperation'
          type: array
        type:
          enum:
          - set_operations
          type: string
      required:
      - operations
      - type
      type: object
    ActionSetParameter:
      description: 'Stage 1: set a parameter of an operation.'
      properties:
        name:
          description: The parameter.
          type: string
        operation:
          description: 0-based index in the operation plan.
          minimum: 0
          type: integer
        type:
          enum:
          - set_parameter
          type: string
        value:
          $ref: '#/components/schemas/hpom.Value'
      required:
      - operation
      - name
      - value
      - type
      type: object
    ArgKind:
      description: The type of a command argument on board.
      enum:
      - float
      - integer
      - enum
      - boolean
      - string
      type: string
    AuditList:
      description: A page of the audit trail.
      properties:
        items:
          description: The entries, oldest first.
          items:
            $ref: '#/components/schemas/AuditView'
          type: array
        next:
          description: The `after` of the next page (the last `seq`), null when this page is the end.
          format: int64
          type:
          - integer
          - 'null'
      required:
      - items
      type: object
    AuditView:
      description: One write.
      properties:
        actor:
          description: 'Who made it: the API key holder''s name (`local` without keys).'
          type: string
        at:
          description: When it was recorded, ISO 8601 UTC with milliseconds.
          type: string
        method:
          description: The HTTP method.
          type: string
        path:
          description: The path requested.
          type: string
        resource:
          description: The resource it made or touched.
          type:
          - string
          - 'null'
        revision:
          description: The session's revision it produced.
          format: int64
          type:
          - integer
          - 'null'
        role:
          description: Their role.
          type: string
        route:
          description: The route template.
          type: string
        seq:
          description: 'Its number: the order of recording.'
          format: int64
          type: integer
        session_id:
          description: The session concerned.
          format: uuid
          type:
          - string
          - 'null'
        status:
          description: The response's status.
          format: int32
          minimum: 0
          type: integer
        what:
          description: What it was.
          type: string
      required:
      - seq
      - at
      - actor
      - role
      - what
      - method
      - route
      - path
      - status
      type: object
    BehaviorMargins:
      description: One behavior's margins.
      properties:
        behavior:
          description: Behavior kind.
          type: string
        id:
          description: Instance id (as in the timeline).
          type: string
        p_energy_floor:
          description: Probability that the charge falls below the floor during it.
          format: double
          type: number
        p_window_miss:
          description: |-
            Probability that it ends after its window's end (the loss of signal), or, unbound but
            needing the link, does not lie inside one window.
          format: double
          type: number
        slack_s:
          oneOf:
          - $ref: '#/components/schemas/SlackQuantiles'
            description: |-
              Seconds to its window's end (bound or link-needing behaviors) or to the next
              behavior's planned start; null when there is neither.
          - type: 'null'
      required:
      - id
      - behavior
      - p_window_miss
      - p_energy_floor
      type: object
    ChangeView:
      description: One change between two iterations.
      properties:
        cause:
          description: Why, in operator terms.
          type: string
        field:
          description: |-
            `behavior`, `start`, `duration`, `energy` (the fine plan), `coarse_behavior`,
            `coarse_duration`, `coarse_energy`, `pinned` (what the later iteration was planned
            with), `findings` (the report) or `fine_plan`.
          type: string
        from:
          description: The earlier value (`null` when the item is new).
        item:
          description: The behavior instance, `plan` or `report`.
          type: string
        to:
          description: The later value (`null` when the item is gone).
      required:
      - item
      - field
      - from
      - to
      - cause
      type: object
    CoarseSpan:
      description: Where the coarse plan had a behavior.
      properties:
        end:
          description: End in the coarse plan.
          type: string
        start:
          description: Start in the coarse plan, ISO 8601 UTC with milliseconds.
          type: string
      required:
      - start
      - end
      type: object
    Command:
      description: One time-tagged command of the accepted sequence.
      properties:
        args:
          description: Its arguments in the dictionary's order, typed and encoded (empty without one).
          items:
            $ref: '#/components/schemas/CommandArg'
          type: array
        behavior:
          description: That behavior's kind (`enter_ttc`, `perceive`, ...).
          type: string
        behavior_id:
          description: The behavior instance it belongs to.
          type: string
        bytes:
          description: Encoded size, bytes (null without a dictionary).
          format: int64
          minimum: 0
          type:
          - integer
          - 'null'
        end:
          description: End.
          type: string
        name:
          description: The instruction.
          type: string
        package:
          description: The uplink package (1-based) that carries it (null when not packaged).
          minimum: 1
          type:
          - integer
          - 'null'
        params:
          description: |-
            Its parameters: with a command dictionary, its arguments as encoded (floats rounded
            to their decimal places, enums by name); without one, every parameter raw.
          type: object
        seq:
          description: 1-based position.
          minimum: 0
          type: integer
        start:
          description: Start, ISO 8601 UTC.
          type: string
        stem:
          description: The command's stem in the dictionary (null without a dictionary).
          type:
          - string
          - 'null'
        window:
          description: The communication window (0-based) that package is sent in.
          minimum: 0
          type:
          - integer
          - 'null'
      required:
      - seq
      - start
      - end
      - behavior_id
      - behavior
      - name
      - params
      - args
      type: object
    CommandArg:
      description: One argument of a command, encoded by the dictionary.
      properties:
        name:
          description: The argument (the instruction parameter it carries).
          type: string
        text:
          description: |-
            The value as `commands.csv` writes it (JSON text, floats with exactly their decimal
            places).
          type: string
        type:
          $ref: '#/components/schemas/ArgKind'
          description: Its type on board.
        unit:
          description: Unit, for people (null when unitless).
          type:
          - string
          - 'null'
        value:
          $ref: '#/components/schemas/hpom.Value'
      required:
      - name
      - type
      - value
      - text
      type: object
    CommandSequence:
      description: |-
        The accepted command sequence (what is still to uplink: behaviors the rover has done
        are left out), with its hash and sign-off.
      properties:
        commands:
          description: In time order.
          items:
            $ref: '#/components/schemas/Command'
          type: array
        iteration:
          description: The (session-global) iteration whose fine plan it is.
          format: int64
          type: integer
        quorum:
          description: Different signers it needs (`hpom serve --signoff-quorum`).
          format: int32
          minimum: 0
          type: integer
        session:
          description: The session.
          format: uuid
          type: string
        sha256:
          description: |-
            SHA-256 (lower-case hex) of the exact bytes `commands.csv` serves for it (also the
            `X-Plan-Sha256` header of both).
          type: string
        signed:
          description: |-
            Whether exactly this sequence is signed off (this iteration, this hash, by as many
            different names as the quorum asks); a later plan is unsigned until signed again.
          type: boolean
        signed_at:
          description: When the quorum was completed (ISO 8601 UTC with milliseconds), when signed.
          type:
          - string
          - 'null'
        signed_by:
          description: Who completed the quorum, when signed.
          type:
          - string
          - 'null'
        signers:
          description: Every signature of exactly this sequence so far, in order.
          items:
            $ref: '#/components/schemas/SignerView'
          type: array
        still_needed:
          description: Signatures still needed (0 once signed).
          format: int32
          minimum: 0
          type: integer
        uplink_sha256:
          description: SHA-256 of the uplink manifest (`GET .../uplink`); null without uplink packages.
          type:
          - string
          - 'null'
      required:
      - session
      - iteration
      - sha256
      - signed
      - signers
      - quorum
      - still_needed
      - commands
      type: object
    CompareRequest:
      additionalProperties: false
      description: A comparison to run, based on the session's revision the operator saw.
      properties:
        revision:
          description: The session's revision.
          format: int64
          minimum: 0
          type: integer
      required:
      - revision
      type: object
    CompareResponse:
      description: 'A comparison: its rows and the session''s revision they were computed at.'
      properties:
        revision:
          description: The session's revision (send it with `choose_option`).
          format: int64
          type: integer
        rows:
          description: One per (operation, option), in operation order.
          items:
            $ref: '#/components/schemas/CompareRow'
          type: array
      required:
      - rows
      - revision
      type: object
    CompareRow:
      description: One (operation, option) of a comparison.
      properties:
        best:
          description: Whether it is the operation's best accepted row by makespan.
          type: boolean
        current:
          description: Whether it is the operation's current choice.
          type: boolean
        explanation:
          description: Why it is not accepted, in operator terms.
          type:
          - string
          - 'null'
        final_energy:
          description: The charge at the end, percent.
          format: double
          type:
          - number
          - 'null'
        iterations:
          description: Iterations of stages 5–7 run.
          format: int32
          minimum: 0
          type: integer
        link_s:
          description: Time the plan uses the link, seconds.
          format: double
          type:
          - number
          - 'null'
        makespan_s:
          description: The last behavior's end minus the scenario's start, seconds.
          format: double
          type:
          - number
          - 'null'
        min_energy:
          description: The lowest charge of the plan, percent.
          format: double
          type:
          - number
          - 'null'
        name:
          description: The operation type.
          type: string
        operation:
          description: |-
            The operation's index in the operation plan, 1-based (`choose_option` takes it
            0-based).
          minimum: 0
          type: integer
        option:
          description: The option.
          type: string
        outcome:
          description: '`accepted`, `awaiting_revision` or `failed`.'
          type: string
      required:
      - operation
      - name
      - option
      - current
      - best
      - outcome
      - iterations
      type: object
    DiffView:
      description: The changes from iteration `from` to iteration `to`.
      properties:
        changes:
          description: What changed.
          items:
            $ref: '#/components/schemas/ChangeView'
          type: array
        from:
          description: The earlier iteration.
          format: int32
          minimum: 0
          type: integer
        to:
          description: The later iteration.
          format: int32
          minimum: 0
          type: integer
      required:
      - from
      - to
      - changes
      type: object
    ElevationView:
      description: A terrain downsampled for drawing.
      properties:
        bounds:
          $ref: '#/components/schemas/TerrainBoundsView'
          description: |-
            The area the cells cover: the terrain's west and north edges, and as far east and
            south as whole cells reach (the last column and row may cover less of the terrain).
        cell_m:
          description: The side of a cell, metres (the terrain's cell size times the block size).
          format: double
          type: number
        height:
          description: Rows.
          format: int64
          minimum: 0
          type: integer
        max:
          description: The greatest value, or null when no cell is known.
          format: double
          type:
          - number
          - 'null'
        min:
          description: The least value, or null when no cell is known.
          format: double
          type:
          - number
          - 'null'
        values:
          description: |-
            `width × height` values, row-major from the north edge (row 0 north, column 0 west):
            for a DEM the mean elevation (m) of each block's known cells, null when it has none;
            for a hazard mask 1 when any cell of the block is a hazard, else 0.
          items:
            format: double
            type:
            - number
            - 'null'
          type: array
        width:
          description: Columns.
          format: int64
          minimum: 0
          type: integer
      required:
      - width
      - height
      - cell_m
      - bounds
      - values
      type: object
    EnergyPoint:
      description: The battery charge at an instant.
      properties:
        energy:
          description: Charge, percent.
          format: double
          type: number
        t:
          description: ISO 8601 UTC with milliseconds.
          type: string
      required:
      - t
      - energy
      type: object
    FailureView:
      description: Why a plan is not valid.
      properties:
        action:
          description: The ground action or timed literal at fault.
          type:
          - string
          - 'null'
        event:
          description: 'Which point of the step: `action`, `start`, `end` or `timed_literal`.'
          type:
          - string
          - 'null'
        kind:
          description: |-
            A stable code: `unknown_action`, `bad_arguments`, `missing_duration`,
            `unsatisfied_precondition`, `invariant_violated`, `bad_duration`, `mutex`,
            `goal_not_satisfied`, `undefined_fluent`, `division_by_zero`, `unsupported`.
          type: string
        message:
          description: The whole explanation, as `hpom validate` prints it.
          type: string
        plan_step:
          description: The plan step at fault, counted from 1.
          minimum: 0
          type:
          - integer
          - 'null'
        time:
          description: The time of the failing happening.
          format: double
          type: number
      required:
      - kind
      - message
      - time
      type: object
    FindingView:
      description: One comparison of a telemetry report with the fine plan.
      properties:
        actual:
          description: 'What the report says (null: not reported done).'
          type:
          - object
          - 'null'
        beyond_tolerance:
          description: Beyond the tolerance.
          type: boolean
        delta:
          description: 'Actual minus predicted (a position: the distance).'
          format: double
          type: number
        field:
          description: '`energy` (percent), `position` (metres), `heading` (degrees) or `end` (seconds).'
          type: string
        item:
          description: '`state` (the rover''s state at `at`) or a behavior''s id.'
          type: string
        message:
          description: In operator terms.
          type: string
        predicted:
          description: What the plan predicted (a number, a point, an ISO time).
          type: object
        tolerance:
          description: The library's tolerance (`tolerances.telemetry`).
          format: double
          type: number
      required:
      - item
      - field
      - predicted
      - actual
      - delta
      - tolerance
      - beyond_tolerance
      - message
      type: object
    GeoTiff:
      description: 'A GeoTIFF file''s bytes (for the document: a binary body).'
      format: binary
      type: string
    Health:
      description: The answer of `/healthz` and `/readyz`.
      properties:
        queued:
          description: Planning runs waiting for a solver (readiness only).
          minimum: 0
          type:
          - integer
          - 'null'
        running:
          description: Planning runs being solved (readiness only).
          minimum: 0
          type:
          - integer
          - 'null'
        status:
          description: '`ok` (alive) or `ready` (the database answers).'
          type: string
        version:
          description: The server's version.
          type: string
      required:
      - status
      - version
      type: object
    IterationList:
      description: The iterations of a session.
      properties:
        items:
          description: In order.
          items:
            $ref: '#/components/schemas/IterationSummary'
          type: array
      required:
      - items
      type: object
    IterationSummary:
      description: An iteration in a list.
      properties:
        artifacts:
          description: The artifacts stored so far (names as in the artifact URL).
          items:
            type: string
          type: array
        created_at:
          description: When it was created.
          type: string
        number:
          description: Its number, from 1 (global to the session).
          format: int64
          type: integer
        updated_at:
          description: When an artifact was last written.
          type: string
      required:
      - number
      - artifacts
      - created_at
      - updated_at
      type: object
    IterationView:
      description: One iteration with every artifact stored so far.
      properties:
        coarse_plan:
          description: The coarse plan (stage 4, or fed back).
          type:
          - object
          - 'null'
        created_at:
          description: When it was created.
          type: string
        domain_extended:
          description: Extended domain (`:processes`, procedures by name).
          type:
          - string
          - 'null'
        domain_standard:
          description: Standard PDDL 2.1 domain.
          type:
          - string
          - 'null'
        fine_plan:
          description: The fine plan.
          type:
          - object
          - 'null'
        number:
          description: Its number, from 1.
          format: int64
          type: integer
        planner_output:
          description: 'The planner''s output: plan, makespan, validated.'
          type:
          - object
          - 'null'
        problem_extended:
          description: Extended problem.
          type:
          - string
          - 'null'
        problem_standard:
          description: Standard PDDL 2.1 problem.
          type:
          - string
          - 'null'
        report:
          description: The consistency report.
          type:
          - object
          - 'null'
        updated_at:
          description: When an artifact was last written.
          type: string
      required:
      - number
      - coarse_plan
      - planner_output
      - fine_plan
      - report
      - created_at
      - updated_at
      type: object
    JobLibrary:
      description: The library version of a job.
      properties:
        id:
          description: The version's id.
          format: uuid
          type: string
        name:
          description: The library's name.
          type: string
        version:
          description: The version.
          type: string
      required:
      - id
      - name
      - version
      type: object
    JobList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - properties:
          items:
            description: The jobs.
            items:
              $ref: '#/components/schemas/JobSummaryView'
            type: array
        required:
        - items
        type: object
      description: A page of jobs, newest first.
    JobSummaryView:
      description: A job in a list.
      properties:
        created_at:
          description: When it was created.
          type: string
        id:
          description: Its id.
          format: uuid
          type: string
        library_id:
          description: The id of its library version.
          format: uuid
          type: string
        name:
          description: A name for people.
          type:
          - string
          - 'null'
      required:
      - id
      - library_id
      - created_at
      type: object
    JobView:
      description: A stored job.
      properties:
        created_at:
          description: When it was created.
          type: string
        id:
          description: Its id.
          format: uuid
          type: string
        library:
          $ref: '#/components/schemas/JobLibrary'
          description: The library version.
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Planner limits.
        name:
          description: A name for people.
          type:
          - string
          - 'null'
        scenario:
          description: The scenario as sent.
          type: object
      required:
      - id
      - library
      - scenario
      - limits
      - created_at
      type: object
    LibraryList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - properties:
          items:
            description: The versions.
            items:
              $ref: '#/components/schemas/LibrarySummaryView'
            type: array
        required:
        - items
        type: object
      description: A page of library versions, newest first.
    LibraryRef:
      additionalProperties: false
      description: Which library version a job uses.
      properties:
        name:
          description: 'The library''s name (as stored: 1 to 200 characters, not all blank).'
          maxLength: 200
          minLength: 1
          pattern: \S
          type: string
        version:
          description: 'The version (as stored: 1 to 100 characters, not all blank).'
          maxLength: 100
          minLength: 1
          pattern: \S
          type: string
      required:
      - name
      - version
      type: object
    LibrarySummaryView:
      description: A library version in a list (without its document).
      properties:
        created_at:
          description: When it was stored.
          type: string
        id:
          description: The id of this version.
          format: uuid
          type: string
        name:
          description: The library's name.
          type: string
        version:
          description: The version.
          type: string
      required:
      - id
      - name
      - version
      - created_at
      type: object
    LibraryView:
      description: A stored library version.
      properties:
        body:
          description: The document as it was sent.
          type: object
        created_at:
          description: When it was stored.
          type: string
        id:
          description: The id of this version.
          format: uuid
          type: string
        name:
          description: The library's name.
          type: string
        version:
          description: The version.
          type: string
      required:
      - id
      - name
      - version
      - created_at
      - body
      type: object
    MarginsBody:
      description: The margins of a fine plan (the schema of [`Margins`]).
      properties:
        behaviors:
          description: Per behavior, in plan order.
          items:
            $ref: '#/components/schemas/BehaviorMargins'
          type: array
        p_success:
          description: Probability that no behavior misses its window or hits the floor.
          format: double
          type: number
        samples:
          description: Samples drawn.
          format: int32
          minimum: 0
          type: integer
        seed:
          description: The seed.
          format: int64
          minimum: 0
          type: integer
        spread:
          description: The spread scale.
          format: double
          type: number
      required:
      - samples
      - seed
      - spread
      - p_success
      - behaviors
      type: object
    NewJobRequest:
      additionalProperties: false
      description: A job to create.
      properties:
        library:
          $ref: '#/components/schemas/LibraryRef'
          description: The library version the scenario is written against (it must be stored).
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Planner limits for the job's solves.
        name:
          description: A name for people (at most 200 characters).
          maxLength: 200
          type:
          - string
          - 'null'
        scenario:
          $ref: '#/components/schemas/hpom.Scenario'
      required:
      - library
      - scenario
      type: object
    NewSessionRequest:
      additionalProperties: false
      description: A session to create with `POST /api/v1/sessions`.
      properties:
        job_id:
          description: The job.
          format: uuid
          type: string
      required:
      - job_id
      type: object
    PackageHash:
      description: An uplink package's hash.
      properties:
        package:
          description: The package (1-based).
          minimum: 1
          type: integer
        sha256:
          description: SHA-256 of its own rows of `commands.csv`.
          type: string
      required:
      - package
      - sha256
      type: object
    PageInfo:
      description: The cursor part of a page.
      properties:
        next:
          description: Pass as `before` to get the next (older) page; null on the last page.
          format: uuid
          type:
          - string
          - 'null'
      type: object
    PlanLimits:
      additionalProperties: false
      description: Limits of one solve.
      properties:
        first_only:
          description: Stop at the first plan instead of improving it until the limit.
          type: boolean
        memory_mib:
          default: 1024
          description: Memory for stored search states, in MiB (default 1024, from 16 to 16384).
          format: int64
          maximum: 16384
          minimum: 16
          type: integer
        planner:
          description: |-
            Plan with this planner: `hpom` (ours, the default) or an entry of the server's
            planners file (`hpom serve --planners`). An outside plan is used only if it
            validates.
          type:
          - string
          - 'null'
        portfolio:
          description: |-
            Run these planners at once (`hpom` for ours) and keep the best validated plan; the
            result lists each one's outcome. Not with `planner`.
          items:
            type: string
          type:
          - array
          - 'null'
        timeout_seconds:
          default: 10.0
          description: |-
            Wall-clock limit in seconds (default 10; at most the server's `--max-plan-seconds`).
            The best plan found by then is the result.
          exclusiveMinimum: 0
          format: double
          maximum: 600.0
          type: number
      type: object
    PlanRequest:
      additionalProperties: false
      description: |-
        A planning request. The document's example is the project's rover-comm problem, so that
        a client (and Schemathesis' examples phase) has one request that plans.
      example:
        domain: |
          ; A small rover day after SPEC §3: a communication window as a timed literal pair, ordering
          ; as done_* propositions, energy as a numeric fluent with a threshold.
          (define (domain rover-comm)
            (:requirements :typing :durative-actions :fluents :timed-initial-literals)
            (:types rover location)
            (:predicates
              (at ?r - rover ?l - location)
              (reachable ?from ?to - location)
              (communication_accessible)
              (done_perceive ?r - rover)
              (done_downlink ?r - rover))
            (:functions (energy ?r - rover) (distance ?from ?to - location))
            (:durative-action move
              :parameters (?r - rover ?from ?to - location)
              :duration (= ?duration (* 2 (distance ?from ?to)))
              :condition (and (at start (at ?r ?from))
                              (at start (reachable ?from ?to))
                              (at start (>= (energy ?r) 80)))
              :effect (and (at start (not (at ?r ?from)))
                           (at end (at ?r ?to))
                           (at end (decrease (energy ?r) (distance ?from ?to)))))
            (:durative-action perceive
              :parameters (?r - rover ?l - location)
              :duration (= ?duration 30)
              :condition (and (over all (at ?r ?l)) (at start (>= (energy ?r) 10)))
              :effect (and (at end (done_perceive ?r)) (at end (decrease (energy ?r) 5))))
            (:durative-action downlink
              :parameters (?r - rover)
              :duration (and (>= ?duration 20) (<= ?duration 40))
              :condition (and (at start (done_perceive ?r))
                              (over all (communication_accessible)))
              :effect (and (at end (done_downlink ?r)))))
        limits:
          first_only: true
          timeout_seconds: 10
        problem: |
          (define (problem rover-comm-p01)
            (:domain rover-comm)
            (:objects yutu2 - rover s1 s2 - location)
            (:init
              (at yutu2 s1)
              (reachable s1 s2)
              (= (energy yutu2) 100)
              (= (distance s1 s2) 10)
              ; the window [66, 188] s: open at 66, closed from 189 (SPEC §3)
              (at 66 (communication_accessible))
              (at 189 (not (communication_accessible))))
            (:goal (and (at yutu2 s2) (done_downlink yutu2)))
            (:metric minimize (total-time)))
      properties:
        domain:
          description: The domain, PDDL 2.1 text (faults are reported against `domain.pddl`).
          type: string
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Limits of the solve.
        problem:
          description: The problem, PDDL text (faults are reported against `problem.pddl`).
          type: string
      required:
      - domain
      - problem
      type: object
    Problem:
      description: The body of every error response.
      properties:
        code:
          description: A stable, machine-readable code (`not_found`, `malformed_json`, `invalid_pddl`, ...).
          type: string
        details:
          description: |-
            Structured facts about the fault (the JSON pointer of a bad field, PDDL diagnostics
            with file, line and column, the current revision, ...), or null.
          type:
          - object
          - 'null'
        message:
          description: What went wrong, for people.
          type: string
      required:
      - code
      - message
      - details
      type: object
    ReconciliationView:
      description: A telemetry report's reconciliation (the schema of [`hpom::execution::Reconciliation`]).
      properties:
        at:
          description: The report's time, ISO 8601 UTC with milliseconds.
          type: string
        completed:
          description: The behaviors reported done.
          items:
            type: string
          type: array
        findings:
          description: The comparisons.
          items:
            $ref: '#/components/schemas/FindingView'
          type: array
        iteration:
          description: The iteration whose fine plan the report was compared with.
          format: int64
          type: integer
        new_iteration:
          description: The first iteration of the new planning round, when replanned.
          format: int64
          type:
          - integer
          - 'null'
        replanned:
          description: 'A finding was beyond tolerance: the rest was planned again from the report.'
          type: boolean
        telemetry:
          description: The report as received.
          type: object
      required:
      - at
      - completed
      - findings
      - replanned
      - iteration
      - telemetry
      type: object
    RevisionTarget:
      description: The stages a revision goes back to.
      enum:
      - operation_planning
      - coarse_behaviors
      type: string
    RunLinks:
      description: Links of a run.
      properties:
        events:
          description: Its server-sent event stream.
          type: string
        self:
          description: The run.
          type: string
      required:
      - self
      - events
      type: object
    RunList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - properties:
          items:
            description: The runs.
            items:
              $ref: '#/components/schemas/RunSummaryView'
            type: array
        required:
        - items
        type: object
      description: A page of planning runs, newest first.
    RunState:
      description: Where a planning run is.
      enum:
      - queued
      - running
      - solved
      - unsolvable
      - no_plan
      - cancelled
      - error
      type: string
    RunSummaryView:
      description: A planning run in a list.
      properties:
        created_at:
          description: When it was queued.
          type: string
        finished_at:
          description: When it finished.
          type:
          - string
          - 'null'
        id:
          description: Its id.
          format: uuid
          type: string
        status:
          $ref: '#/components/schemas/RunState'
          description: Where it is.
      required:
      - id
      - status
      - created_at
      type: object
    RunView:
      description: A planning run.
      properties:
        attempts:
          description: 'How many times a solver started it (2 or more: resumed after a restart).'
          format: int64
          type: integer
        cancel_requested:
          description: Whether cancellation was asked for.
          type: boolean
        created_at:
          description: When it was queued.
          type: string
        error:
          oneOf:
          - $ref: '#/components/schemas/Problem'
            description: 'For `error`: what went wrong, in the shape of every error.'
          - type: 'null'
        finished_at:
          description: When it finished.
          type:
          - string
          - 'null'
        id:
          description: Its id.
          format: uuid
          type: string
        limits:
          $ref: '#/components/schemas/PlanLimits'
          description: Its limits.
        links:
          $ref: '#/components/schemas/RunLinks'
          description: Links.
        progress:
          description: |-
            The last progress report: `elapsed_seconds`, `budget_used` (0 to 1), `expanded`,
            `generated`, `evaluated`, `stored`, `memory_bytes`, `best`, `plans_found`.
          type:
          - object
          - 'null'
        result:
          description: |-
            The result once finished: for `solved`, `plan` (IPC format), `value`, `steps`,
            `stopped` (why improving ended early, or null), `elapsed_seconds`, `statistics`; for
            `unsolvable`, `reason`; for `no_plan` and `cancelled`, `stopped`.
          type:
          - object
          - 'null'
        started_at:
          description: When a solver last started it.
          type:
          - string
          - 'null'
        status:
          $ref: '#/components/schemas/RunState'
          description: Where it is.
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
      type: object
    ServerSentEvent:
      description: |-
        One server-sent event as the OpenAPI document describes it (the body schema of the
        `text/event-stream` responses, each event read as its fields). Only the documentation
        uses this type: the streams are written by [`sse`].
      properties:
        data:
          description: Its data, a JSON object as text.
          pattern: ^\{
          type: string
        event:
          description: |-
            Its kind: `status`, `progress`, `plan_found` for planning runs; `stage`,
            `planner_progress`, `report_ready` for sessions (more may be added).
          minLength: 1
          type: string
        id:
          description: 'The event''s number in its stream, from 1: what `Last-Event-ID` and `after` take.'
          pattern: ^[1-9][0-9]*$
          type: string
      required:
      - id
      - event
      - data
      type: object
    SessionList:
      allOf:
      - $ref: '#/components/schemas/PageInfo'
        description: The cursor of the next page.
      - properties:
          items:
            description: The sessions.
            items:
              $ref: '#/components/schemas/SessionView'
            type: array
        required:
        - items
        type: object
      description: A page of a job's sessions, newest first (each as `GET /api/v1/sessions/{id}` gives it).
    SessionView:
      description: A session.
      properties:
        created_at:
          description: When it was created.
          type: string
        id:
          description: Its id.
          format: uuid
          type: string
        iteration:
          description: The iteration of stages 5–7 in progress or last finished (0 before the first).
          format: int64
          type: integer
        job_id:
          description: The job it runs.
          format: uuid
          type: string
        last_error:
          description: The last error (a failed stage), or null.
          type:
          - object
          - 'null'
        revision:
          description: Committed transitions so far; every action carries the revision it was based on.
          format: int64
          type: integer
        stage:
          description: |-
            The stage: the seven of SPEC §4 (`operation_planning` … `consistency_analysis`),
            `awaiting_revision`, `accepted`, `cancelled` or `failed`.
          type: string
        state:
          description: |-
            The HPOM machine state as the operator needs it: stage, operations (stage 1),
            behaviors (stage 2), the last report, infeasibility or failure, `has_fine_plan`. The
            plans and the history are the iterations' artifacts; `?view=full` gives the whole
            machine state instead.
          type: object
        status:
          description: '`waiting_operator`, `running` or `finished`.'
          type: string
        updated_at:
          description: When its last transition was committed.
          type: string
        waiting_for:
          oneOf:
          - $ref: '#/components/schemas/WaitingFor'
            description: What the session waits for (null when finished).
          - type: 'null'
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
      type: object
    SignerView:
      description: One signature of a command sequence.
      properties:
        by:
          description: Who signed.
          type: string
        signed_at:
          description: When, ISO 8601 UTC with milliseconds.
          type: string
      required:
      - by
      - signed_at
      type: object
    SignoffRequest:
      additionalProperties: false
      description: A sign-off request.
      properties:
        by:
          description: |-
            Who signs (1 to 200 characters, not all blank). With API keys the signer is the
            key's holder: leave it out, or give exactly that name. Without keys (loopback
            only) it is required.
          maxLength: 200
          minLength: 1
          pattern: \S
          type:
          - string
          - 'null'
        revision:
          description: The session's revision the flight director saw.
          format: int64
          minimum: 0
          type: integer
      required:
      - revision
      type: object
    SignoffView:
      description: A sign-off as recorded.
      properties:
        by:
          description: Who signed.
          type: string
        iteration:
          description: The (session-global) iteration whose commands were signed.
          format: int64
          type: integer
        packages:
          description: Each uplink package's SHA-256 (of its own rows of `commands.csv`).
          items:
            $ref: '#/components/schemas/PackageHash'
          type: array
        quorum:
          description: Different signers the sequence needs (`hpom serve --signoff-quorum`).
          format: int32
          minimum: 0
          type: integer
        revision:
          description: The session's revision after the sign-off.
          format: int64
          type: integer
        sha256:
          description: SHA-256 (lower-case hex) of the exact `commands.csv` bytes signed.
          type: string
        signed:
          description: 'Whether the sequence is signed now: `quorum` different names have signed it.'
          type: boolean
        signed_at:
          description: When, ISO 8601 UTC with milliseconds.
          type: string
        signers:
          description: Every signature of these bytes so far, in order.
          items:
            $ref: '#/components/schemas/SignerView'
          type: array
        still_needed:
          description: Signatures still needed (0 once signed).
          format: int32
          minimum: 0
          type: integer
        uplink_sha256:
          description: |-
            SHA-256 of the uplink manifest of the signed commands (every package's window,
            times, size, commands and hash); null without uplink packages.
          type:
          - string
          - 'null'
      required:
      - sha256
      - iteration
      - by
      - signed_at
      - revision
      - packages
      - signed
      - signers
      - quorum
      - still_needed
      type: object
    SlackQuantiles:
      description: Percentiles of a behavior's slack, seconds.
      properties:
        p5:
          description: 5th percentile.
          format: double
          type: number
        p50:
          description: Median.
          format: double
          type: number
        p95:
          description: 95th percentile.
          format: double
          type: number
      required:
      - p5
      - p50
      - p95
      type: object
    StageInfo:
      description: One stage.
      properties:
        id:
          description: The `stage` of a session (`operation_planning`).
          type: string
        kind:
          $ref: '#/components/schemas/StageKind'
          description: '`operator` or `automatic`.'
        label:
          description: Its name for people (`Operation planning`).
          type: string
        number:
          description: |-
            Its number in SPEC §4 (1 to 7), or null for `awaiting_revision`, `accepted`,
            `cancelled` and `failed`.
          format: int32
          maximum: 7
          minimum: 1
          type:
          - integer
          - 'null'
      required:
      - id
      - number
      - label
      - kind
      type: object
    StageKind:
      description: Who moves a session on from a stage.
      enum:
      - operator
      - automatic
      type: string
    TelemetryAccepted:
      description: |-
        The answer to a telemetry report: its reconciliation, and whether a new planning round
        started (follow it with the session's events or `GET /api/v1/sessions/{id}`).
      properties:
        reconciliation:
          $ref: '#/components/schemas/ReconciliationView'
          description: The reconciliation (as `GET .../reconciliation` serves it).
        revision:
          description: The session's revision after the report.
          format: int64
          type: integer
        stage:
          description: |-
            The session's stage after the report (`accepted`, or `instruction_expansion` when a
            round from the reported state runs).
          type: string
      required:
      - revision
      - stage
      - reconciliation
      type: object
    TelemetryRequest:
      additionalProperties: false
      description: A telemetry report with the revision it was based on.
      properties:
        at:
          description: When the state was measured, ISO 8601 UTC (`2019-12-24T05:36:32.397Z`).
          type: string
        completed:
          description: Every behavior completed so far, in plan order (`b01`, ..., inserted `c01` too).
          items:
            type: string
          type: array
        energy:
          description: Battery charge, percent (0 to the rover's maximum, which the library sets).
          format: double
          minimum: 0
          type: number
        heading_deg:
          description: Heading, degrees from north through east, if measured.
          format: double
          type:
          - number
          - 'null'
        position:
          description: |-
            A waypoint's name (`"S2"`) or a point of the map's frame (`{"x": -32.5, "y": -0.9}`,
            metres).
          type: object
        revision:
          description: The session's revision the report was based on.
          format: int64
          minimum: 0
          type: integer
      required:
      - revision
      - at
      - completed
      - energy
      - position
      type: object
    TerrainBoundsView:
      description: The edges of a raster in the site frame (x east, y north), metres.
      properties:
        max_x:
          description: The east edge.
          format: double
          type: number
        max_y:
          description: The north edge.
          format: double
          type: number
        min_x:
          description: The west edge.
          format: double
          type: number
        min_y:
          description: The south edge.
          format: double
          type: number
      required:
      - min_x
      - min_y
      - max_x
      - max_y
      type: object
    TerrainKind:
      description: What a terrain raster is.
      enum:
      - dem
      - hazards
      type: string
    TerrainView:
      description: 'A stored terrain: what decoding its GeoTIFF found.'
      properties:
        bounds:
          $ref: '#/components/schemas/TerrainBoundsView'
          description: Where the raster lies.
        bytes:
          description: How many bytes were uploaded.
          format: int64
          minimum: 0
          type: integer
        created_at:
          description: When it was first stored.
          type: string
        height:
          description: Rows.
          format: int64
          minimum: 1
          type: integer
        id:
          description: Its id; a scenario names it as `terrain:ID`.
          format: uuid
          type: string
        kind:
          $ref: '#/components/schemas/TerrainKind'
          description: DEM or hazard mask.
        resolution_m:
          description: Cell size, metres (square cells).
          exclusiveMinimum: 0
          format: double
          type: number
        sha256:
          description: SHA-256 of the uploaded bytes, hex.
          pattern: ^[0-9a-f]{64}$
          type: string
        width:
          description: Columns.
          format: int64
          minimum: 1
          type: integer
      required:
      - id
      - kind
      - width
      - height
      - resolution_m
      - bounds
      - sha256
      - bytes
      - created_at
      type: object
    Threshold:
      description: The charge a behavior needs at its start.
      properties:
        energy:
          description: Charge needed at its start, percent.
          format: double
          type: number
        id:
          description: The behavior instance.
          type: string
      required:
      - id
      - energy
      type: object
    Timeline:
      description: One iteration's plan in time.
      properties:
        behaviors:
          description: The fine plan's behaviors in plan order (empty when the iteration has no fine plan).
          items:
            $ref: '#/components/schemas/TimelineBehavior'
          type: array
        energy:
          description: |-
            The charge at each behavior's start and end and at each instruction's end, in time
            order.
          items:
            $ref: '#/components/schemas/EnergyPoint'
          type: array
        floor:
          description: 'The rover''s energy floor, percent: the charge must never fall below it.'
          format: double
          type: number
        start:
          description: The plan's origin (the scenario's `start`), ISO 8601 UTC with milliseconds.
          type: string
        thresholds:
          description: The behaviors that need a least charge at their start.
          items:
            $ref: '#/components/schemas/Threshold'
          type: array
        windows:
          description: The scenario's communication windows.
          items:
            $ref: '#/components/schemas/TimelineWindow'
          type: array
      required:
      - start
      - windows
      - behaviors
      - energy
      - floor
      - thresholds
      type: object
    TimelineBehavior:
      allOf:
      - allOf:
        - description: |-
            The fields of one behavior of `hpom run --format json`, as a timeline behavior carries
            them (the server sends exactly what `hpom run` prints).
          properties:
            behavior:
              description: Behavior kind (`enter_ttc`, `perceive`, `charge`, ...).
              type: string
            climb_m:
              description: A move's sum of elevation gains, metres.
              format: double
              type:
              - number
              - 'null'
            done:
              description: 'The rover has done it (telemetry): history, not commanded again.'
              type: boolean
            end:
              description: End.
              type: string
            energy_end:
              description: Charge at the end, percent.
              format: double
              type: number
            energy_start:
              description: Charge at the start, percent.
              format: double
              type: number
            id:
              description: Instance id (`b01`, ...; inserted ones too).
              type: string
            inserted:
              description: Inserted by the planner (a charge, ...).
              type: boolean
            max_slope_deg:
              description: A move's steepest footprint slope, degrees.
              format: double
              type:
              - number
              - 'null'
            note:
              description: The plan table's note.
              type: string
            params:
              description: Parameters and branch settings.
              type: object
            path:
              description: |-
                A move's path in the site frame, metres (`{"x", "y", "z"}`, start and end included;
                `z` from the DEM, 0 off one).
              items:
                type: object
              type:
              - array
              - 'null'
            path_length_m:
              description: A move's 3-D length, metres.
              format: double
              type:
              - number
              - 'null'
            pitch_deg:
              description: A move's `[min, max]` pitch, degrees (positive nose up).
              items:
                format: double
                type: number
              type:
              - array
              - 'null'
            roll_deg:
              description: A move's `[min, max]` roll, degrees (positive right side down).
              items:
                format: double
                type: number
              type:
              - array
              - 'null'
            start:
              description: Start, ISO 8601 UTC with milliseconds.
              type: string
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
          type: object
        - description: The behavior as `hpom run --format json` prints it.
          type: object
      - properties:
          coarse:
            oneOf:
            - $ref: '#/components/schemas/CoarseSpan'
              description: |-
                Where the iteration's coarse plan had it; absent for a behavior the coarse plan does not
                have (one the planner inserted) or an iteration without a coarse plan.
            - type: 'null'
          instructions:
            description: Its virtual instructions, in order.
            items:
              $ref: '#/components/schemas/TimelineInstruction'
            type: array
        required:
        - instructions
        type: object
      description: |-
        One behavior of the fine plan: the fields of `hpom run --format json` ([`RunBehavior`]),
        plus `instructions` and `coarse`.
    TimelineInstruction:
      description: A virtual instruction of a behavior.
      properties:
        end:
          description: End.
          type: string
        name:
          description: The instruction.
          type: string
        params:
          description: Its parameter table.
          type: object
        start:
          description: Start, ISO 8601 UTC with milliseconds.
          type: string
      required:
      - name
      - start
      - end
      - params
      type: object
    TimelineWindow:
      description: A communication window of the job's scenario.
      properties:
        end:
          description: 'Loss of signal: work that needs the link ends at or before it.'
          type: string
        index:
          description: 0-based, in the scenario's order (`forecasts.communication`).
          minimum: 0
          type: integer
        start:
          description: First instant with a link, ISO 8601 UTC with milliseconds.
          type: string
      required:
      - index
      - start
      - end
      type: object
    UplinkPackageView:
      description: One uplink package (the schema of [`hpom::run::UplinkPackage`]).
      properties:
        bytes:
          description: Size with the per-package overhead, bytes.
          format: int64
          minimum: 0
          type: integer
        commands:
          description: The commands it carries, by `seq`, in time order.
          items:
            minimum: 0
            type: integer
          type: array
        package:
          description: 1-based, in time order.
          minimum: 1
          type: integer
        sha256:
          description: SHA-256 of its own rows of `commands.csv` under the same header.
          type: string
        uplink_bps:
          description: The window's uplink rate, bits per second.
          format: double
          type: number
        uplink_end:
          description: |-
            Uplink end: its bytes over the window's rate after the start; at least the
            library's lead time before its first command.
          type: string
        uplink_start:
          description: Uplink start, ISO 8601 UTC with milliseconds.
          type: string
        window:
          description: The communication window it is sent in (0-based).
          minimum: 0
          type: integer
        window_capacity_bytes:
          description: What its window can carry in all, bytes.
          format: int64
          minimum: 0
          type: integer
      required:
      - package
      - window
      - uplink_start
      - uplink_end
      - bytes
      - commands
      - sha256
      - window_capacity_bytes
      - uplink_bps
      type: object
    UplinkView:
      description: The uplink of the accepted commands.
      properties:
        commands_sha256:
          description: 'SHA-256 of the `commands.csv` bytes: what a sign-off signs.'
          type: string
        iteration:
          description: The (session-global) iteration whose fine plan it is.
          format: int64
          type: integer
        packages:
          description: |-
            The packages in time order; every command of `GET .../commands` is in exactly one
            (empty when the library has no command dictionary).
          items:
            $ref: '#/components/schemas/UplinkPackageView'
          type: array
        session:
          description: The session.
          format: uuid
          type: string
        uplink_sha256:
          description: |-
            SHA-256 of the uplink manifest (`package,window,uplink_start,uplink_end,bytes,
            commands,sha256` per package); null without packages.
          type:
          - string
          - 'null'
        windows:
          description: Every communication window of the job, with its capacity and use.
          items:
            $ref: '#/components/schemas/UplinkWindowView'
          type: array
      required:
      - session
      - iteration
      - packages
      - commands_sha256
      - windows
      type: object
    UplinkWindowView:
      description: A communication window as the uplink uses it.
      properties:
        capacity_bytes:
          description: 'What it can carry in all, bytes: its length times its rate over 8.'
          format: int64
          minimum: 0
          type: integer
        end:
          description: Its end.
          type: string
        start:
          description: Its start, ISO 8601 UTC with milliseconds.
          type: string
        uplink_bps:
          description: 'Its uplink rate, bits per second (0: no uplink).'
          format: double
          type: number
        used_bytes:
          description: The bytes of the packages sent in it.
          format: int64
          minimum: 0
          type: integer
        window:
          description: The window (0-based, the scenario's order).
          minimum: 0
          type: integer
      required:
      - window
      - start
      - end
      - capacity_bytes
      - used_bytes
      - uplink_bps
      type: object
    ValidateRequest:
      additionalProperties: false
      description: |-
        A validation request. The document's example is the project's rover-comm problem and
        its valid plan.
      example:
        domain: |
          ; A small rover day after SPEC §3: a communication window as a timed literal pair, ordering
          ; as done_* propositions, energy as a numeric fluent with a threshold.
          (define (domain rover-comm)
            (:requirements :typing :durative-actions :fluents :timed-initial-literals)
            (:types rover location)
            (:predicates
              (at ?r - rover ?l - location)
              (reachable ?from ?to - location)
              (communication_accessible)
              (done_perceive ?r - rover)
              (done_downlink ?r - rover))
            (:functions (energy ?r - rover) (distance ?from ?to - location))
            (:durative-action move
              :parameters (?r - rover ?from ?to - location)
              :duration (= ?duration (* 2 (distance ?from ?to)))
              :condition (and (at start (at ?r ?from))
                              (at start (reachable ?from ?to))
                              (at start (>= (energy ?r) 80)))
              :effect (and (at start (not (at ?r ?from)))
                           (at end (at ?r ?to))
                           (at end (decrease (energy ?r) (distance ?from ?to)))))
            (:durative-action perceive
              :parameters (?r - rover ?l - location)
              :duration (= ?duration 30)
              :condition (and (over all (at ?r ?l)) (at start (>= (energy ?r) 10)))
              :effect (and (at end (done_perceive ?r)) (at end (decrease (energy ?r) 5))))
            (:durative-action downlink
              :parameters (?r - rover)
              :duration (and (>= ?duration 20) (<= ?duration 40))
              :condition (and (at start (done_perceive ?r))
                              (over all (communication_accessible)))
              :effect (and (at end (done_downlink ?r)))))
        plan: |
          ; perceive at s1, drive to s2, downlink inside the window
          0.000: (perceive yutu2 s1) [30.000]
          30.001: (move yutu2 s1 s2) [20.000]
          66.001: (downlink yutu2) [20.000]
        problem: |
          (define (problem rover-comm-p01)
            (:domain rover-comm)
            (:objects yutu2 - rover s1 s2 - location)
            (:init
              (at yutu2 s1)
              (reachable s1 s2)
              (= (energy yutu2) 100)
              (= (distance s1 s2) 10)
              ; the window [66, 188] s: open at 66, closed from 189 (SPEC §3)
              (at 66 (communication_accessible))
              (at 189 (not (communication_accessible))))
            (:goal (and (at yutu2 s2) (done_downlink yutu2)))
            (:metric minimize (total-time)))
      properties:
        domain:
          description: The domain, PDDL text (faults are reported against `domain.pddl`).
          type: string
        plan:
          description: |-
            The plan in the IPC format, `0.000: (action arg ...) [duration]` a line (faults
            against `plan.txt`).
          type: string
        problem:
          description: The problem, PDDL text (faults against `problem.pddl`).
          type: string
        tolerance:
          default: 0.001
          description: |-
            VAL's `-t`: the slack of duration constraints and ten times the width of a happening,
            in seconds (default 0.001).
          exclusiveMinimum: 0
          format: double
          maximum: 1
          type: number
      required:
      - domain
      - problem
      - plan
      type: object
    ValidateResponse:
      description: The verdict.
      properties:
        failure:
          oneOf:
          - $ref: '#/components/schemas/FailureView'
            description: The first failure, when not valid.
          - type: 'null'
        happenings:
          description: How many happenings the plan has.
          minimum: 0
          type: integer
        makespan:
          description: The time of the last happening holding a plan step.
          format: double
          type: number
        valid:
          description: Whether VAL would say `Plan valid`.
          type: boolean
        value:
          description: The plan's value (the metric, or VAL's step count without one), when valid.
          format: double
          type:
          - number
          - 'null'
      required:
      - valid
      - makespan
      - happenings
      type: object
    WaitingFor:
      description: What a session waits for.
      properties:
        actions:
          description: The actions that apply now (`type` values of [`Action`]).
          items:
            type: string
          type: array
        kind:
          description: '`operator` (an action) or `worker` (a stage function is running or queued).'
          type: string
      required:
      - kind
      - actions
      type: object
    hpom.ArgDef:
      additionalProperties: false
      description: One argument of a command.
      properties:
        bytes:
          description: Encoded size, bytes.
          format: uint64
          minimum: 0
          type: integer
        decimals:
          description: 'Float: decimal places it is encoded with (default 3).'
          format: uint32
          maximum: 9
          minimum: 0
          type:
          - integer
          - 'null'
        name:
          description: The instruction parameter it carries.
          type: string
        range:
          description: 'Float and integer: `[min, max]`, both included.'
          items:
            format: double
            type: number
          maxItems: 2
          minItems: 2
          type:
          - array
          - 'null'
        type:
          $ref: '#/components/schemas/hpom.ArgType'
          description: Its type on board.
        unit:
          description: Unit, for people.
          type:
          - string
          - 'null'
        values:
          description: 'Enum: the members, in encoding order.'
          items:
            type: string
          type: array
        width:
          description: 'String: most characters.'
          format: uint32
          minimum: 0
          type:
          - integer
          - 'null'
      required:
      - name
      - type
      - bytes
      type: object
    hpom.ArgType:
      description: |-
        The type of a command argument.

        - `float`: A real number, rounded to `decimals`.
        - `integer`: A whole number.
        - `enum`: One of `values`, sent by name (encoded as its index).
        - `boolean`: `true` or `false`.
        - `string`: Text of at most `width` characters.
      enum:
      - float
      - integer
      - enum
      - boolean
      - string
      type: string
    hpom.Behavior:
      additionalProperties: false
      description: 'Layer 2: a constrained behavior.'
      properties:
        constraints:
          $ref: '#/components/schemas/hpom.Constraints'
          default:
            comm_window: false
          description: Temporal and resource constraints.
        description:
          description: Free text.
          type: string
        effects:
          $ref: '#/components/schemas/hpom.StateEffects'
          default: {}
          description: Rover state at the end.
        insertable:
          default: false
          description: The planner may insert it by itself, any number of times (charge, wait).
          type: boolean
        name:
          description: 'Unique name (the behavior kind: `perceive`, `blind_move`, ...).'
          type: string
        note:
          description: |-
            A note for the plan table, an expression over parameters and the values computed
            (`"site + ' sun ' + sun_azimuth"`); its instructions' parameters are in scope.
          type:
          - string
          - 'null'
        params:
          default: []
          description: Parameters.
          items:
            $ref: '#/components/schemas/hpom.ParamDecl'
          type: array
        preconditions:
          $ref: '#/components/schemas/hpom.StatePreconditions'
          default: {}
          description: Rover state required at the start.
        sequence:
          description: The one default instruction sequence.
          type: string
        sized:
          anyOf:
          - $ref: '#/components/schemas/hpom.Sizing'
          - type: 'null'
          description: |-
            An insertable behavior whose numeric parameter the planner chooses (a charge's
            `target`): sized to what the day needs instead of always the default.
      required:
      - name
      - sequence
      type: object
    hpom.Bracket:
      description: |-
        Which side of a TT&C bracket a behavior is (see [`Constraints::bracket`]).

        - `open`: Opens the bracket: the work after it belongs to its window.
        - `close`: Closes the bracket: the work before it (back to the open) belongs to its window.
      enum:
      - open
      - close
      type: string
    hpom.BranchItem:
      additionalProperties: false
      description: '`{"branch": {...}}`: a branch point.'
      properties:
        branch:
          $ref: '#/components/schemas/hpom.BranchPoint'
          description: The branch point.
      required:
      - branch
      type: object
    hpom.BranchKind:
      description: |-
        The kinds of branch point.

        - `repeat`: Repeat `items` N times (N from the variable, an int ≥ 0).
        - `choice`: Choose the variant named by the variable's value.
        - `optional`: Include `items` if the variable is true.
      enum:
      - repeat
      - choice
      - optional
      type: string
    hpom.BranchPoint:
      additionalProperties: false
      description: 'A branch point: expands the sequence by pattern (SPEC §2 layer 3).'
      properties:
        default:
          description: The value when no option binds it.
        items:
          description: 'Repeat and optional: the items repeated or included.'
          items:
            $ref: '#/components/schemas/hpom.SequenceItem'
          type: array
        kind:
          $ref: '#/components/schemas/hpom.BranchKind'
          description: What kind of branch point.
        name:
          description: The branch variable's name; options bind it by this name.
          type: string
        type:
          $ref: '#/components/schemas/hpom.ParamType'
          description: |-
            The variable's type: `int` for repeat, `bool` for optional, `enum` (or `string`,
            `bool`, `int`) for choice.
        values:
          description: 'An enum''s members (for a choice: the variant names).'
          items:
            type: string
          type: array
        variants:
          additionalProperties:
            items:
              $ref: '#/components/schemas/hpom.SequenceItem'
            type: array
          description: 'Choice: the items of each variant, by value.'
          type: object
      required:
      - name
      - kind
      - type
      - default
      type: object
    hpom.CommandDef:
      additionalProperties: false
      description: 'One command of the dictionary: the stem a virtual instruction is uplinked as.'
      properties:
        args:
          description: The arguments in encoding order, each one of the instruction's parameters.
          items:
            $ref: '#/components/schemas/hpom.ArgDef'
          type: array
        bytes:
          description: Fixed size of the encoded command (opcode, time tag, length), bytes.
          format: uint64
          minimum: 0
          type: integer
        description:
          description: Free text.
          type: string
        instruction:
          description: The virtual instruction (of kind `command`).
          type: string
        stem:
          description: The command's stem in the flight dictionary (`YT2_DRV_MOVE`).
          type: string
      required:
      - instruction
      - stem
      - bytes
      type: object
    hpom.CommandDictionary:
      additionalProperties: false
      description: |-
        The command dictionary of a rover type: for each commanded virtual instruction its stem
        and typed arguments, and the figures of uplink packaging (docs/design/commanding.md).

        An instruction is *commanded* when its kind is `command` and it is not listed in
        `ground_only`; a `delay` or `computation` never is. A commanded instruction without an
        entry is a stage-7 finding wherever a plan uses it (not a library fault).
      properties:
        commands:
          description: The commands, one per commanded instruction.
          items:
            $ref: '#/components/schemas/hpom.CommandDef'
          type: array
        description:
          description: Free text (where the figures come from).
          type: string
        ground_only:
          description: |-
            Instructions of kind `command` carried out by the ground (or a relay), producing no
            rover command.
          items:
            type: string
          type: array
        lead_s:
          default: 0.0
          description: Seconds a package must be on board before its first command executes.
          format: double
          minimum: 0.0
          type: number
        max_package_bytes:
          description: 'Largest package, bytes with the overhead (absent: no limit but the window''s).'
          format: uint64
          minimum: 1
          type:
          - integer
          - 'null'
        package_overhead_bytes:
          default: 0
          description: Bytes every uplink package adds to its commands (file header, checksum, framing).
          format: uint64
          minimum: 0
          type: integer
      required:
      - commands
      type: object
    hpom.ConstSource:
      additionalProperties: false
      description: A constant value.
      properties:
        const:
          description: The value.
        dynamic:
          default: false
          description: Recomputed when timing changes (meaningless for a constant; allowed for symmetry).
          type: boolean
      required:
      - const
      type: object
    hpom.Constraints:
      additionalProperties: false
      description: |-
        Temporal and resource constraints of a behavior. Expressions may read the behavior's
        parameters, `duration` (its computed duration) and the job functions `window_start(i)`
        and `window_end(i)`; times are seconds from the plan's origin. A window's end is the
        instant the link is lost: work that needs it ends at or before that instant.
      properties:
        after:
          description: Must come after the nearest earlier behavior of each of these kinds.
          items:
            type: string
          type: array
        before:
          description: Must come before the nearest later behavior of each of these kinds.
          items:
            type: string
          type: array
        bracket:
          anyOf:
          - $ref: '#/components/schemas/hpom.Bracket'
          - type: 'null'
          description: |-
            Makes the behavior one side of a TT&C bracket of its `window`: `open` (entering the
            TT&C zone) or `close` (leaving it). Every behavior the operator places between the
            `open` of window k and the `close` of window k (or the next `open`) is bound to
            window k.
        comm_window:
          default: false
          description: Needs the communication link over all of its duration.
          type: boolean
        deadline:
          description: To end by this time.
          type:
          - string
          - 'null'
        max_duration:
          description: Greatest acceptable duration, seconds.
          type:
          - string
          - 'null'
        min_duration:
          description: Least acceptable duration, seconds.
          type:
          - string
          - 'null'
        min_energy_at_start:
          description: Battery charge (percent) needed at the start.
          type:
          - string
          - 'null'
        release:
          description: Not to start before this time.
          type:
          - string
          - 'null'
        window:
          description: |-
            Binds the instance to one communication window: an expression giving the window's
            index (0-based, in the job's forecast). A bound behavior starts at or after the
            window's start, ends at or before its end, and holds the link over all of it.
          type:
          - string
          - 'null'
      type: object
    hpom.DriveModel:
      additionalProperties: false
      description: Driving figures for the path planner.
      properties:
        footprint_radius_m:
          default: 0.75
          description: |-
            Radius of the rover's footprint, metres: slope and roughness are taken over it, and
            hazards and unknown ground are kept this far away (DEM maps).
          format: double
          type: number
        max_roughness_m:
          description: |-
            Roughest traversable ground (RMS residual of the footprint's plane), metres; none:
            no limit (DEM maps).
          format: double
          type:
          - number
          - 'null'
        max_slope_deg:
          default: 20.0
          description: Steepest traversable slope, degrees (grid and DEM maps).
          format: double
          type: number
        max_step_m:
          default: 0.2
          description: Largest elevation step between neighbouring DEM cells, metres.
          format: double
          type: number
        mode:
          default: drive
          description: Work mode while driving (its consumption applies).
          type: string
        speed_m_s:
          description: Speed on flat ground, m/s.
          format: double
          type: number
        turn_rate_deg_s:
          description: Turning rate in place, degrees per second.
          format: double
          type: number
      required:
      - speed_m_s
      - turn_rate_deg_s
      type: object
    hpom.Edge:
      additionalProperties: false
      description: A traversable edge between two waypoints.
      properties:
        cost:
          default: 1.0
          description: 'Cost factor (1: flat ground; 1.5: 50 % slower).'
          format: double
          type: number
        from:
          description: One end.
          type: string
        to:
          description: The other end.
          type: string
      required:
      - from
      - to
      type: object
    hpom.ExprSource:
      additionalProperties: false
      description: |-
        An expression over behavior parameters, branch variables, item arguments, earlier
        parameters and the rover state (`energy`, `heading`, `time`).
      properties:
        dynamic:
          default: false
          description: Recomputed when timing changes.
          type: boolean
        expr:
          description: The expression ([`crate::expr`]).
          type: string
      required:
      - expr
      type: object
    hpom.Forecasts:
      additionalProperties: false
      description: Forecasts given with the job.
      properties:
        communication:
          description: Communication (TT&C) windows, in time order.
          items:
            $ref: '#/components/schemas/hpom.Window'
          type: array
        sun:
          description: |-
            A sun forecast at the site; when given it is interpolated instead of the analytic
            model.
          items:
            $ref: '#/components/schemas/hpom.SunSample'
          type: array
      required:
      - communication
      type: object
    hpom.Grid:
      additionalProperties: false
      description: |-
        A terrain grid: cells of `cell_m` metres, row 0 at `origin` (south-west corner), rows
        going north.
      properties:
        cell_m:
          description: Cell size, metres.
          format: double
          type: number
        elevation:
          description: 'Elevation of each cell, metres, row-major (`height * width` values); empty: flat.'
          items:
            format: double
            type: number
          type: array
        height:
          description: Rows.
          format: uint
          minimum: 0
          type: integer
        obstacles:
          description: Obstacle cells as (column, row).
          items:
            maxItems: 2
            minItems: 2
            prefixItems:
            - format: uint
              minimum: 0
              type: integer
            - format: uint
              minimum: 0
              type: integer
            type: array
          type: array
        origin:
          $ref: '#/components/schemas/hpom.Point'
          description: South-west corner of cell (0, 0).
        width:
          description: Columns.
          format: uint
          minimum: 0
          type: integer
      required:
      - origin
      - cell_m
      - width
      - height
      type: object
    hpom.InstructionItem:
      additionalProperties: false
      description: '`{"instruction": "trial_photo", "args": {"mode": "''trial''"}}`.'
      properties:
        args:
          additionalProperties:
            type: string
          description: Extra names visible to the instruction's sources, each an expression.
          type: object
        instruction:
          description: The instruction's name.
          type: string
      required:
      - instruction
      type: object
    hpom.InstructionKind:
      description: |-
        What a virtual instruction stands for (SPEC §2 layer 4).

        - `command`: A real rover command whose parameters are computed.
        - `delay`: A time placeholder (an active delay).
        - `computation`: A computation request to a sub-planner.
      enum:
      - command
      - delay
      - computation
      type: string
    hpom.InstructionParam:
      additionalProperties: false
      description: One row of an instruction's parameter table.
      properties:
        name:
          description: Parameter name.
          type: string
        tolerance:
          description: |-
            Largest fine-versus-coarse difference that is still consistent (overrides the
            library's default for the type).
          format: double
          type:
          - number
          - 'null'
        type:
          $ref: '#/components/schemas/hpom.ParamType'
          description: Its type.
        unit:
          description: Unit, for people (`deg`, `s`, `Mbit`, ...).
          type:
          - string
          - 'null'
        value:
          $ref: '#/components/schemas/hpom.ValueSource'
          description: How the value is obtained.
        values:
          description: An enum's members.
          items:
            type: string
          type: array
      required:
      - name
      - type
      - value
      type: object
    hpom.InstructionSequence:
      additionalProperties: false
      description: 'Layer 3: a multi-branch instruction sequence.'
      properties:
        description:
          description: Free text.
          type: string
        items:
          description: The items, in order.
          items:
            $ref: '#/components/schemas/hpom.SequenceItem'
          type: array
        name:
          description: Unique name.
          type: string
      required:
      - name
      - items
      type: object
    hpom.Library:
      additionalProperties: false
      description: The four layers of the hierarchical plan object model (operations, behaviors, instruction sequences, virtual instructions) plus the rover's power and drive model and the consistency tolerances.
      properties:
        behaviors:
          description: 'Layer 2: constrained behaviors.'
          items:
            $ref: '#/components/schemas/hpom.Behavior'
          type: array
        description:
          description: Free text for operators.
          type: string
        dictionary:
          anyOf:
          - $ref: '#/components/schemas/hpom.CommandDictionary'
          - type: 'null'
          description: |-
            The command dictionary: how each commanded instruction is encoded for uplink, and
            how commands are packaged ([`crate::commanding`]). Absent: every instruction is a
            row of `commands.csv` with its raw parameters, and nothing is packaged.
        format:
          description: Always `hpom-library`.
          type: string
        instructions:
          description: 'Layer 4: parameterised virtual instructions.'
          items:
            $ref: '#/components/schemas/hpom.VirtualInstruction'
          type: array
        name:
          description: The library's name (becomes the PDDL domain name).
          type: string
        operations:
          description: 'Layer 1: multi-option operations.'
          items:
            $ref: '#/components/schemas/hpom.Operation'
          type: array
        rover:
          $ref: '#/components/schemas/hpom.RoverModel'
          description: The rover's power and drive model, used by the built-in procedures.
        sequences:
          description: 'Layer 3: multi-branch instruction sequences.'
          items:
            $ref: '#/components/schemas/hpom.InstructionSequence'
          type: array
        tolerances:
          $ref: '#/components/schemas/hpom.Tolerances'
          default:
            angle_deg: 0.5
            duration_rel: 0.01
            duration_s: 1.0
            energy: 0.5
            numeric_rel: 0.01
            telemetry:
              energy: 5.0
              heading_deg: 5.0
              position_m: 0.5
              time_s: 300.0
          description: Tolerances of the fine-versus-coarse comparison (stage 7).
        version:
          description: Format version; this crate reads version 1.
          format: uint32
          minimum: 0
          type: integer
      required:
      - format
      - version
      - name
      - rover
      - instructions
      - sequences
      - behaviors
      - operations
      title: HPOM domain library
      type: object
    hpom.Map:
      additionalProperties: false
      description: |-
        The terrain: waypoints, and traversable edges between them, an inline grid, or the
        terrain team's DEM.
      properties:
        edges:
          description: |-
            Traversable edges (both directions). Empty and no grid: every pair is traversable
            in a straight line.
          items:
            $ref: '#/components/schemas/hpom.Edge'
          type: array
        grid:
          anyOf:
          - $ref: '#/components/schemas/hpom.Grid'
          - type: 'null'
          description: A terrain grid; when given, paths are planned over it.
        terrain:
          anyOf:
          - $ref: '#/components/schemas/hpom.TerrainRef'
          - type: 'null'
          description: The terrain team's rasters; when given, paths are planned over the DEM.
        waypoints:
          description: Named points of the local frame (x east, y north, metres).
          items:
            $ref: '#/components/schemas/hpom.Waypoint'
          type: array
      required:
      - waypoints
      type: object
    hpom.Operation:
      additionalProperties: false
      description: 'Layer 1: a multi-option operation.'
      properties:
        default_option:
          description: The option taken when the operator chooses none.
          type: string
        default_order:
          description: |-
            Behavior kinds in their default order; behaviors of an option are sorted by it
            (stably; kinds not listed keep their place at the end). Empty: the option's order.
          items:
            type: string
          type: array
        goal:
          description: The one clear goal, in words.
          type: string
        name:
          description: Unique name.
          type: string
        options:
          description: The options.
          items:
            $ref: '#/components/schemas/hpom.OperationOption'
          type: array
        params:
          default: []
          description: Parameters given when the operation is planned (e.g. the site).
          items:
            $ref: '#/components/schemas/hpom.ParamDecl'
          type: array
      required:
      - name
      - goal
      - options
      - default_option
      type: object
    hpom.OperationOption:
      additionalProperties: false
      description: |-
        One option of an operation: a combination of behaviors with their parameters, and the
        settings of every matching branch point in those behaviors.
      properties:
        behaviors:
          description: The behaviors, with parameters as expressions over the operation's parameters.
          items:
            $ref: '#/components/schemas/hpom.OptionBehavior'
          type: array
        bindings:
          additionalProperties: true
          description: |-
            Branch-point settings: `name` sets that branch point in every behavior of the option
            that has it; `behavior.name` sets it in that behavior only.
          type: object
        description:
          description: Free text.
          type: string
        name:
          description: Name, unique within the operation.
          type: string
      required:
      - name
      - behaviors
      type: object
    hpom.OptionBehavior:
      additionalProperties: false
      description: A behavior of an option.
      properties:
        behavior:
          description: The behavior kind.
          type: string
        params:
          additionalProperties:
            type: string
          description: Parameters, each an expression over the operation's parameters.
          type: object
      required:
      - behavior
      type: object
    hpom.ParamDecl:
      additionalProperties: false
      description: A named, typed parameter with an optional default (behaviors and operations).
      properties:
        default:
          description: Value when none is given; without one the parameter is required.
        name:
          description: Name.
          type: string
        type:
          $ref: '#/components/schemas/hpom.ParamType'
          description: Type.
        unit:
          description: Unit, for people.
          type:
          - string
          - 'null'
        values:
          description: An enum's members.
          items:
            type: string
          type: array
      required:
      - name
      - type
      type: object
    hpom.ParamType:
      description: |-
        The type of a parameter (SPEC §2 layer 4; the issue's list plus `path`).

        - `int`: A whole number.
        - `float`: A real number.
        - `bool`: `true` or `false`.
        - `string`: Free text.
        - `enum`: One of a declared list of names (`values`).
        - `angle`: An angle in degrees.
        - `duration`: A duration in seconds.
        - `position`: A waypoint name or a point `{x, y}` of the local frame.
        - `path`: A list of points (a sub-planner's path).
      enum:
      - int
      - float
      - bool
      - string
      - enum
      - angle
      - duration
      - position
      - path
      type: string
    hpom.PlannedOperation:
      additionalProperties: false
      description: One operation of the job's plan.
      properties:
        operation:
          description: The library operation.
          type: string
        option:
          description: 'The chosen option; absent: the operation''s default.'
          type:
          - string
          - 'null'
        params:
          additionalProperties:
            $ref: '#/components/schemas/hpom.Value'
          description: Parameters of the operation.
          type: object
      required:
      - operation
      type: object
    hpom.Point:
      additionalProperties: false
      description: A point of the job's local metric frame (x east, y north, metres).
      properties:
        x:
          description: Metres east of the frame's origin.
          format: double
          type: number
        y:
          description: Metres north of the frame's origin.
          format: double
          type: number
      required:
      - x
      - y
      type: object
    hpom.ProcedureSource:
      additionalProperties: false
      description: A call of an external computation procedure (a sub-planner).
      properties:
        dynamic:
          default: true
          description: 'Recomputed when timing changes (default: yes, procedures read the rover state).'
          type: boolean
        inputs:
          additionalProperties:
            type: string
          default: {}
          description: Named inputs, each an expression.
          type: object
        output:
          description: Which of the procedure's outputs is the value.
          type: string
        procedure:
          description: The procedure's name in the registry.
          type: string
      required:
      - procedure
      - output
      type: object
    hpom.RoverModel:
      additionalProperties: false
      description: The rover model the built-in procedures use.
      properties:
        battery_wh:
          description: Battery capacity, watt-hours (100 % of charge).
          format: double
          type: number
        drive:
          $ref: '#/components/schemas/hpom.DriveModel'
          description: Driving.
        energy_floor:
          description: Charge (percent) never to be gone below.
          format: double
          type: number
        energy_max:
          default: 100.0
          description: Charge (percent) of a full battery; computed energy is capped here.
          format: double
          type: number
        idle_mode:
          default: idle
          description: The work mode between behaviors (its consumption applies while the rover waits).
          type: string
        modes:
          additionalProperties:
            format: double
            type: number
          description: Consumption per work mode, watts.
          type: object
        uplink_bps:
          description: |-
            Ground-to-rover uplink rate, bits per second, where the scenario's window gives
            none (`forecasts.communication[k].uplink_bps`).
          format: double
          type:
          - number
          - 'null'
        wings:
          description: The solar wings.
          items:
            $ref: '#/components/schemas/hpom.Wing'
          type: array
      required:
      - battery_wh
      - energy_floor
      - wings
      - modes
      - drive
      type: object
    hpom.RoverState:
      additionalProperties: false
      description: The rover's state.
      properties:
        energy:
          description: Battery charge, percent.
          format: double
          type: number
        heading_deg:
          description: Heading, degrees from north through east.
          format: double
          type: number
        pitch_deg:
          default: 0.0
          description: Pitch, degrees (nose up positive).
          format: double
          type: number
        position:
          description: The waypoint it stands at.
          type: string
        roll_deg:
          default: 0.0
          description: Roll, degrees (right side down positive).
          format: double
          type: number
        work_mode:
          description: Work mode.
          type: string
      required:
      - position
      - heading_deg
      - energy
      - work_mode
      type: object
    hpom.Scenario:
      additionalProperties: false
      description: A job.
      properties:
        description:
          description: Free text.
          type: string
        forecasts:
          $ref: '#/components/schemas/hpom.Forecasts'
          description: Forecasts.
        format:
          description: Always `hpom-scenario`.
          type: string
        library:
          description: |-
            The library, as a path relative to the scenario file (read by the caller; this crate
            does no I/O).
          type: string
        map:
          $ref: '#/components/schemas/hpom.Map'
          description: The terrain.
        name:
          description: Name.
          type: string
        operations:
          description: 'Stage 1: the operations to complete, in logical order.'
          items:
            $ref: '#/components/schemas/hpom.PlannedOperation'
          type: array
        rover:
          $ref: '#/components/schemas/hpom.RoverState'
          description: The rover's state at `start`.
        settings:
          $ref: '#/components/schemas/hpom.Settings'
          default:
            max_iterations: 5
            planner_expansions: 200000
          description: Tunables of the run.
        site:
          $ref: '#/components/schemas/hpom.Site'
          description: Where on the body the rover is.
        start:
          $ref: '#/components/schemas/hpom.UtcTime'
          description: 'The plan''s origin: nothing starts earlier. Plan times are seconds from here.'
        version:
          description: Format version; 1.
          format: uint32
          minimum: 0
          type: integer
      required:
      - format
      - version
      - name
      - library
      - start
      - site
      - rover
      - forecasts
      - map
      - operations
      title: Scenario
      type: object
    hpom.SequenceItem:
      anyOf:
      - $ref: '#/components/schemas/hpom.InstructionItem'
        description: A virtual instruction.
      - $ref: '#/components/schemas/hpom.SubSequenceItem'
        description: 'A sub-sequence (a macro: sequences nest).'
      - $ref: '#/components/schemas/hpom.BranchItem'
        description: A branch point.
      description: One item of a sequence.
    hpom.Settings:
      additionalProperties: false
      description: Tunables of a run.
      properties:
        max_iterations:
          default: 5
          description: Most iterations of stages 5–7 before the session waits for revision.
          format: uint32
          minimum: 0
          type: integer
        planner_expansions:
          default: 200000
          description: Planner budget per solve, in expanded states.
          format: uint64
          minimum: 0
          type: integer
      type: object
    hpom.Site:
      additionalProperties: false
      description: The landing site.
      properties:
        latitude_deg:
          description: Selenographic latitude, degrees.
          format: double
          type: number
        longitude_deg:
          description: Selenographic longitude, degrees east (mean-Earth frame).
          format: double
          type: number
      required:
      - longitude_deg
      - latitude_deg
      type: object
    hpom.Sizing:
      additionalProperties: false
      description: |-
        How the planner sizes an insertable behavior: it chooses `param` among the levels the
        day's behaviors need at their starts (each need plus `margin`, up to the parameter's
        default, which is always a level), one PDDL action per level.
      properties:
        levels:
          default: 4
          description: Most levels, the default included (the lowest needs are dropped first).
          format: uint
          minimum: 0
          type: integer
        margin:
          default: 0.0
          description: Added to each need, in the parameter's unit (percentage points for a charge).
          format: double
          type: number
        param:
          description: The numeric parameter chosen (a charge's `target`, percent).
          type: string
      required:
      - param
      type: object
    hpom.StateEffects:
      additionalProperties: false
      description: Rover state after a behavior.
      properties:
        position:
          description: Where the rover ends (expression giving a waypoint name).
          type:
          - string
          - 'null'
        work_mode:
          description: The work mode it ends in.
          type:
          - string
          - 'null'
      type: object
    hpom.StatePreconditions:
      additionalProperties: false
      description: Rover state a behavior needs at its start.
      properties:
        position:
          description: The rover must stand here (expression giving a waypoint name) throughout.
          type:
          - string
          - 'null'
        work_mode:
          description: The rover must be in one of these work modes.
          items:
            type: string
          type: array
      type: object
    hpom.StateSets:
      additionalProperties: false
      description: State changes at the end of an instruction.
      properties:
        heading:
          description: New heading, degrees from north through east.
          type:
          - string
          - 'null'
        position:
          description: New rover position (waypoint name or point).
          type:
          - string
          - 'null'
        work_mode:
          description: New work mode.
          type:
          - string
          - 'null'
      type: object
    hpom.SubSequenceItem:
      additionalProperties: false
      description: '`{"sequence": "formal_photos", "args": {...}}`.'
      properties:
        args:
          additionalProperties:
            type: string
          description: Extra names visible inside it, each an expression.
          type: object
        sequence:
          description: The sub-sequence's name.
          type: string
      required:
      - sequence
      type: object
    hpom.SunSample:
      additionalProperties: false
      description: One row of a sun forecast.
      properties:
        azimuth_deg:
          description: Azimuth, degrees from north through east.
          format: double
          type: number
        elevation_deg:
          description: Elevation above the horizon, degrees.
          format: double
          type: number
        time:
          $ref: '#/components/schemas/hpom.UtcTime'
          description: When.
      required:
      - time
      - azimuth_deg
      - elevation_deg
      type: object
    hpom.TelemetryTolerances:
      additionalProperties: false
      description: |-
        Largest differences between a telemetry report and the fine plan's prediction that
        leave the plan standing ([`crate::execution::reconcile`]). Beyond any of them the
        remaining behaviors are planned again from the reported state.

        They are wider than the fine-versus-coarse tolerances on purpose: those compare two
        computations of the same model, these compare the model with the Moon.
      properties:
        energy:
          default: 5.0
          description: Battery charge, percentage points (default 5).
          format: double
          type: number
        heading_deg:
          default: 5.0
          description: Heading, degrees, when the report gives one (default 5).
          format: double
          type: number
        position_m:
          default: 0.5
          description: 'Position, metres (default 0.5: a tenth of a CE-4 traverse leg).'
          format: double
          type: number
        time_s:
          default: 300.0
          description: |-
            Time, seconds: how far a completed behavior's end (or the schedule) may be from the
            plan (default 300).
          format: double
          type: number
      type: object
    hpom.TerrainRef:
      additionalProperties: false
      description: |-
        The terrain team's rasters: a digital elevation model and, optionally, a hazard mask.
        With the CLI each is a GeoTIFF file relative to the scenario; the service takes
        `terrain:ID`, a terrain stored with `POST /api/v1/terrains`.
      properties:
        dem:
          description: |-
            The DEM: one band of float32 elevations in metres, georeferenced in the site frame
            (ModelPixelScale and ModelTiepoint); its nodata value is unknown ground.
          type: string
        hazards:
          description: 'The hazard mask: one band, nonzero where the terrain team flagged a hazard.'
          type:
          - string
          - 'null'
      required:
      - dem
      type: object
    hpom.Tolerances:
      additionalProperties: false
      description: Largest fine-versus-coarse differences that are still consistent.
      properties:
        angle_deg:
          default: 0.5
          description: Angles, degrees.
          format: double
          type: number
        duration_rel:
          default: 0.01
          description: 'Durations: relative part (the tolerance is the larger of the two).'
          format: double
          type: number
        duration_s:
          default: 1.0
          description: 'Durations: absolute part, seconds.'
          format: double
          type: number
        energy:
          default: 0.5
          description: Energies, percentage points.
          format: double
          type: number
        numeric_rel:
          default: 0.01
          description: Other numbers, relative.
          format: double
          type: number
        telemetry:
          $ref: '#/components/schemas/hpom.TelemetryTolerances'
          default:
            energy: 5.0
            heading_deg: 5.0
            position_m: 0.5
            time_s: 300.0
          description: |-
            How far the rover's reported state may be from the fine plan's prediction before
            the rest of the day is planned again (telemetry reconciliation).
      type: object
    hpom.Uncertainty:
      additionalProperties: false
      description: |-
        The relative spread of an instruction's real duration and energy around the computed
        values: the real value is the computed one times a multiplier on `[1 − s, 1 + s]`
        (triangular, see [`crate::margins`]).
      properties:
        duration_rel:
          description: 'Relative spread of the duration, 0 to 1 (default: `tolerances.duration_rel`).'
          format: double
          maximum: 1.0
          minimum: 0.0
          type:
          - number
          - 'null'
        energy_rel:
          description: 'Relative spread of the energy change, 0 to 1 (default: `tolerances.numeric_rel`).'
          format: double
          maximum: 1.0
          minimum: 0.0
          type:
          - number
          - 'null'
      type: object
    hpom.UtcTime:
      description: A UTC instant in ISO 8601, e.g. 2019-12-23T22:31:50.000Z
      pattern: ^\d{4}-\d{2}-\d{2}T\d{2}:\d{2}(:\d{2}(\.\d+)?)?(Z|[+-]\d{2}:?\d{2})$
      type: string
    hpom.Value:
      anyOf:
      - description: '`true` / `false`.'
        type: boolean
      - description: A whole number.
        format: int64
        type: integer
      - description: A real number.
        format: double
        type: number
      - description: Text, an enum member or a waypoint name.
        type: string
      - $ref: '#/components/schemas/hpom.Point'
        description: A point in the local frame.
      - description: A list (a path is a list of points).
        items:
          description: 'A `hpom.Value`, stated as a double `not`: code generators, which cannot type a union that holds itself, read any JSON here'
          not:
            not:
              $ref: '#/components/schemas/hpom.Value'
        type: array
      description: A computed or given value.
    hpom.ValueSource:
      anyOf:
      - description: A number (static).
        format: double
        type: number
      - description: An expression (static), e.g. `"volume_mbit * 1000 / rate_kbps"`.
        type: string
      - $ref: '#/components/schemas/hpom.ConstSource'
        description: '`{"const": v, "dynamic": false}`.'
      - $ref: '#/components/schemas/hpom.ExprSource'
        description: '`{"expr": "...", "dynamic": false}`.'
      - $ref: '#/components/schemas/hpom.ProcedureSource'
        description: '`{"procedure": "path_planner", "inputs": {"to": "to"}, "output": "duration"}`.'
      description: |-
        How a value is obtained: a constant, an expression, or a procedure call. Static values
        are computed once, in the coarse plan; dynamic ones are recomputed whenever the timing of
        the layers above changes (in the fine plan of every iteration).
    hpom.VirtualInstruction:
      additionalProperties: false
      description: 'Layer 4: a parameterised virtual instruction.'
      properties:
        description:
          description: Free text.
          type: string
        duration:
          $ref: '#/components/schemas/hpom.ValueSource'
          description: How long the instruction takes, in seconds (may read the parameters).
        energy:
          anyOf:
          - $ref: '#/components/schemas/hpom.ValueSource'
          - type: 'null'
          description: |-
            Net energy change in percent of the battery (negative: consumed); may read the
            parameters and `duration`. Absent: zero.
        kind:
          $ref: '#/components/schemas/hpom.InstructionKind'
          description: Command, delay or computation.
        name:
          description: Unique name.
          type: string
        params:
          default: []
          description: The parameter table, computed in order (a later parameter may read an earlier one).
          items:
            $ref: '#/components/schemas/hpom.InstructionParam'
          type: array
        sets:
          $ref: '#/components/schemas/hpom.StateSets'
          description: |-
            Rover state the instruction changes when it ends, each an expression over its
            parameters (e.g. `heading` from a drive's final heading).
        uncertainty:
          anyOf:
          - $ref: '#/components/schemas/hpom.Uncertainty'
          - type: 'null'
          description: |-
            How much the real duration and energy draw may differ from the computed ones, for
            the Monte-Carlo margins ([`crate::margins`]). Absent, or a spread absent from it:
            the library's default from its `tolerances`.
      required:
      - name
      - kind
      - duration
      type: object
    hpom.Waypoint:
      additionalProperties: false
      description: A named point.
      properties:
        name:
          description: Name (`S1`, `target`).
          type: string
        x:
          description: Metres east.
          format: double
          type: number
        y:
          description: Metres north.
          format: double
          type: number
      required:
      - name
      - x
      - y
      type: object
    hpom.Window:
      additionalProperties: false
      description: A communication window, both ends included.
      properties:
        end:
          $ref: '#/components/schemas/hpom.UtcTime'
          description: Last instant with a link.
        start:
          $ref: '#/components/schemas/hpom.UtcTime'
          description: First instant with a link.
        uplink_bps:
          description: |-
            Ground-to-rover uplink rate in this window, bits per second (absent: the
            library's `rover.uplink_bps`).
          format: double
          type:
          - number
          - 'null'
      required:
      - start
      - end
      type: object
    hpom.Wing:
      additionalProperties: false
      description: A flat solar wing fixed to the rover body.
      properties:
        area_m2:
          description: Cell area, m².
          format: double
          type: number
        azimuth_deg:
          description: |-
            Direction the normal leans to, degrees clockwise from the rover's forward axis
            (90: right side, 270: left side).
          format: double
          type: number
        efficiency:
          description: Conversion efficiency, 0..1.
          format: double
          type: number
        name:
          description: Name, for reports.
          type: string
        tilt_deg:
          description: Tilt of the wing's normal from the rover's up axis, degrees.
          format: double
          type: number
      required:
      - name
      - area_m2
      - efficiency
      - tilt_deg
      - azimuth_deg
      type: object
  securitySchemes:
    bearer:
      scheme: bearer
      type: http
info:
  description: 'Planning service for teleoperated planetary rovers. Every error has the body {code, message, details}. Authentication: `Authorization: Bearer KEY` with a key of role viewer (read, validate), operator (plan, jobs) or admin (libraries); a server without configured keys accepts every request and listens on loopback only.'
  license:
    name: Apache-2.0
  title: hpom
  version: 0.1.0
openapi: 3.1.0
paths:
  /api/v1/audit:
    get:
      operationId: list_audit
      parameters:
      - description: Only entries after this `seq` (the `next` of the previous page).
        in: query
        name: after
        required: false
        schema:
          format: int64
          minimum: 0
          type: integer
      - description: At most this many (1 to 1000, default 100).
        in: query
        name: limit
        required: false
        schema:
          format: int32
          maximum: 1000
          minimum: 1
          type: integer
      - description: Only this actor's writes (an API key holder's name).
        in: query
        name: actor
        required: false
        schema:
          type: string
      - description: Only writes to this session.
        in: query
        name: session
        required: false
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/AuditList'
          description: A page of the trail, oldest first
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: A bad query (invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: The key's role is below admin
      security:
      - bearer: []
      summary: 'The audit trail: every write the API answered with success, in order.'
      tags:
      - audit
  /api/v1/jobs:
    get:
      operationId: list_jobs
      parameters:
      - description: At most this many items (1 to 200, default 50).
        in: query
        name: limit
        required: false
        schema:
          format: int32
          maximum: 200
          minimum: 1
          type: integer
      - description: 'The `next` cursor of the previous page: only items older than it.'
        in: query
        name: before
        required: false
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
          description: A page of jobs
          links:
            create_job_session:
              operationId: create_job_session
              parameters:
                path.id: $response.body#/items/0/id
            create_session:
              operationId: create_session
              requestBody:
                job_id: $response.body#/items/0/id
            get_job:
              operationId: get_job
              parameters:
                path.id: $response.body#/items/0/id
            list_job_sessions:
              operationId: list_job_sessions
              parameters:
                path.id: $response.body#/items/0/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad query (code invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
      security:
      - bearer: []
      summary: Lists jobs, newest first.
      tags:
      - jobs
    post:
      operationId: create_job
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NewJobRequest'
        required: true
      responses:
        '201':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobView'
          description: Created
          headers:
            location:
              description: The job's URL
              schema:
                type: string
          links:
            create_job_session:
              operationId: create_job_session
              parameters:
                path.id: $response.body#/id
            create_session:
              operationId: create_session
              requestBody:
                job_id: $response.body#/id
            get_job:
              operationId: get_job
              parameters:
                path.id: $response.body#/id
            list_job_sessions:
              operationId: list_job_sessions
              parameters:
                path.id: $response.body#/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '413':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Body over the limit
        '415':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not JSON
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Wrong fields or types (invalid_body), limits out of range (invalid_limits), no such library (unknown_library), a `map.terrain` raster that is no stored terrain (unknown_terrain), a scenario the HPOM core refuses or whose rasters do not fit it (invalid_scenario, every fault's JSON pointer in details.errors)
      security:
      - bearer: []
      summary: Creates a job.
      tags:
      - jobs
  /api/v1/jobs/{id}:
    get:
      operationId: get_job
      parameters:
      - description: The job's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobView'
          description: The job
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such job
      security:
      - bearer: []
      summary: One job.
      tags:
      - jobs
  /api/v1/jobs/{id}/sessions:
    get:
      operationId: list_job_sessions
      parameters:
      - description: The job's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: At most this many items (1 to 200, default 50).
        in: query
        name: limit
        required: false
        schema:
          format: int32
          maximum: 200
          minimum: 1
          type: integer
      - description: 'The `next` cursor of the previous page: only items older than it.'
        in: query
        name: before
        required: false
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionList'
          description: A page of the job's sessions
          links:
            compare_options:
              operationId: compare_options
              parameters:
                path.id: $response.body#/items/0/id
              requestBody:
                revision: $response.body#/items/0/revision
            get_artifact:
              operationId: get_artifact
              parameters:
                path.id: $response.body#/items/0/id
                path.n: $response.body#/items/0/iteration
            get_commands:
              operationId: get_commands
              parameters:
                path.id: $response.body#/items/0/id
            get_commands_csv:
              operationId: get_commands_csv
              parameters:
                path.id: $response.body#/items/0/id
            get_comparison:
              operationId: get_comparison
              parameters:
                path.id: $response.body#/items/0/id
            get_day_seqjson:
              operationId: get_day_seqjson
              parameters:
                path.id: $response.body#/items/0/id
            get_iteration:
              operationId: get_iteration
              parameters:
                path.id: $response.body#/items/0/id
                path.n: $response.body#/items/0/iteration
            get_iteration_diff:
              operationId: get_iteration_diff
              parameters:
                path.id: $response.body#/items/0/id
                path.n: $response.body#/items/0/iteration
            get_margins:
              operationId: get_margins
              parameters:
                path.id: $response.body#/items/0/id
                path.n: $response.body#/items/0/iteration
            get_package_seqjson:
              operationId: get_package_seqjson
              parameters:
                path.id: $response.body#/items/0/id
            get_reconciliation:
              operationId: get_reconciliation
              parameters:
                path.id: $response.body#/items/0/id
            get_session:
              operationId: get_session
              parameters:
                path.id: $response.body#/items/0/id
            get_timeline:
              operationId: get_timeline
              parameters:
                path.id: $response.body#/items/0/id
                path.n: $response.body#/items/0/iteration
            get_uplink:
              operationId: get_uplink
              parameters:
                path.id: $response.body#/items/0/id
            list_iterations:
              operationId: list_iterations
              parameters:
                path.id: $response.body#/items/0/id
            post_telemetry:
              operationId: post_telemetry
              parameters:
                path.id: $response.body#/items/0/id
              requestBody:
                revision: $response.body#/items/0/revision
            session_action:
              operationId: session_action
              parameters:
                path.id: $response.body#/items/0/id
              requestBody:
                revision: $response.body#/items/0/revision
            session_events:
              operationId: session_events
              parameters:
                path.id: $response.body#/items/0/id
            sign_off:
              operationId: sign_off
              parameters:
                path.id: $response.body#/items/0/id
              requestBody:
                revision: $response.body#/items/0/revision
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id), or a bad query (invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such job
      security:
      - bearer: []
      summary: Lists the sessions of a job, newest first.
      tags:
      - sessions
    post:
      operationId: create_job_session
      parameters:
      - description: The job's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '201':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
          description: Created
          headers:
            location:
              description: The session's URL
              schema:
                type: string
          links:
            compare_options:
              operationId: compare_options
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            get_artifact:
              operationId: get_artifact
              parameters:
                path.id: $response.body#/id
            get_commands:
              operationId: get_commands
              parameters:
                path.id: $response.body#/id
            get_commands_csv:
              operationId: get_commands_csv
              parameters:
                path.id: $response.body#/id
            get_comparison:
              operationId: get_comparison
              parameters:
                path.id: $response.body#/id
            get_day_seqjson:
              operationId: get_day_seqjson
              parameters:
                path.id: $response.body#/id
            get_iteration:
              operationId: get_iteration
              parameters:
                path.id: $response.body#/id
            get_iteration_diff:
              operationId: get_iteration_diff
              parameters:
                path.id: $response.body#/id
            get_margins:
              operationId: get_margins
              parameters:
                path.id: $response.body#/id
            get_package_seqjson:
              operationId: get_package_seqjson
              parameters:
                path.id: $response.body#/id
            get_reconciliation:
              operationId: get_reconciliation
              parameters:
                path.id: $response.body#/id
            get_session:
              operationId: get_session
              parameters:
                path.id: $response.body#/id
            get_timeline:
              operationId: get_timeline
              parameters:
                path.id: $response.body#/id
            get_uplink:
              operationId: get_uplink
              parameters:
                path.id: $response.body#/id
            list_iterations:
              operationId: list_iterations
              parameters:
                path.id: $response.body#/id
            post_telemetry:
              operationId: post_telemetry
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_action:
              operationId: session_action
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_events:
              operationId: session_events
              parameters:
                path.id: $response.body#/id
            sign_off:
              operationId: sign_off
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such job
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Stage 1 refuses the scenario (code invalid_scenario)
      security:
      - bearer: []
      summary: Starts a session for a job, at stage 1 (operation planning, waiting for the operator).
      tags:
      - sessions
  /api/v1/libraries:
    get:
      operationId: list_libraries
      parameters:
      - description: Only versions of the library of this name.
        in: query
        name: name
        required: false
        schema:
          type: string
      - description: At most this many items (1 to 200, default 50).
        in: query
        name: limit
        required: false
        schema:
          format: int32
          maximum: 200
          minimum: 1
          type: integer
      - description: The `next` cursor of the previous page.
        in: query
        name: before
        required: false
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryList'
          description: A page of versions
          links:
            get_library:
              operationId: get_library
              parameters:
                path.id: $response.body#/items/0/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad query (code invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
      security:
      - bearer: []
      summary: Lists library versions, newest first.
      tags:
      - libraries
    post:
      operationId: create_library
      parameters:
      - description: |-
          The version to store the document under (1 to 100 characters; default `1`). The
          document's own `version` is its format version, so the stored version is named here.
        in: query
        name: version
        required: false
        schema:
          maxLength: 100
          minLength: 1
          pattern: \S
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/hpom.Library'
        description: An HPOM domain library (format hpom-library)
        required: true
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryView'
          description: This exact version was already stored
          links:
            get_library:
              operationId: get_library
              parameters:
                path.id: $response.body#/id
        '201':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryView'
          description: Stored
          headers:
            location:
              description: The new version's URL
              schema:
                type: string
          links:
            get_library:
              operationId: get_library
              parameters:
                path.id: $response.body#/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: The version exists with another document (code library_version_exists)
        '413':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Body over the limit
        '415':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not JSON
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a valid library (code invalid_library, every fault's JSON pointer in details.errors)
      security:
      - bearer: []
      summary: |-
        Stores a library version. The same name, version and document again is a no-op (200);
        the same name and version with another document is refused (409): versions are immutable.
      tags:
      - libraries
  /api/v1/libraries/{id}:
    get:
      operationId: get_library
      parameters:
      - description: The version's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LibraryView'
          description: The version
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such version
      security:
      - bearer: []
      summary: One library version, with its document.
      tags:
      - libraries
  /api/v1/plan:
    get:
      operationId: list_planning_runs
      parameters:
      - description: At most this many items (1 to 200, default 50).
        in: query
        name: limit
        required: false
        schema:
          format: int32
          maximum: 200
          minimum: 1
          type: integer
      - description: 'The `next` cursor of the previous page: only items older than it.'
        in: query
        name: before
        required: false
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunList'
          description: A page of runs
          links:
            cancel_planning_run:
              operationId: cancel_planning_run
              parameters:
                path.id: $response.body#/items/0/id
            get_planning_run:
              operationId: get_planning_run
              parameters:
                path.id: $response.body#/items/0/id
            planning_run_events:
              operationId: planning_run_events
              parameters:
                path.id: $response.body#/items/0/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad query (code invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
      security:
      - bearer: []
      summary: Lists planning runs, newest first.
      tags:
      - planning
    post:
      operationId: create_planning_run
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PlanRequest'
        required: true
      responses:
        '202':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
          description: Queued
          headers:
            location:
              description: The run's URL
              schema:
                type: string
          links:
            cancel_planning_run:
              operationId: cancel_planning_run
              parameters:
                path.id: $response.body#/id
            get_planning_run:
              operationId: get_planning_run
              parameters:
                path.id: $response.body#/id
            planning_run_events:
              operationId: planning_run_events
              parameters:
                path.id: $response.body#/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '413':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Body over the limit
        '415':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not JSON
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad PDDL (invalid_pddl), wrong fields (invalid_body) or limits (invalid_limits)
        '503':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: The queue is full (queue_full)
      security:
      - bearer: []
      summary: |-
        Queues a planning run. The domain and problem are parsed and checked first: faults are a
        422 `invalid_pddl` whose `details.diagnostics` give file, line, column and message.
      tags:
      - planning
  /api/v1/plan/{id}:
    delete:
      operationId: cancel_planning_run
      parameters:
      - description: The run's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
          description: Cancelled (it was queued)
        '202':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
          description: Cancellation requested (it is running)
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such run
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Already finished (code run_finished)
      security:
      - bearer: []
      summary: |-
        Cancels a planning run. A queued run is cancelled at once (200, status `cancelled`); a
        running one stops within moments (202, `cancel_requested`; watch its status or events).
      tags:
      - planning
    get:
      operationId: get_planning_run
      parameters:
      - description: The run's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/RunView'
          description: The run
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such run
      security:
      - bearer: []
      summary: 'One planning run: status, progress, result.'
      tags:
      - planning
  /api/v1/plan/{id}/events:
    get:
      operationId: planning_run_events
      parameters:
      - description: The run's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: Resume after this event
        in: header
        name: last-event-id
        required: false
        schema:
          format: int64
          minimum: 0
          type: integer
      - description: Start after this event number (the `Last-Event-ID` header, if sent, wins).
        in: query
        name: after
        required: false
        schema:
          format: int64
          minimum: 0
          type: integer
      responses:
        '200':
          content:
            text/event-stream:
              schema:
                $ref: '#/components/schemas/ServerSentEvent'
          description: The events (each with id, event and data)
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad id or Last-Event-ID
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such run
      security:
      - bearer: []
      summary: |-
        The run's events as server-sent events: `status` (`{"status": ...}` at every change),
        `progress` (about once a second while solving), `plan_found` (each improved plan), and
        `cancel_requested`. Each event's id is its number; reconnect with `Last-Event-ID` to
        resume. The stream ends after the run's final status.
      tags:
      - planning
  /api/v1/sessions:
    get:
      operationId: list_sessions
      parameters:
      - description: Only sessions with this status.
        in: query
        name: status
        required: false
        schema:
          description: A session's status, as a filter.
          enum:
          - waiting_operator
          - running
          - finished
          type: string
      - description: Only sessions at this stage.
        in: query
        name: stage
        required: false
        schema:
          description: A session's stage, as a filter.
          enum:
          - operation_planning
          - coarse_behaviors
          - instruction_generation
          - instruction_expansion
          - problem_construction
          - solving
          - consistency_analysis
          - awaiting_revision
          - accepted
          - cancelled
          - failed
          type: string
      - description: Only sessions waiting for an operator (an action) or a worker (a stage running).
        in: query
        name: waiting_for
        required: false
        schema:
          description: Whom a session waits for, as a filter.
          enum:
          - operator
          - worker
          type: string
      - description: Only this job's sessions.
        in: query
        name: job
        required: false
        schema:
          format: uuid
          type: string
      - description: 'The `next` cursor of the previous page: only sessions older than it.'
        in: query
        name: after
        required: false
        schema:
          format: uuid
          type: string
      - description: At most this many (1 to 200, default 50).
        in: query
        name: limit
        required: false
        schema:
          format: int32
          maximum: 200
          minimum: 1
          type: integer
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionList'
          description: A page of sessions
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: An unknown status, stage or waiting_for, or a bad limit (invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
      security:
      - bearer: []
      summary: |-
        Lists sessions across jobs, newest first, by status, stage, what they wait for, or job:
        where an operator finds their work.
      tags:
      - sessions
    post:
      operationId: create_session
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/NewSessionRequest'
        required: true
      responses:
        '201':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
          description: Created
          headers:
            location:
              description: The session's URL
              schema:
                type: string
          links:
            compare_options:
              operationId: compare_options
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            get_artifact:
              operationId: get_artifact
              parameters:
                path.id: $response.body#/id
            get_commands:
              operationId: get_commands
              parameters:
                path.id: $response.body#/id
            get_commands_csv:
              operationId: get_commands_csv
              parameters:
                path.id: $response.body#/id
            get_comparison:
              operationId: get_comparison
              parameters:
                path.id: $response.body#/id
            get_day_seqjson:
              operationId: get_day_seqjson
              parameters:
                path.id: $response.body#/id
            get_iteration:
              operationId: get_iteration
              parameters:
                path.id: $response.body#/id
            get_iteration_diff:
              operationId: get_iteration_diff
              parameters:
                path.id: $response.body#/id
            get_margins:
              operationId: get_margins
              parameters:
                path.id: $response.body#/id
            get_package_seqjson:
              operationId: get_package_seqjson
              parameters:
                path.id: $response.body#/id
            get_reconciliation:
              operationId: get_reconciliation
              parameters:
                path.id: $response.body#/id
            get_session:
              operationId: get_session
              parameters:
                path.id: $response.body#/id
            get_timeline:
              operationId: get_timeline
              parameters:
                path.id: $response.body#/id
            get_uplink:
              operationId: get_uplink
              parameters:
                path.id: $response.body#/id
            list_iterations:
              operationId: list_iterations
              parameters:
                path.id: $response.body#/id
            post_telemetry:
              operationId: post_telemetry
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_action:
              operationId: session_action
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_events:
              operationId: session_events
              parameters:
                path.id: $response.body#/id
            sign_off:
              operationId: sign_off
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such job
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Wrong fields (invalid_body) or a scenario stage 1 refuses (invalid_scenario)
      security:
      - bearer: []
      summary: Starts a session for the job named in the body.
      tags:
      - sessions
  /api/v1/sessions/{id}:
    get:
      operationId: get_session
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: |-
          `summary` (default: the operator's view of the state) or `full` (the whole machine
          state, with the plans and the iteration history).
        in: query
        name: view
        required: false
        schema:
          description: How much of the machine state `GET /api/v1/sessions/{id}` gives.
          enum:
          - summary
          - full
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
          description: The session
          links:
            compare_options:
              operationId: compare_options
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            get_artifact:
              operationId: get_artifact
              parameters:
                path.id: $response.body#/id
                path.n: $response.body#/iteration
            get_commands:
              operationId: get_commands
              parameters:
                path.id: $response.body#/id
            get_commands_csv:
              operationId: get_commands_csv
              parameters:
                path.id: $response.body#/id
            get_comparison:
              operationId: get_comparison
              parameters:
                path.id: $response.body#/id
            get_day_seqjson:
              operationId: get_day_seqjson
              parameters:
                path.id: $response.body#/id
            get_iteration:
              operationId: get_iteration
              parameters:
                path.id: $response.body#/id
                path.n: $response.body#/iteration
            get_iteration_diff:
              operationId: get_iteration_diff
              parameters:
                path.id: $response.body#/id
                path.n: $response.body#/iteration
            get_margins:
              operationId: get_margins
              parameters:
                path.id: $response.body#/id
                path.n: $response.body#/iteration
            get_package_seqjson:
              operationId: get_package_seqjson
              parameters:
                path.id: $response.body#/id
            get_reconciliation:
              operationId: get_reconciliation
              parameters:
                path.id: $response.body#/id
            get_timeline:
              operationId: get_timeline
              parameters:
                path.id: $response.body#/id
                path.n: $response.body#/iteration
            get_uplink:
              operationId: get_uplink
              parameters:
                path.id: $response.body#/id
            list_iterations:
              operationId: list_iterations
              parameters:
                path.id: $response.body#/id
            post_telemetry:
              operationId: post_telemetry
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_action:
              operationId: session_action
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_events:
              operationId: session_events
              parameters:
                path.id: $response.body#/id
            sign_off:
              operationId: sign_off
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id), or an unknown view (invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
      security:
      - bearer: []
      summary: 'One session: stage, status, revision, iteration, what it waits for, last error.'
      tags:
      - sessions
  /api/v1/sessions/{id}/actions:
    post:
      operationId: session_action
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ActionRequest'
        required: true
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SessionView'
          description: Applied; the session after it
          links:
            compare_options:
              operationId: compare_options
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            get_artifact:
              operationId: get_artifact
              parameters:
                path.id: $response.body#/id
            get_commands:
              operationId: get_commands
              parameters:
                path.id: $response.body#/id
            get_commands_csv:
              operationId: get_commands_csv
              parameters:
                path.id: $response.body#/id
            get_comparison:
              operationId: get_comparison
              parameters:
                path.id: $response.body#/id
            get_day_seqjson:
              operationId: get_day_seqjson
              parameters:
                path.id: $response.body#/id
            get_iteration:
              operationId: get_iteration
              parameters:
                path.id: $response.body#/id
            get_iteration_diff:
              operationId: get_iteration_diff
              parameters:
                path.id: $response.body#/id
            get_margins:
              operationId: get_margins
              parameters:
                path.id: $response.body#/id
            get_package_seqjson:
              operationId: get_package_seqjson
              parameters:
                path.id: $response.body#/id
            get_reconciliation:
              operationId: get_reconciliation
              parameters:
                path.id: $response.body#/id
            get_session:
              operationId: get_session
              parameters:
                path.id: $response.body#/id
            get_timeline:
              operationId: get_timeline
              parameters:
                path.id: $response.body#/id
            get_uplink:
              operationId: get_uplink
              parameters:
                path.id: $response.body#/id
            list_iterations:
              operationId: list_iterations
              parameters:
                path.id: $response.body#/id
            post_telemetry:
              operationId: post_telemetry
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_action:
              operationId: session_action
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
            session_events:
              operationId: session_events
              parameters:
                path.id: $response.body#/id
            sign_off:
              operationId: sign_off
              parameters:
                path.id: $response.body#/id
              requestBody:
                revision: $response.body#/revision
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON or not a UUID
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: A stale revision (code stale_revision, details.current), or an action the stage does not allow (code not_allowed_in_<stage>, details.stage and reason)
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Wrong fields or types (invalid_body)
      security:
      - bearer: []
      summary: |-
        An operator action. The transition and its outputs are committed in one transaction,
        only if the session is still at `revision`.
      tags:
      - sessions
  /api/v1/sessions/{id}/commands:
    get:
      operationId: get_commands
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CommandSequence'
          description: The time-tagged commands still to uplink, with their hash and sign-off
          headers:
            x-plan-sha256:
              description: SHA-256 of the commands.csv bytes of this sequence
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not accepted (code not_accepted)
      security:
      - bearer: []
      summary: The accepted command sequence as JSON.
      tags:
      - sessions
  /api/v1/sessions/{id}/commands.csv:
    get:
      operationId: get_commands_csv
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            text/csv:
              schema:
                type: string
          description: CSV with a header row
          headers:
            x-plan-sha256:
              description: SHA-256 of these bytes
              schema:
                type: string
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not accepted (code not_accepted)
      security:
      - bearer: []
      summary: |-
        The accepted command sequence as CSV: `seq,start,end,behavior_id,name,params` (params
        as JSON), with a command dictionary followed by `stem,bytes,package,window`; the bytes a
        sign-off hashes.
      tags:
      - sessions
  /api/v1/sessions/{id}/compare:
    get:
      operationId: get_comparison
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CompareResponse'
          description: The newest comparison
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: None compared yet (code no_comparison)
      security:
      - bearer: []
      summary: The newest comparison stored with the session.
      tags:
      - sessions
    post:
      operationId: compare_options
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CompareRequest'
        required: true
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CompareResponse'
          description: The rows, stored with the session
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON or not a UUID
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: A stale revision (code stale_revision, details.current), or a stage that is not operation_planning or awaiting_revision, or a stage running (code compare_not_allowed, details.stage)
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Wrong fields or types (invalid_body), or operations stage 1 refuses (invalid_operations)
      security:
      - bearer: []
      summary: |-
        Compares every option of the session's operations (stage 1, or awaiting revision): one
        row per (operation, option), each the whole loop run as `hpom run` runs it. The rows are
        stored with the session.
      tags:
      - sessions
  /api/v1/sessions/{id}/events:
    get:
      operationId: session_events
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: Resume after this event number (the `Last-Event-ID` header wins).
        in: query
        name: after
        required: false
        schema:
          format: int64
          minimum: 0
          type: integer
      - description: Resume after this event
        in: header
        name: last-event-id
        required: false
        schema:
          format: int64
          minimum: 0
          type: integer
      responses:
        '200':
          content:
            text/event-stream:
              schema:
                $ref: '#/components/schemas/ServerSentEvent'
          description: The events (each with id, event and data)
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad Last-Event-ID
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
      security:
      - bearer: []
      summary: |-
        The session's events as server-sent events: `stage` (every transition), `planner_progress`,
        `report_ready`. Resumable with `Last-Event-ID`.
      tags:
      - sessions
  /api/v1/sessions/{id}/iterations:
    get:
      operationId: list_iterations
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/IterationList'
          description: The iterations, in order
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
      security:
      - bearer: []
      summary: The iterations of a session.
      tags:
      - sessions
  /api/v1/sessions/{id}/iterations/{n}:
    get:
      operationId: get_iteration
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The iteration, from 1
        in: path
        name: n
        required: true
        schema:
          format: int64
          minimum: 1
          type: integer
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/IterationView'
          description: The iteration
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session or iteration
      security:
      - bearer: []
      summary: One iteration and its artifacts.
      tags:
      - sessions
  /api/v1/sessions/{id}/iterations/{n}/diff:
    get:
      operationId: get_iteration_diff
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The later iteration, from 1
        in: path
        name: n
        required: true
        schema:
          format: int64
          minimum: 1
          type: integer
      - description: The earlier iteration to compare with (from 1; default `n - 1`).
        in: query
        name: against
        required: false
        schema:
          format: int64
          minimum: 1
          type: integer
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DiffView'
          description: The changes
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad id or query (codes invalid_id, invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session or iteration
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: '`against` is not an earlier iteration (code invalid_against)'
      security:
      - bearer: []
      summary: |-
        What changed between iteration `against` (default `n - 1`) and iteration `n`: behaviors
        added or removed, start, duration and energy shifts of the fine plan, what the later
        iteration was planned with (fed-back values, pins), the report's verdict — each with its
        cause.
      tags:
      - sessions
  /api/v1/sessions/{id}/iterations/{n}/margins:
    get:
      operationId: get_margins
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The iteration, from 1
        in: path
        name: n
        required: true
        schema:
          format: int64
          minimum: 1
          type: integer
      - description: Number of samples, 1 to 100000 (default 10000).
        in: query
        name: samples
        required: false
        schema:
          format: int32
          maximum: 100000
          minimum: 1
          type: integer
      - description: |-
          Seed of the PRNG (ChaCha8), 0 to 2^63 - 1, default 1: one seed gives one result.
          (The document's integers are 64-bit signed, so the seed's range is theirs.)
        in: query
        name: seed
        required: false
        schema:
          format: int64
          maximum: 9223372036854775807
          minimum: 0
          type: integer
      - description: 'Scales every instruction''s spread, 0 to 10 (default 1; 0: none).'
        in: query
        name: spread
        required: false
        schema:
          format: double
          maximum: 10
          minimum: 0
          type: number
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/MarginsBody'
          description: The fine plan's margins
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session or iteration, or the iteration has no fine plan
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: A parameter out of range
      security:
      - bearer: []
      summary: |-
        The Monte-Carlo margins of the iteration's fine plan executed as scheduled: per behavior
        the probability of missing its window and of hitting the energy floor and its slack's
        percentiles, and `p_success`, the probability that none of this happens anywhere. Each
        instruction's duration and energy vary around their computed values by the library's
        spreads (`uncertainty`, default from `tolerances`) times `spread`; deterministic for one
        `seed`; `spread=0` gives `p_success` 1 for an accepted plan. 404 when the iteration has no
        fine plan.
      tags:
      - sessions
  /api/v1/sessions/{id}/iterations/{n}/timeline:
    get:
      operationId: get_timeline
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The iteration, from 1
        in: path
        name: n
        required: true
        schema:
          format: int64
          minimum: 1
          type: integer
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Timeline'
          description: The iteration's plan in time
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session or iteration
      security:
      - bearer: []
      summary: |-
        One iteration's plan in time: the job's communication windows (0-based `index`), the fine
        plan's behaviors — each with exactly the fields of `hpom run --format json` plus
        `instructions` and, when the iteration has a coarse plan, `coarse: {start, end}` — the
        charge over time (`energy`), the `floor` and each behavior's `thresholds`. All times ISO 8601
        UTC with milliseconds.
      tags:
      - sessions
  /api/v1/sessions/{id}/iterations/{n}/{artifact}:
    get:
      operationId: get_artifact
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The iteration, from 1
        in: path
        name: n
        required: true
        schema:
          format: int64
          minimum: 1
          type: integer
      - description: The artifact's name
        in: path
        name: artifact
        required: true
        schema:
          description: The artifacts of an iteration, by the name in their URL.
          enum:
          - coarse_plan
          - planner_output
          - fine_plan
          - report
          - domain.pddl
          - problem.pddl
          - domain.extended.pddl
          - problem.extended.pddl
          type: string
      - description: 'For `domain.pddl` and `problem.pddl`: `standard` (default) or `extended`.'
        in: query
        name: form
        required: false
        schema:
          description: The form of a PDDL artifact.
          enum:
          - standard
          - extended
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                type: object
            text/plain:
              schema:
                type: string
          description: The artifact (JSON, or text/plain for PDDL)
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad form (code invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session, iteration, artifact, or not made yet
      security:
      - bearer: []
      summary: |-
        One artifact of an iteration: `coarse_plan`, `planner_output`, `fine_plan`, `report`
        (JSON), `domain.pddl`, `problem.pddl` (text; `?form=extended` for the extended form, also
        `domain.extended.pddl`, `problem.extended.pddl`).
      tags:
      - sessions
  /api/v1/sessions/{id}/reconciliation:
    get:
      operationId: get_reconciliation
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReconciliationView'
          description: The latest reconciliation
        '400':
          $ref: '#/components/responses/BadRequest'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No telemetry yet (code no_telemetry)
      security:
      - bearer: []
      summary: |-
        The latest telemetry reconciliation of a session (earlier ones stay in the session's
        history, `GET /api/v1/sessions/{id}?view=full`, `reconciliations`).
      tags:
      - sessions
  /api/v1/sessions/{id}/signoff:
    post:
      operationId: sign_off
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SignoffRequest'
        required: true
      responses:
        '201':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SignoffView'
          description: Signed
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON or not a UUID
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: The key's role is below operator
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: A stale revision (stale_revision), or not accepted (not_allowed_in_<stage>)
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Wrong fields (invalid_body), an empty or too long name (invalid_signoff, /by)
      security:
      - bearer: []
      summary: |-
        Signs the accepted command sequence off: records the SHA-256 of the exact bytes
        `commands.csv` serves for the current iteration, who signed and when. Any later plan
        (a revision, a round from telemetry) is unsigned until signed again.
      tags:
      - sessions
  /api/v1/sessions/{id}/telemetry:
    post:
      operationId: post_telemetry
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/TelemetryRequest'
        required: true
      responses:
        '202':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TelemetryAccepted'
          description: Reconciled; a new round runs when `reconciliation.replanned`
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON or not a UUID
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: The key's role is below operator
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: A stale revision (stale_revision), or not accepted (not_allowed_in_<stage>)
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMediaType'
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Wrong fields (invalid_body), or a report that does not fit the plan (invalid_telemetry; details.errors[0].path names the field)
      security:
      - bearer: []
      summary: |-
        Takes a telemetry report of an accepted (or signed) session: reconciles it with the fine
        plan and, when anything is beyond the library's tolerances, starts a new planning round
        from the reported state (the completed behaviors are history; stages 4–7 run in the
        session's workers, ending accepted or awaiting revision). A report that does not fit
        (an unknown behavior, a time before the session's start, a list out of plan order, ...)
        changes nothing: 422 naming the field.
      tags:
      - sessions
  /api/v1/sessions/{id}/uplink:
    get:
      operationId: get_uplink
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/UplinkView'
          description: The packages in time order, their hashes and every window's capacity and use
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not accepted (code not_accepted)
      security:
      - bearer: []
      summary: The uplink packages of the accepted commands, their hashes and the windows' use.
      tags:
      - sessions
  /api/v1/sessions/{id}/uplink/day.seq.json:
    get:
      operationId: get_day_seqjson
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                type: object
          description: The day as SeqJSON (seq-json-schema 1.3)
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not accepted (code not_accepted)
      security:
      - bearer: []
      summary: |-
        The whole day's commands as one SeqJSON sequence (`{name}-day`), with the packages and
        the signed hashes in the metadata.
      tags:
      - sessions
  /api/v1/sessions/{id}/uplink/{k}/seq.json:
    get:
      operationId: get_package_seqjson
      parameters:
      - description: The session's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The package, from 1
        in: path
        name: k
        required: true
        schema:
          format: int64
          minimum: 1
          type: integer
      responses:
        '200':
          content:
            application/json:
              schema:
                type: object
          description: The package as SeqJSON (seq-json-schema 1.3)
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID or not a whole number (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such session, or no such package
        '409':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not accepted (code not_accepted)
      security:
      - bearer: []
      summary: |-
        Uplink package `k` as a NASA-AMMOS SeqJSON sequence (`{name}-package-{k}`): one command
        step per command with its stem, absolute time tag and typed arguments; the package's
        window, uplink times, size and hash in the metadata.
      tags:
      - sessions
  /api/v1/stages:
    get:
      operationId: list_stages
      responses:
        '200':
          content:
            application/json:
              schema:
                items:
                  $ref: '#/components/schemas/StageInfo'
                type: array
          description: Every stage, the seven numbered ones first
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
      security:
      - bearer: []
      summary: |-
        Every stage: the seven of SPEC §4 in order, then `awaiting_revision`, `accepted`,
        `cancelled` and `failed`.
      tags:
      - sessions
  /api/v1/terrains:
    post:
      operationId: create_terrain
      parameters:
      - description: 'What the GeoTIFF is: `dem` (the default) or `hazards`.'
        in: query
        name: kind
        required: false
        schema:
          $ref: '#/components/schemas/TerrainKind'
      requestBody:
        content:
          image/tiff:
            schema:
              $ref: '#/components/schemas/GeoTiff'
        description: The GeoTIFF file, at most `--max-terrain-bytes` (64 MiB by default)
        required: true
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TerrainView'
          description: These bytes were already stored as this kind
          links:
            get_terrain:
              operationId: get_terrain
              parameters:
                path.id: $response.body#/id
            get_terrain_elevation:
              operationId: get_terrain_elevation
              parameters:
                path.id: $response.body#/id
        '201':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TerrainView'
          description: Stored
          headers:
            location:
              description: The terrain's URL
              schema:
                type: string
          links:
            get_terrain:
              operationId: get_terrain
              parameters:
                path.id: $response.body#/id
            get_terrain_elevation:
              operationId: get_terrain_elevation
              parameters:
                path.id: $response.body#/id
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad query (code invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '413':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Body over `--max-terrain-bytes` (code payload_too_large, details.limit)
        '415':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: 'Not `content-type: image/tiff` (code unsupported_media_type)'
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a readable single-band GeoTIFF of this kind, or more cells than `--max-terrain-cells` (code invalid_terrain, the decoder's reason in details.reason)
      security:
      - bearer: []
      summary: |-
        Stores a terrain: the body is a single-band GeoTIFF (a DEM of float32 or float64
        elevations, or with `?kind=hazards` a mask whose nonzero cells are hazards), placed by
        ModelPixelScale and ModelTiepoint or a ModelTransformation without rotation, square cells.
        The same bytes of the same kind again are the stored terrain (200).
      tags:
      - terrains
  /api/v1/terrains/{id}:
    get:
      operationId: get_terrain
      parameters:
      - description: The terrain's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TerrainView'
          description: The terrain
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such terrain
      security:
      - bearer: []
      summary: One terrain's metadata.
      tags:
      - terrains
  /api/v1/terrains/{id}/elevation:
    get:
      operationId: get_terrain_elevation
      parameters:
      - description: The terrain's id
        in: path
        name: id
        required: true
        schema:
          format: uuid
          type: string
      - description: The longer side of the preview at most, in cells (1 to 1024, default 256).
        in: query
        name: max_side
        required: false
        schema:
          format: int32
          maximum: 1024
          minimum: 1
          type: integer
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ElevationView'
          description: The downsampled grid
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not a UUID (code invalid_id) or max_side out of range (invalid_query)
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '404':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: No such terrain
      security:
      - bearer: []
      summary: |-
        A terrain downsampled for the console's map: blocks of whole cells, the longer side at
        most `max_side`; a DEM's mean elevations (null: unknown), a hazard mask's 0/1 (1: any
        hazard in the block).
      tags:
      - terrains
  /api/v1/validate:
    post:
      operationId: validate_plan
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ValidateRequest'
        required: true
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ValidateResponse'
          description: The verdict
        '400':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Malformed JSON
        '401':
          $ref: '#/components/responses/Unauthorized'
        '403':
          $ref: '#/components/responses/Forbidden'
        '413':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Body over the limit
        '415':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Not JSON
        '422':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: Bad PDDL or plan text (invalid_pddl), wrong fields (invalid_body), bad tolerance (invalid_tolerance)
      security:
      - bearer: []
      summary: |-
        Validates a plan with VAL's semantics (`Validate -t 0.001` by default). An invalid plan is
        a 200 with `valid: false` and the first failure; PDDL or plan text that does not parse or
        check is a 422 `invalid_pddl` with file, line and column.
      tags:
      - planning
  /healthz:
    get:
      operationId: healthz
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
          description: The server is alive
      summary: 'Liveness: the process answers.'
      tags:
      - health
  /readyz:
    get:
      operationId: readyz
      responses:
        '200':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
          description: Ready to serve
        '503':
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
          description: The database does not answer
      summary: 'Readiness: the database answers.'
      tags:
      - health
tags:
- description: Liveness and readiness
  name: health
- description: HPOM domain libraries (immutable versions)
  name: libraries
- description: Scenarios to plan
  name: jobs
- description: 'The audit trail: who did what, in order'
  name: audit
- description: GeoTIFF DEMs and hazard masks that scenarios name as terrain:ID
  name: terrains
- description: 'HITL sessions: the HPOM state machine, iterations, artifacts, command sequences'
  name: sessions
- description: Direct planning and validation of PDDL
  name: planning
