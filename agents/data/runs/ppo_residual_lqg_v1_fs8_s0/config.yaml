algo: ppo
env_id: flutter_env/FinFlutter-Benchmark-v1
seed: 0
n_timesteps: 1000000
n_envs: 64
policy: MlpPolicy
normalize:
  norm_obs: true
  norm_reward: true
hyperparams:
  n_steps: 256
  batch_size: 4096
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: 0.0001
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
      pi:
      - 64
      - 64
      vf:
      - 64
      - 64
    log_std_init: -1.5
    activation_fn: tanh
env_kwargs:
  frame_stack: 8
eval:
  freq_steps: 500000
  n_episodes: 32
  seed: 12345
checkpoint:
  freq_steps: 500000
  keep: 2
  replay_buffer: false
evaluation:
  protocol: v2
  baselines: pid+nominal,pid+light
  which: best
budget:
  max_train_minutes: 8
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
- budget.max_train_minutes=8
- env_kwargs.frame_stack=8
