"""Networked fuzzy gain network: (d2, d3, θ) -> (α_JL, α_VA, β)  (MATH.md §5.2-§5.4).

Inputs are the distances of joints q2 and q3 to their nearest bound, d2, d3 [rad] (MATH §4.4),
and the vehicle pitch θ [rad] (ZYX Euler angle of the body FSD frame in the NED world frame). The
network has four layers:

* L1 fuzzification (§5.2): μ = [close(d2), ¬close(d2), close(d3), ¬close(d3), small(θ), ¬small(θ)],
  piecewise linear between the breakpoints (default) or sigmoids with the same 0.5 crossings;
* L2 complete rule layer (§5.4): the 2·2·2 = 8 products r_k = μ_a(d2) μ_b(d3) μ_c(θ), normalised,
  in the order of RULE_NAMES (rule k = 4a + 2b + c, a, b = 0 for "close", c = 0 for "small");
* L3 hidden layer shared by all outputs: h = tanh(W_h r̄ + b_h), H neurons (default 8);
* L4 outputs: [α_JL, α_VA, β] = clip(sigmoid(W_o h + b_o), 0, 1).

The weights are data (config/planner/fuzzy_network.yaml, written by scripts/fit_fuzzy_weights.py),
together with the rule table C (3, 8) that defines the zero-order TSK target α = C r̄ they were
fitted to: editing C and refitting reconfigures the network without growing a rule base.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

OUTPUT_NAMES = ("alpha_jl", "alpha_va", "beta")
MEMBERSHIP_NAMES = (
    "d2_close",
    "d2_not_close",
    "d3_close",
    "d3_not_close",
    "theta_small",
    "theta_not_small",
)
RULE_NAMES = tuple(
    f"d2_{d2}_d3_{d3}_theta_{theta}"
    for d2 in ("close", "not_close")
    for d3 in ("close", "not_close")
    for theta in ("small", "not_small")
)
MEMBERSHIP_SHAPES = ("linear", "sigmoid")

_N_RULES = len(RULE_NAMES)
_N_OUTPUTS = len(OUTPUT_NAMES)


class FuzzyNetworkError(ValueError):
    """A fuzzy network file or parameter set breaks a rule; the message names file and key."""


@dataclass(frozen=True)
class MembershipBreakpoints:
    """Breakpoints [rad] of the L1 membership functions (MATH §5.2).

    close(d) = 1 for d <= d_a, 0 for d >= d_b, linear in between; small(θ) likewise in |θ| with
    θ_a, θ_b. The 'sigmoid' shape uses 1 / (1 + exp((x - m) / s)) with m = (a + b) / 2 (same 0.5
    crossing) and s = (b - a) / 4 (same slope at the crossing).
    """

    d_a: float = float(np.deg2rad(5.0))
    d_b: float = float(np.deg2rad(30.0))
    theta_a: float = float(np.deg2rad(5.0))
    theta_b: float = float(np.deg2rad(25.0))
    shape: str = "linear"
    _upper: np.ndarray = field(init=False, repr=False, compare=False)
    _span: np.ndarray = field(init=False, repr=False, compare=False)
    _centre: np.ndarray = field(init=False, repr=False, compare=False)
    _scale: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        values = {
            "d_a": self.d_a,
            "d_b": self.d_b,
            "theta_a": self.theta_a,
            "theta_b": self.theta_b,
        }
        for name, value in values.items():
            if not np.isfinite(value) or value < 0.0:
                raise FuzzyNetworkError(f"membership {name} = {value}: must be finite and >= 0")
        if not self.d_a < self.d_b:
            raise FuzzyNetworkError(
                f"membership d_a = {self.d_a}, d_b = {self.d_b}: need d_a < d_b"
            )
        if not self.theta_a < self.theta_b:
            raise FuzzyNetworkError(
                f"membership theta_a = {self.theta_a}, theta_b = {self.theta_b}: "
                "need theta_a < theta_b"
            )
        if self.shape not in MEMBERSHIP_SHAPES:
            raise FuzzyNetworkError(
                f"membership shape = {self.shape!r}: must be one of {MEMBERSHIP_SHAPES}"
            )
        lower = np.array([self.d_a, self.d_a, self.theta_a])
        upper = np.array([self.d_b, self.d_b, self.theta_b])
        object.__setattr__(self, "_upper", upper)
        object.__setattr__(self, "_span", upper - lower)
        object.__setattr__(self, "_centre", 0.5 * (lower + upper))
        object.__setattr__(self, "_scale", 0.25 * (upper - lower))

    def memberships(self, d2: Any, d3: Any, theta: Any) -> np.ndarray:
        """μ (L1) for broadcastable inputs [rad] of shape S -> (*S, 6), order MEMBERSHIP_NAMES."""
        if (
            isinstance(d2, float | int)
            and isinstance(d3, float | int)
            and isinstance(theta, float | int)
        ):
            x = np.array((d2, d3, abs(theta)), dtype=float)
        else:
            x = np.stack(np.broadcast_arrays(d2, d3, np.abs(theta)), axis=-1).astype(float)
        if self.shape == "linear":
            near = np.minimum(np.maximum((self._upper - x) / self._span, 0.0), 1.0)
        else:
            near = 1.0 / (1.0 + np.exp((x - self._centre) / self._scale))
        mu = np.empty(x.shape[:-1] + (3, 2))
        mu[..., 0] = near
        mu[..., 1] = 1.0 - near
        return mu.reshape(x.shape[:-1] + (6,))


def rule_activations(memberships: np.ndarray) -> np.ndarray:
    """Normalised complete rule layer r̄ (L2): μ (*S, 6) -> (*S, 8), order RULE_NAMES.

    r_k = μ_a(d2) μ_b(d3) μ_c(θ) for k = 4a + 2b + c, formed as one outer product.
    """
    mu = memberships.reshape(memberships.shape[:-1] + (3, 2))
    r = mu[..., 0, :, None, None] * mu[..., 1, None, :, None] * mu[..., 2, None, None, :]
    r = r.reshape(memberships.shape[:-1] + (_N_RULES,))
    return r / r.sum(axis=-1, keepdims=True)


@dataclass(frozen=True)
class FuzzyOutput:
    """One evaluation: arrays carry the input shape S in front ((6,), (8,), (H,) for scalars)."""

    memberships: np.ndarray
    rule_activations: np.ndarray
    hidden: np.ndarray
    alpha_jl: float | np.ndarray
    alpha_va: float | np.ndarray
    beta: float | np.ndarray


@dataclass(frozen=True, eq=False)
class FuzzyNetwork:
    """Weights, rule table and membership breakpoints of the networked fuzzy network (MATH §5.4).

    W_h (H, 8), b_h (H,), W_o (3, H), b_o (3,); rule_table C (3, 8) with rows OUTPUT_NAMES and
    columns RULE_NAMES, entries in [0, 1].
    """

    W_h: np.ndarray
    b_h: np.ndarray
    W_o: np.ndarray
    b_o: np.ndarray
    rule_table: np.ndarray
    breakpoints: MembershipBreakpoints = MembershipBreakpoints()
    _W_h_t: np.ndarray = field(init=False, repr=False)
    _W_o_t: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        arrays = {
            "hidden.weights": self.W_h,
            "hidden.bias": self.b_h,
            "output.weights": self.W_o,
            "output.bias": self.b_o,
            "rule_table": self.rule_table,
        }
        for key, value in arrays.items():
            arrays[key] = _array(value, key)
        n_hidden = arrays["hidden.weights"].shape[0] if arrays["hidden.weights"].ndim == 2 else 0
        expected = {
            "hidden.weights": (n_hidden, _N_RULES),
            "hidden.bias": (n_hidden,),
            "output.weights": (_N_OUTPUTS, n_hidden),
            "output.bias": (_N_OUTPUTS,),
            "rule_table": (_N_OUTPUTS, _N_RULES),
        }
        for key, shape in expected.items():
            if arrays[key].shape != shape or n_hidden < 1:
                raise FuzzyNetworkError(
                    f"{key} has shape {arrays[key].shape}, expected {shape} "
                    f"(H >= 1 hidden neurons, {_N_RULES} rules, {_N_OUTPUTS} outputs)"
                )
        if np.any((arrays["rule_table"] < 0.0) | (arrays["rule_table"] > 1.0)):
            raise FuzzyNetworkError("rule_table entries must lie in [0, 1]")
        for name, key in (
            ("W_h", "hidden.weights"),
            ("b_h", "hidden.bias"),
            ("W_o", "output.weights"),
            ("b_o", "output.bias"),
            ("rule_table", "rule_table"),
        ):
            object.__setattr__(self, name, arrays[key])
        object.__setattr__(self, "_W_h_t", np.ascontiguousarray(arrays["hidden.weights"].T))
        object.__setattr__(self, "_W_o_t", np.ascontiguousarray(arrays["output.weights"].T))

    @property
    def n_hidden(self) -> int:
        """Number H of hidden neurons."""
        return self.W_h.shape[0]

    def evaluate(self, d2: Any, d3: Any, theta: Any) -> FuzzyOutput:
        """Gains for distances d2, d3 [rad] to the nearest joint bound and pitch θ [rad].

        Inputs broadcast to a shape S; scalars give float gains, arrays give gains of shape S.
        """
        mu = self.breakpoints.memberships(d2, d3, theta)
        r_bar = rule_activations(mu)
        hidden = np.tanh(r_bar @ self._W_h_t + self.b_h)
        y = np.minimum(
            np.maximum(1.0 / (1.0 + np.exp(-(hidden @ self._W_o_t + self.b_o))), 0.0), 1.0
        )
        if y.ndim == 1:
            return FuzzyOutput(mu, r_bar, hidden, float(y[0]), float(y[1]), float(y[2]))
        return FuzzyOutput(mu, r_bar, hidden, y[..., 0], y[..., 1], y[..., 2])

    def tsk_target(self, d2: Any, d3: Any, theta: Any) -> np.ndarray:
        """Zero-order TSK map C r̄ the weights approximate: inputs of shape S -> (*S, 3)."""
        return rule_activations(self.breakpoints.memberships(d2, d3, theta)) @ self.rule_table.T

    def to_dict(self) -> dict[str, Any]:
        """Plain-list form written by to_file (angles in degrees)."""
        bp = self.breakpoints
        return {
            "membership": {
                "shape": bp.shape,
                "d_a_deg": _round_deg(bp.d_a),
                "d_b_deg": _round_deg(bp.d_b),
                "theta_a_deg": _round_deg(bp.theta_a),
                "theta_b_deg": _round_deg(bp.theta_b),
            },
            "rule_order": list(RULE_NAMES),
            "rule_table": dict(zip(OUTPUT_NAMES, self.rule_table.tolist(), strict=True)),
            "hidden": {"weights": self.W_h.tolist(), "bias": self.b_h.tolist()},
            "output": {"weights": self.W_o.tolist(), "bias": self.b_o.tolist()},
        }

    def to_file(self, path: str | Path, comment: str = "") -> None:
        """Write YAML (or JSON if the name ends in .json); comment lines head a YAML file."""
        path = Path(path)
        if path.suffix == ".json":
            path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
            return
        header = "".join(f"# {line}".rstrip() + "\n" for line in comment.splitlines())
        body = yaml.dump(self.to_dict(), Dumper=_Dumper, sort_keys=False, width=99)
        path.write_text(header + body)

    @classmethod
    def from_file(cls, path: str | Path) -> FuzzyNetwork:
        """Load and validate a network file (YAML, or JSON for a .json name)."""
        path = Path(path)
        try:
            text = path.read_text()
            data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
        except (OSError, ValueError, yaml.YAMLError) as exc:
            raise FuzzyNetworkError(f"{path}: cannot read fuzzy network file: {exc}") from exc
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data: Any, source: str = "<dict>") -> FuzzyNetwork:
        """Validate the to_dict layout (keys, shapes, finiteness); errors name source and key."""
        try:
            return cls._from_dict(data)
        except FuzzyNetworkError as exc:
            raise FuzzyNetworkError(f"{source}: {exc}") from exc

    @classmethod
    def _from_dict(cls, data: Any) -> FuzzyNetwork:
        top = _mapping(data, "", {"membership", "rule_order", "rule_table", "hidden", "output"})
        if top["rule_order"] != list(RULE_NAMES):
            raise FuzzyNetworkError(
                f"rule_order = {top['rule_order']}: must be {list(RULE_NAMES)}"
            )
        membership = _mapping(
            top["membership"],
            "membership",
            {"shape", "d_a_deg", "d_b_deg", "theta_a_deg", "theta_b_deg"},
        )
        angles = {
            key[: -len("_deg")]: float(
                np.deg2rad(_array(membership[key], f"membership.{key}", ndim=0))
            )
            for key in ("d_a_deg", "d_b_deg", "theta_a_deg", "theta_b_deg")
        }
        rules = _mapping(top["rule_table"], "rule_table", set(OUTPUT_NAMES))
        rows = [_array(rules[name], f"rule_table.{name}", ndim=1) for name in OUTPUT_NAMES]
        for name, row in zip(OUTPUT_NAMES, rows, strict=True):
            if row.shape != (_N_RULES,):
                raise FuzzyNetworkError(
                    f"rule_table.{name} has {row.size} entries, expected {_N_RULES} (rule_order)"
                )
        hidden = _mapping(top["hidden"], "hidden", {"weights", "bias"})
        output = _mapping(top["output"], "output", {"weights", "bias"})
        return cls(
            W_h=_array(hidden["weights"], "hidden.weights", ndim=2),
            b_h=_array(hidden["bias"], "hidden.bias", ndim=1),
            W_o=_array(output["weights"], "output.weights", ndim=2),
            b_o=_array(output["bias"], "output.bias", ndim=1),
            rule_table=np.stack(rows),
            breakpoints=MembershipBreakpoints(shape=membership["shape"], **angles),
        )


class _Dumper(yaml.SafeDumper):
    """Block style, except that lists of numbers (matrix rows, vectors) stay on one line."""

    def represent_list(self, data: list[Any]) -> yaml.Node:
        numbers = all(isinstance(x, (int, float)) for x in data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=numbers)


_Dumper.add_representer(list, _Dumper.represent_list)


def _round_deg(angle_rad: float) -> float:
    return round(float(np.rad2deg(angle_rad)), 9)


def _mapping(value: Any, key: str, keys: set[str]) -> dict[str, Any]:
    where = key or "top level"
    if not isinstance(value, dict):
        raise FuzzyNetworkError(f"{where} must be a mapping, got {type(value).__name__}")
    unknown = sorted(set(value) - keys)
    missing = sorted(keys - set(value))
    if unknown:
        raise FuzzyNetworkError(f"{where}: unknown key(s) {unknown}")
    if missing:
        raise FuzzyNetworkError(f"{where}: missing key(s) {missing}")
    return value


def _array(value: Any, key: str, ndim: int | None = None) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise FuzzyNetworkError(f"{key} must be numbers: {exc}") from exc
    if ndim is not None and array.ndim != ndim:
        raise FuzzyNetworkError(f"{key} must be a {ndim}-D array, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = array[~np.isfinite(array)]
        raise FuzzyNetworkError(f"{key} must contain only finite numbers, found {bad.tolist()}")
    return array
