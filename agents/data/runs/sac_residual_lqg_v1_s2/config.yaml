algo: sac
env_id: flutter_env/FinFlutter-Benchmark-v1
seed: 2
n_timesteps: 1000000
n_envs: 16
policy: MlpPolicy
normalize:
  norm_obs: true
  norm_reward: false
hyperparams:
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  train_freq: 1
  gradient_steps: 1
  gamma: 0.995
  tau: 0.005
  ent_coef: auto
  target_entropy: -2.0
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -2.0
env_kwargs: {}
eval:
  freq_steps: 100000
  n_episodes: 32
  seed: 12345
checkpoint:
  freq_steps: 100000
  keep: 2
  replay_buffer: false
evaluation:
  protocol: v2
  baselines: pid+nominal,pid+light
  which: best
budget:
  max_train_minutes: 5
wrappers:
  rate_noise_deg_s: protocol
  residual:
    base: lqg+light
    scale:
    - 0.5
  aligned_reward: {}
  curriculum:
    start:
    - 600
    - 760
    end:
    - 600
    - 950
    ramp_fraction: 0.4
source_config: configs/ppo_residual_lqg_v1.yaml
overrides:
- budget.max_train_minutes=5
- eval.freq_steps=100000
- checkpoint.freq_steps=100000
