"""Stable-Baselines3's SAC, unmodified, on alongside/Navigation-v0: how well a standard client
learns the task. Prints one JSON object (docs/navigation.md quotes it).

    .venv/bin/python benchmarks/sb3_navigation.py --steps 60000 --seed 0
"""

import argparse
import json
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC

import alongside.envs  # noqa: F401  (registers the ids)


def success_rate(model, map_name: str, episodes: int, seed: int) -> tuple[float, float]:
    env = gym.make("alongside/Navigation-v0", map=map_name, speed="A", step="stc")
    wins, times = 0, []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                wins += info["episode"]["success"]
                if info["episode"]["success"]:
                    times.append(info["episode"]["time"])
                break
    return wins / episodes, float(np.mean(times)) if times else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=60_000, help="env steps of training")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    env = gym.make("alongside/Navigation-v0", map="nav-train", speed="A", step="stc")
    model = SAC("MlpPolicy", env, batch_size=128, learning_rate=3e-4, gamma=0.99, tau=0.01, buffer_size=100_000,
                policy_kwargs=dict(net_arch=[256, 256]), learning_starts=2_000, seed=args.seed, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - start
    train_sr, train_t = success_rate(model, "nav-train", 30, 10_000)
    val_sr, val_t = success_rate(model, "nav-val", 30, 20_000)
    print(json.dumps({"benchmark": "sb3-sac-navigation", "steps": args.steps, "seed": args.seed, "wall_s": wall,
                      "train_success": train_sr, "train_time_to_goal_s": train_t,
                      "val_success": val_sr, "val_time_to_goal_s": val_t}))


if __name__ == "__main__":
    main()
