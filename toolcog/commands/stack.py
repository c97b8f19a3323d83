"""``toolcog up``, ``down``, ``status`` and ``plan``: the service stack from the shell.

The service package ``toolcog_services`` (and Zenoh with it) is imported inside the
handlers only, so ``toolcog --help`` stays fast and needs neither.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

DEFAULT_STACK = "config/stack.yaml"


def _run_dir_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--run-dir",
        help="run directory holding the stack's lock, state and logs "
        "(default $TOOLCOG_RUN_DIR, else .toolcog-run)",
    )


def _run_dir(args: argparse.Namespace) -> Any:
    from toolcog_services.run_dir import RunDir, default_run_dir

    return RunDir(args.run_dir or default_run_dir())


def register(subparsers: argparse._SubParsersAction) -> None:
    up = subparsers.add_parser("up", help="start the service stack (router + services)")
    up.add_argument("--config", default=DEFAULT_STACK, help=f"stack file (default {DEFAULT_STACK})")
    _run_dir_option(up)
    up.add_argument("--listen", action="append", help="router endpoint, overriding the file")
    up.add_argument("--namespace", help="key namespace, overriding the file")
    up.add_argument("--foreground", action="store_true", help="run here until Ctrl-C")
    up.add_argument("--timeout", type=float, default=120.0, help="wait for the services [s]")
    up.set_defaults(handler=run_up)

    down = subparsers.add_parser("down", help="stop the service stack")
    _run_dir_option(down)
    down.add_argument("--timeout", type=float, default=30.0, help="wait for the stop [s]")
    down.set_defaults(handler=run_down)

    status = subparsers.add_parser("status", help="list the stack's services")
    _run_dir_option(status)
    status.add_argument("--json", action="store_true", help="print the state as JSON")
    status.set_defaults(handler=run_status)

    plan = subparsers.add_parser("plan", help="ask a running stack for a planar plan")
    plan.add_argument("--task", required=True, help="planar task YAML")
    plan.add_argument("--tool", action="append", required=True, help="planar tool YAML (repeat)")
    plan.add_argument(
        "--method",
        default="mcts",
        help="planar solver method (default mcts; a wrong one lists them)",
    )
    plan.add_argument("--nsim", type=int, default=3200, help="MCTS simulations per tool")
    plan.add_argument("--seed", type=int, default=0)
    plan.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    plan.add_argument("--connect", action="append", help="router endpoint (default: the run dir's)")
    plan.add_argument("--namespace", help="key namespace (default: the run dir's)")
    plan.add_argument(
        "--credentials",
        help="credentials file {user, password} to log in with (default $TOOLCOG_CREDENTIALS, "
        "else the run dir's access/client.json)",
    )
    _run_dir_option(plan)
    plan.add_argument("--timeout", type=float, default=600.0, help="wait for the answer [s]")
    plan.set_defaults(handler=run_plan)


def run_up(args: argparse.Namespace) -> int:
    from pathlib import Path

    from toolcog.limits import check_timeout
    from toolcog_services import control
    from toolcog_services.listen_check import check_listen
    from toolcog_services.stack_config import load_stack
    from toolcog_services.supervisor import PROJECT_ROOT, Supervisor, configure

    check_timeout(args.timeout, "--timeout")  # before anything starts
    run_dir = _run_dir(args)
    if args.config == DEFAULT_STACK and not Path(DEFAULT_STACK).exists():
        args.config = str(PROJECT_ROOT / DEFAULT_STACK)  # run from outside the checkout
    config = configure(load_stack(args.config), listen=args.listen, namespace=args.namespace)
    if not run_dir.is_locked():  # a running stack holds its own port: "already running" below
        check_listen(list(config.zenoh.listen))  # a port in use: one line, nothing started
    if args.foreground:
        import signal

        if run_dir.is_locked():
            print(control.already_running_message(run_dir), file=sys.stderr)
            return 1
        supervisor = Supervisor(config, run_dir, config_path=args.config)
        signal.signal(signal.SIGTERM, supervisor.request_stop)
        signal.signal(signal.SIGINT, supervisor.request_stop)
        return supervisor.run()
    try:
        result = control.up(
            run_dir,
            args.config,
            listen=args.listen,
            namespace=args.namespace,
            timeout_s=args.timeout,
        )
    except control.AlreadyRunning as error:
        print(str(error), file=sys.stderr)
        return 1
    if not result.ok:
        # One line says why. A supervisor whose services failed stays up so that `status`
        # shows their states and restarts; the line says how to stop it.
        tail = "" if result.state is None else "; 'toolcog status' shows them, 'toolcog down' stops"
        print(f"toolcog up: {result.message}{tail}", file=sys.stderr)
        return 1
    print(result.message)
    if result.state is not None:
        _print_state(result.state)
    return 0


def run_down(args: argparse.Namespace) -> int:
    from toolcog.limits import check_timeout
    from toolcog_services import control

    check_timeout(args.timeout, "--timeout")
    print(control.down(_run_dir(args), timeout_s=args.timeout))
    return 0


def _given_up(state: dict[str, Any], service: str | None = None) -> list[dict[str, Any]]:
    """The services (of ``service``, or all) that the supervisor has given up on."""
    return [
        s
        for s in state["services"]
        if s["state"] == "failed" and (service is None or s["service"] == service)
    ]


def _with_given_up(state: dict[str, Any]) -> dict[str, Any]:
    """The state as the user should read it: not ready while a service is given up."""
    failed = [s["instance"] for s in _given_up(state)]
    return {**state, "ready": bool(state["ready"]) and not failed, "given_up": failed}


def _print_state(state: dict[str, Any]) -> None:
    state = _with_given_up(state)
    access = f"on, credentials in {state['access']}" if state.get("access") else "off"
    print(
        f"supervisor pid {state['pid']}, router {', '.join(state['listen'])}, "
        f"namespace {state['namespace']}, ready {state['ready']}, "
        f"access control {access}"
    )
    print(f"{'instance':<24} {'pid':>8} {'state':<9} {'alive':<6} {'restarts':>8}")
    for s in state["services"]:
        pid = s["pid"] if s["pid"] is not None else "-"
        print(f"{s['instance']:<24} {pid:>8} {s['state']:<9} {s['alive']!s:<6} {s['restarts']:>8}")
    for s in _given_up(state):
        print(
            f"given up by the supervisor: {s['instance']} (last exit {s['last_exit']}; {s['log']})"
        )


def run_status(args: argparse.Namespace) -> int:
    """Exit 0 with the state; 1 when no stack runs, or when its bus cannot be reached (then
    one line on stderr names the endpoint, and ``--json`` has ``bus_reachable: false`` and
    ``bus_alive: null``: liveliness unknown)."""
    from toolcog_services import control

    run_dir = _run_dir(args)
    state = control.status(run_dir)
    if state is None:
        print(f"no stack is running in {run_dir.path}", file=sys.stderr)
        return 1
    state = _with_given_up(state)
    alive, unreachable = _alive_on_bus(state, control.client_credentials(None, state))
    state["bus_reachable"] = unreachable is None
    state["bus_alive"] = alive
    if args.json:
        print(json.dumps(state, indent=1))
    else:
        _print_state(state)
        local = {s["instance"] for s in state["services"]}
        for service, instance in alive or []:
            where = "" if instance in local else "  (not started by this supervisor)"
            print(f"alive on the bus: {service}/{instance}{where}")
    if unreachable is not None:
        print(unreachable, file=sys.stderr)
        return 1
    return 0


def _alive_on_bus(
    state: dict[str, Any], credentials: Any
) -> tuple[list[tuple[str, str]] | None, str | None]:
    """(service, instance) of every liveliness token on the stack's bus, remote ones too;
    or None and a one-line message naming the endpoint when the bus cannot be reached."""
    from toolcog.errors import ToolcogError
    from toolcog.messages import Keys
    from toolcog_services.zenoh_bus import ZenohBus

    keys = Keys(state["namespace"])
    endpoint = state["connect"]
    try:
        bus = ZenohBus.connect([endpoint], credentials)
    except ToolcogError:
        return None, (
            f"toolcog status: cannot reach the stack's bus at {endpoint}: "
            "which services are alive on it is unknown"
        )
    try:
        found = bus.alive(keys.alive_pattern(), timeout_s=1.0)
    finally:
        bus.close()
    return [parsed for key in found if (parsed := keys.parse_alive(key)) is not None], None


def _check_request_files(task: str, tools: list[str], request: Any) -> None:
    """The service's own checks (toolcog.limits) on the files, here, before the bus."""
    from toolcog.planar.task import parse_task
    from toolcog.planar.tool2d import check_tool_data

    parse_task(request.task, source=task)
    for path, spec in zip(tools, request.tools, strict=True):
        check_tool_data(spec.data, source=path)


def run_plan(args: argparse.Namespace) -> int:
    from toolcog.errors import ConfigError
    from toolcog.limits import check_nsim, check_seed, check_timeout
    from toolcog.messages import Keys
    from toolcog_services import control
    from toolcog_services.augmentation.client import request_from_files, request_plan
    from toolcog_services.zenoh_bus import ZenohBus

    check_nsim(args.nsim, "--nsim")
    check_seed(args.seed, "--seed")
    check_timeout(args.timeout, "--timeout")
    connect, namespace, state = args.connect, args.namespace, None
    if not connect:
        run_dir = _run_dir(args)
        state = run_dir.read_state() if run_dir.is_locked() else None
        if state is None:
            raise ConfigError(
                f"no stack is running in {run_dir.path}: start one with 'toolcog up' "
                "or pass --connect ENDPOINT"
            )
        connect = [state["connect"]]
        namespace = namespace or state["namespace"]
        failed = _given_up(state, "augmentation")
        if failed and len(failed) == len(
            [s for s in state["services"] if s["service"] == "augmentation"]
        ):
            raise ConfigError(
                f"the supervisor has given up on the augmentation service ({failed[0]['log']}): "
                "'toolcog down', fix the cause, then 'toolcog up'"
            )
    namespace = namespace or "default"
    request = request_from_files(
        args.task, args.tool, method=args.method, nsim=args.nsim, seed=args.seed
    )
    _check_request_files(args.task, args.tool, request)
    keys = Keys(namespace)
    bus = ZenohBus.connect(connect, control.client_credentials(args.credentials, state))
    try:
        plan = request_plan(bus, keys, request, timeout_s=args.timeout)
    finally:
        bus.close()
    if args.json:
        print(json.dumps(plan.model_dump(mode="json")))
        return 0
    for r in plan.results:
        res = r.result
        utility = "infeasible" if r.utility is None else f"utility {r.utility:.6g}"
        print(
            f"{r.tool:<12} {utility:<20} solutions {res.get('n_solutions')!s:<6} "
            f"evaluations {res.get('evaluations')!s:<7} {r.solve_s:.3f} s on {r.instance}"
        )
    if plan.best_tool is None:
        print("no tool can do the task")
    else:
        best = plan.best or {}
        scalars = ", ".join(
            f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
            for k, v in best.items()
            if isinstance(v, int | float | str)
        )
        print(f"best tool: {plan.best_tool} ({scalars}); --json for the poses")
    print(f"answered in {plan.elapsed_s:.3f} s by {', '.join(plan.instances)}")
    return 0
