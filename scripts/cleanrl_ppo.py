"""CleanRL-style PPO (single file, continuous actions) on the natively batched env.

    python scripts/cleanrl_ppo.py --env-id flutter_env/FinFlutter-Benchmark-v0 --num-envs 64 \\
        --total-timesteps 1000000

The shape of CleanRL's ``ppo_continuous_action.py`` on Gymnasium 1.x, with the env made by
``gym.make_vec(..., vectorization_mode="vector_entry_point", autoreset_mode=SAME_STEP)``
(one compiled call per step for all sub-envs): each episode's return and length are summed
here (Gymnasium's vector ``RecordEpisodeStatistics`` counts ``SAME_STEP`` episodes right in
1.4, not in 1.2.2), what ended it and its friction energy come from ``infos["final_info"]``;
the value bootstrap at a time limit uses ``infos["final_obs"]``. No reward wrapper: the
benchmark id shapes its own reward. Every random draw is seeded by ``--seed``. :func:`main` returns
the logged episodes (the test runs it with a tiny budget).
"""

from __future__ import annotations

import argparse
import json
import sys

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from torch import nn

import flutter_env.envs  # noqa: F401  (registers the ids)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="cleanrl_ppo.py", description=__doc__.splitlines()[0])
    ap.add_argument("--env-id", default="flutter_env/FinFlutter-Benchmark-v0")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--num-steps", type=int, default=256, help="steps per env per rollout")
    ap.add_argument("--total-timesteps", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--learning-rate", type=float, default=3e-4)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--gae-lambda", type=float, default=0.95)
    ap.add_argument("--num-minibatches", type=int, default=4)
    ap.add_argument("--update-epochs", type=int, default=10)
    ap.add_argument("--clip-coef", type=float, default=0.2)
    ap.add_argument("--ent-coef", type=float, default=0.0)
    ap.add_argument("--vf-coef", type=float, default=0.5)
    ap.add_argument("--max-grad-norm", type=float, default=0.5)
    ap.add_argument("--episode-duration", type=float, default=None,
                    help="override the id's episode length [s]")
    ap.add_argument("--quiet", action="store_true")
    return ap.parse_args(argv)


def layer(n_in: int, n_out: int, std: float = np.sqrt(2)) -> nn.Linear:
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, std)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    def __init__(self, n_obs: int, n_act: int):
        super().__init__()
        self.critic = nn.Sequential(layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0))
        self.actor_mean = nn.Sequential(layer(n_obs, 64), nn.Tanh(), layer(64, 64), nn.Tanh(),
                                        layer(64, n_act, 0.01))
        self.actor_logstd = nn.Parameter(torch.full((1, n_act), -2.0))

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x)

    def act(self, x: torch.Tensor, action: torch.Tensor | None = None):
        mean = self.actor_mean(x)
        dist = torch.distributions.Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)


def make_envs(args: argparse.Namespace):
    kw = {} if args.episode_duration is None else {"episode_duration": args.episode_duration}
    envs = gym.make_vec(args.env_id, num_envs=args.num_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **kw)
    return gym.wrappers.vector.ClipAction(envs)


class EpisodeLog:
    """Per-sub-env return and length; an ended episode is logged with what ``final_info`` says."""

    def __init__(self, n: int, quiet: bool):
        self.ret, self.len = np.zeros(n), np.zeros(n, np.int64)
        self.episodes: list[dict] = []
        self.quiet = quiet

    def add(self, reward: np.ndarray, done: np.ndarray, infos: dict, step: int) -> None:
        self.ret += reward
        self.len += 1
        final = infos.get("final_info", {})
        for i in np.flatnonzero(done):
            reason = final["termination_reason"][i] if "termination_reason" in final else None
            energy = float(final["friction_energy_j"][i]) if "friction_energy_j" in final else None
            ep = {"global_step": step, "return": float(self.ret[i]), "length": int(self.len[i]),
                  "termination_reason": reason, "friction_energy_j": energy}
            self.episodes.append(ep)
            if not self.quiet:
                print(json.dumps(ep))
        self.ret[done], self.len[done] = 0.0, 0


def main(argv: list[str] | None = None) -> list[dict]:
    args = parse_args(argv)
    rng_seed = args.seed
    np.random.seed(rng_seed)
    torch.manual_seed(rng_seed)
    envs = make_envs(args)
    n, T = args.num_envs, args.num_steps
    n_obs = envs.single_observation_space.shape[0]
    n_act = envs.single_action_space.shape[0]
    agent = Agent(n_obs, n_act)
    opt = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)
    obs_b = torch.zeros((T, n, n_obs))
    act_b = torch.zeros((T, n, n_act))
    logp_b, rew_b, done_b, val_b = (torch.zeros((T, n)) for _ in range(4))
    batch = n * T
    mb = batch // args.num_minibatches
    log = EpisodeLog(n, args.quiet)
    obs, _ = envs.reset(seed=args.seed)
    envs.action_space.seed(args.seed)
    next_obs = torch.as_tensor(obs)
    next_done = torch.zeros(n)
    step = 0
    for _ in range(max(1, args.total_timesteps // batch)):
        for t in range(T):
            step += n
            obs_b[t], done_b[t] = next_obs, next_done
            with torch.no_grad():
                action, logp, _, value = agent.act(next_obs)
            val_b[t], act_b[t], logp_b[t] = value.flatten(), action, logp
            obs, reward, term, trunc, infos = envs.step(action.numpy())
            log.add(reward, term | trunc, infos, step)
            reward = np.asarray(reward, np.float64).copy()
            if "final_obs" in infos:  # SAME_STEP: bootstrap a time limit from the episode's last obs
                for i in np.flatnonzero(trunc & ~term):
                    with torch.no_grad():
                        v_last = agent.value(torch.as_tensor(infos["final_obs"][i])[None])
                    reward[i] += args.gamma * float(v_last)
            rew_b[t] = torch.as_tensor(reward, dtype=torch.float32)
            next_obs, next_done = torch.as_tensor(obs), torch.as_tensor(term | trunc, dtype=torch.float32)
        with torch.no_grad():  # GAE
            next_value = agent.value(next_obs).flatten()
            adv = torch.zeros_like(rew_b)
            last = torch.zeros(n)
            for t in reversed(range(T)):
                nonterm = 1.0 - (next_done if t == T - 1 else done_b[t + 1])
                nv = next_value if t == T - 1 else val_b[t + 1]
                delta = rew_b[t] + args.gamma * nv * nonterm - val_b[t]
                last = delta + args.gamma * args.gae_lambda * nonterm * last
                adv[t] = last
            ret = adv + val_b
        b_obs, b_act = obs_b.reshape(batch, n_obs), act_b.reshape(batch, n_act)
        b_logp, b_adv, b_ret = logp_b.reshape(-1), adv.reshape(-1), ret.reshape(-1)
        order = np.arange(batch)
        for _ in range(args.update_epochs):
            np.random.shuffle(order)
            for s in range(0, batch, mb):
                j = order[s:s + mb]
                _, logp, ent, v = agent.act(b_obs[j], b_act[j])
                ratio = (logp - b_logp[j]).exp()
                a = b_adv[j]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg = torch.max(-a * ratio, -a * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef)).mean()
                v_loss = 0.5 * ((v.flatten() - b_ret[j]) ** 2).mean()
                loss = pg - args.ent_coef * ent.mean() + args.vf_coef * v_loss
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                opt.step()
    envs.close()
    return log.episodes


if __name__ == "__main__":
    eps = main(sys.argv[1:])
    print(f"{len(eps)} episodes logged", file=sys.stderr)
