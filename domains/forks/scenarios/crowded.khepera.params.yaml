# interrap tune: DynamicPrioritySelection parameters (docs/cli.md)
# scenario: crowded dock, khepera world, cooperative agents
# training seeds 1..40, 30 evaluations of LN_SBPLX: 28.00 orders done
# held-out seeds 401..460: static 27.93 done, 5.2 collisions; tuned 27.97 done, 3.7 collisions
selection: dynamic
# local agents, seeds 1..20, 101..120, 201..240: static 24.93 done, 5.6 collisions; these 25.76 done
# (+0.84 [+0.13, +1.55] per seed), 6.4 collisions (+0.85 [-1.08, +2.78]); reactive agents did worse
# (seeds 1..20, 101..120: 8.83 done against 12.33), so they select statically
agents: [cooperative, local]
parameters:
  class_weight.physical: 5.5  # [0, 10] base priority of physical patterns (avoid harm)
  class_weight.task: 4.5  # [0, 10] base priority of task patterns (transport orders)
  class_weight.social: 1  # [0, 10] base priority of social patterns (help others)
  class_weight.optimisation: 0  # [0, 10] base priority of optimisation patterns
  dos_weight: 0.2  # [-5, 5] weight of the degree of satisfaction (how much of the goal is achieved)
  resource_weight: -0.3  # [-5, 5] weight of the cycles a pattern has run (the resources it consumed, up to 100)
  waiting_weight: 0  # [0, 5] weight of the cycles a pattern has waited (up to 100)
