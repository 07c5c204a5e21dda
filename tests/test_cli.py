"""The command line's edges (heural/cli.py): Hydra's whole override grammar, output folders, a stuck robot.

Every form of Hydra's override grammar either runs or gets exactly one line on stderr and exit
code 2; a robot stuck for good is one line and exit code 3. `main` is called in-process as
`python -m heural.run` would be (the same path: the check, then Hydra, then `run`); the forms
that run are tiny sweeps on an open 8 x 8 floor, several forms to a sweep.
"""

import json
import os
import re
import subprocess
import sys

import pytest
import yaml

from heural.cli import compose_run
from heural.errors import ConfigError
from heural.run import EXIT_BAD_INPUT, EXIT_STUCK, main
from tests.commandline import assert_one_line, main_in_process, subprocess_env, write_map

# A run of a few tenths of a second: fifo, 6 tasks, 2 robots, no charging, one list per test set.
TINY = ["policy=fifo", "layout=movingai", "layout.map={d}/open8.map", "tasks=6", "fleet=2", "charging=false", "eval.lists=1",
        "eval.baselines=[]", "eval.record=0", "eval.test_seed=7357"]
# Two robots cannot pass each other in a corridor one cell wide.
CORRIDOR = ["policy=fifo", "layout=movingai", "layout.map={d}/corridor.map", "fleet=2", "tasks=10", "charging=false",
            "eval.lists=1", "eval.baselines=[]", "eval.record=0", "eval.test_seed=7357", "planner.stuck_bound=50"]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """Maps, a file where a folder should be, and a user's config folder extending the packaged configs."""
    d = tmp_path_factory.mktemp("cli")
    write_map(d / "open8.map", ["." * 8] * 8)
    write_map(d / "corridor.map", ["." * 40])
    (d / "a_file").write_text("not a folder\n")
    user = d / "user_conf"
    (user / "dataset").mkdir(parents=True)
    (user / "experiment").mkdir()
    (user / "battery").mkdir()
    # A battery of one's own is checked against the schema's Battery.
    (user / "battery" / "typo.yaml").write_text("discharge_per_mov: 0.1\n")
    (user / "dataset" / "early.yaml").write_text("name: early\nkind: gauss\nmean: 100\nstd: 10\nfile: null\n")
    # Options of one's own: one that names no schema gets the dataclass its name names, one that extends
    # a schema takes its defaults; a key the dataclass lacks is refused in both.
    (user / "policy").mkdir()
    (user / "planner").mkdir()
    (user / "policy" / "aging5.yaml").write_text("name: bruteforce_aging\nlead: 5\n")
    (user / "policy" / "leed.yaml").write_text("name: bruteforce_aging\nleed: 5\n")
    (user / "planner" / "careful.yaml").write_text("defaults:\n  - astar\n  - _self_\n\nmax_expansions: 500\n")
    (user / "dataset" / "sdt.yaml").write_text("defaults:\n  - /schema/dataset/gauss@_here_\n\n"
                                               "name: sdt\nmean: 100\nsdt: 10\n")
    (user / "experiment" / "two_seeds.yaml").write_text(
        "# @package _global_\nhydra:\n  sweeper:\n    params:\n      seed: 5,6\n")
    (user / "experiment" / "no_seeds.yaml").write_text(
        "# @package _global_\nhydra:\n  sweeper:\n    params:\n      seed: range(0,0)\n")
    # A baseline of one's own: the check and each job read it from the user's folder.
    (user / "policy" / "first_in.yaml").write_text("name: fifo\n")
    # A sweeper option of one's own that runs the basic sweeper (in batches of one job).
    (user / "hydra" / "sweeper").mkdir(parents=True)
    (user / "hydra" / "sweeper" / "one_at_a_time.yaml").write_text("defaults:\n  - basic\nmax_batch_size: 1\n")
    return d


def args_of(argv, d, tmp_path) -> list[str]:
    return [arg.format(d=d, tmp=tmp_path) for arg in argv]


def jobs_of(sweep_dir) -> list[dict]:
    """Each job's composed config (.hydra/config.yaml), in job order; every job must have finished."""
    jobs = sorted((p for p in sweep_dir.iterdir() if (p / ".hydra").is_dir()), key=lambda p: int(p.name.split("_")[0]))
    for job in jobs:
        assert json.loads((job / "job.json").read_text())["status"] == "ok", job.name
        assert (job / "eval.parquet").is_file()
    return [yaml.safe_load((job / ".hydra" / "config.yaml").read_text()) for job in jobs]


# ------------------------------------------------------------------------------------------ forms that run
# (id, Hydra's options, overrides, the jobs' (dataset, seed, reward.alpha) in launch order, a shuffle's in any)
SWEEPS = [
    # glob over a group's options, a deletion, a forced add, an append of an empty value to Hydra's settings, a launcher.
    ("glob_delete_add", ["-m"], ["dataset=glob(gauss*)", "~experiment", "++eval.rrd=false", "+hydra.job.env_set.HEURAL_FORM=",
                                 "hydra/launcher=basic"], [("gauss", 0, 0.75), ("gauss_moderate", 0, 0.75)]),
    # choice with a quoted value.
    ("quoted_choice", ["-m"], ["dataset=choice('gauss',uniform)"], [("gauss", 0, 0.75), ("uniform", 0, 0.75)]),
    # sort of a range over floats, descending.
    ("sorted_float_range", ["-m"], ["reward.alpha=sort(range(0.5,1.0,0.25),reverse=true)"],
     [("gauss", 0, 0.75), ("gauss", 0, 0.5)]),
    # A shuffled range, swept by hydra.mode instead of -m, the same key twice (the last wins).
    ("shuffle_by_mode", [], ["hydra.mode=MULTIRUN", "seed=9", "seed=shuffle(range(3,5))"],
     [("gauss", 3, 0.75), ("gauss", 4, 0.75)]),
    # A user's own config folder: a new dataset option (with its test sets), and an experiment whose
    # sweeper params sweep the seed.
    ("user_config_dir_sweeper_params", ["-m", "--config-dir", "{d}/user_conf"],
     ["experiment=two_seeds", "dataset=early", "+eval.test_sets.early={{similar:early,totally_different:uniform}}"],
     [("early", 5, 0.75), ("early", 6, 0.75)]),
    # A sweeper option of one's own whose target is the basic sweeper; a baseline of one's own.: the basic sweeper's reading applies.
    ("users_sweeper_and_baseline", ["-m", "--config-dir", "{d}/user_conf"],
     ["hydra/sweeper=one_at_a_time", "seed=1,2", "eval.baselines=[first_in]"], [("gauss", 1, 0.75), ("gauss", 2, 0.75)]),
    # A user's own policy (no schema) as the run's policy and a baseline, and planner (extending astar's).
    ("user_options_typed_or_not", ["-m", "--config-dir", "{d}/user_conf"],
     ["policy=aging5", "planner=careful", "eval.baselines=[aging5,fifo]", "seed=0,1"],
     [("gauss", 0, 0.75), ("gauss", 1, 0.75)]),
]


@pytest.mark.parametrize("options, overrides, expected", [case[1:] for case in SWEEPS], ids=[case[0] for case in SWEEPS])
def test_a_sweep_form_runs_every_job_it_expands_to(options, overrides, expected, inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HEURAL_FORM", "0")  # restored after the test: a job's env_set stays in os.environ
    command = [*options, *TINY, *overrides, "hydra.sweep.dir={tmp}/sweep"]
    code, err = main_in_process(args_of(command, inputs, tmp_path), monkeypatch, capsys)
    assert code == 0, err
    jobs = [(job["dataset"]["name"], job["seed"], job["reward"]["alpha"]) for job in jobs_of(tmp_path / "sweep")]
    shuffled = any("shuffle" in override for override in overrides)
    assert (sorted(jobs) if shuffled else jobs) == expected


@pytest.mark.parametrize("argv", [["--cfg", "hydra"], ["--cfg", "job", "--resolve"],
                                  ["--cfg", "job", "-cn", "config", "hydra/launcher=joblib"],
                                  ["--cfg", "job", "--config-dir", "{d}/user_conf", "dataset=early"]],
                         ids=["cfg_hydra", "cfg_resolve", "config_name_launcher", "config_dir"])
def test_hydra_options_with_values_pass_and_run_nothing(argv, inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(args_of([*argv, "hydra.run.dir={tmp}/run"], inputs, tmp_path), monkeypatch, capsys)
    assert code == 0 and err == ""
    assert not (tmp_path / "run").exists()


# ------------------------------------------------------------------------------------------ forms refused
# (id, command line, a piece of the one line); {d}: the inputs folder, {tmp}: the test's own.
REFUSED = [
    ("range_empty", ["-m", "seed=range(0,0)"], "seed=range(0,0): expands to no value, so the sweep would run no job"),
    ("glob_matches_nothing", ["-m", "dataset=glob(nope*)"], "dataset=glob(nope*): expands to no value"),
    ("interval", ["-m", "tasks=interval(1,2)"], "tasks=interval(1,2): the basic sweeper runs a list of jobs and "
                                                  "cannot enumerate interval(...)"),
    ("interval_on_users_basic_sweeper", ["-m", "--config-dir", "{d}/user_conf", "hydra/sweeper=one_at_a_time",
                                         "tasks=interval(1,2)"], "tasks=interval(1,2): the basic sweeper runs a list"),
    # A sweeper heural's check has no rule for (heural/sweepers.py RULES) is refused, not guessed at.
    ("sweeper_without_a_rule", ["-m", "hydra.sweeper._target_=mine.Sweeper", "seed=0,1"],
     "hydra.sweeper._target_=mine.Sweeper: heural's check reads the sweeps of the hydra/sweeper options basic, optuna only"),
    ("range_step_0", ["-m", "seed=range(0,10,0)"], "seed=range(0,10,0): range() arg 3 must not be zero"),
    ("float_range_step_0", ["-m", "reward.alpha=range(0.5,1.0,0.0)"], "Invalid range values (start:0.5, stop:1, step:0)"),
    ("range_too_long", ["-m", "seed=range(0,100000000)"], "seed=range(0,100000000): more than 10000 values; sweep fewer"),
    ("shuffled_range_too_long", ["-m", "seed=shuffle(range(0,100000000))"], "more than 10000 values"),
    ("too_many_jobs", ["-m", "seed=range(0,200)", "tasks=range(1,100)"],
     "the sweep has 19800 jobs, more than 10000; sweep fewer values"),
    ("choice_unknown_option", ["-m", "dataset=choice(gauss,nope)"],
     "dataset='nope' is unknown; allowed gauss, gauss_moderate, uniform"),
    ("list_unknown_option", ["-m", "layout=open64,nope"], "layout='nope' is unknown; allowed movingai, open64, sorting64"),
    ("quoted_unknown_option", ["dataset='nope'"], "dataset='nope' is unknown"),
    ("launcher_not_installed", ["hydra/launcher=ray"], "hydra/launcher='ray' is unknown; allowed basic, joblib, slurm"),
    ("sweep_over_launcher", ["-m", "hydra/launcher=basic,joblib"],
     "hydra/launcher=basic,joblib: Hydra's own settings cannot be swept"),
    ("sweep_over_hydra_key", ["-m", "hydra.job.chdir=true,false"], "Hydra's own settings cannot be swept"),
    ("list_without_m", ["dataset=gauss,uniform"], "dataset=gauss,uniform: a sweep needs -m (--multirun)"),
    ("range_without_m", ["seed=range(0,2)"], "seed=range(0,2): a sweep needs -m (--multirun)"),
    ("sweep_with_cfg", ["--cfg", "job", "seed=0,1"], "seed=0,1: a sweep needs -m (--multirun)"),
    ("empty_choice", ["-m", "seed=choice()"], "override 'seed=choice()': ValueError while evaluating 'choice()': "
                                              "empty choice is not legal"),
    ("trailing_comma", ["-m", "seed=1,"], "override 'seed=1,': mismatched input '<EOF>'"),
    ("unclosed_bracket", ["fleet=[1"], "override 'fleet=[1': no viable alternative at input '[1'"),
    ("append_existing_key", ["+seed=3"], "Could not append to config. An item is already at 'seed'"),
    # The schema (heural/schema.py): unknown and added keys, deletions, types and ranges, every job of a sweep.
    ("misspelt_key", ["fleeet=4"], "fleeet: the run has no key 'fleeet'; it has fleet, la, charging, tasks, seed"),
    ("added_key", ["+fleeet=4"], "fleeet: the run has no key 'fleeet'"),
    ("added_key_in_a_group", ["+trainer.zz=1"], "trainer.zz: trainer has no key 'zz'; it has episodes, validation_lists"),
    ("deleted_key", ["~fleet"], "~fleet: a key cannot be deleted, the run needs each of its keys; set fleet=VALUE instead"),
    ("deleted_group_the_run_needs", ["~policy"], "policy was deleted; the run needs every key of its schema"),
    ("node_given_a_value", ["reward=3"], "reward=3: allowed a mapping of alpha, beta, penalty, t_threshold"),
    ("hydra_key_wrong_type", ["hydra.job.chdir=maybe"], "hydra.job.chdir='maybe': allowed null or true or false"),
    ("wrong_type_in_a_sweep", ["-m", "trainer.lr=0.1,abc"], "trainer.lr='abc': allowed a number > 0"),
    ("out_of_range_in_a_sweep", ["-m", "la=1,0"], "la=0: allowed an integer >= 1"),
    ("users_option_unknown_key", ["--config-dir", "{d}/user_conf", "battery=typo"],
     "battery.discharge_per_mov: battery has no key 'discharge_per_mov'; it has discharge_per_move"),
    ("users_policy_unknown_key", ["--config-dir", "{d}/user_conf", "policy=leed"],
     "policy bruteforce_aging: unknown keys ['leed'], missing keys []; allowed keys lead, name"),
    ("users_dataset_unknown_key", ["--config-dir", "{d}/user_conf", "dataset=sdt"],
     "dataset.sdt: dataset has no key 'sdt'; it has name, kind, mean, std, file"),
    # Only the second job fails to compose: uniform has no std.
    ("key_missing_in_one_job", ["-m", "dataset=gauss,uniform", "dataset.std=5"], "dataset.std: dataset has no key 'std'"),
    ("delete_missing_group", ["-m", "~nothing", "seed=0,1"], "nothing"),
    ("group_under_package", ["-m", "dataset@train=gauss"], "Could not override 'dataset@train'"),
    ("sweeper_params_empty", ["-m", "--config-dir", "{d}/user_conf", "experiment=no_seeds"],
     "seed=range(0,0): expands to no value"),
    ("mode_sweep_empty", ["hydra.mode=MULTIRUN", "seed=range(0,0)"], "seed=range(0,0): expands to no value"),
    ("cfg_choice", ["--cfg", "nope"], "argument --cfg/-c: invalid choice: 'nope' (choose from 'job', 'hydra', 'all')"),
    ("two_commands", ["-r", "-m"], "only one of --run, --multirun, --cfg, --info and --shell-completion can be given"),
    ("resolve_alone", ["--resolve"], "--resolve goes with --cfg or --help"),
    ("unknown_option", ["--nope"], "unrecognized arguments: --nope"),
    ("option_after_overrides", ["seed=1", "-m", "seed=2,3"], "put Hydra's options (-m, --cfg, ...) before the overrides"),
    ("config_dir_missing", ["--config-dir", "{tmp}/missing"], "--config-dir {tmp}/missing: no such folder"),
    ("config_name_missing", ["-cn", "nope"], "Cannot find primary config 'nope'"),
    ("config_path_missing", ["-cp", "{tmp}/missing"], "Primary config directory not found"),
    ("rerun_missing", ["--experimental-rerun", "{tmp}/config.pickle"], "--experimental-rerun {tmp}/config.pickle: file not found"),
    # Output folders Hydra could not make, checked before it opens its log there.
    ("run_dir_is_a_file", ["hydra.run.dir={d}/a_file"], "hydra.run.dir={d}/a_file: is a file, not a folder"),
    ("run_dir_under_a_file", ["hydra.run.dir={d}/a_file/run"],
     "hydra.run.dir={d}/a_file/run: {d}/a_file is a file, so no folder can be made in it"),
    ("run_dir_name_too_long", ["hydra.run.dir={tmp}/" + "a" * 300], "File name too long"),
    ("run_dir_name_too_long_deeper", ["hydra.run.dir={tmp}/new/" + "a" * 300],
     "the name aaaaaaaaaaaaaaaaaaaaaaaaaaaaaa... is longer than the file system allows (255 bytes)"),
    ("job_folder_name_too_long", ["-m", "seed=0,1", "dataset.name=" + "n" * 250, "hydra.sweep.dir={tmp}/sweep"],
     "is longer than the file system allows (255 bytes); a job's folder is named by its overrides"),
    ("run_dir_unresolved", ["hydra.run.dir=${{nope}}"], "hydra.run.dir: Interpolation key 'nope' not found"),
    ("sweep_dir_is_a_file", ["-m", "seed=0,1", "hydra.sweep.dir={d}/a_file"], "hydra.sweep.dir={d}/a_file: is a file"),
    ("sweep_dir_under_a_file", ["-m", "seed=0,1", "hydra.sweep.dir={d}/a_file/sweep"],
     "{d}/a_file is a file, so no folder can be made in it"),
]


@pytest.mark.parametrize("argv, fragment", [case[1:] for case in REFUSED], ids=[case[0] for case in REFUSED])
def test_a_bad_command_line_gets_one_line_and_exit_code_2(argv, fragment, inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(args_of(argv, inputs, tmp_path), monkeypatch, capsys)
    assert code == 2, err
    assert_one_line(err, fragment.format(d=inputs, tmp=tmp_path))
    assert os.listdir(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder, and so may Hydra")
@pytest.mark.parametrize("mode", ["-r", "-m"])
def test_a_read_only_output_folder_gets_one_line_and_exit_code_2(mode, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "locked").mkdir(mode=0o555)
    key = "hydra.run.dir" if mode == "-r" else "hydra.sweep.dir"
    code, err = main_in_process([mode, f"{key}={tmp_path}/locked/out", "seed=0"], monkeypatch, capsys)
    assert code == 2
    assert_one_line(err, f"{key}={tmp_path}/locked/out: cannot make a folder in {tmp_path}/locked: Permission denied")


def test_tools_compose_a_runs_overrides_with_the_same_checks():
    assert compose_run(["fleet=3", "dataset=uniform"]).dataset.name == "uniform"
    with pytest.raises(ConfigError, match=r"^seed=0,1: a sweep needs -m"):
        compose_run(["seed=0,1"])
    with pytest.raises(ConfigError, match=r"^policy='nope' is unknown"):
        compose_run(["policy=nope"])


def test_help_ends_with_the_exit_codes(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["heural.run", "--help"])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 0
    (codes,) = [" ".join(part.split()) for part in capsys.readouterr().out.split("\n\n") if part.strip().startswith("Exit codes")]
    assert codes.startswith("Exit codes: 0 done; 1 a sweep with a failed job (each job's job.json says why) or a bug;")
    assert f"; {EXIT_BAD_INPUT} bad input, one line on stderr; {EXIT_STUCK} a robot stuck past planner.stuck_bound" in codes


# ------------------------------------------------------------------------------------------ a stuck robot
STUCK = re.compile(r"error: stuck: step \d+: robot [01] at \(\d+, 0\) found no path to \(\d+, 0\) for 5\d steps \(\w+\)")


def test_a_stuck_robot_is_one_line_with_exit_code_3(inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(args_of([*CORRIDOR, "hydra.run.dir={tmp}/run"], inputs, tmp_path), monkeypatch, capsys)
    assert code == 3
    assert STUCK.fullmatch(err.strip()), err
    assert not (tmp_path / "run" / "eval.parquet").exists()


def test_a_stuck_job_is_recorded_in_its_job_json_and_the_sweep_goes_on(inputs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    command = ["-m", *CORRIDOR, "fleet=1,2", "hydra.sweep.dir={tmp}/sweep"]
    code, err = main_in_process(args_of(command, inputs, tmp_path), monkeypatch, capsys)
    assert code == 1
    (alone,) = (tmp_path / "sweep").glob("0_*")
    (stuck,) = (tmp_path / "sweep").glob("1_*")
    assert json.loads((alone / "job.json").read_text())["status"] == "ok"
    status = json.loads((stuck / "job.json").read_text())
    assert status["status"] == "failed"
    assert STUCK.fullmatch(f"error: {status['error']}"), status
    assert not (stuck / "error.txt").exists()
    assert err.splitlines()[-1] == f"error: 1 of 2 jobs failed: {stuck.name}"


# ------------------------------------------------------------------------------------------ checked before the work is imported
# What the run's work brings in (heural.job): the agent, the simulator, and the libraries they are built on.
HEAVY = ("torch", "numba", "rerun", "pandas", "pyarrow", "scipy", "matplotlib", "tensorboard", "heural.job",
         "heural.agent", "heural.sim", "heural.policies", "heural.record", "heural.planning", "heural.evaluate")
PRINT_HEAVY = ("import json, sys; print(json.dumps(sorted(m for m in sys.modules "
               f"if any(m == h or m.startswith(h + '.') for h in {HEAVY!r}))))")


def heavy_modules(code: str, *args: str) -> tuple[subprocess.CompletedProcess, list[str]]:
    done = subprocess.run([sys.executable, "-c", f"{code}\n{PRINT_HEAVY}", *args], capture_output=True, text=True,
                          timeout=120, env=subprocess_env())
    return done, json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize("override, fragment", [("fleet=abc", "fleet='abc': allowed an integer >= 1"),
                                                ("dataset=nope", "dataset='nope' is unknown")])
def test_a_bad_override_is_answered_before_the_runs_work_is_imported(override, fragment, tmp_path):
    # The check's process: heural.run's main, as `python -m heural.run OVERRIDE` calls it, then what it imported.
    probe = ("from heural.run import main\ntry:\n    main()\nexcept SystemExit as exit_:\n    code = exit_.code\n"
             "import heural.cli; print(code, heural.cli.checked.__module__)")
    done, imported = heavy_modules(probe, override, f"hydra.run.dir={tmp_path}/run")
    code, checked_in = done.stdout.splitlines()[-2].split()
    assert code == "2"
    assert_one_line(done.stderr, fragment)
    # Whatever heavy module the check imports comes with the schema and `checked` (their own modules' imports),
    # none with the check itself: once those are light, this asks for no heavy module at all.
    _, theirs = heavy_modules(f"import heural.schema, {checked_in}")
    assert set(imported) <= set(theirs), sorted(set(imported) - set(theirs))
