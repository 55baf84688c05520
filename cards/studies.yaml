# The studies demoflow reproduces (../shared/seeds), their citations, and the tasks each one uses.
# A dataset card cites every study whose `tasks` holds the dataset's task name, whose `families`
# holds its task family, or one of whose `match` words occurs in the lower-cased task name.
"000":
  title: "Learning Efficient Planning-based Rewards for Imitation Learning"
  short: "vPERL: planning-based rewards from one-life demonstrations (Atari, inverted pendulums)"
  families: [atari]
  tasks: [InvertedPendulum-v5, InvertedDoublePendulum-v5]
  match: []
  bibtex: |
    @misc{vperl2021,
      title        = {Learning Efficient Planning-based Rewards for Imitation Learning},
      author       = {Anonymous},
      year         = {2021},
      howpublished = {Submitted to the International Conference on Learning Representations (ICLR 2021), under double-blind review}
    }
"001":
  title: "Learning from Demonstrations: Applications to Autonomous UAV Landing and Minecraft"
  short: "GAIL and BC from SAC experts and human pilots; DQfD on Minecraft tree chopping"
  families: [classic]
  tasks: [Hopper-v5]
  match: [uav, landing, minecraft, tree]
  bibtex: |
    @misc{kalkur_lfd,
      title        = {Learning from Demonstrations: Applications to Autonomous {UAV} Landing and Minecraft},
      author       = {Kalkur, Prabhasa},
      howpublished = {Master's thesis}
    }
"002":
  title: "Evaluation of Autonomous Warehouse Navigation through General Reinforcement and Imitation Learning Algorithms: A Comparative Study of PPO, BC and GAIL Methods"
  short: "PPO, BC, GAIL and their combinations on 8-level warehouse navigation"
  families: []
  tasks: []
  match: [warehouse]
  bibtex: |
    @misc{warehouse_ppo_bc_gail,
      title        = {Evaluation of Autonomous Warehouse Navigation through General Reinforcement and Imitation Learning Algorithms: A Comparative Study of {PPO}, {BC} and {GAIL} Methods},
      howpublished = {Degree project}
    }
