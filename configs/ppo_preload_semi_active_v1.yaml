# PPO preload-only residual on the LQG + latched semi-active sheet (flutter_env/FinFlutter-SemiActive-v1):
# the voltage is the LQG's as it is, the policy (1-D action) moves only the preload, on the score-aligned
# reward. Issue 14's semi-active goal, limit (2) of docs/results.md "RL on protocol v2": the voltage
# residual excited the fin at 600-850 m/s. The leaderboard row ppo-preload-semi (3 seeds x 10 M steps).
#
#   python train.py --config configs/ppo_preload_semi_active_v1.yaml --seed 0
#   python -m agents.evaluate_v2 --run runs/ppo_preload_semi_active_v1_s0 --name ppo-preload-semi --out out/v2
#
# Options (agents/wrappers.py, agents/residual.py; docs/envs.md "Training options"):
#   wrappers.residual        channels [1]: the policy's action added to the base's preload only (±2: anywhere
#                            in [n_min, n_max]); the voltage column is lqg+latched-sheet's (the LQG's). A zero
#                            action is lqg+latched-sheet bit for bit. The LQG's Kalman estimate (19 states +
#                            its LQR voltage) and the base actions appended to the observation.
#   wrappers.aligned_reward  as configs/ppo_residual_semi_active_v1.yaml with friction + preload power 0.05 W
#                            costing 1 (the fine-tune of ppo-residual-semi). The linear friction charge
#                            (friction_linear > 0, rewards.linear_friction_charge) was piloted at 3 M steps and
#                            raised the service power (docs/results.md), so it is off here.
#   wrappers.rate_noise_deg_s  protocol v2's rate noise (1.571 deg/s) during training too.
#   wrappers.curriculum      training speeds 600-800 m/s at the start, widened to 600-1100 by 40 % of the budget.
algo: ppo
env_id: flutter_env/FinFlutter-SemiActive-v1
seed: 0

budget:
  max_train_minutes: 12.5

wrappers:
  rate_noise_deg_s: protocol
  residual: {base: lqg+latched-sheet, channels: [1], scale: [2.0]}
  aligned_reward: {friction_ref_w: 0.05}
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
    target_entropy: -1.0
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
