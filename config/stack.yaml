# The toolcog service stack, started by `toolcog up` and stopped by `toolcog down`.
# Keys are below toolcog/<namespace>/ (see toolcog/messages/keys.py).
version: 1
namespace: default

zenoh:
  # The supervisor is the Zenoh router. Loopback by default; to let services on other
  # machines join, listen on an address they can reach (see docs/distributed.md).
  listen: ["tcp/127.0.0.1:17447"]
  multicast_scouting: false

access:
  # The router logs every session in and lets each user do what its role allows only
  # (services/access.py). `toolcog up` writes the credentials into <run dir>/access/ (0600):
  # service.json for the stack's processes and remote workers, client.json for the local
  # commands. Roles: service (everything), client (ask solve and health, read), reader (read).
  enabled: true
  users: {}                  # more users and their roles, e.g. {lab-viewer: reader}

supervisor:
  stop_timeout_s: 5.0        # SIGTERM, then SIGKILL after this long [s]

services:
  augmentation:
    # started through services/orphan_guard.py, in its own process group (see docs/distributed.md)
    command: ["python", "-m", "toolcog_services.augmentation"]
    instances: 1               # more instances split multi-tool requests between them
    env:                       # how much one request may ask of an instance
      TOOLCOG_MAX_TOOLS: "16"          # tools in one request
      TOOLCOG_REQUEST_BUDGET: "60"     # worker time one request may hold [s]
      TOOLCOG_MAX_PENDING: "32"        # requests in progress at once; more are refused as busy
    ready_timeout_s: 60.0      # wait for the liveliness token after each start [s]
    restart:
      policy: on-failure       # always | on-failure | never
      max_restarts: 5          # then the service is marked failed
      backoff_s: 0.5           # first delay, doubled per restart [s]
      backoff_max_s: 10.0
      reset_after_s: 60.0      # up this long, the restarts in a row start again [s]
    keys:
      answers: [augmentation/solve, "augmentation/part/<instance>", augmentation/health]
      publishes: [augmentation/plan, error/augmentation]
