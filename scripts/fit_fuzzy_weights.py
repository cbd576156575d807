"""Fit the weights of the networked fuzzy gain network and write them (MATH.md §5.4).

Target: the zero-order TSK map α = C r̄ (rule table C, rows α_JL, α_VA, β; MATH §5.4) on a grid
d2, d3, |θ| ∈ [0, 60°]. The fit is deterministic (no random numbers):

* hidden neuron j is tied to one row g(j) of C: W_h[j] = κ_j C[g(j)], b_h[j] = -κ_j c_j, so that
  h_j = tanh(κ_j (C[g(j)] r̄ - c_j)) is a monotone function of that row's TSK value (slopes κ_j and
  centres c_j are FitSettings);
* the output layer (W_o, b_o) is a bounded nonlinear least-squares fit of sigmoid(W_o h + b_o) to
  C r̄ (scipy trust-region reflective, analytic Jacobian). The sign of W_o[i, j] is restricted so
  that output i inherits every monotonicity of its target row C[i]: α_JL never grows with the
  distance to a joint bound, α_VA never shrinks with |θ|. The bounds are derived from C, so an
  edited rule table keeps the guarantee that the TSK map itself has.

Usage (from the repository root):
    python scripts/fit_fuzzy_weights.py [--input NETWORK.yaml] [--output NETWORK.yaml]
--input takes the rule table and membership breakpoints from an existing network file (edit them
there, then refit); without it the MATH §5.4 rules and default breakpoints are used. The output
defaults to config/planner/fuzzy_network.yaml. The fit residual is printed.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from uvms_planner.fuzzy import (
    OUTPUT_NAMES,
    RULE_NAMES,
    FuzzyNetwork,
    MembershipBreakpoints,
    rule_activations,
)

DEFAULT_OUTPUT = Path(__file__).resolve().parents[1] / "config" / "planner" / "fuzzy_network.yaml"


@dataclass(frozen=True)
class FitSettings:
    """Grid, hidden-layer structure and solver limits of the fit.

    neurons: one (output name, centre c, slope κ) per hidden neuron (H = len(neurons)).
    """

    grid_points: int = 31
    grid_max_deg: float = 60.0
    neurons: tuple[tuple[str, float, float], ...] = (
        ("alpha_jl", 0.0, 6.0),
        ("alpha_jl", 0.5, 6.0),
        ("alpha_jl", 1.0, 6.0),
        ("alpha_va", 0.0, 6.0),
        ("alpha_va", 0.5, 6.0),
        ("alpha_va", 1.0, 6.0),
        ("beta", 0.05, 5.0),
        ("beta", 0.95, 5.0),
    )
    max_evaluations: int = 200
    decimals: int = 10


@dataclass(frozen=True)
class FitResidual:
    """|network - TSK target| on the fit grid, per output (3,) in OUTPUT_NAMES order."""

    rms: np.ndarray
    max: np.ndarray


def default_rule_table() -> np.ndarray:
    """C (3, 8) of MATH §5.4 in RULE_NAMES order.

    C_JL = 1 if q2 or q3 is close, C_VA = 1 if neither is close and θ is not small,
    C_β = max(C_JL, C_VA).
    """
    close_2 = np.array(["d2_close" in name for name in RULE_NAMES])
    close_3 = np.array(["d3_close" in name for name in RULE_NAMES])
    small = np.array(["theta_small" in name for name in RULE_NAMES])
    c_jl = close_2 | close_3
    c_va = ~close_2 & ~close_3 & ~small
    return np.stack([c_jl, c_va, c_jl | c_va]).astype(float)


def monotonicity(row: np.ndarray) -> np.ndarray:
    """Direction of a TSK row C r̄ in each input's first set (close d2, close d3, small θ).

    (8,) -> (3,): +1 non-decreasing, -1 non-increasing, 0 constant, nan neither.
    """
    cube = row.reshape(2, 2, 2)
    directions = np.empty(3)
    for axis in range(3):
        diff = np.take(cube, 0, axis=axis) - np.take(cube, 1, axis=axis)
        if np.all(diff == 0.0):
            directions[axis] = 0.0
        elif np.all(diff >= 0.0):
            directions[axis] = 1.0
        elif np.all(diff <= 0.0):
            directions[axis] = -1.0
        else:
            directions[axis] = np.nan
    return directions


def weight_bounds(target: np.ndarray, neuron: np.ndarray) -> tuple[float, float]:
    """Bounds on an output weight so that the neuron cannot break the target's monotonicity.

    target, neuron: (3,) directions from monotonicity().
    """

    def keeps(sign: float) -> bool:
        definite = np.isfinite(target) & (target != 0.0)
        contribution = sign * neuron[definite]
        return bool(np.all((contribution == 0.0) | (contribution == target[definite])))

    positive, negative = keeps(1.0), keeps(-1.0)
    return (-np.inf if negative else 0.0, np.inf if positive else 0.0)


def fit_grid(settings: FitSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs d2, d3, θ [rad], each (G,), on the grid [0, grid_max]^3."""
    axis = np.deg2rad(np.linspace(0.0, settings.grid_max_deg, settings.grid_points))
    return tuple(a.ravel() for a in np.meshgrid(axis, axis, axis, indexing="ij"))


def fit_network(
    rule_table: np.ndarray,
    breakpoints: MembershipBreakpoints,
    settings: FitSettings = FitSettings(),
) -> tuple[FuzzyNetwork, FitResidual]:
    """Fit (W_h, b_h, W_o, b_o) to the TSK map of rule_table (3, 8); see the module docstring."""
    groups = np.array([OUTPUT_NAMES.index(name) for name, _, _ in settings.neurons])
    centres = np.array([centre for _, centre, _ in settings.neurons])
    slopes = np.array([slope for _, _, slope in settings.neurons])
    W_h = slopes[:, None] * rule_table[groups]
    b_h = -slopes * centres

    grid = fit_grid(settings)
    r_bar = rule_activations(breakpoints.memberships(*grid))
    target = r_bar @ rule_table.T
    features = np.hstack([np.tanh(r_bar @ W_h.T + b_h), np.ones((len(r_bar), 1))])
    directions = np.array([monotonicity(row) for row in rule_table])

    W_o = np.zeros((len(OUTPUT_NAMES), len(groups)))
    b_o = np.zeros(len(OUTPUT_NAMES))
    for i in range(len(OUTPUT_NAMES)):
        bounds = np.array([weight_bounds(directions[i], directions[g]) for g in groups])
        free = np.r_[bounds[:, 0] < bounds[:, 1], True]
        lower = np.r_[bounds[:, 0], -np.inf][free]
        upper = np.r_[bounds[:, 1], np.inf][free]
        A = features[:, free]
        start = np.clip(np.r_[np.ones(len(groups)), 0.0][free], lower, upper)

        def residual(x: np.ndarray, A: np.ndarray = A, y: np.ndarray = target[:, i]) -> np.ndarray:
            return 1.0 / (1.0 + np.exp(-(A @ x))) - y

        def jacobian(x: np.ndarray, A: np.ndarray = A) -> np.ndarray:
            alpha = 1.0 / (1.0 + np.exp(-(A @ x)))
            return (alpha * (1.0 - alpha))[:, None] * A

        solution = least_squares(
            residual,
            start,
            jac=jacobian,
            bounds=(lower, upper),
            method="trf",
            max_nfev=settings.max_evaluations,
        ).x
        weights = np.zeros(len(groups) + 1)
        weights[free] = np.round(solution, settings.decimals)
        W_o[i], b_o[i] = weights[:-1], weights[-1]

    # "+ 0.0" turns the -0.0 of rounding and of -κ·0 into 0.0 for a clean file.
    network = FuzzyNetwork(
        W_h=W_h + 0.0,
        b_h=b_h + 0.0,
        W_o=W_o + 0.0,
        b_o=b_o + 0.0,
        rule_table=rule_table,
        breakpoints=breakpoints,
    )
    output = network.evaluate(*grid)
    errors = np.stack([output.alpha_jl, output.alpha_va, output.beta], axis=-1) - target
    return network, FitResidual(np.sqrt(np.mean(errors**2, axis=0)), np.abs(errors).max(axis=0))


def header(residual: FitResidual, settings: FitSettings) -> str:
    """Comment block written at the top of the network file."""
    lines = [
        "Networked fuzzy gain network (MATH.md 5.2-5.4): membership breakpoints, rule table C",
        "(rows: outputs, columns: rule_order) and the weights fitted to the TSK map C r_bar.",
        "Generated by scripts/fit_fuzzy_weights.py; do not edit the weights by hand. To",
        "reconfigure, edit membership or rule_table here, then run",
        "  python scripts/fit_fuzzy_weights.py --input config/planner/fuzzy_network.yaml",
        f"Fit residual on a {settings.grid_points}^3 grid of d2, d3, |theta| in "
        f"[0, {settings.grid_max_deg:g} deg]:",
    ]
    lines += [
        f"  {name}: RMS {rms:.4f}, max {worst:.4f}"
        for name, rms, worst in zip(OUTPUT_NAMES, residual.rms, residual.max, strict=True)
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Fit, write the network file, print the residual."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--input", type=Path, help="take rule_table and membership from here")
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    args = parser.parse_args(argv)

    if args.input is None:
        rule_table, breakpoints = default_rule_table(), MembershipBreakpoints()
    else:
        source = FuzzyNetwork.from_file(args.input)
        rule_table, breakpoints = source.rule_table, source.breakpoints
    settings = FitSettings()
    network, residual = fit_network(rule_table, breakpoints, settings)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    network.to_file(args.output, comment=header(residual, settings))
    for name, rms, worst in zip(OUTPUT_NAMES, residual.rms, residual.max, strict=True):
        print(f"{name:9s} fit residual: RMS {rms:.5f}, max {worst:.5f}")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
