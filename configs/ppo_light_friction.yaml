# PPO on the light friction-sheet scenario: the default config of train.py.
#
#   python train.py --config configs/ppo_light_friction.yaml
#
# Budget: see `budget` below (measured on the 2-core development machine). RL-Zoo style:
# hyperparameters keyed by env id, then algorithm; `env_kwargs` are FinFlutterConfig
# fields (flutter_env/envs/config.py), `reward` its RewardWeights, `randomize` a
# domain-randomisation spec (flutter_env/envs/randomization.py). Any entry can be
# overridden on the command line: --set hyperparams.learning_rate=1e-4,
# --set env_kwargs.reward.lco=2, --set n_timesteps=500000.
algo: ppo
env_id: flutter_env/FinFlutter-Benchmark-v0
seed: 0

budget:
  # The default run: 16M env steps, ~11 min on an idle 2-core machine (~24k steps/s measured,
  # docs/results.md); the final evaluation adds < 1 min. On a busy machine the wall-clock cap
  # stops training at 12.5 min (then checkpoint, model and evaluation as usual), so the main
  # command stays within ~15 min; training.json records which limit ended the run. A seed
  # reproduces a run exactly when the step budget, not the cap, ends it.
  max_train_minutes: 12.5

flutter_env/FinFlutter-Benchmark-v0:
  ppo:
    n_timesteps: 1.6e7
    n_envs: 64
    policy: MlpPolicy
    normalize: {norm_obs: false, norm_reward: true}
    n_steps: 256            # x 64 envs = 16384 steps per update
    batch_size: 4096
    n_epochs: 10
    gamma: 0.99
    gae_lambda: 0.95
    learning_rate: 1.0e-4
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    policy_kwargs: {net_arch: {pi: [64, 64], vf: [64, 64]}, log_std_init: -2.0, activation_fn: tanh}
  # with --algo sac / td3 (same sections as configs/sac_light_friction.yaml, td3_light_friction.yaml)
  sac:
    n_timesteps: 2.0e6
    n_envs: 16
    policy: MlpPolicy
    normalize: {norm_obs: false, norm_reward: false}
    learning_rate: 3.0e-4
    buffer_size: 500000
    batch_size: 256
    learning_starts: 10000
    train_freq: 1           # one vector step = 16 env steps
    gradient_steps: 1
    gamma: 0.99
    tau: 0.005
    ent_coef: auto
    target_entropy: -2.0
    policy_kwargs: {net_arch: [128, 128], log_std_init: -2.0}
  td3:
    n_timesteps: 2.0e6
    n_envs: 16
    policy: MlpPolicy
    normalize: {norm_obs: false, norm_reward: false}
    learning_rate: 1.0e-3
    buffer_size: 500000
    batch_size: 256
    learning_starts: 10000
    train_freq: 1           # one vector step = 16 env steps
    gradient_steps: 1
    gamma: 0.99
    tau: 0.005
    policy_delay: 2
    target_policy_noise: 0.1
    target_noise_clip: 0.3
    action_noise: {type: normal, sigma: 0.1}
    policy_kwargs: {net_arch: [128, 128]}

env_kwargs: {}              # the task is the id (flutter_env/envs/benchmark.py): observation (3 frames,
                            # 0.2 deg units, 0.005 deg noise), +-28 V action, the bounded shaped reward with
                            # its fin-rate term, speeds 600-1050 m/s. Any FinFlutterConfig field set here
                            # overrides the id's (e.g. --set env_kwargs.reward.friction=1.0 changes that
                            # weight only). Before 0.2 these settings were written out here on
                            # FinFlutter-LightFriction-v0, with a `reward_shaping` transform inside
                            # train.py: configs/ppo_light_friction_legacy.yaml keeps that form, and the
                            # two give the same observations and rewards bit for bit
                            # (tests/envs/test_benchmark_task.py).

eval:                       # evaluation during training (deterministic, seeded scenarios), scored by the
                            # env's weighted reward (info["reward_unshaped"]), as before 0.2
  freq_steps: 250000
  n_episodes: 32
  seed: 12345

checkpoint:
  freq_steps: 250000
  keep: 2
  replay_buffer: true       # off-policy: the replay buffer goes into the checkpoint (exact resume)

evaluation:                 # the benchmark run at the end of training (agents/protocol.md)
  protocol: full
  which: best
  baselines: pid+nominal,pid+light
