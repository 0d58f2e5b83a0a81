"""alongside: train a mobile robot to navigate to a person and walk at his side, in a fast
batched 2D simulator (Dewa 2021, "Policy Integration for Person-Following Robot Training
Using Deep Reinforcement Learning")."""

__version__ = "0.1.0"
__all__ = ["__version__"]
