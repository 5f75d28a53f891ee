"""Learning happened: final returns against the known optimum, through the same CLI configs."""

from __future__ import annotations

from adapt import train
from tests.helpers import compose_train

DEEPSEA_N5 = [
    "env=deepsea",
    "n=5",
    "total_timesteps=30000",
    "algorithm.batch_size=2000",
    "algorithm.epochs=62",
    "optimizer.lr=0.01",
    "experiment_name=learning",
]


def test_adapt_consistent_learns_deep_sea() -> None:
    final = train.run(compose_train(*DEEPSEA_N5, "algorithm=adapt"))
    assert final["eval/exact_return"] >= 0.98  # optimum 0.99


def test_counting_learns_deep_sea() -> None:
    final = train.run(compose_train(*DEEPSEA_N5, "algorithm=counting"))
    assert final["eval/exact_return"] >= 0.98


def test_counting_on_the_true_model_reaches_the_frozenlake_optimum() -> None:
    """Exploitation-only with the perfect model, Appendix A.1 (Adam, lr 0.01, 1000 epochs)."""
    cfg = compose_train(
        "env=frozenlake",
        "algorithm=counting",
        "algorithm.offline=true",
        "algorithm.perfect_model=true",
        "algorithm.epochs=1000",
        "optimizer.lr=0.01",
        "eval.every_epochs=1000",
        "experiment_name=learning",
    )
    final = train.run(cfg)
    assert final["eval/exact_return"] >= 0.98 * 0.7442  # DP optimum within 100 steps: 0.7442


def test_adapt_exploitation_only_improves_on_frozenlake() -> None:
    """ADAPT on a fixed 5,000-step dataset of the uniform policy (whose return is ≈ 0.014)."""
    cfg = compose_train(
        "env=frozenlake",
        "algorithm=adapt",
        "algorithm.offline=true",
        "algorithm.epochs=300",
        "optimizer.lr=0.01",
        "eval.every_epochs=300",
        "experiment_name=learning",
    )
    final = train.run(cfg)
    assert final["eval/exact_return"] >= 0.5 * 0.7442


def test_adapt_rff_learns_temperature_control_from_a_fixed_dataset() -> None:
    """Exploitation-only ADAPT, Gaussian cos-sin RFF (A.8: 10,000 steps, 100 epochs, lr 0.01).

    Optimum −12.6 (exact); the uniform initial policy scores about −78.
    """
    cfg = compose_train(
        "env=temperature",
        "features=rff",
        "algorithm=adapt",
        "algorithm.offline=true",
        "total_timesteps=10000",
        "algorithm.epochs=100",
        "optimizer.lr=0.01",
        "eval.episodes=50",
        "eval.every_epochs=100",
        "experiment_name=learning",
    )
    final = train.run(cfg)
    assert final["eval/return"] >= -20
