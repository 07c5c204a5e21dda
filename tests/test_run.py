"""The entry point (docs/model.md, The evaluation protocol): what `run(cfg, out_dir)` writes, and what the command line says to bad input.

`run` is called directly on configs built with Hydra's compose API. The command line is
`python -m heural.run`: a few cases run it as a real subprocess; the full list of bad inputs
calls `heural.run.main` in-process with `sys.argv` patched, which takes the same path
(heural.cli's check, then Hydra, then run) in a fraction of the time.
"""

import itertools
import subprocess
import sys

import pandas as pd
import pyarrow.parquet as pq
import pytest
import rerun.chunk
import yaml
from omegaconf import DictConfig

from heural.build import Run
from heural.config import CONF_DIR, load_option
from heural.planning.settings import AStar
from heural.policies.settings import RolloutConfig
from heural.schema import RunConfig
from heural.sim.setup import Setup
from heural.record import load_episode
from heural.run import main, run
from heural.sim.world.datasets import Dataset, generate, save_parquet
from heural.sim.world.layout import load_layout
from heural.sim.world.settings import GaussDataset, layout_from
from tests.commandline import assert_one_line, main_in_process, subprocess_env, write_map

# The figures of eval.parquet a table needs (docs/model.md, The evaluation protocol), beyond the run's own keys.
COLUMNS = ["policy", "train_dataset", "test_set", "test_dataset", "list", "seed", "layout", "fleet", "la", "charging",
           "tasks", "recorded", "cost", "trto", "ttgt", "penalty", "decisions", "delivered", "makespan", "latency_mean",
           "latency_p95", "moves", "wait_steps", "charging_visits", "utilization", "s_per_task"]
# Wall-clock figures: the only columns two runs of one config may disagree on.
TIMING = ["seconds", "s_per_task", "decisions_per_s"]
TEST_SETS = {"similar": "gauss", "moderately_different": "gauss_moderate", "totally_different": "uniform"}
# A 10 x 6 floor whose corner (9, 0) is a free pocket walled off by (8, 0), (8, 1) and (9, 1).
POCKET_MAP = ["........@.", "........@@", "..........", "..........", "..........", ".........."]
MALFORMED_MAPS = {
    "empty": ("", "file ends inside the 4-line header"),
    "no_rows": ("type octile\nheight 2\nwidth 2\n", "file ends inside the 4-line header"),
    "type": ("typo octile\nheight 2\nwidth 2\nmap\n..\n..\n", "expected 'type octile'"),
    "height": ("type octile\nheight x\nwidth 2\nmap\n..\n..\n", "height must be an integer >= 1"),
    "rows": ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "expected 3 map rows"),
    "width": ("type octile\nheight 2\nwidth 2\nmap\n...\n..\n", "row has 3 cells, expected width 2"),
    "cell": ("type octile\nheight 2\nwidth 2\nmap\n.x\n..\n", "unknown cell 'x' at column 1"),
    "all_blocked": ("type octile\nheight 2\nwidth 2\nmap\n@@\n@@\n", "the map has no free cell"),
    "height_0": ("type octile\nheight 0\nwidth 2\nmap\n", "height must be an integer >= 1, got '0'"),
    "height_huge": ("type octile\nheight 100000000\nwidth 100000000\nmap\n..\n", "expected 100000000 map rows"),
    "extra_rows": ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", "expected 1 map rows (height 1), found 2"),
    "tab_cell": ("type octile\nheight 2\nwidth 2\nmap\n.\t\n..\n", "unknown cell '\\t' at column 1"),
}
# The pocket floor's run: the size of the task list written for it.
POCKET_RUN = ("layout=movingai", "layout.map={d}/pocket.map", "tasks=10", "fleet=2")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A folder of inputs: the pocket map, malformed maps, and task lists for it, good and bad."""
    d = tmp_path_factory.mktemp("inputs")
    write_map(d / "pocket.map", POCKET_MAP)
    for name, (text, _) in MALFORMED_MAPS.items():
        (d / f"{name}.map").write_text(text)
    (d / "binary.map").write_bytes(b"\xff\xfe\x00\x01")

    layout_cfg = yaml.safe_load((CONF_DIR / "layout" / "movingai.yaml").read_text())
    layout = load_layout(layout_from({**layout_cfg, "map": str(d / "pocket.map")}))
    dataset_cfg = load_option("dataset", "gauss")
    ds = generate(dataset_cfg, 10, layout, 2, True, 0)
    save_parquet(ds, d / "good.parquet")
    for name, (x, y) in {"blocked": (8, 0), "pocket": (9, 0), "outside": (10, 2), "negative": (-1, 0)}.items():
        tasks = ds.tasks.copy()
        tasks.loc[3, ["ox", "oy"]] = [x, y]
        save_parquet(Dataset(tasks, ds.robots, ds.meta), d / f"{name}.parquet")
    late = ds.tasks.copy()
    late.loc[9, "t_gen"] = 1 << 40
    save_parquet(Dataset(late, ds.robots, ds.meta), d / "late.parquet")
    pq.write_table(pq.read_table(d / "good.parquet").drop(["dy"]), d / "no_dy.parquet")
    (d / "csv.parquet").write_text("task_id,t_gen,ox,oy,dx,dy\n0,1,0,0,1,1\n")
    return d


# ------------------------------------------------------------------------------------------ run(cfg, out_dir)
def test_run_writes_one_row_per_policy_test_set_and_list(compose_cfg, tmp_path):
    frame = run(compose_cfg("policy=bruteforce", "eval.baselines=[fifo, bruteforce]", "eval.lists=2"), tmp_path)

    saved = pd.read_parquet(tmp_path / "eval.parquet")
    pd.testing.assert_frame_equal(saved, frame)
    assert set(COLUMNS) <= set(saved.columns)
    keys = sorted(zip(saved["policy"], saved["test_set"], saved["list"]))
    assert keys == sorted(itertools.product(["bruteforce", "fifo"], TEST_SETS, [0, 1]))
    assert (saved["test_dataset"] == saved["test_set"].map(TEST_SETS)).all()
    assert (saved[["train_dataset", "layout", "fleet", "la", "tasks", "seed"]].drop_duplicates().values.tolist()
            == [["gauss", "open64", 4, 5, 40, 0]])
    assert (saved["delivered"] == 40).all() and (saved["decisions"] == 40).all()
    # Equation 1 with the config's alpha 0.75 and beta 1; every figure in units of 10^3.
    for row in saved.itertuples():
        assert row.cost == pytest.approx(row.trto + 0.75 * row.ttgt + row.penalty, rel=1e-12, abs=1e-12)
    assert (saved["cost"] > 0).all() and (saved["penalty"] >= 0).all()
    assert ((saved["utilization"] > 0) & (saved["utilization"] <= 1)).all()
    assert ((saved["makespan"] > 0) & (saved["moves"] > 0) & (saved["s_per_task"] > 0)).all()
    # Charging is on by default: every robot starts at 50-100 % and some go to a dock.
    assert saved["charging"].all() and (saved["charging_visits"] > 0).any()
    # Only the run's own policy is recorded, on the first `eval.record` lists.
    assert (saved["recorded"] == ((saved["policy"] == "bruteforce") & (saved["list"] == 0))).all()


def test_below_run_only_typed_objects_go_down_and_the_config_is_checked_once(compose_cfg, tmp_path, monkeypatch):
    import heural.build
    import heural.job

    seen, checks = {}, []
    real_evaluate, real_checked = heural.job.evaluate, heural.build.checked

    def spy_evaluate(*args, **kwargs):
        seen["args"] = args
        return real_evaluate(*args, **kwargs)

    monkeypatch.setattr(heural.job, "evaluate", spy_evaluate)
    monkeypatch.setattr(heural.build, "checked", lambda cfg: checks.append(cfg) or real_checked(cfg))
    run(compose_cfg("policy=rollout_la_only", "policy.samples=1", "policy.horizon=1", "tasks=20",
                    "eval.baselines=[fifo, bruteforce_aging]"), tmp_path)
    built, policies = seen["args"][:2]
    assert len(checks) == 1
    assert isinstance(built, Run) and isinstance(built.config, RunConfig) and isinstance(built.setup, Setup)
    assert built.config.policy == RolloutConfig(horizon=1, information="la_only", samples=1)
    assert built.config.dataset == GaussDataset(name="gauss", mean=600, std=50)
    assert built.setup.params.planner == AStar()
    assert built.composed["policy"] == {"base": "bruteforce_aging", "horizon": 1, "information": "la_only",
                                        "samples": 1, "name": "rollout"}
    assert list(policies) == ["rollout_la_only", "fifo", "bruteforce_aging"]
    assert not any(isinstance(arg, DictConfig) for arg in seen["args"])


def test_eval_sets_keeps_only_the_test_sets_it_names(compose_cfg, tmp_path):
    every = run(compose_cfg("eval.lists=2"), tmp_path / "every")
    one = run(compose_cfg("eval.lists=2", "eval.sets=[moderately_different]"), tmp_path / "one")
    assert set(one.test_set) == {"moderately_different"} and len(one) == 2
    kept = every[every.test_set == "moderately_different"].reset_index(drop=True)
    assert one.cost.tolist() == kept.cost.tolist()


def test_run_records_the_first_list_of_each_test_set_to_mcap(compose_cfg, tmp_path):
    frame = run(compose_cfg("policy=greedy_cost", "eval.baselines=[fifo]"), tmp_path)

    names = sorted(p.name for p in (tmp_path / "episodes").iterdir())
    assert names == sorted(f"greedy_cost_{source}_0.mcap" for source in TEST_SETS.values())
    for test_set, source in TEST_SETS.items():
        episode = load_episode(tmp_path / "episodes" / f"greedy_cost_{source}_0.mcap")
        assert episode.complete
        assert (episode.episode["policy"], episode.episode["layout"]) == ("greedy_cost", "open64")
        assert (episode.episode["width"], episode.episode["height"], len(episode.episode["docks"])) == (64, 64, 8)
        assert len(episode.decisions) == 40
        (row,) = frame[(frame["policy"] == "greedy_cost") & (frame["test_set"] == test_set)].itertuples()
        assert {key: episode.summary[key] for key in ("cost", "trto", "ttgt", "penalty", "makespan", "moves")} == {
            "cost": row.cost, "trto": row.trto, "ttgt": row.ttgt, "penalty": row.penalty,
            "makespan": row.makespan, "moves": row.moves}
    # The first test set's first recording is also written for Rerun, and nothing is left half-written.
    chunks = list(rerun.chunk.RrdReader(tmp_path / "episode.rrd").stream())
    assert {"/robots", "/tasks", "/plans"} <= {str(c.entity_path) for c in chunks}
    assert not list(tmp_path.glob(".*.tmp"))


def test_eval_rrd_false_writes_no_replay(compose_cfg, tmp_path):
    run(compose_cfg("eval.rrd=false"), tmp_path)
    assert (tmp_path / "episodes" / "fifo_gauss_0.mcap").is_file() and not (tmp_path / "episode.rrd").exists()


def test_the_same_config_gives_the_same_numbers_bit_for_bit(compose_cfg, tmp_path):
    cfg = compose_cfg("policy=random", "eval.baselines=[greedy_cost]", "seed=3")
    first = run(cfg, tmp_path / "a").drop(columns=TIMING)
    again = run(cfg, tmp_path / "b").drop(columns=TIMING)
    pd.testing.assert_frame_equal(first, again, check_exact=True)
    assert first["cost"].tolist() == again["cost"].tolist()
    for path in sorted((tmp_path / "a" / "episodes").iterdir()):
        assert path.read_bytes() == (tmp_path / "b" / "episodes" / path.name).read_bytes(), path.name
    other = run(compose_cfg("policy=random", "eval.baselines=[greedy_cost]", "seed=4"), tmp_path / "c")
    assert other[other["policy"] == "random"]["cost"].tolist() != first[first["policy"] == "random"]["cost"].tolist()


def test_the_policy_is_not_run_twice_when_it_is_also_a_baseline(compose_cfg, tmp_path):
    frame = run(compose_cfg("policy=fifo", "eval.baselines=[fifo]"), tmp_path)
    assert frame["policy"].tolist() == ["fifo"] * 3


# ------------------------------------------------------------------------------------------ the command line
def test_the_command_line_on_small_defaults_prints_the_cost_table(tmp_path):
    args = ["tasks=40", "fleet=4", "eval.lists=1", "eval.baselines=[fifo]", "eval.record=1", "policy=bruteforce",
            "eval.test_seed=7357"]
    done = subprocess.run([sys.executable, "-m", "heural.run", *args], cwd=tmp_path, env=subprocess_env(),
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    lines = done.stdout.splitlines()
    # Not a terminal: the evaluation's progress is a line per test list (2 policies), with its ETA.
    progress, lines = lines[:3], lines[3:]
    assert [line.split()[:3] for line in progress] == [["evaluation:", f"{n}/6", "episodes"] for n in (2, 4, 6)]
    assert all("<" in line and line.endswith(", policy fifo") for line in progress), progress
    assert lines[0] == ("cost x 10^3, mean over 1 lists of the development stream: open64, 4 robots, LA 5, 40 tasks, charging on, "
                        "trained on gauss")
    assert lines[1].split() == ["test_set", *TEST_SETS, "ms/task"]
    assert [line.split()[0] for line in lines[3:5]] == ["bruteforce", "fifo"]
    # The run directory is Hydra's, under runs/ of the working directory, named policy_dataset_layout.
    (out,) = (tmp_path / "runs").glob("*/*_bruteforce_gauss_open64")
    assert lines[5:] == [f"results: {out / 'eval.parquet'}", f"episodes: {out / 'episodes'}",
                         f"replay: rerun {out / 'episode.rrd'}  (episode bruteforce_gauss_0.mcap)"]
    assert (out / ".hydra" / "config.yaml").is_file()
    # run.log holds the same lines, each with its time, source and level.
    logged = (out / "run.log").read_text().splitlines()
    assert [line.split(" - ", 1)[1] for line in logged if " - " in line] == [*progress, lines[0], *lines[5:]]
    assert "[heural.run][INFO]" in logged[3] and logged[4:4 + 4] == lines[1:5]
    frame = pd.read_parquet(out / "eval.parquet")
    assert len(frame) == 6
    table = {line.split()[0]: [float(v) for v in line.split()[1:4]] for line in lines[3:5]}
    for policy, costs in table.items():
        by_set = frame[frame["policy"] == policy].set_index("test_set")["cost"]
        assert costs == pytest.approx([by_set[name] for name in TEST_SETS], abs=0.005)
    assert sorted(p.name for p in (out / "episodes").iterdir()) == sorted(
        f"bruteforce_{source}_0.mcap" for source in TEST_SETS.values())


# Every bad input (docs/model.md, Bad input and reproducibility) that the run can meet so far: (id, overrides, a piece of the one line).
# {d} is the folder of the `files` fixture.
BAD_INPUTS = [
    ("la_0", ["la=0"], "la=0: allowed an integer >= 1"),
    ("la_negative", ["la=-3"], "la=-3: allowed an integer >= 1"),
    ("fleet_0", ["fleet=0"], "fleet=0: allowed an integer >= 1"),
    ("fleet_not_int", ["fleet=abc"], "fleet='abc': allowed an integer >= 1"),
    ("fleet_over_free_cells", ["fleet=5000"], "fleet=5000: layout open64 has only 4088 free non-dock cells; allowed 1..4088"),
    ("fleet_over_pocket_floor", [*POCKET_RUN, "fleet=49"], "fleet=49: layout movingai has only 48 free non-dock cells"),
    ("tasks_0", ["tasks=0"], "tasks=0: allowed an integer >= 1"),
    ("unknown_layout", ["layout=nope"], "layout='nope' is unknown; allowed movingai, open64, sorting64"),
    ("unknown_policy", ["policy=nope"], "policy='nope' is unknown; allowed bruteforce, bruteforce_aging, fifo"),
    ("unknown_dataset", ["dataset=nope"], "dataset='nope' is unknown; allowed gauss, gauss_moderate, uniform"),
    ("unknown_battery", ["battery=nope"], "battery='nope' is unknown; allowed default"),
    ("unknown_in_sweep", ["-m", "layout=open64,nope"], "layout='nope' is unknown"),
    ("unknown_launcher", ["hydra/launcher=nope"], "hydra/launcher"),
    ("unknown_experiment", ["experiment=nope"], "experiment='nope' is unknown; allowed quickstart, table1_gauss, table1_uniform, table3_fleet20"),
    ("experiment_needs_checkpoint", ["experiment=table5_tasks255"], "trainer.episodes=0 evaluates a trained agent: set policy.checkpoint=PATH"),
    ("unknown_task_features", ["policy=ppo", "policy.task_features=nope", "trainer.episodes=1"],
     "policy.task_features='nope' is unknown; allowed paper, heuristic"),
    ("episodes_negative", ["policy=ppo", "trainer.episodes=-1"], "trainer.episodes=-1: allowed an integer >= 0"),
    *((f"trainer_{key}", ["policy=ppo", f"trainer.{key}={value}"], message) for key, value, message in [
        ("num_steps", 0, "trainer.num_steps=0: allowed an integer >= 1"),
        ("num_envs", -2, "trainer.num_envs=-2: allowed an integer >= 1"),
        ("minibatch_size", 0, "trainer.minibatch_size=0: allowed an integer >= 1"),
        ("update_epochs", 0, "trainer.update_epochs=0: allowed an integer >= 1"),
        ("validate_every", 0, "trainer.validate_every=0: allowed an integer >= 1"),
        ("validation_lists", 0, "trainer.validation_lists=0: allowed an integer >= 1"),
        ("lr", 0, "trainer.lr=0: allowed a number > 0"),
        ("lr", "nan", "trainer.lr=nan: allowed a number > 0"),
        ("gamma", 1.5, "trainer.gamma=1.5: allowed a number in (0, 1]"),
        ("gae_lambda", -0.1, "trainer.gae_lambda=-0.1: allowed a number in [0, 1]"),
        ("ent_coef", -1, "trainer.ent_coef=-1: allowed a number >= 0"),
        ("max_grad_norm", 0, "trainer.max_grad_norm=0: allowed a number > 0"),
        ("target_kl", -1, "trainer.target_kl=-1: allowed a number > 0"),
        ("norm_adv", "maybe", "trainer.norm_adv='maybe': allowed true or false"),
    ]),
    ("unknown_reward", ["policy=ppo", "trainer.reward=nope", "trainer.episodes=1"],
     "trainer.reward='nope' is unknown; allowed paper, accrued_waiting"),
    ("unknown_baseline", ["eval.baselines=[nope]"], "policy='nope' is unknown"),
    ("unknown_test_set", ["eval.sets=[similar,nope]"], "eval.sets: nope is not a test set of dataset 'gauss'"),
    ("threshold_open64", ["battery.threshold=1"],
     "battery.threshold=1 cannot reach a dock: (31, 31) is 46 moves = 6.9 % from its nearest dock on layout open64"),
    ("threshold_sorting64", ["layout=sorting64", "battery.threshold=5"], "battery.threshold=5 cannot reach a dock"),
    ("charging_maybe", ["charging=maybe"], "charging='maybe': allowed true or false"),
    ("unknown_planner", ["planner=nope"], "planner='nope' is unknown; allowed astar, pibt"),
    ("ring_not_power_of_two", ["planner.ring=1000"], "planner.ring=1000: allowed a power of two in 64..65536"),
    ("astar_key_under_pibt", ["planner=pibt", "planner.ring=2048"], "planner.ring"),
    ("planner_key_added", ["+planner.window=4"], "planner.window: planner has no key 'window'; it has name, ring"),
    ("pibt_swap_maybe", ["planner=pibt", "planner.swap=maybe"], "planner.swap='maybe': allowed true or false"),
    ("pibt_stuck_bound_0", ["planner=pibt", "planner.stuck_bound=0"], "planner.stuck_bound=0: allowed an integer >= 1"),
    ("pibt_seed_negative", ["planner=pibt", "planner.seed=-1"], "planner.seed=-1: allowed an integer 0..9223372036854775807"),
    ("movingai_without_map", ["layout=movingai"], "layout.map is required"),
    ("map_not_found", ["layout=movingai", "layout.map={d}/missing.map"], "is neither in"),
    *((f"map_{name}", ["layout=movingai", f"layout.map={{d}}/{name}.map"], fragment)
      for name, (_, fragment) in MALFORMED_MAPS.items()),
    ("map_binary", ["layout=movingai", "layout.map={d}/binary.map"], "cannot read a text .map file"),
    ("dock_unreachable", [*POCKET_RUN, "layout.docks=[[9,0]]", "layout.n_docks=null"],
     "dock [9, 0] lies outside the largest connected region of free cells"),
    ("dock_blocked", [*POCKET_RUN, "layout.docks=[[8,0]]", "layout.n_docks=null"], "dock [8, 0] is a blocked cell"),
    ("dock_outside", ["layout.docks=[[64,0]]"], "dock [64, 0] is outside the 64 x 64 map"),
    ("task_blocked", [*POCKET_RUN, "dataset.file={d}/blocked.parquet"], "task 3 origin (8, 0) is a blocked cell"),
    ("task_cut_off", [*POCKET_RUN, "dataset.file={d}/pocket.parquet"], "task 3 origin (9, 0) is cut off"),
    ("task_out_of_range", [*POCKET_RUN, "dataset.file={d}/outside.parquet"], "task 3 origin (10, 2) is outside the 10 x 6 map"),
    ("task_negative", [*POCKET_RUN, "dataset.file={d}/negative.parquet"], "task 3 origin (-1, 0) is outside"),
    ("dataset_missing_column", [*POCKET_RUN, "dataset.file={d}/no_dy.parquet"], "missing task columns dy"),
    ("dataset_not_parquet", [*POCKET_RUN, "dataset.file={d}/csv.parquet"], "not a readable Parquet file"),
    ("dataset_not_found", [*POCKET_RUN, "dataset.file={d}/nothere.parquet"], "file not found"),
    ("dataset_other_size", [*POCKET_RUN, "tasks=11", "dataset.file={d}/good.parquet"], "holds 10 tasks but tasks=11"),
    # Arrivals at 2^40 s would record an episode forever (heural.sim.world.datasets.t_gen_bound).
    ("dataset_t_gen_absurd", [*POCKET_RUN, "dataset.file={d}/late.parquet"],
     "task 9 arrives at t_gen=1099511627776 s; allowed <= 4200 s for 10 tasks (3600 + 60 s a task, at most 2^24)"),
    ("generator_t_gen_absurd", ["dataset.mean=1099511627776"],
     "dataset gauss: arrivals up to dataset.mean + 6 x dataset.std = 1.09951e+12 s; allowed <= 4800 s for 20 tasks"),
    ("generator_uniform_late", ["dataset=uniform", "dataset.high=100000"],
     "dataset uniform: arrivals up to dataset.high = 100000 s; allowed <= 4800 s for 20 tasks"),
    # Mistakes Hydra itself would report in many lines with exit code 1.
    ("misspelt_key", ["fleeet=4"], "fleeet"),
    ("empty_group_option", ["policy="], "policy"),
    ("override_syntax", ["fleet=[1"], "fleet"),
    ("unknown_launcher", ["hydra/launcher=nope"], "launcher"),
    # The run's own dataset group is checked even when the test sets come from conf/dataset/.
    ("dataset_std_0", ["dataset.std=0"], "dataset.std=0"),
    ("dataset_kind_unknown", ["dataset.kind=nope"], "dataset.kind='nope'"),
]


def cli_args(overrides, d, run_dir) -> list[str]:
    """The command line of a case: its options (-m) first, as Hydra's parser needs, then the small run, then its overrides."""
    small = ["tasks=20", "fleet=4", "eval.lists=1", "eval.baselines=[]", "eval.record=0", "eval.test_seed=7357",
             f"hydra.run.dir={run_dir}", f"hydra.sweep.dir={run_dir}"]
    options = [arg for arg in overrides if arg.startswith("-")]
    return [*options, *small, *(arg.format(d=d) for arg in overrides if not arg.startswith("-"))]


@pytest.mark.parametrize("overrides, fragment", [case[1:] for case in BAD_INPUTS], ids=[case[0] for case in BAD_INPUTS])
def test_bad_input_gives_one_line_and_exit_code_2(overrides, fragment, files, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, err = main_in_process(cli_args(overrides, files, tmp_path / "run"), monkeypatch, capsys)
    assert code == 2, err
    assert_one_line(err, fragment)
    assert not (tmp_path / "run" / "eval.parquet").exists()


@pytest.mark.parametrize("case", ["la_0", "unknown_layout", "map_cell", "task_blocked"])
def test_bad_input_on_the_real_command_line(case, files, tmp_path):
    (overrides, fragment), = [c[1:] for c in BAD_INPUTS if c[0] == case]
    done = subprocess.run([sys.executable, "-m", "heural.run", *cli_args(overrides, files, tmp_path / "run")],
                          cwd=tmp_path, env=subprocess_env(), capture_output=True, text=True, timeout=600)
    assert done.returncode == 2, done.stderr
    assert_one_line(done.stderr, fragment)
    assert not (tmp_path / "runs").exists()


def test_main_works_when_imported(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("HYDRA_MAIN_MODULE", raising=False)
    monkeypatch.setattr(sys, "argv", ["heural", "la=0", f"hydra.run.dir={tmp_path / 'run'}"])
    with pytest.raises(SystemExit) as exit_:
        main()
    assert exit_.value.code == 2
    assert_one_line(capsys.readouterr().err, "la=0")
