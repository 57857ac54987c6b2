generated_by: python -m agents.design_classical --model v1
model: v1
env_id: flutter_env/FinFlutter-LightFriction-v1
tuning_protocol:
  speeds:
  - 600.0
  - 625.0
  - 650.0
  - 675.0
  - 700.0
  - 725.0
  - 750.0
  - 775.0
  - 800.0
  - 825.0
  - 850.0
  - 875.0
  - 900.0
  - 925.0
  - 950.0
  - 975.0
  - 1000.0
  - 1025.0
  - 1050.0
  - 1075.0
  - 1100.0
  delta0_deg:
  - 0.5
  - 1.0
  - 2.0
  freeplay_deg:
  - 0.1
  - 0.2
  - 0.5
  seeds:
  - 99
  duration: 1.5
selection_rule: max worst-case LCO-free speed, then max mean onset over (delta0, e),
  then max onset at (1 deg, 0.2 deg), then min guidance friction power
wall_s: 396.4
best_fc_factor: 100.0
best_Fc_n_m: 125.64999999999999
tried:
- fc_factor: 0.01
  Fc_n_m: 0.012565
  lco_free_worst_m_s: 625.0
  onset_ref_m_s: 650.0
  onset_mean_m_s: 697.2222222222222
  friction_power_release_w: 1.7689054887643119
  friction_power_guidance_w: 0.049023943243357564
  divergence_rate: 0.656084656084656
  action_rms: 0.0
- fc_factor: 0.03
  Fc_n_m: 0.037695
  lco_free_worst_m_s: 625.0
  onset_ref_m_s: 650.0
  onset_mean_m_s: 697.2222222222222
  friction_power_release_w: 2.0086930028231964
  friction_power_guidance_w: 0.0503923487653278
  divergence_rate: 0.656084656084656
  action_rms: 0.0
- fc_factor: 0.1
  Fc_n_m: 0.12565
  lco_free_worst_m_s: 625.0
  onset_ref_m_s: 650.0
  onset_mean_m_s: 708.3333333333334
  friction_power_release_w: 2.524024967376096
  friction_power_guidance_w: 0.05151759653184203
  divergence_rate: 0.656084656084656
  action_rms: 0.0
- fc_factor: 0.3
  Fc_n_m: 0.37694999999999995
  lco_free_worst_m_s: 625.0
  onset_ref_m_s: 675.0
  onset_mean_m_s: 722.2222222222222
  friction_power_release_w: 3.443989858280835
  friction_power_guidance_w: 0.056853500803247234
  divergence_rate: 0.6507936507936508
  action_rms: 0.0
- fc_factor: 1.0
  Fc_n_m: 1.2565
  lco_free_worst_m_s: 675.0
  onset_ref_m_s: 750.0
  onset_mean_m_s: 775.0
  friction_power_release_w: 6.393159466289769
  friction_power_guidance_w: 0.08938747749850424
  divergence_rate: 0.6031746031746031
  action_rms: 0.0
- fc_factor: 2.0
  Fc_n_m: 2.513
  lco_free_worst_m_s: 725.0
  onset_ref_m_s: 800.0
  onset_mean_m_s: 811.1111111111111
  friction_power_release_w: 2.2083864504251087
  friction_power_guidance_w: 0.13057604912302953
  divergence_rate: 0.5661375661375662
  action_rms: 0.0
- fc_factor: 3.0
  Fc_n_m: 3.7695
  lco_free_worst_m_s: 750.0
  onset_ref_m_s: 825.0
  onset_mean_m_s: 822.2222222222222
  friction_power_release_w: 0.1822062505013583
  friction_power_guidance_w: 0.1602781379995136
  divergence_rate: 0.5396825396825397
  action_rms: 0.0
- fc_factor: 5.0
  Fc_n_m: 6.2825
  lco_free_worst_m_s: 750.0
  onset_ref_m_s: 825.0
  onset_mean_m_s: 827.7777777777778
  friction_power_release_w: 0.18089116989824425
  friction_power_guidance_w: 0.1958635458906322
  divergence_rate: 0.5343915343915344
  action_rms: 0.0
- fc_factor: 10.0
  Fc_n_m: 12.565
  lco_free_worst_m_s: 750.0
  onset_ref_m_s: 825.0
  onset_mean_m_s: 830.5555555555555
  friction_power_release_w: 0.18770578830369972
  friction_power_guidance_w: 0.23160076838332952
  divergence_rate: 0.5343915343915344
  action_rms: 0.0
- fc_factor: 30.0
  Fc_n_m: 37.695
  lco_free_worst_m_s: 775.0
  onset_ref_m_s: 825.0
  onset_mean_m_s: 825.0
  friction_power_release_w: 0.1783223946982483
  friction_power_guidance_w: 0.25957507771937466
  divergence_rate: 0.5238095238095238
  action_rms: 0.0
- fc_factor: 100.0
  Fc_n_m: 125.64999999999999
  lco_free_worst_m_s: 800.0
  onset_ref_m_s: 825.0
  onset_mean_m_s: 827.7777777777778
  friction_power_release_w: 0.17615359439214312
  friction_power_guidance_w: 0.26100311783428504
  divergence_rate: 0.5079365079365079
  action_rms: 0.0
