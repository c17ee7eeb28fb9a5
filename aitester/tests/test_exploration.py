"""AITester's exploration: Table 3's exponential decay and the linear one that lasts a whole test budget
(``epsilon_schedule``, ``epsilon_floor_episode``), random actions among the correct events only
(``explore_correct_events``), the benchmark's explorations, and a resumed run keeping its schedule."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from aitester.agents.dqn_lstm import DQNLSTMAgent
from aitester.benchmark import BY_NAME, benchmark_config, exploration_hyperparameters
from aitester.config import DQNArgs
from aitester.results import read_run
from aitester.train import RESUME_CHECKPOINT, train
from aitester_fakes import make_toy_env
from test_checkpoints import FAST, assert_same_run, fly_and_learn, run_cfg


def test_the_linear_schedule_falls_straight_to_its_floor_at_the_given_episode_and_stays_there():
    schedule = DQNArgs(epsilon_schedule="linear", epsilon_floor_episode=199)
    assert schedule.epsilon(0) == 1.0
    assert schedule.epsilon(50) == pytest.approx(1.0 - 0.99 * 50 / 199)
    assert schedule.epsilon(100) == pytest.approx(0.5025, abs=1e-4)
    assert schedule.epsilon(198) == pytest.approx(0.01 + 0.99 / 199)
    assert schedule.epsilon(199) == pytest.approx(0.01)
    assert schedule.epsilon(400) == pytest.approx(0.01)


def test_the_default_schedule_is_still_table_3s_exponential():
    assert DQNArgs().epsilon_schedule == "exponential"
    assert DQNArgs().epsilon(100) == pytest.approx(0.01 + 0.99 * 0.36787944)


@pytest.mark.parametrize("fields, message", [({"epsilon_schedule": "cosine"}, "expected one of"),
                                             ({"epsilon_floor_episode": 0}, "expected an episode >= 1")])
def test_a_schedule_that_does_not_exist_is_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        DQNArgs(**fields)


def test_the_benchmarks_explorations_give_epsilon_at_the_episodes_the_report_names():
    tenth = DQNArgs.from_dict(exploration_hyperparameters("tenth-exponential", 200))
    assert (round(tenth.epsilon(50), 3), round(tenth.epsilon(100), 3)) == (0.091, 0.017)
    budget = DQNArgs.from_dict(exploration_hyperparameters("budget-linear", 200))
    assert budget.epsilon(100) > 0.5 > budget.epsilon(101) and budget.epsilon(199) == pytest.approx(0.01)
    with pytest.raises(ValueError, match="exploration 'forever'"):
        exploration_hyperparameters("forever", 200)


def test_each_benchmark_agent_flies_its_own_exploration(tmp_path):
    def epsilon_at(name, episode):
        cfg = benchmark_config(tmp_path, BY_NAME[name], seed=101, episodes=200)
        return DQNArgs.from_dict(cfg.hyperparameters).epsilon(episode)

    assert epsilon_at("aitester-budget-linear", 150) == pytest.approx(1.0 - 0.99 * 150 / 199)
    assert epsilon_at("aitester-paper", 150) < 0.02
    assert benchmark_config(tmp_path, BY_NAME["random"], seed=101, episodes=200).hyperparameters == {}


LINEAR = {**FAST, "epsilon_schedule": "linear", "epsilon_floor_episode": 9}


def test_a_resumed_run_keeps_the_linear_schedule(tmp_path):
    env = make_toy_env(max_episode_steps=20)
    uninterrupted = train(run_cfg(tmp_path / "whole", 8, hyperparameters=LINEAR), env=env)
    stopped = tmp_path / "stopped"
    train(run_cfg(stopped, 3, hyperparameters=LINEAR), env=make_toy_env(max_episode_steps=20))
    train(run_cfg(stopped, 8, hyperparameters=LINEAR, resume=True), env=make_toy_env(max_episode_steps=20))
    assert_same_run(stopped, uninterrupted)
    resumed = DQNLSTMAgent(env.observation_space, env.action_space, seed=4, hyperparameters=LINEAR)
    resumed.load_checkpoint(stopped / "checkpoints" / RESUME_CHECKPOINT)
    assert resumed.episode == 8 and resumed.epsilon == pytest.approx(1.0 - 0.99 * 8 / 9)


def test_a_checkpoint_of_another_schedule_is_refused_and_one_saved_before_the_schedules_loads(tmp_path):
    env = make_toy_env(max_episode_steps=20)
    saved = DQNLSTMAgent(env.observation_space, env.action_space, seed=3, hyperparameters=FAST)
    fly_and_learn(saved, env, 2)
    saved.save_checkpoint(tmp_path / "c.zip")
    linear = DQNLSTMAgent(env.observation_space, env.action_space, seed=3, hyperparameters=LINEAR)
    with pytest.raises(ValueError, match="was trained with hyperparameters"):
        linear.load_checkpoint(tmp_path / "c.zip")

    # a checkpoint written before epsilon_schedule existed trained with Table 3's exponential decay
    with zipfile.ZipFile(tmp_path / "c.zip") as z:
        members = {name: z.read(name) for name in z.namelist()}
    config = json.loads(members["data.json"])
    for field in ("epsilon_schedule", "epsilon_floor_episode"):
        del config["hyperparameters"][field]
    members["data.json"] = json.dumps(config).encode()
    with zipfile.ZipFile(tmp_path / "old.zip", "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    loaded = DQNLSTMAgent(env.observation_space, env.action_space, seed=3, hyperparameters=FAST)
    loaded.load_checkpoint(tmp_path / "old.zip")
    assert (loaded.episode, loaded.epsilon) == (2, saved.epsilon)


ALWAYS_EXPLORING = {**FAST, "epsilon_start": 1.0, "epsilon_end": 1.0}


@pytest.mark.parametrize("correct_only", [True, False])
def test_exploring_among_the_correct_events_flies_no_incorrect_one(tmp_path, correct_only):
    hyperparameters = {**ALWAYS_EXPLORING, "explore_correct_events": correct_only}
    run = read_run(train(run_cfg(tmp_path / "run", 4, hyperparameters=hyperparameters),
                         env=make_toy_env(max_episode_steps=20)))
    incorrect = [s for s in run.steps if not s.correct]
    assert (not incorrect) if correct_only else len(incorrect) > len(run.steps) / 4


def test_the_greedy_action_still_ignores_the_mask():
    """Only exploration reads the mask: the agent still has to learn the state machine."""
    env = make_toy_env(max_episode_steps=20)
    agent = DQNLSTMAgent(env.observation_space, env.action_space, seed=3,
                         hyperparameters={**FAST, "explore_correct_events": True})
    obs, info = env.reset(seed=1)
    greedy, _ = agent.predict(obs, None, True, deterministic=True)
    none_correct_but_the_greedy = np.zeros(env.action_space.n, np.int8)
    other = (greedy + 1) % env.action_space.n
    none_correct_but_the_greedy[other] = 1
    assert agent.act(obs, None, True, deterministic=True, action_mask=none_correct_but_the_greedy)[0] == greedy
    agent.args.epsilon_start = agent.args.epsilon_end = 1.0
    assert {agent.act(obs, None, True, deterministic=False, action_mask=none_correct_but_the_greedy)[0]
            for _ in range(20)} == {other}


def test_the_benchmarks_correct_event_explorations_keep_their_schedules():
    assert exploration_hyperparameters("budget-linear-correct", 200) == {
        **exploration_hyperparameters("budget-linear", 200), "explore_correct_events": True}
    assert exploration_hyperparameters("tenth-exponential-correct", 200) == {
        **exploration_hyperparameters("tenth-exponential", 200), "explore_correct_events": True}
