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
  # The tool-use stack of the design card: sim (SAPIEN, cameras) -> perception -> augmentation
  # (MCTS on the full robot) -> executor (OMPL + Ruckig) -> sim. `toolcog demo` is a client
  # that runs the Sec. 4.6 sequence through them (docs/services.md).
  sim:
    command: ["python", "-m", "toolcog_services.sim"]
    env:
      TOOLCOG_SIM_ROBOT: "olivia"          # robot of scenes that name none (config/robots/)
      TOOLCOG_SIM_CAMERA_SIZE: "640x480"   # every camera's images [px]
      TOOLCOG_SIM_STEP_HZ: "50"            # idle physics ticks per wall-clock second
      TOOLCOG_SIM_JOINT_HZ: "20"           # joint states per simulated second
      TOOLCOG_SIM_CAMERA_HZ: "0.5"         # frames per camera per simulated second (and after every command)
    ready_timeout_s: 120.0
    restart:
      policy: on-failure
      max_restarts: 5
      backoff_s: 0.5
      backoff_max_s: 10.0
      reset_after_s: 60.0
    keys:
      answers: [sim/scene, sim/truth, "sim/robot/<op>", sim/health]
      publishes: [sim/joint_states, "sim/camera/<name>", error/sim]
  perception:
    command: ["python", "-m", "toolcog_services.perception"]
    env:
      # learnt: read from the template cache ($TOOLCOG_CACHE; `toolcog demo` learns them
      # first when they are not there, `toolcog learn TASK` does one); example | both
      TOOLCOG_PERCEPTION_TEMPLATES: "learnt"
    ready_timeout_s: 120.0
    restart:
      policy: on-failure
      max_restarts: 5
      backoff_s: 0.5
      backoff_max_s: 10.0
      reset_after_s: 60.0
    keys:
      answers: [perception/table, perception/object, perception/rack, perception/health]
      subscribes: ["sim/camera/*"]
      publishes: [perception/found, error/perception]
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
      answers: [augmentation/solve, "augmentation/part/<instance>", augmentation/health,
                augmentation/robot/solve, "augmentation/robot/part/<instance>",
                augmentation/robot/hand, augmentation/robot/replan]
      publishes: [augmentation/plan, error/augmentation]
  executor:
    command: ["python", "-m", "toolcog_services.executor"]
    env:
      TOOLCOG_EXECUTOR_SIM_TIMEOUT: "10"   # longest wait for any answer of the sim [s]
      TOOLCOG_EXECUTOR_SLOWDOWN: "5"       # a robot command may take this many wall s per simulated s
    ready_timeout_s: 60.0
    restart:
      policy: on-failure
      max_restarts: 5
      backoff_s: 0.5
      backoff_max_s: 10.0
      reset_after_s: 60.0
    keys:
      answers: [executor/do, executor/health]
      publishes: [executor/status, error/executor]
