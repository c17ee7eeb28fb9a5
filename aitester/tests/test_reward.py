"""The rewards on hand-computed episodes: Eq. 1, and the guided reward's novelty, shaping and ground loop."""

import math

import pytest

from aitester.reward import NoveltyReward, PaperReward, make_reward
from aitester_fakes import ALT, BATTERY, FakeGateway, Result, describe, make_toy_env

GAMMA = 0.9


def _step(reward, state, failed=(), margins=None, correct=True, terminated=False):
    return reward.step(correct=correct, next_state=state, failed=failed, margins=margins or {},
                       terminated=terminated)


def test_paper_reward_is_eq_1():
    reward = PaperReward()
    assert _step(reward, "High").total == 1.0
    assert _step(reward, "High", ("C1", "C2")).total == 3.0
    assert _step(reward, "Idle", correct=False).total == -1.0


def test_first_violation_of_a_pair_pays_most_repeats_in_an_episode_nothing_later_episodes_less():
    reward = NoveltyReward(GAMMA)
    reward.reset()
    assert _step(reward, "High", ("C1",)).novelty == 1.0
    assert _step(reward, "High", ("C1",)).novelty == 0.0  # a repeat within the episode
    assert _step(reward, "Low", ("C1",)).novelty == 1.0  # another state: another pair
    assert _step(reward, "Low", ("C1", "C2")).novelty == 1.0  # only C2 is new
    correct_nothing = _step(reward, "Ready")
    assert correct_nothing.total == 0.0  # a correct event that neither violates nor nears anything
    assert _step(reward, "Ready", correct=False).total == -1.0
    reward.reset()
    assert _step(reward, "High", ("C1",)).novelty == pytest.approx(1 / math.sqrt(2))
    assert _step(reward, "High", ("C1",)).novelty == 0.0
    reward.reset()
    assert _step(reward, "High", ("C1", "C3")).novelty == pytest.approx(1 / math.sqrt(3) + 1.0)
    reward.reset()
    assert _step(reward, "High", ("C1",)).novelty == pytest.approx(0.5)


def test_restored_counts_continue_the_run():
    reward = NoveltyReward(GAMMA)
    reward.restore([[("High", "C1")], [("High", "C1"), ("High", "C1")], []])
    assert _step(reward, "High", ("C1",)).novelty == pytest.approx(1 / math.sqrt(3))


def test_potential_rises_towards_the_boundary_of_uncovered_constraints_only():
    reward = NoveltyReward(GAMMA, margin_scale=0.2)
    reward.reset()
    # Phi = max(0, 1 - margin / 0.2) over uncovered constraints; far margins give 0.
    assert _step(reward, "High", margins={"C1": 0.5, "C2": None}).shaping == 0.0
    assert reward.potential == 0.0
    assert _step(reward, "High", margins={"C1": 0.1}).shaping == pytest.approx(GAMMA * 0.5)
    assert _step(reward, "High", margins={"C1": 0.05}).shaping == pytest.approx(GAMMA * 0.75 - 0.5)
    step = _step(reward, "High", ("C1",), margins={"C1": -0.3})  # violated: covered from now on
    assert (step.novelty, reward.potential) == (1.0, 0.0)
    assert step.shaping == pytest.approx(-0.75)
    assert _step(reward, "High", margins={"C1": 0.0, "C4": 0.15}).shaping == pytest.approx(GAMMA * 0.25)
    assert _step(reward, "Low", margins={"C1": 0.0}).shaping == pytest.approx(GAMMA * 1.0 - 0.25)
    assert _step(reward, "Low", correct=False).shaping == pytest.approx((GAMMA - 1.0) * 1.0)
    assert _step(reward, "Done", margins={"C1": 0.0}, terminated=True).shaping == pytest.approx(-1.0)


class MarginGateway(FakeGateway):
    """The toy constraints with margins: C1 (High) ``(12 - altitude) / 24``, C2 (Low) ``(battery - 96) / 20``,
    and a ground loop ``Ready --disarm--> Idle``."""

    def describe(self) -> dict:
        info = describe()
        info["transitions"].append({"source": "Ready", "event": "disarm", "target": "Idle", "guard": None})
        return info

    def evaluate(self, state: str, sample: dict) -> Result:
        verdict = super().evaluate(state, sample)
        margins = {"High": {"C1": (12 - sample[ALT]) / 24},
                   "Low": {"C2": (sample[BATTERY] - 96) / 20, "C3": None}}.get(state, {})
        return Result(verdict.failed, verdict.undefined, margins=margins)


def _fly(env, events, seed=3):
    env.reset(seed=seed)
    steps = []
    for event in events:
        _, reward, terminated, truncated, info = env.step(env.event_names.index(event))
        steps.append((reward, info))
        if terminated or truncated:
            break
    return steps


def test_shaping_over_an_episode_telescopes_to_gamma_t_phi_t_minus_phi_0():
    env = make_toy_env(gateway=MarginGateway(), max_episode_steps=4)
    try:
        env.reward_function = NoveltyReward(GAMMA, margin_scale=0.2)
        steps = _fly(env, ["arm", "takeoff", "climb", "takeoff"])  # the last is incorrect in High: truncated
        assert [info["next_state"] for _, info in steps] == ["Ready", "Low", "High", "High"]
        assert steps[-1][1]["episode_outcome"] == "truncated" and not steps[-1][1]["correct"]
        shaping = [info["reward_terms"].shaping for _, info in steps]
        # Hand-computed potentials: Ready 0 (no constraint); Low after take-off: battery 98, C2's margin 0.1,
        # Phi 0.5; High at 10 m: C1's margin ~2/24, Phi ~0.583; the incorrect event leaves the state as it was.
        high = 1 - (12 - steps[2][1]["samples"][-1][ALT]) / 24 / 0.2
        phi = [0.0, 0.0, 0.5, high, high]
        assert shaping == pytest.approx([GAMMA * phi[t + 1] - phi[t] for t in range(4)])
        T = len(steps)
        assert sum(GAMMA ** t * f for t, f in enumerate(shaping)) == pytest.approx(GAMMA ** T * phi[T] - phi[0])
        assert env.reward_function.potential == pytest.approx(phi[T])
        assert [reward for reward, _ in steps] == pytest.approx(shaping[:3] + [shaping[3] - 1.0])
    finally:
        env.close()


def test_the_ground_loop_pays_nothing_under_the_guided_reward_and_one_per_event_under_eq_1():
    loop = ["arm", "disarm"] * 10
    returns = {}
    for name in ("paper", "novelty"):
        env = make_toy_env(gateway=MarginGateway(), max_episode_steps=20)
        try:
            env.reward_function = make_reward(name, gamma=GAMMA)
            steps = _fly(env, loop)
            assert [info["correct"] for _, info in steps] == [True] * 20
            returns[name] = sum(reward for reward, _ in steps)
        finally:
            env.close()
    assert returns == {"paper": 20.0, "novelty": 0.0}


def test_a_violation_in_the_env_pays_its_novelty_once_per_episode():
    env = make_toy_env(gateway=MarginGateway(), max_episode_steps=8)
    try:
        env.reward_function = NoveltyReward(GAMMA)
        # Climbing to 15 m violates C1 (altitude <= 12) in High, and again at 20 m.
        first = _fly(env, ["arm", "takeoff", "climb", "climb", "climb"])
        assert [info["reward_terms"].novelty for _, info in first] == [0, 0, 0, 1.0, 0]
        second = _fly(env, ["arm", "takeoff", "climb", "climb"], seed=4)
        assert second[-1][1]["failed"] == ("C1",)
        assert second[-1][1]["reward_terms"].novelty == pytest.approx(1 / math.sqrt(2))
    finally:
        env.close()


def test_a_run_pays_the_guided_reward_unless_it_names_the_papers():
    from aitester.cli import build_parser
    from aitester.config import RunConfig
    assert RunConfig(run_dir=".").reward == "novelty"
    for command in ("train", "experiment"):
        assert build_parser().parse_args([command]).reward == "novelty"
        assert build_parser().parse_args([command, "--reward", "paper"]).reward == "paper"
    assert isinstance(make_reward("paper", gamma=GAMMA), PaperReward)
    assert isinstance(make_reward("novelty", gamma=GAMMA), NoveltyReward)
