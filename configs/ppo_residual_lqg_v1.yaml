# PPO residual on the speed-scheduled LQG, voltage only (flutter_env/FinFlutter-Benchmark-v1, light sheet),
# trained on the score-aligned reward under protocol v2's rate noise. Aimed at issue 14's voltage-only goal
# (match the LQG's worst-case LCO-free speed, 710 m/s, and its held-out one, 805 m/s): the policy starts at
# the LQG's level (its action is added to the LQG's) and sees the LQG's Kalman estimate.
#
#   python train.py --config configs/ppo_residual_lqg_v1.yaml --seed 0
#   python -m agents.evaluate_v2 --run runs/ppo_residual_lqg_v1_s0 --name ppo-residual-lqg --out out/v2
#
# Options: see configs/ppo_residual_semi_active_v1.yaml and docs/envs.md "Training options". Here the
# residual is ±0.5 of the ±28 V channel (±14 V), and the curriculum widens the training speeds from
# 600-760 m/s to 600-950 m/s (above ~950 m/s no voltage controller on this drive recovers: issue 14).
algo: ppo
env_id: flutter_env/FinFlutter-Benchmark-v1
seed: 0

budget:
  max_train_minutes: 12.5

wrappers:
  rate_noise_deg_s: protocol
  residual: {base: lqg+light, scale: [0.5]}
  aligned_reward: {}
  curriculum: {start: [600, 760], end: [600, 950], ramp_fraction: 0.4}

flutter_env/FinFlutter-Benchmark-v1:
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
