# PPO on the light friction-sheet scenario, in the form used before 0.2 (kept so that runs made
# with it resume and reproduce): the task written out as env_kwargs on FinFlutter-LightFriction-v0
# plus train.py's `reward_shaping` transform. configs/ppo_light_friction.yaml is the same run on the
# registered id flutter_env/FinFlutter-Benchmark-v0 (same observations and rewards, bit for bit).
#
#   python train.py --config configs/ppo_light_friction_legacy.yaml   # -> runs/ppo_light_friction_legacy_s0
#
# Budget: see `budget` below (measured on the 2-core development machine). RL-Zoo style:
# hyperparameters keyed by env id, then algorithm; `env_kwargs` are FinFlutterConfig
# fields (flutter_env/envs/config.py), `reward` its RewardWeights, `randomize` a
# domain-randomisation spec (flutter_env/envs/randomization.py). Any entry can be
# overridden on the command line: --set hyperparams.learning_rate=1e-4,
# --set env_kwargs.reward.lco=2, --set n_timesteps=500000.
algo: ppo
env_id: flutter_env/FinFlutter-LightFriction-v0
seed: 0

budget:
  # The default run: 16M env steps, ~11 min on an idle 2-core machine (~24k steps/s measured,
  # docs/results.md); the final evaluation adds < 1 min. On a busy machine the wall-clock cap
  # stops training at 12.5 min (then checkpoint, model and evaluation as usual), so the main
  # command stays within ~15 min; training.json records which limit ended the run. A seed
  # reproduces a run exactly when the step budget, not the cap, ends it.
  max_train_minutes: 12.5

flutter_env/FinFlutter-LightFriction-v0:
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

env_kwargs:
  friction: light           # the light sheet (F_c, F_s x0.1) the agent flies with
  action_mode: voltage
  max_voltage: 28.0         # action +-1 = +-28 V added to the PID output (the supply; as the LQG baseline)
  frame_stack: 3            # the last 3 frames (3 ms) of the 9 observation entries
  obs_angle_deg: 0.2        # observed angles in units of 0.2 deg (rates: 0.2 deg at 50 Hz), clipped at 10:
                            # freeplay-sized motions are O(1) inputs (no running normalisation needed)
  sensor_noise_deg: 0.005   # as in the evaluation protocol
  episode_duration: 1.0
  reward:                   # env reward weights (flutter_env/envs/rewards.py)
    lco: 0.05               # (δ - δ_cmd)²/e²: kept small, it also charges the fin for resting at ±e
    friction: 0.1           # P_f / 1 W
    effort: 0.01
    tracking: 0.05
    divergence_penalty: 100.0
  randomize:
    speed: {dist: uniform, low: 600.0, high: 1050.0}
    delta0_deg: {dist: choice, values: [0.5, 1.0, 2.0]}
    freeplay_deg: {dist: uniform, low: 0.1, high: 0.5}
    guidance: {dist: choice, values: [hold, hold, hold, steps]}

reward_shaping:             # training only; train.py moves it into env_kwargs.shaping (the env shapes it)
  mode: bounded             # per step 1/(1 + cost) in (0, 1]: divergence forfeits the rest of the episode
  fin_rate_weight: 1.0      # + (δ̇/δ̇_ref)² in the cost, δ̇_ref = a 0.2° oscillation at 55 Hz
  fin_rate_ref_deg: 0.2
  fin_rate_ref_hz: 55.0

eval:                       # evaluation during training (EvalCallback, deterministic, seeded scenarios)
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
