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

from uvms_model.config_reader import (
    ConfigReader,
    check_number,
    check_vector,
    choice,
    finite,
    in_range,
    non_negative,
    vector,
)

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

FILE_KEYS = ("membership", "rule_order", "rule_table", "hidden", "output")
LAYER_KEYS = ("weights", "bias")
MEMBERSHIP_RULES = {
    "shape": choice(MEMBERSHIP_SHAPES, "L1 membership functions: piecewise linear or sigmoids"),
    "d_a_deg": non_negative("close(d) = 1 for d <= d_a", "deg"),
    "d_b_deg": non_negative("close(d) = 0 for d >= d_b", "deg"),
    "theta_a_deg": non_negative("small(theta) = 1 for |theta| <= theta_a", "deg"),
    "theta_b_deg": non_negative("small(theta) = 0 for |theta| >= theta_b", "deg"),
}
"""The schema of the ``membership`` section of a network file (MATH §5.2); d_a < d_b and
theta_a < theta_b are checked by MembershipBreakpoints."""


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
    _bounds: tuple[tuple[float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("d_a", "d_b", "theta_a", "theta_b"):
            where = f"membership.{name}"
            check_number(getattr(self, name), where, FuzzyNetworkError, at_least=0.0)
        if not self.d_a < self.d_b:
            raise FuzzyNetworkError(
                f"membership d_a = {self.d_a}, d_b = {self.d_b}: need d_a < d_b"
            )
        if not self.theta_a < self.theta_b:
            raise FuzzyNetworkError(
                f"membership theta_a = {self.theta_a}, theta_b = {self.theta_b}: "
                "need theta_a < theta_b"
            )
        MEMBERSHIP_RULES["shape"].check(self.shape, "membership.shape", FuzzyNetworkError)
        lower = np.array([self.d_a, self.d_a, self.theta_a])
        upper = np.array([self.d_b, self.d_b, self.theta_b])
        object.__setattr__(self, "_upper", upper)
        object.__setattr__(self, "_span", upper - lower)
        object.__setattr__(self, "_centre", 0.5 * (lower + upper))
        object.__setattr__(self, "_scale", 0.25 * (upper - lower))
        # (upper, span) per input as floats, for one evaluation
        bounds = tuple(zip(upper.tolist(), (upper - lower).tolist(), strict=True))
        object.__setattr__(self, "_bounds", bounds)

    def memberships(self, d2: Any, d3: Any, theta: Any) -> np.ndarray:
        """μ (L1) for broadcastable inputs [rad] of shape S -> (*S, 6), order MEMBERSHIP_NAMES."""
        if (
            isinstance(d2, float | int)
            and isinstance(d3, float | int)
            and isinstance(theta, float | int)
        ):
            if self.shape == "linear":  # one evaluation: the same numbers in floats
                mu = []
                for x, (upper, span) in zip((d2, d3, abs(theta)), self._bounds, strict=True):
                    near = min(max((upper - float(x)) / span, 0.0), 1.0)
                    mu += (near, 1.0 - near)
                return np.array(mu)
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

    r_k = μ_a(d2) μ_b(d3) μ_c(θ) for k = 4a + 2b + c, formed as one outer product (for one
    evaluation, μ (6,), the same products in floats).
    """
    if memberships.shape == (6,):
        m = memberships.tolist()
        r = np.array([m[a] * m[2 + b] * m[4 + c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])
        return r / r.sum(axis=-1, keepdims=True)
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
        top = ConfigReader(data, FuzzyNetworkError, source, allowed=FILE_KEYS, required=FILE_KEYS)
        if top.get("rule_order") != list(RULE_NAMES):
            top.fail("rule_order", f"expected {list(RULE_NAMES)}, got {top.get('rule_order')!r}")
        membership = top.child("membership")
        degrees = membership.read_all(MEMBERSHIP_RULES)
        rules = top.child("rule_table", allowed=OUTPUT_NAMES, required=OUTPUT_NAMES)
        row = vector(in_range(0.0, 1.0, "rule table row, order RULE_NAMES", "-"), _N_RULES)
        rule_table = np.stack([rules.read(name, row) for name in OUTPUT_NAMES])
        hidden = top.child("hidden", allowed=LAYER_KEYS, required=LAYER_KEYS)
        W_h = _matrix(hidden, "weights", None, _N_RULES)
        output = top.child("output", allowed=LAYER_KEYS, required=LAYER_KEYS)
        weights = vector(finite("weights"))
        try:
            return cls(
                W_h=W_h,
                b_h=hidden.read("bias", weights, n=W_h.shape[0]),
                W_o=_matrix(output, "weights", _N_OUTPUTS, W_h.shape[0]),
                b_o=output.read("bias", weights, n=_N_OUTPUTS),
                rule_table=rule_table,
                breakpoints=MembershipBreakpoints(
                    shape=degrees.pop("shape"),
                    **{
                        key.removesuffix("_deg"): float(np.deg2rad(value))
                        for key, value in degrees.items()
                    },
                ),
            )
        except FuzzyNetworkError as exc:
            raise FuzzyNetworkError(f"{source}: {exc}") from exc


class _Dumper(yaml.SafeDumper):
    """Block style, except that lists of numbers (matrix rows, vectors) stay on one line."""

    def represent_list(self, data: list[Any]) -> yaml.Node:
        numbers = all(isinstance(x, (int, float)) for x in data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=numbers)


_Dumper.add_representer(list, _Dumper.represent_list)


def _round_deg(angle_rad: float) -> float:
    return round(float(np.rad2deg(angle_rad)), 9)


def _matrix(reader: ConfigReader, key: str, n_rows: int | None, n_cols: int) -> np.ndarray:
    """The (n_rows, n_cols) matrix of finite numbers under ``key`` (n_rows None: at least 1)."""
    rows = reader.get(key)
    if not isinstance(rows, list) or not rows or (n_rows is not None and len(rows) != n_rows):
        count = "one or more" if n_rows is None else f"{n_rows}"
        reader.fail(key, f"expected {count} rows of {n_cols} numbers, got {rows!r}")
    path = reader.path(key)
    return np.stack(
        [
            check_vector(row, n_cols, f"{path}[{i}]", reader.error, source=reader.source)
            for i, row in enumerate(rows)
        ]
    )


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
