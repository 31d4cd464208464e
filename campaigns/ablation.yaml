description: >
  As it ran, before the acceptance study (every child placed; phototaxis' 1/d^2 lamp at 0.04: pinned below).
  The declared ablation (results/ablation/notes.md), 20 paired repeats on selection seeds 0-19 per row: the
  readings of formula (1) (wheel drive; phototaxis' lamp) and the paper-era world's choices (wheel speed, the
  wedge rule, PDE's parents; RF's success test; wheel geometry and the control period, which change the compiled
  program), then the table with the rule's decisions. Commit the step folders into results/ablation/ and
  ablation.md / .json into results/.
steps:
  - name: phototaxis_readings
    run: configs/phototaxis.yaml
    set:
      - optimiser.params.acceptance=every_child
      - "env.sensors.light_attenuation=[0.0, 0.0, 1.0]"
      - env.sensors.light_intensity=0.04
      - name=phototaxis_readings
      - seed=0
      - optimiser.repeats=20
      - "sweep=[{seed: 0}, {env.controller.wheel_drive: forward},
         {env.sensors.light_attenuation: [0.0, 1.0, 0.0], env.sensors.light_intensity: 0.05},
         {env.sensors.light_attenuation: [0.0, 1.0, 0.0], env.sensors.light_intensity: 0.03},
         {env.sensors.light_intensity: 0.01}]"
  - name: rf_localization_readings
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child, name=rf_localization_readings, seed=0, optimiser.repeats=20,
          "sweep=[{seed: 0}, {env.controller.wheel_drive: forward}]"]
  - name: phototaxis_choices
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_choices, seed=0, optimiser.repeats=20,
          "sweep=[{env.robot.max_wheel_speed: 5.0}, {env.robot.max_wheel_speed: 20.0}, {env.robot.wedge_rule: false},
                  {optimiser.params.parent_selection: extremes}]"]
  - name: rf_localization_choices
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child, name=rf_localization_choices, seed=0, optimiser.repeats=20,
          "sweep=[{env.robot.max_wheel_speed: 5.0}, {env.robot.max_wheel_speed: 20.0}, {env.robot.wedge_rule: false},
                  {optimiser.params.parent_selection: extremes}, {env.task.success_radius: 0.1}]"]
  - name: phototaxis_proto_wheels
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_proto_wheels, seed=0, optimiser.repeats=20, env.robot.wheel_radius=0.0075,
          env.robot.axle_length=0.052]
  - name: rf_localization_proto_wheels
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child, name=rf_localization_proto_wheels, seed=0, optimiser.repeats=20, env.robot.wheel_radius=0.0075,
          env.robot.axle_length=0.052]
  - name: phototaxis_control_32ms
    run: configs/phototaxis.yaml
    set: [optimiser.params.acceptance=every_child, "env.sensors.light_attenuation=[0.0, 0.0, 1.0]", env.sensors.light_intensity=0.04, name=phototaxis_control_32ms, seed=0, optimiser.repeats=20, env.sim.control_period=0.032]
  - name: rf_localization_control_32ms
    run: configs/rf_localization.yaml
    set: [optimiser.params.acceptance=every_child, name=rf_localization_control_32ms, seed=0, optimiser.repeats=20, env.sim.control_period=0.032]
  - name: ablation
    ablation: [phototaxis_readings, rf_localization_readings, phototaxis_choices, rf_localization_choices,
               phototaxis_proto_wheels, rf_localization_proto_wheels, phototaxis_control_32ms,
               rf_localization_control_32ms]
    notes: results/ablation/notes.md
