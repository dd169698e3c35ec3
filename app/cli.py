"""The ``psalmv`` command line: plan, validate, f1.

Every command takes ``--json`` and then prints exactly one JSON object on stdout. Bad
input files print the parser's error on stderr and exit with status 2, never a traceback.
Parser repairs (warnings) go to stderr as ``warning: ...``.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer

from app.llm.retrieval import RetrievalUnavailableError
from app.metrics import f1_score
from app.pddl.errors import PDDLError
from app.pddl.model import Domain, Plan, Problem
from app.pddl.parser import parse_domain, parse_plan, parse_problem
from app.pddl.simulator import validate_plan
from app.planner import DEFAULT_SEARCH, PlannerUnavailableError, plan
from app.plugins import PluginError

cli = typer.Typer(
    name="psalmv",
    help="Learn the preconditions and effects of planning actions by acting, then plan.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
T = TypeVar("T")


class InputError(Exception):
    """A file the user named cannot be used; the message says why."""


@contextmanager
def _user_errors() -> Iterator[None]:
    """Turn input problems into a message on stderr and exit status 2."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        except (
            InputError,
            PDDLError,
            PlannerUnavailableError,
            RetrievalUnavailableError,
            PluginError,
            ValueError,
        ) as exc:
            _print_warnings(caught)
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2) from None
    _print_warnings(caught)


def _print_warnings(caught: list[warnings.WarningMessage]) -> None:
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)


def _read(path: Path, parse: Callable[[str], T]) -> T:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, not a PDDL file") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise InputError(f"{path}: {exc.strerror}") from None
    return parse(text)


def _domain(path: Path) -> Domain:
    return _read(path, lambda text: parse_domain(text, source=str(path)))


def _problem(path: Path, domain: Domain) -> Problem:
    return _read(path, lambda text: parse_problem(text, domain, source=str(path)))


def _plan(path: Path) -> Plan:
    return _read(path, lambda text: parse_plan(text, source=str(path)))


def _emit_json(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(payload) + "\n")


@cli.command("plan")
def plan_command(
    domain: Path,
    problem: Path,
    timeout: Annotated[float, typer.Option(help="Planner time limit, seconds.")] = 30.0,
    search: Annotated[
        str, typer.Option(help="A Fast Downward alias (lama-first) or search string.")
    ] = DEFAULT_SEARCH,
    as_json: JsonOption = False,
) -> None:
    """Plan with Fast Downward. Exit 0 when solved, 1 otherwise (a partial plan may be shown)."""
    if timeout <= 0:
        typer.echo("error: --timeout must be positive", err=True)
        raise typer.Exit(2)
    with _user_errors():
        parsed_domain = _domain(domain)
        parsed_problem = _problem(problem, parsed_domain)
        result = plan(parsed_domain, parsed_problem, timeout_s=timeout, search=search)
    steps = [str(step) for step in result.plan] if result.plan is not None else []
    if as_json:
        _emit_json(
            {
                "status": str(result.status),
                "plan": steps,
                "partial": result.partial,
                "time_s": round(result.time_s, 4),
                "message": result.message,
            }
        )
    else:
        for step in steps:
            typer.echo(step)
        kind = "partial plan, " if result.partial else ""
        summary = f"; {result.status}: {kind}{len(steps)} steps in {result.time_s:.2f} s"
        typer.echo(summary + (f" ({result.message})" if result.message else ""))
    raise typer.Exit(0 if result.solved else 1)


@cli.command("validate")
def validate_command(
    domain: Path,
    problem: Path,
    plan_file: Annotated[Path, typer.Argument(metavar="PLAN")],
    as_json: JsonOption = False,
) -> None:
    """Replay a plan in the simulator. Exit 0 when valid, 1 when not."""
    with _user_errors():
        parsed_domain = _domain(domain)
        parsed_problem = _problem(problem, parsed_domain)
        parsed_plan = _plan(plan_file)
    outcome = validate_plan(parsed_domain, parsed_problem, parsed_plan)
    if as_json:
        _emit_json(
            {
                "valid": outcome.valid,
                "goal_reached": outcome.goal_reached,
                "failed_step": outcome.failed_step,
                "reason": outcome.reason,
            }
        )
    else:
        typer.echo(("valid: " if outcome.valid else "invalid: ") + outcome.reason)
    raise typer.Exit(0 if outcome.valid else 1)


@cli.command("f1")
def f1_command(
    true_domain: Path,
    predicted_domain: Path,
    as_json: JsonOption = False,
) -> None:
    """Path F1 of a predicted domain against the true one (PSALM-V appendix D)."""
    with _user_errors():
        truth = _domain(true_domain)
        predicted = _domain(predicted_domain)
    report = f1_score(truth, predicted)
    if as_json:
        _emit_json(
            {
                "f1": report.f1,
                "precision": report.precision,
                "recall": report.recall,
                "per_action": {
                    name: {"f1": a.f1, "precision": a.precision, "recall": a.recall}
                    for name, a in report.per_action.items()
                },
            }
        )
        return
    typer.echo(f"F1 {report.f1:.3f}  precision {report.precision:.3f}  recall {report.recall:.3f}")
    for name, a in report.per_action.items():
        typer.echo(f"  {name:24} F1 {a.f1:.3f}  missing {len(a.missing)}  extra {len(a.extra)}")


def _options(pairs: list[str]) -> dict[str, object]:
    """``key=value`` pairs; a value that reads as JSON (3, 0.2, true) is taken as such."""
    out: dict[str, object] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InputError(f"--opt takes key=value, got {pair!r}")
        try:
            parsed: object = json.loads(value)
        except json.JSONDecodeError:
            parsed = value
        out[key.strip().replace("-", "_")] = parsed
    return out


@cli.command("run")
def run_command(
    env: Annotated[str, typer.Option(help="Environment name (see the registry).")] = "pddl",
    domain: Annotated[Path | None, typer.Option(help="Ground-truth domain (pddl env).")] = None,
    problem: Annotated[Path | None, typer.Option(help="Problem file (pddl env).")] = None,
    opt: Annotated[
        list[str] | None, typer.Option("--opt", help="Environment option key=value.")
    ] = None,
    proposer: Annotated[str, typer.Option(help="Backend of the six modules.")] = "symbolic",
    seed: int = 0,
    max_iterations: int = 100,
    max_steps: int = 1000,
    max_wall_s: float = 600.0,
    planner_timeout: Annotated[float, typer.Option(help="Planner limit (W), seconds.")] = 30.0,
    no_prospection: bool = False,
    no_error_prediction: bool = False,
    no_problem_check: bool = False,
    no_hard_evidence: bool = False,
    no_persistence: Annotated[
        bool, typer.Option(help="Read hidden atoms only as observed, not from the views around.")
    ] = False,
    explore_after_goal: Annotated[
        bool, typer.Option(help="Keep learning after the goal is reached, while budgets last.")
    ] = False,
    stepwise_check: Annotated[
        bool, typer.Option(help="Stop a plan at the first outcome the model did not predict.")
    ] = False,
    no_guess: Annotated[
        bool,
        typer.Option(help="Report the domain as learned: no guesses from the skeleton's names."),
    ] = False,
    observability: Annotated[str | None, typer.Option(help="full or masked.")] = None,
    llm_base_url: Annotated[
        str | None, typer.Option(help="OpenAI-compatible server, e.g. http://host:8000/v1.")
    ] = None,
    llm_model: Annotated[str | None, typer.Option(help="Model name the server knows.")] = None,
    llm_api_key_env: Annotated[
        str, typer.Option(help="Variable holding the API key (the key is never printed).")
    ] = "OPENAI_API_KEY",
    llm_temperature: float = 0.0,
    llm_module_model: Annotated[
        list[str] | None,
        typer.Option("--llm-module-model", help="A module's own model: module=model."),
    ] = None,
    goal_examples: Annotated[
        Path | None,
        typer.Option(help="JSON (lines) of {instruction, goal}: retrieved into the goal prompt."),
    ] = None,
    as_json: JsonOption = False,
    out: Annotated[Path | None, typer.Option(help="Write domain, problem, plan, trace.")] = None,
) -> None:
    """Learn the domain's action semantics by acting in the environment, then reach the goal."""
    from app.induction.cli_run import RunRequest, execute_run, prepare_run
    from app.induction.state import LoopConfig

    with _user_errors():
        options = _options(opt or [])
        if domain is not None:
            options["domain_path"] = str(domain)
        if problem is not None:
            options["problem_path"] = str(problem)
        if observability is not None:
            options["observability"] = observability
        config = LoopConfig(
            seed=seed,
            max_iterations=max_iterations,
            max_steps=max_steps,
            max_wall_s=max_wall_s,
            planner_timeout_s=planner_timeout,
            prospection=not no_prospection,
            error_prediction=not no_error_prediction,
            problem_check=not no_problem_check,
            hard_evidence=not no_hard_evidence,
            persistence=not no_persistence,
            explore_after_goal=explore_after_goal,
            stepwise_check=stepwise_check,
            guess_from_names=not no_guess,
        )
        llm = None
        if llm_base_url or llm_model:
            from app.llm.client import LLMConfig

            models = {}
            for pair in llm_module_model or []:
                module, sep, model = pair.partition("=")
                if not sep or not module or not model:
                    raise InputError(f"--llm-module-model takes module=model, got {pair!r}")
                models[module.strip()] = model.strip()
            llm = LLMConfig(
                base_url=llm_base_url or LLMConfig.base_url,
                model=llm_model or LLMConfig.model,
                api_key_env=llm_api_key_env,
                temperature=llm_temperature,
                models=models,
            )
        request = RunRequest(
            env=env,
            options=options,
            proposer=proposer,
            config=config,
            llm=llm,
            goal_examples=goal_examples,
        )
        prepared = prepare_run(request, out)
    # Outside the input-error guard: a failure from here on is ours, not the user's input.
    summary = execute_run(prepared, progress=None if as_json else typer.echo)
    if as_json:
        _emit_json(summary)
    raise typer.Exit(0 if summary["goal_reached"] else 1)


@cli.command("serve")
def serve_command(
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="Port to listen on.")] = 8000,
    workers: Annotated[
        bool, typer.Option(help="Start the embedded Celery workers (one per queue group).")
    ] = True,
    demo: Annotated[
        str | None,
        typer.Option(
            help="A first job to submit: an environment name (its default task, e.g. "
            "blocksworld) or a benchmark folder (domain.pddl, p01.pddl)."
        ),
    ] = None,
) -> None:
    """The API and its workers: SQLite and a filesystem broker unless PSALMV_* say otherwise."""
    from app.plugins import load_plugins
    from app.serve import run_service
    from app.settings import get_settings

    with _user_errors():
        load_plugins(get_settings())  # a plugin that cannot be imported is the user's to fix
        demo_job = _demo_request(demo) if demo is not None else None
    raise typer.Exit(run_service(host, port, start_embedded_workers=workers, demo=demo_job))


def _demo_request(demo: str) -> dict[str, Any]:
    from app.envs import available_environments

    if demo in available_environments():
        return {"env": {"name": demo, "options": {}}, "seed": 0}
    folder = Path(demo)
    if not folder.is_dir():
        known = ", ".join(available_environments())
        raise InputError(f"--demo {demo}: neither an environment ({known}) nor a folder")
    domain = _read(folder / "domain.pddl", str)
    problem = _read(folder / "p01.pddl", str)
    return {"env": {"name": "pddl", "options": {"domain": domain, "problem": problem}}, "seed": 0}


@cli.command("worker")
def worker_command(
    queues: Annotated[str, typer.Option(help="Comma-separated: default, env, planner, llm.")] = (
        "default,env,planner,llm"
    ),
    concurrency: Annotated[int, typer.Option(help="Worker processes.")] = 1,
    name: Annotated[str, typer.Option(help="Worker name (host is appended).")] = "psalmv",
) -> None:
    """A Celery worker for a deployment (the settings name the database and broker)."""
    from app.service.dispatch import QUEUES

    with _user_errors():
        wanted = [q.strip() for q in queues.split(",") if q.strip()]
        unknown = sorted(set(wanted) - set(QUEUES))
        if unknown or not wanted:
            raise InputError(f"--queues: unknown {unknown or queues!r}; known: {', '.join(QUEUES)}")
    from app.serve import worker_command as command

    argv = command(name, ",".join(wanted), concurrency)
    os.execv(argv[0], argv)


@cli.command("env-serve")
def env_serve_command(
    name: Annotated[str, typer.Argument(help="A registered environment (see psalmv run).")],
    opt: Annotated[
        list[str] | None, typer.Option("--opt", help="Environment option key=value.")
    ] = None,
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(help="Port to listen on.")] = 8100,
) -> None:
    """Serve an environment over HTTP (the remote protocol, docs/remote.md), so that a
    job elsewhere can act in it as environment 'remote' with option url."""
    import uvicorn

    from app.envs import make_environment
    from app.envs.remote import serving_app

    with _user_errors():
        env = make_environment(name, _options(opt or []))
    typer.echo(f"environment {name} on http://{host}:{port}", err=True)
    uvicorn.run(serving_app(env), host=host, port=port, log_level="warning")


@cli.command("eval")
def eval_command(
    api: Annotated[str, typer.Option(help="The service's base URL.")] = "http://127.0.0.1:8000",
    suite: Annotated[
        str, typer.Option(help="A shipped suite (smoke, paper, ipc) or a YAML file.")
    ] = ("smoke"),
    repeat: Annotated[
        int | None, typer.Option(help="Runs per entry (seeds seed..seed+N-1).")
    ] = None,
    concurrency: Annotated[int, typer.Option(help="Jobs in flight at once.")] = 2,
    out: Annotated[
        Path | None, typer.Option(help="Results folder (default out/eval/SUITE).")
    ] = None,
    poll: Annotated[float, typer.Option(help="Seconds between polls.")] = 1.0,
) -> None:
    """Run a suite of jobs over the REST API; write results.csv, results.md and a plot."""
    from app.evaluation.command import run_eval

    raise typer.Exit(run_eval(api, suite, repeat, concurrency, out, poll))


def main() -> None:
    cli()
