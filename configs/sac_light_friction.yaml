# SAC on the light friction-sheet scenario.
#
#   python train.py --config configs/sac_light_friction.yaml
#
# Same task, reward and randomisation as configs/ppo_light_friction.yaml (see there);
# RL-Zoo style hyperparameters keyed by env id, then algorithm. Off-policy SB3 on 2 CPU
# cores did 2.6 k (SAC) / 3.9 k (TD3) env steps/s here (one gradient step per 16 env steps), so
# the budget below is a 15-minute one too (the wall-clock cap ends it on a busy machine),
# with far fewer steps than PPO.
algo: sac
env_id: flutter_env/FinFlutter-Benchmark-v0
seed: 0

budget:
  max_train_minutes: 12.5

flutter_env/FinFlutter-Benchmark-v0:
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
  freq_steps: 500000
  keep: 2
  replay_buffer: true       # off-policy: the replay buffer goes into the checkpoint (exact resume)

evaluation:                 # the benchmark run at the end of training (agents/protocol.md)
  protocol: full
  which: best
  baselines: pid+nominal,pid+light
