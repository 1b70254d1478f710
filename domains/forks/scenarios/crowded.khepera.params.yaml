# interrap tune: DynamicPrioritySelection parameters (docs/cli.md)
# scenario: crowded dock, khepera world, cooperative agents
# training seeds 1..40, 30 evaluations of LN_SBPLX: 28.00 orders done
# held-out seeds 401..460: static 27.93 done, 5.2 collisions; tuned 27.97 done, 3.7 collisions
selection: dynamic
agents: cooperative
parameters:
  class_weight.physical: 5.5  # [0, 10] base priority of physical patterns (avoid harm)
  class_weight.task: 4.5  # [0, 10] base priority of task patterns (transport orders)
  class_weight.social: 1  # [0, 10] base priority of social patterns (help others)
  class_weight.optimisation: 0  # [0, 10] base priority of optimisation patterns
  dos_weight: 0.2  # [-5, 5] weight of the degree of satisfaction (how much of the goal is achieved)
  resource_weight: -0.3  # [-5, 5] weight of the cycles a pattern has run (the resources it consumed, up to 100)
  waiting_weight: 0  # [0, 5] weight of the cycles a pattern has waited (up to 100)
