# Known exceptions to api/redocly.yaml's rules, each for a reason:
# - the probes answer no client error (no body, no parameters, no authentication);
# - the SSE events' `data` schemas are documented by link from planEvents: a text/event-stream
#   body is a string, so OpenAPI 3.1 has no place to reference them from.
openapi.yaml:
  operation-4xx-response:
    - '#/paths/~1healthz/get/responses'
    - '#/paths/~1readyz/get/responses'
  no-unused-components:
    - '#/components/schemas/QueuedEvent'
    - '#/components/schemas/StartedEvent'
