openapi: 3.1.0
# The API of `desliver serve`, served by the daemon itself at
# GET /v1/openapi.yaml. The request examples marked "# example: NAME" are
# submitted by tests/http/test_http.sh, so they are kept on one line each.
info:
  title: desliver
  version: "1.0.0"
  summary: Sliver-free Delaunay tetrahedralizations of point sets, as a service.
  description: |
    desliver moves each point of a point set (bounded, or periodic in a box)
    by a small fraction of its nearest-neighbour distance so that no
    tetrahedron of the Delaunay triangulation of the moved points is a
    sliver, and reports the mesh quality before and after.

    Jobs are accepted by `POST /v1/jobs`, validated in full before they are
    queued (a bad request never becomes a job), run one per worker process
    (a crash, a time limit or a memory limit fails that job alone), and kept
    in a spool directory that survives restarts: every job that got a 202
    is still there after a crash, finished ones with their results, queued
    and running ones run again. Finished jobs are removed after the
    retention time (`--retention`, default one day).

    Errors are `application/problem+json` documents (RFC 9457) whose
    `detail` says what was wrong and where; 400 adds the byte `offset` of a
    JSON syntax error, 422 the JSON `path` of the bad value when known.

    When the daemon runs with `--token-file`, every `/v1/` request needs
    `Authorization: Bearer TOKEN`; `/healthz`, `/readyz` and `/metrics`
    stay open.

    Every response carries `Link: </v1/source>; rel="source"`: desliver
    uses TetGen, which is AGPL-3.0, so users of the service can get its
    source there.
  license:
    name: AGPL-3.0-or-later
    identifier: AGPL-3.0-or-later
servers:
  - url: http://127.0.0.1:8080
    description: the default `desliver serve` (loopback only)
security:
  - {}
  - bearer: []
tags:
  - name: jobs
    description: submit, follow, fetch and remove jobs
  - name: service
    description: health, readiness, metrics, this document, the source

paths:
  /v1/jobs:
    post:
      tags: [jobs]
      operationId: submitJob
      summary: Submit a point set
      description: |
        The body is the engine's input document: a point set with optional
        `periodic`, `box` and `options` (unknown top-level keys are ignored,
        unknown options are refused). It is validated in full (JSON syntax,
        shapes, finite numbers, options, and the geometry: at least 4 points,
        not all coplanar, no duplicates, periodic points inside the box)
        before the job is queued.

        Without `wait`, the answer is 202 with the job's status and its
        `Location`. With `?wait=S` (or `Prefer: wait=S`) the request is held
        up to S seconds (capped by `--max-wait`): 200 with the result when
        the job succeeded in time, the job's error (problem document, with
        its status) when it failed, else 202 as without `wait`.

        Any of `application/json`, `application/*+json`, `text/json`, no
        Content-Type, and `application/x-www-form-urlencoded` (what
        `curl --data-binary` sends by default) is accepted: the body must be
        JSON in every case. Other media types get 415.
      parameters:
        - $ref: "#/components/parameters/wait"
        - $ref: "#/components/parameters/prefer"
      requestBody:
        required: true
        content:
          application/json:
            schema: { $ref: "#/components/schemas/Input" }
            examples:
              bounded:
                summary: 27 points of a jittered grid in the unit cube
                value: {"points": [[0.131,0.097,0.197],[0.081,0.174,0.473],[0.078,0.168,0.741],[0.153,0.414,0.085],[0.152,0.565,0.425],[0.111,0.525,0.923],[0.182,0.813,0.262],[0.076,0.905,0.458],[0.096,0.757,0.795],[0.563,0.103,0.183],[0.528,0.141,0.51],[0.413,0.079,0.775],[0.536,0.486,0.129],[0.517,0.491,0.46],[0.559,0.54,0.782],[0.515,0.838,0.242],[0.546,0.791,0.596],[0.424,0.817,0.885],[0.764,0.164,0.075],[0.867,0.22,0.515],[0.908,0.129,0.872],[0.852,0.516,0.158],[0.901,0.589,0.495],[0.866,0.412,0.874],[0.863,0.932,0.231],[0.79,0.81,0.534],[0.738,0.826,0.767]], "options": {"max_impact": 0.2, "seed": 1}} # example: bounded
              quick:
                summary: the same points, stopping once every tet reaches 10 degrees
                value: {"points": [[0.131,0.097,0.197],[0.081,0.174,0.473],[0.078,0.168,0.741],[0.153,0.414,0.085],[0.152,0.565,0.425],[0.111,0.525,0.923],[0.182,0.813,0.262],[0.076,0.905,0.458],[0.096,0.757,0.795],[0.563,0.103,0.183],[0.528,0.141,0.51],[0.413,0.079,0.775],[0.536,0.486,0.129],[0.517,0.491,0.46],[0.559,0.54,0.782],[0.515,0.838,0.242],[0.546,0.791,0.596],[0.424,0.817,0.885],[0.764,0.164,0.075],[0.867,0.22,0.515],[0.908,0.129,0.872],[0.852,0.516,0.158],[0.901,0.589,0.495],[0.866,0.412,0.874],[0.863,0.932,0.231],[0.79,0.81,0.534],[0.738,0.826,0.767]], "options": {"target_dihedral": 10, "seed": 1}} # example: quick
              tetrahedron:
                summary: the smallest input, one tetrahedron
                value: {"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]]} # example: tetrahedron
              malformed:
                summary: not JSON (answered 400 with the byte offset)
                value: '{"points": [[0,0,0],[1,0,0] [0,1,0]]}' # example: malformed
              invalid:
                summary: a point with two coordinates (422, path points[1])
                value: {"points": [[0,0,0],[1,0],[0,1,0],[0,0,1]]} # example: invalid
              bad-option:
                summary: an option out of range (422)
                value: {"points": [[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "options": {"max_impact": 0.7}} # example: bad-option
      responses:
        "200":
          description: (with wait) the job succeeded in time; its result
          headers:
            Location: { $ref: "#/components/headers/Location" }
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Result" }
        "202":
          description: accepted and queued (or still running after wait)
          headers:
            Location: { $ref: "#/components/headers/Location" }
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Job" }
              examples:
                queued:
                  value:
                    id: 3f6c1b0e9a8d4c2f8e7d6c5b4a392817
                    state: queued
                    queue_position: 1
                    created: "2025-01-01T12:00:00.000Z"
                    started: null
                    finished: null
                    attempts: 0
                    links: { self: /v1/jobs/3f6c1b0e9a8d4c2f8e7d6c5b4a392817 }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "413": { $ref: "#/components/responses/TooLarge" }
        "415": { $ref: "#/components/responses/UnsupportedMediaType" }
        "422": { $ref: "#/components/responses/Unprocessable" }
        "500": { $ref: "#/components/responses/JobError" }
        "503": { $ref: "#/components/responses/Unavailable" }
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs, oldest first, a page at a time
      parameters:
        - name: limit
          in: query
          schema: { type: integer, minimum: 1, maximum: 1000, default: 100 }
        - name: after
          in: query
          description: the id of the last job of the previous page
          schema: { $ref: "#/components/schemas/JobId" }
      responses:
        "200":
          description: a page of jobs
          content:
            application/json:
              schema:
                type: object
                required: [jobs, next]
                properties:
                  jobs:
                    type: array
                    items: { $ref: "#/components/schemas/Job" }
                  next:
                    description: the URL of the next page, null on the last
                    type: [string, "null"]
                    examples: ["/v1/jobs?after=3f6c1b0e9a8d4c2f8e7d6c5b4a392817&limit=100"]
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }

  /v1/jobs/{id}:
    parameters:
      - $ref: "#/components/parameters/id"
    get:
      tags: [jobs]
      operationId: getJob
      summary: A job's state, phase and progress
      description: |
        With `?wait=S` the request is held until the job reaches a final
        state or S seconds pass (long polling); the answer is the status
        either way.
      parameters:
        - $ref: "#/components/parameters/wait"
      responses:
        "200":
          description: the job
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Job" }
              examples:
                running:
                  value:
                    id: 3f6c1b0e9a8d4c2f8e7d6c5b4a392817
                    state: running
                    phase: repair
                    progress: 0.42
                    worker_pid: 4242
                    created: "2025-01-01T12:00:00.000Z"
                    started: "2025-01-01T12:00:00.020Z"
                    finished: null
                    attempts: 1
                    links: { self: /v1/jobs/3f6c1b0e9a8d4c2f8e7d6c5b4a392817 }
                failed:
                  value:
                    id: 3f6c1b0e9a8d4c2f8e7d6c5b4a392817
                    state: failed
                    created: "2025-01-01T12:00:00.000Z"
                    started: "2025-01-01T12:00:00.020Z"
                    finished: "2025-01-01T12:00:30.020Z"
                    attempts: 1
                    links: { self: /v1/jobs/3f6c1b0e9a8d4c2f8e7d6c5b4a392817 }
                    error:
                      type: urn:desliver:problem:time-limit
                      title: The job ran past its time limit
                      status: 500
                      detail: time limit of 30 s exceeded
                      instance: /v1/jobs/3f6c1b0e9a8d4c2f8e7d6c5b4a392817
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
    delete:
      tags: [jobs]
      operationId: deleteJob
      summary: Cancel a queued or running job, or delete a finished one
      description: |
        A queued job is taken off the queue, a running one has its worker
        killed; both become `canceled` (200 with the status). A finished
        job (succeeded, failed or canceled) is deleted with its files
        (204).
      responses:
        "200":
          description: canceled
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Job" }
        "204":
          description: deleted
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }

  /v1/jobs/{id}/result:
    parameters:
      - $ref: "#/components/parameters/id"
    get:
      tags: [jobs]
      operationId: getResult
      summary: The cleaned mesh and its quality
      description: |
        The output of `desliver clean` for the job's input and options,
        byte for byte, streamed from the spool. `?format=vtu` gives VTK
        XML (per-tet minimum dihedral and sigma as cell data, displacement
        as point data), `node` and `ele` TetGen's files; these are made
        from the JSON result on first request and kept.
      parameters:
        - name: format
          in: query
          schema: { type: string, enum: [json, vtu, node, ele], default: json }
      responses:
        "200":
          description: the result
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Result" }
            application/vnd.vtk.vtu+xml:
              schema: { type: string }
            text/plain:
              schema: { type: string, description: TetGen .node or .ele }
        "400": { $ref: "#/components/responses/BadRequest" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/NoResult" }

  /v1/jobs/{id}/report:
    parameters:
      - $ref: "#/components/parameters/id"
    get:
      tags: [jobs]
      operationId: getReport
      summary: Quality before and after, with histograms
      description: The result without its mesh arrays.
      responses:
        "200":
          description: the report
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Report" }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/NoResult" }

  /v1/jobs/{id}/report.svg:
    parameters:
      - $ref: "#/components/parameters/id"
    get:
      tags: [jobs]
      operationId: getReportSvg
      summary: The report as a picture
      description: |
        Histograms of the minimum dihedral angle, the normalized sigma and
        the radius-edge ratio, before (blue) and after (orange) overlaid,
        with axes, labels, legend and title.
      responses:
        "200":
          description: an SVG image
          content:
            image/svg+xml:
              schema: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }
        "404": { $ref: "#/components/responses/NotFound" }
        "409": { $ref: "#/components/responses/NoResult" }

  /v1/openapi.yaml:
    get:
      tags: [service]
      operationId: getOpenApi
      summary: This document
      responses:
        "200":
          description: OpenAPI 3.1
          content:
            application/yaml:
              schema: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }

  /v1/source:
    get:
      tags: [service]
      operationId: getSource
      summary: Where to get the source (AGPL-3.0)
      description: |
        The source archive itself when the daemon runs with
        `--source-file`, else a JSON document with its address
        (`--source-url`).
      responses:
        "200":
          description: the source, or where it is
          content:
            application/gzip:
              schema: { type: string, contentEncoding: binary }
            application/json:
              schema:
                type: object
                properties:
                  name: { type: string }
                  license: { type: string, const: AGPL-3.0-or-later }
                  source: { type: string, format: uri }
                  notice: { type: string }
        "401": { $ref: "#/components/responses/Unauthorized" }

  /healthz:
    get:
      tags: [service]
      operationId: healthz
      summary: Liveness
      security: [{}]
      responses:
        "200":
          description: the daemon answers
          content:
            application/json:
              schema:
                type: object
                properties: { status: { type: string, const: ok } }

  /readyz:
    get:
      tags: [service]
      operationId: readyz
      summary: Readiness (not draining, queue not full)
      security: [{}]
      responses:
        "200":
          description: ready for jobs
          content:
            application/json:
              schema:
                type: object
                properties: { status: { type: string, const: ready } }
        "503":
          description: draining or queue full
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: { type: string, enum: [draining, queue full] }

  /metrics:
    get:
      tags: [service]
      operationId: metrics
      summary: Prometheus metrics (text exposition format 0.0.4)
      description: |
        `desliver_jobs{state}`, `desliver_queue_depth`,
        `desliver_queue_capacity`, `desliver_workers`,
        `desliver_workers_busy`, `desliver_helpers_busy`,
        `desliver_requests_waiting`,
        `desliver_http_requests_total{route,method,code}`,
        `desliver_jobs_submitted_total`,
        `desliver_jobs_finished_total{state}`,
        `desliver_worker_restarts_total` (workers that died of a signal or
        were killed at a limit) and the histogram
        `desliver_job_duration_seconds`.
      security: [{}]
      responses:
        "200":
          description: the metrics
          content:
            text/plain:
              schema: { type: string }

components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: only when the daemon runs with --token-file

  parameters:
    id:
      name: id
      in: path
      required: true
      schema: { $ref: "#/components/schemas/JobId" }
    wait:
      name: wait
      in: query
      description: seconds to hold the request for the job to finish
      schema: { type: number, minimum: 0 }
    prefer:
      name: Prefer
      in: header
      description: "`wait=S`, the same as ?wait=S (RFC 7240)"
      schema: { type: string, examples: ["wait=30"] }

  headers:
    Location:
      description: the job, /v1/jobs/{id}
      schema: { type: string }
    RetryAfter:
      description: seconds to wait before retrying
      schema: { type: integer }
    Allow:
      description: the methods of this path
      schema: { type: string }

  schemas:
    JobId:
      description: 128 random bits as 32 lowercase hex digits
      type: string
      pattern: "^[0-9a-f]{32}$"

    Point:
      type: array
      items: { type: number }
      minItems: 3
      maxItems: 3

    Options:
      description: the options of `desliver clean`; unknown ones are refused
      type: object
      additionalProperties: false
      properties:
        max_impact:
          description: phi, each point moves at most phi times its nearest-neighbour distance
          type: number
          minimum: 0
          exclusiveMaximum: 0.5
          default: 0.2
        target_dihedral:
          description: degrees; stop when every tet reaches it (0, the default, as high as time_limit allows)
          type: number
          minimum: 0
          default: 0
        time_limit:
          description: seconds for the engine's repair phase (the worker is killed at the service's --job-time-limit)
          type: number
          minimum: 0
          default: 60
        seed:
          type: integer
          minimum: 0
        threads:
          description: accepted for the CLI's sake and ignored by the service, whose jobs each run on the daemon's --threads (the output does not depend on it)
          type: integer
          minimum: 0
        peel:
          description: bounded sets, remove hull slivers
          type: boolean
          default: true
        snap_box:
          description: bounded sets, move the points within their impact ball of a side of the bounding box onto a plane there, so that the side becomes a flat face (far fewer tets peeled; see the README); false leaves the boundary as it is
          type: boolean
          default: true
        pass:
          description: the paper's pass (its Section 5), which moves every point lying in a forbidden tube before the repair; false starts the repair from the original points (snapped ones excepted), faster on large periodic sets at modest targets, slower on bounded jittered sets at high targets (see the README)
          type: boolean
          default: true

    Input:
      type: object
      required: [points]
      properties:
        points:
          type: array
          minItems: 4
          items: { $ref: "#/components/schemas/Point" }
        periodic:
          description: the points lie in [0,1)^3 (or the box) and stand for S0 + Z^3
          type: boolean
          default: false
        box:
          description: periodic cell sizes
          type: array
          items: { type: number, exclusiveMinimum: 0 }
          minItems: 3
          maxItems: 3
          default: [1, 1, 1]
        options: { $ref: "#/components/schemas/Options" }

    Job:
      type: object
      required: [id, state, created, started, finished, attempts, links]
      properties:
        id: { $ref: "#/components/schemas/JobId" }
        state:
          type: string
          enum: [queued, running, succeeded, failed, canceled]
        phase:
          description: while running, the engine's phase (nn, delaunay, pass, rebuild, repair, peel, output)
          type: string
        progress:
          description: while running, 0..1 within the phase
          type: number
          minimum: 0
          maximum: 1
        worker_pid:
          description: while running, the worker process
          type: integer
        queue_position:
          description: while queued, 1 = next to run
          type: integer
          minimum: 1
        created: { type: string, format: date-time }
        started: { type: [string, "null"], format: date-time }
        finished: { type: [string, "null"], format: date-time }
        attempts:
          description: workers started for this job (more than 1 after a restart)
          type: integer
        links:
          type: object
          properties:
            self: { type: string }
            result: { type: string }
            report: { type: string }
            report_svg: { type: string }
        error:
          description: when failed
          $ref: "#/components/schemas/Problem"

    Histogram:
      type: object
      required: [bin_width, lo, counts]
      properties:
        bin_width: { type: number }
        lo: { type: number }
        counts:
          type: array
          items: { type: integer, minimum: 0 }

    Stat:
      type: object
      properties:
        min: { type: number }
        max: { type: number }
        mean: { type: number }

    Quality:
      type: object
      properties:
        tets: { type: integer }
        min_dihedral: { $ref: "#/components/schemas/Stat" }
        max_dihedral: { $ref: "#/components/schemas/Stat" }
        sigma: { $ref: "#/components/schemas/Stat" }
        sigma_normalized: { $ref: "#/components/schemas/Stat" }
        radius_edge: { $ref: "#/components/schemas/Stat" }
        below:
          description: tets with a minimum dihedral angle below 5, 10, 15, 20 degrees
          type: object
          additionalProperties: { type: integer }
        histograms:
          type: object
          properties:
            min_dihedral: { $ref: "#/components/schemas/Histogram" }
            sigma_normalized: { $ref: "#/components/schemas/Histogram" }
            radius_edge: { $ref: "#/components/schemas/Histogram" }

    Report:
      type: object
      properties:
        periodic: { type: boolean }
        box: { type: array, items: { type: number } }
        quality:
          type: object
          properties:
            before: { $ref: "#/components/schemas/Quality" }
            after: { $ref: "#/components/schemas/Quality" }
        max_impact_used: { type: number }
        moved_points: { type: integer }
        peeled: { type: integer }
        repair_rounds: { type: integer }
        repair_moves: { type: integer }
        repair_pair_moves:
          type: integer
          description: of the repair moves, how many moved two points at once (each pair counts 2 in repair_moves)
        repair_stopped:
          type: string
          enum: [target, ceiling, converged, time_limit, round_limit, none]
          description: >-
            why the repair stopped: the target was reached, or without a
            target the worst tet reached 30 degrees (ceiling), five rounds
            made no progress, the time limit or the cap of 1000 rounds was
            hit, or no repair ran (max_impact 0). Only time_limit makes the
            output depend on the machine.
        reverted:
          type: boolean
          description: >-
            true when the moved points came out worse than the original ones
            (a smaller worst angle and no fewer tets below any threshold, as
            for an already good grid): the original points and their
            Delaunay tetrahedra are returned, with moved_points 0.
        threads: { type: integer }
        timings:
          type: object
          additionalProperties: { type: number }

    Result:
      allOf:
        - $ref: "#/components/schemas/Report"
        - type: object
          required: [points, tetrahedra]
          properties:
            points:
              description: the moved points, in input order
              type: array
              items: { $ref: "#/components/schemas/Point" }
            tetrahedra:
              description: 4 point indices per tet, positively oriented
              type: array
              items:
                type: array
                items: { type: integer, minimum: 0 }
                minItems: 4
                maxItems: 4
            offsets:
              description: periodic only, one integer translation per vertex
              type: array

    Problem:
      description: RFC 9457 problem details
      type: object
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          format: uri
          examples: ["urn:desliver:problem:invalid-input"]
        title: { type: string }
        status: { type: integer }
        detail: { type: string }
        instance: { type: string }
        offset:
          description: 400, the byte offset of a JSON syntax error
          type: integer
        path:
          description: 422, the JSON path of the bad value
          type: string
          examples: ["points[17][2]"]

  responses:
    BadRequest:
      description: malformed JSON (with offset) or a bad query parameter
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
          example:
            type: urn:desliver:problem:malformed-json
            title: The body is not well-formed JSON
            status: 400
            detail: "malformed JSON at byte 28: expected ',' or ']'"
            instance: /v1/jobs
            offset: 28
    Unauthorized:
      description: missing or wrong bearer token (only with --token-file)
      headers:
        WWW-Authenticate:
          schema: { type: string, const: 'Bearer realm="desliver"' }
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    NotFound:
      description: no such route or job
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    NoResult:
      description: the job has not succeeded (yet)
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    TooLarge:
      description: the body is larger than --max-body (refused from Content-Length before it is read)
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    UnsupportedMediaType:
      description: the Content-Type is not JSON
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    Unprocessable:
      description: well-formed JSON with invalid shape, numbers, options or geometry
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
          example:
            type: urn:desliver:problem:invalid-input
            title: The input is invalid
            status: 422
            detail: points[1] has 2 coordinates, expected 3
            instance: /v1/jobs
            path: points[1]
    JobError:
      description: (with wait) the job failed; its error
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
    Unavailable:
      description: the queue is full or the daemon is shutting down
      headers:
        Retry-After: { $ref: "#/components/headers/RetryAfter" }
      content:
        application/problem+json:
          schema: { $ref: "#/components/schemas/Problem" }
