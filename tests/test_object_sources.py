"""Object sources without the development set: ManiSkill3's download layout (laid out in a
temporary MS_ASSET_DIR with our own exported models standing in for the real ones), folders of
models, and the CLI's checks."""
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import az_manipulator  # noqa: F401
from az_manipulator.evaluation import cli
from az_manipulator.evaluation.runner import EvalOptions, requested_tasks
from az_manipulator.evaluation.results import episode_key
from az_manipulator.sim.objects import dual_arm_splits as reg
from az_manipulator.sim.objects.bucket import generate_bucket
from az_manipulator.sim.objects.export import export_partnet
from az_manipulator.sim.objects.sources import (ObjectSourceError, check_object_source, describe_objects,
                                                 folder_models, maniskill_models, train_metadata)
from test_evaluation_support import SUPPORT


@pytest.fixture(scope="module")
def exported_buckets(tmp_path_factory):
    """Two of our buckets written at scale 1 in PartNet layout (as the dataset ships them)."""
    root = tmp_path_factory.mktemp("buckets")
    for k in range(2):
        export_partnet(generate_bucket(reg.bucket_models("train")[k].seed, 1.0), root / f"b{k}")
    return root


@pytest.fixture()
def maniskill_dir(tmp_path, exported_buckets, monkeypatch):
    """MS_ASSET_DIR laid out as ``download_asset partnet_mobility_bucket`` leaves it: every id
    of the shipped bucket metadata under data/partnet_mobility/dataset/<id>/mobility_cvx.urdf."""
    dataset = tmp_path / "data" / "partnet_mobility" / "dataset"
    for i, model_id in enumerate(train_metadata("bucket")):
        src = exported_buckets / f"b{i % 2}"
        dst = dataset / model_id
        dst.mkdir(parents=True)
        (dst / "textured_objs").symlink_to(src / "textured_objs")
        (dst / "mobility_cvx.urdf").write_text((src / "mobility.urdf").read_text())
    monkeypatch.setenv("MS_ASSET_DIR", str(tmp_path))
    return dataset


def test_maniskill_models_follow_the_metadata(maniskill_dir):
    meta = train_metadata("bucket")
    models = maniskill_models("MoveBucket")
    assert [m.model_id for m in models] == list(meta)
    assert [m.scale for m in models] == [v["scale"] for v in meta.values()]
    assert all(m.urdf.name == "mobility_cvx.urdf" for m in models)


def test_missing_download_prints_the_download_command(tmp_path, monkeypatch):
    monkeypatch.setenv("MS_ASSET_DIR", str(tmp_path))
    with pytest.raises(ObjectSourceError, match="python -m mani_skill.utils.download_asset partnet_mobility_cabinet"):
        maniskill_models("OpenCabinetDrawer")
    rc = cli.main(["--env", "MoveBucket-v0", "--objects", "maniskill", "--out", str(tmp_path / "o")])
    assert rc == cli.EXIT_BAD_INPUT


def test_chair_metadata_carries_pose_and_joints():
    entry = next(iter(train_metadata("chair").values()))
    assert {"initial_qpos", "position", "rotation"} <= set(entry)


@pytest.mark.sim
def test_maniskill_objects_load_at_their_scale(maniskill_dir):
    env = gym.make("MoveBucket-v0", obs_mode="agent", objects="maniskill")
    try:
        meta = train_metadata("bucket")
        seen = set()
        for level in range(4):
            _, info = env.reset(seed=level)
            u = env.unwrapped
            assert u.model_id in meta and info["ball_in_bucket"]
            lo, hi = u.body_bbox
            ref = generate_bucket(reg.bucket_models("train")[list(meta).index(u.model_id) % 2].seed,
                                  meta[u.model_id]["scale"]).meta["body_bbox"]
            assert np.sort(hi - lo) == pytest.approx(np.sort(np.subtract(ref[1], ref[0])), abs=3e-3)
            seen.add(u.model_id)
        assert len(seen) > 1  # the level draws the model, as in the original challenge
    finally:
        env.close()


def test_folder_source_lists_models_and_checks_input(exported_buckets, tmp_path):
    models = folder_models(exported_buckets, "MoveBucket")
    assert [m.model_id for m in models] == ["b0", "b1"] and models[0].scale == pytest.approx(0.3017, abs=1e-3)
    with pytest.raises(ObjectSourceError, match="no PartNet-Mobility model"):
        folder_models(tmp_path, "MoveBucket")
    with pytest.raises(ObjectSourceError, match="'procedural', 'maniskill' or a folder"):
        check_object_source("/no/such/folder", ["MoveBucket-v0"])
    with pytest.raises(ObjectSourceError, match="object-scale"):
        check_object_source("procedural", ["MoveBucket-v0"], 0.5)
    with pytest.raises(ValueError, match="unknown bucket model_id 'b7'"):
        gym.make("MoveBucket-v0", obs_mode="agent", objects=str(exported_buckets), model_id="b7")


def test_a_folder_runs_every_level_on_every_model(exported_buckets):
    opts = EvalOptions(envs=["MoveBucket-v0"], split="train", levels=[0, 1, 2], out_dir=Path("."),
                       objects=str(exported_buckets))
    tasks = requested_tasks(opts)
    assert [(t["model"], t["level"]) for t in tasks] == [(m, lv) for m in ("b0", "b1") for lv in (0, 1, 2)]
    assert {t["split"] for t in tasks} == {f"real:{exported_buckets.name}"} == {describe_objects(exported_buckets)}
    keys = {episode_key({**t, "policy": "p", "config": None}) for t in tasks}
    assert len(keys) == 6  # model + level make the episode


@pytest.mark.sim
@pytest.mark.timeout(600)
def test_eval_on_a_folder_records_each_model_and_resumes(exported_buckets, tmp_path, capsys):
    args = ["--env", "MoveBucket-v0", "--objects", str(exported_buckets), "--levels", "0-1",
            "--policy", f"{SUPPORT}:AgentZeroPolicy", "--out", str(tmp_path), "--no-progress"]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    recs = [json.loads(line) for line in (tmp_path / "episodes.jsonl").read_text().splitlines()]
    assert sorted((r["model"], r["level"]) for r in recs) == [("b0", 0), ("b0", 1), ("b1", 0), ("b1", 1)]
    assert all(r["error"] is None and r["model_id"] == r["model"] for r in recs)
    assert "b0" in out and "b1" in out and "model" in out  # the per-model table
    assert cli.main(args) == 0  # resumes: nothing new
    assert len((tmp_path / "episodes.jsonl").read_text().splitlines()) == 4
    assert "0 episodes run, 4 already recorded" in capsys.readouterr().out
