"""The cluster classifier: numpy inference equals the torch network, the shipped weights load
without pickle, retraining on a small rendered set reaches a useful accuracy on held-out scenes."""

from __future__ import annotations

import numpy as np
import pytest

from core.objects import OBJECTS
from core.perception.classifier import BACKGROUND, UNKNOWN, WEIGHTS, Classifier
from core.perception.features import CHANNELS, CROP, FEATURES


@pytest.fixture(autouse=True)
def _one_thread():
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def test_numpy_inference_equals_the_torch_network():
    import torch

    from core.perception.train import CLASSES, _net

    torch.manual_seed(0)
    net = _net(len(FEATURES), len(CLASSES)).eval()
    x = torch.rand(7, CHANNELS, CROP, CROP)
    f = torch.randn(7, len(FEATURES))
    with torch.no_grad():
        ref = net(x, f).numpy()
    params = {k: v.numpy() for k, v in net.state_dict().items()}
    clf = Classifier(params, CLASSES, np.zeros(len(FEATURES)), np.ones(len(FEATURES)))
    np.testing.assert_allclose(clf.logits(x.numpy(), f.numpy()), ref, atol=1e-5)
    probs = clf.probabilities(x.numpy(), f.numpy())
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-6)


def test_shipped_weights_are_plain_arrays_for_every_catalogue_object(tmp_path):
    with np.load(WEIGHTS, allow_pickle=False) as z:  # raises if anything needs pickle
        classes = [str(c) for c in z["classes"]]
    assert set(OBJECTS) | {UNKNOWN, BACKGROUND} == set(classes)
    assert WEIGHTS.stat().st_size < 5_000_000
    clf = Classifier.load(WEIGHTS)
    copy = clf.save(tmp_path / "w.npz")
    again = Classifier.load(copy)
    x = np.random.default_rng(0).uniform(0, 1, (3, CHANNELS, CROP, CROP))
    f = np.random.default_rng(1).normal(size=(3, len(FEATURES)))
    np.testing.assert_array_equal(clf.logits(x, f), again.logits(x, f))
    assert list(tmp_path.iterdir()) == [copy]  # atomic write left no temporary file
    with pytest.raises(FileNotFoundError, match=r"core\.perception\.train"):
        Classifier.load(tmp_path / "missing.npz")


@pytest.mark.slow
def test_retraining_on_a_small_rendered_set_classifies_held_out_scenes():
    """Renders of 40 domain-randomized training scenes (about 450 clusters), a short training,
    then 10 held-out scenes: most of their clusters get their class (measured 0.77-0.80 over
    two training seeds; chance is 1 in 9). The shipped weights, trained on 900 scenes, do
    much better on the same held-out clusters."""
    from core.perception.classifier import default_classifier
    from core.perception.train import SEED_BASE, evaluate, generate, train

    data = generate(50, seed0=SEED_BASE + 500_000)
    held = data["scene"] >= SEED_BASE + 500_040
    part = {k: v[~held] for k, v in data.items()}
    rest = {k: v[held] for k, v in data.items()}
    clf = train(part, epochs=25)
    report = evaluate(clf, rest)
    assert report["clusters"] >= 100
    assert report["accuracy"] >= 0.7, report
    shipped = evaluate(default_classifier(), rest)
    assert shipped["accuracy"] >= 0.95, shipped
