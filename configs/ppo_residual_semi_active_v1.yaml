# PPO residual on the LQG + latched semi-active sheet (flutter_env/FinFlutter-SemiActive-v1, 2-D action:
# voltage, preload), trained on the score-aligned reward under protocol v2's rate noise. Aimed at issue
# 14's semi-active goal: the latched heuristic reaches 1100 m/s LCO-free but presses the sheet in most
# guidance runs (0.79 W service friction power); the residual may release it where it is not needed.
#
#   python train.py --config configs/ppo_residual_semi_active_v1.yaml --seed 0
#   python -m agents.evaluate_v2 --run runs/ppo_residual_semi_active_v1_s0 --name ppo-residual-semi --out out/v2
#
# Options (agents/wrappers.py, agents/residual.py; docs/envs.md "Training options"):
#   wrappers.residual        the policy's action added to the baseline's (lqg+latched-sheet: the LQG voltage,
#                            preload -1 until its detector fires, then +1); the LQG's Kalman estimate
#                            (19 states + its LQR voltage) and the base actions appended to the observation.
#                            scale: voltage residual ±0.25 (±7 V), preload ±2 (anywhere in [n_min, n_max]).
#   wrappers.aligned_reward  flutter-band oscillation (δ − δ_cmd high-passed at 20 Hz, 0.02° costs 1, full
#                            weight from 0.5 s), friction + preload drive power (0.1 W costs 1), electrical
#                            power (1 W costs 0.02); bounded 1/(1 + cost), 0 on divergence.
#   wrappers.rate_noise_deg_s  protocol v2's rate noise (1.571 deg/s) during training too.
#   wrappers.curriculum      training speeds 600-800 m/s at the start, widened to 600-1100 by 40 % of the budget.
algo: ppo
env_id: flutter_env/FinFlutter-SemiActive-v1
seed: 0

budget:
  max_train_minutes: 12.5

wrappers:
  rate_noise_deg_s: protocol
  residual: {base: lqg+latched-sheet, scale: [0.25, 2.0]}
  aligned_reward: {}
  curriculum: {start: [600, 800], end: [600, 1100], ramp_fraction: 0.4}

flutter_env/FinFlutter-SemiActive-v1:
  ppo:
    n_timesteps: 4.0e6
    n_envs: 64
    policy: MlpPolicy
    normalize: {norm_obs: true, norm_reward: true}
    n_steps: 256            # x 64 envs = 16384 steps per update
    batch_size: 4096
    n_epochs: 10
    gamma: 0.995            # 0.2 s horizon at 1 kHz
    gae_lambda: 0.95
    learning_rate: 1.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [64, 64], vf: [64, 64]}, log_std_init: -1.5, activation_fn: tanh}
  sac:
    n_timesteps: 1.0e6
    n_envs: 16
    policy: MlpPolicy
    normalize: {norm_obs: true, norm_reward: false}
    learning_rate: 3.0e-4
    buffer_size: 300000
    batch_size: 256
    learning_starts: 10000
    train_freq: 1           # one vector step = 16 env steps
    gradient_steps: 1
    gamma: 0.995
    tau: 0.005
    ent_coef: auto
    target_entropy: -2.0
    policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}

env_kwargs: {}

eval:
  freq_steps: 500000
  n_episodes: 32
  seed: 12345

checkpoint:
  freq_steps: 500000
  keep: 2
  replay_buffer: false      # no replay buffer in the run folder (kept small)

evaluation:                 # protocol v2 is run by agents.evaluate_v2 (see the command above)
  protocol: v2
