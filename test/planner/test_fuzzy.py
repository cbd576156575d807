"""uvms_planner/fuzzy.py: the networked fuzzy network (MATH.md 5.2-5.4) and its weights file."""

import dataclasses
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from uvms_planner.fuzzy import (
    RULE_NAMES,
    FuzzyNetwork,
    FuzzyNetworkError,
    MembershipBreakpoints,
    rule_activations,
)

REPO = Path(__file__).resolve().parents[2]
NETWORK_FILE = REPO / "config" / "planner" / "fuzzy_network.yaml"
DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def network() -> FuzzyNetwork:
    return FuzzyNetwork.from_file(NETWORK_FILE)


@pytest.fixture(scope="module", params=["linear", "sigmoid"])
def any_network(request, network) -> FuzzyNetwork:
    breakpoints = dataclasses.replace(network.breakpoints, shape=request.param)
    return dataclasses.replace(network, breakpoints=breakpoints)


def _random_inputs(seed: int, n: int = 2000):
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.2, 1.6, n), rng.uniform(-0.2, 1.6, n), rng.uniform(-1.5, 1.5, n)


def _fit_script():
    spec = importlib.util.spec_from_file_location(
        "fit_fuzzy_weights", REPO / "scripts" / "fit_fuzzy_weights.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up here
    spec.loader.exec_module(module)
    return module


def test_gains_lie_in_the_unit_interval(any_network):
    out = any_network.evaluate(*_random_inputs(0))
    for gain in (out.alpha_jl, out.alpha_va, out.beta):
        assert np.all((gain >= 0.0) & (gain <= 1.0))


def test_memberships_are_complementary(any_network):
    mu = any_network.evaluate(*_random_inputs(1)).memberships
    assert mu.shape == (2000, 6)
    assert np.all((mu >= 0.0) & (mu <= 1.0))
    np.testing.assert_allclose(mu[:, 0::2] + mu[:, 1::2], 1.0, atol=1e-15)


def test_rule_activations_sum_to_one_and_are_the_products(any_network):
    out = any_network.evaluate(*_random_inputs(2))
    np.testing.assert_allclose(out.rule_activations.sum(axis=-1), 1.0, atol=1e-12)
    mu = out.memberships
    for k, name in enumerate(RULE_NAMES):
        d2 = mu[:, 0] if name.startswith("d2_close") else mu[:, 1]
        d3 = mu[:, 2] if "d3_close" in name else mu[:, 3]
        theta = mu[:, 4] if name.endswith("theta_small") else mu[:, 5]
        np.testing.assert_allclose(out.rule_activations[:, k], d2 * d3 * theta, atol=1e-12)


def test_linear_memberships_have_the_configured_breakpoints():
    bp = MembershipBreakpoints()
    mu = bp.memberships(
        np.array([4.0, 17.5, 31.0]) * DEG, np.zeros(3), np.array([-4.0, 15.0, 26.0]) * DEG
    )
    np.testing.assert_allclose(mu[:, 0], [1.0, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(mu[:, 4], [1.0, 0.5, 0.0], atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_alpha_jl_never_grows_with_the_distance_to_a_bound(any_network, seed):
    rng = np.random.default_rng(seed)
    sweep = np.linspace(-0.1, 1.6, 400)
    for _ in range(25):
        other, theta = rng.uniform(-0.1, 1.6), rng.uniform(-1.5, 1.5)
        along_d2 = any_network.evaluate(sweep, other, theta).alpha_jl
        along_d3 = any_network.evaluate(other, sweep, theta).alpha_jl
        assert np.all(np.diff(along_d2) <= 1e-12)
        assert np.all(np.diff(along_d3) <= 1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_alpha_va_never_shrinks_with_pitch_far_from_the_limits(any_network, seed):
    rng = np.random.default_rng(seed)
    pitch = np.linspace(0.0, 1.5, 400)
    far = any_network.breakpoints.d_b
    for _ in range(25):
        d2, d3 = rng.uniform(far, 1.6, 2)
        for sign in (1.0, -1.0):
            alpha_va = any_network.evaluate(d2, d3, sign * pitch).alpha_va
            assert np.all(np.diff(alpha_va) >= -1e-12)


def test_gains_follow_the_rules_at_the_corners(network):
    far, close = 45 * DEG, 0.0
    at_rest = network.evaluate(far, far, 0.0)
    assert max(at_rest.alpha_jl, at_rest.alpha_va, at_rest.beta) < 0.1
    near_limit = network.evaluate(close, far, 40 * DEG)
    assert near_limit.alpha_jl > 0.9 and near_limit.alpha_va < 0.1 and near_limit.beta > 0.9
    pitched = network.evaluate(far, far, -40 * DEG)
    assert pitched.alpha_jl < 0.1 and pitched.alpha_va > 0.9 and pitched.beta > 0.9


def test_network_approximates_its_tsk_target(network):
    inputs = _random_inputs(3)
    out = network.evaluate(*inputs)
    gains = np.stack([out.alpha_jl, out.alpha_va, out.beta], axis=-1)
    assert np.max(np.abs(gains - network.tsk_target(*inputs))) < 0.1


def test_scalar_evaluation_matches_the_vectorised_one(network):
    d2, d3, theta = _random_inputs(4, 20)
    many = network.evaluate(d2, d3, theta)
    for i in range(20):
        one = network.evaluate(float(d2[i]), float(d3[i]), float(theta[i]))
        assert isinstance(one.alpha_jl, float)
        assert one.hidden.shape == (network.n_hidden,)
        np.testing.assert_allclose(one.memberships, many.memberships[i], atol=1e-15)
        np.testing.assert_allclose(
            [one.alpha_jl, one.alpha_va, one.beta],
            [many.alpha_jl[i], many.alpha_va[i], many.beta[i]],
            atol=1e-15,
        )


def test_committed_weights_equal_a_fresh_fit(tmp_path, network):
    fresh = tmp_path / "fuzzy_network.yaml"
    _fit_script().main(["--output", str(fresh)])
    assert fresh.read_text() == NETWORK_FILE.read_text()
    refit = FuzzyNetwork.from_file(fresh)
    for name in ("W_h", "b_h", "W_o", "b_o", "rule_table"):
        np.testing.assert_array_equal(getattr(refit, name), getattr(network, name))


def test_refit_from_an_edited_rule_table_keeps_it(tmp_path, network):
    edited = network.to_dict()
    edited["rule_table"]["beta"] = [0.5] * 8
    source = tmp_path / "edited.yaml"
    source.write_text(yaml.safe_dump(edited))
    target = tmp_path / "refit.yaml"
    _fit_script().main(["--input", str(source), "--output", str(target)])
    refit = FuzzyNetwork.from_file(target)
    np.testing.assert_array_equal(refit.rule_table[2], 0.5)
    assert np.allclose(refit.evaluate(*_random_inputs(5)).beta, 0.5, atol=0.02)


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_file_round_trip_preserves_the_network(tmp_path, network, suffix):
    path = tmp_path / f"network{suffix}"
    network.to_file(path, comment="round trip")
    loaded = FuzzyNetwork.from_file(path)
    assert loaded.breakpoints == network.breakpoints
    for name in ("W_h", "b_h", "W_o", "b_o", "rule_table"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(network, name))


def _set(data, path, value):
    *parents, last = path
    for key in parents:
        data = data[key]
    data[last] = value


@pytest.mark.parametrize(
    ("path", "value", "named"),
    [
        (("hidden", "weights"), [[1.0] * 7] * 8, "hidden.weights"),
        (("hidden", "bias"), [0.0] * 5, "hidden.bias"),
        (("output", "weights"), [[0.0] * 8] * 2, "output.weights"),
        (("output", "bias"), [0.0, float("nan"), 0.0], "output.bias"),
        (("output", "bias"), "zero", "output.bias"),
        (("rule_table", "alpha_va"), [2.0] * 8, "rule_table"),
        (("rule_table", "alpha_jl"), [1.0] * 7, "rule_table"),
        (("membership", "d_a_deg"), 40.0, "d_a"),
        (("membership", "shape"), "gaussian", "shape"),
        (("membership", "colour"), "red", "colour"),
        (("rule_order",), ["a"] * 8, "rule_order"),
    ],
)
def test_bad_weights_file_is_refused_naming_the_key(tmp_path, network, path, value, named):
    data = network.to_dict()
    _set(data, path, value)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(FuzzyNetworkError, match=named) as caught:
        FuzzyNetwork.from_file(bad)
    assert str(bad) in str(caught.value)


def test_missing_section_is_refused_naming_it(tmp_path, network):
    data = network.to_dict()
    del data["output"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(FuzzyNetworkError, match="output"):
        FuzzyNetwork.from_file(bad)


def test_rule_activations_accept_any_batch_shape():
    mu = MembershipBreakpoints().memberships(np.zeros((4, 5)), 0.3, np.ones((1, 5)))
    assert mu.shape == (4, 5, 6)
    assert rule_activations(mu).shape == (4, 5, 8)


def test_one_evaluation_gives_the_bits_of_a_batch(any_network):
    """The float path of one evaluation (memberships, rule layer) gives the batch's bits."""
    d = np.linspace(-0.1, 0.8, 7)
    theta = np.linspace(-0.6, 0.6, 5)
    grid = np.meshgrid(d, d[::-1], theta, indexing="ij")
    batch = any_network.evaluate(*grid)
    for index in np.ndindex(grid[0].shape):
        one = any_network.evaluate(*(float(g[index]) for g in grid))
        np.testing.assert_array_equal(one.memberships, batch.memberships[index])
        np.testing.assert_array_equal(one.rule_activations, batch.rule_activations[index])
