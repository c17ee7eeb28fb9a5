"""A model archive or checkpoint from elsewhere is input: loading one never runs code it carries."""

from __future__ import annotations

import io
import pickle
import zipfile

import pytest
import torch
from test_dqn_archive import ACTIONS, OBSERVATION, SMALL, Env, trained

from aitester.agents.dqn_lstm import DQNLSTMAgent

RAN: list[str] = []


def record(word: str) -> None:
    """What a hostile pickle calls when it is loaded: proof that code ran."""
    RAN.append(word)


class Payload:
    def __reduce__(self):
        return record, ("loaded",)


def with_member_replaced(source, target, name: str, obj) -> None:
    """``source`` copied to ``target`` with member ``name`` a torch.save of ``obj``."""
    buffer = io.BytesIO()
    torch.save(obj, buffer, pickle_module=pickle)
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for item in old.namelist():
            new.writestr(item, buffer.getvalue() if item == name else old.read(item))


def test_a_model_archive_whose_weights_carry_code_is_refused_without_running_it(tmp_path):
    saved = trained().save(tmp_path / "model.zip")
    hostile = tmp_path / "shared-model.zip"
    with_member_replaced(saved, hostile, "policy.pth", {"weights": Payload()})
    RAN.clear()
    with pytest.raises(ValueError, match=r"^.*shared-model\.zip: policy\.pth holds more than tensors and plain "
                                         r"values, refused \(it could run code when loaded\): "):
        DQNLSTMAgent.load(hostile, Env())
    assert RAN == []


@pytest.mark.parametrize("member", ["target.pth", "optimizer.pth", "rng.pth"])
def test_a_checkpoint_whose_state_carries_code_is_refused_without_running_it(tmp_path, member):
    saved = trained().save_checkpoint(tmp_path / "checkpoint.zip")
    hostile = tmp_path / "hostile.zip"
    with_member_replaced(saved, hostile, member, {"state": Payload()})
    agent = DQNLSTMAgent(OBSERVATION, ACTIONS, seed=2, hyperparameters=SMALL)
    RAN.clear()
    with pytest.raises(ValueError, match=rf"^.*hostile\.zip: {member} holds more than tensors"):
        agent.load_checkpoint(hostile)
    assert RAN == []


def test_an_archive_of_ours_still_loads_with_every_state_it_saved(tmp_path):
    saved = trained()
    path = saved.save_checkpoint(tmp_path / "checkpoint.zip")
    resumed = DQNLSTMAgent(OBSERVATION, ACTIONS, seed=2, hyperparameters=SMALL)
    resumed.load_checkpoint(path)
    for mine, theirs in zip(resumed.optimizer.state_dict()["state"].values(),
                            saved.optimizer.state_dict()["state"].values()):
        assert torch.equal(mine["exp_avg"], theirs["exp_avg"])
    assert resumed.rng.bit_generator.state == saved.rng.bit_generator.state
    assert DQNLSTMAgent.load(saved.save(tmp_path / "model.zip"), Env()).global_step == saved.global_step
